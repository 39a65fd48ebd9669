"""The compiled kernels of `knifegrip.jit` (imports numba: import this module only through
`knifegrip.jit.kernel`). Module-level functions, so that numba's cache (``cache=True``, in
``__pycache__``) finds them again in the next process; no ``fastmath`` anywhere."""

from __future__ import annotations

import types

import numba
import numpy as np
from llvmlite import ir
from numba import types as nt
from numba.extending import intrinsic

from knifegrip.mechanics import contact_forces

jit = numba.njit(cache=True)


@intrinsic
def _fma(typingctx, a, b, c):  # noqa: ARG001
    """a * b + c, rounded once (llvm.fma)."""
    sig = nt.float64(nt.float64, nt.float64, nt.float64)

    def codegen(context, builder, signature, args):  # noqa: ARG001
        return builder.fma(*args)

    return sig, codegen


@intrinsic
def _libm_pow(typingctx, x, y):  # noqa: ARG001
    """libm's pow(x, y), as Python's ``x ** y`` and ``math.pow`` call it; marked ``nobuiltin`` so
    that LLVM does not fold pow(x, 2.0) into x * x (which differs in ~1 of 1200 cases)."""
    sig = nt.float64(nt.float64, nt.float64)

    def codegen(context, builder, signature, args):  # noqa: ARG001
        double = ir.DoubleType()
        fn = builder.module.globals.get("pow")
        if fn is None:
            fn = ir.Function(builder.module, ir.FunctionType(double, [double, double]), name="pow")
            fn.attributes.add("nobuiltin")
        return builder.call(fn, args)

    return sig, codegen


def _compiled(fn, names: dict):
    """`fn`'s own code compiled, its globals with `names` replaced: the same source, the same
    operations in the same order."""
    scope = dict(fn.__globals__)
    scope.update(names)
    clone = types.FunctionType(fn.__code__, scope, fn.__name__, fn.__defaults__, fn.__closure__)
    clone.__qualname__ = fn.__qualname__
    clone.__module__ = fn.__module__
    return jit(clone)


_helpers: dict = {"_pow": _libm_pow}
_helpers["_cross"] = _compiled(contact_forces._cross, {})
_helpers["_dot"] = _compiled(contact_forces._dot, {})
_helpers["_cone_interval"] = _compiled(contact_forces._cone_interval, _helpers)
solve = _compiled(contact_forces._solve, _helpers)
"""`contact_forces._solve` compiled: (inputs (37,), outputs (33,)) -> solved."""


@jit
def libm_pow(x, y):
    return _libm_pow(x, y)


@jit
def transposed_product(frame, f, w):
    """w = frame.T @ f for one 3x3 frame (row-major, 9 entries), as OpenBLAS's dgemv computes it
    for numpy here: per entry, fma(F[2,j], f2, fma(F[1,j], f1, F[0,j] * f0))."""
    for j in range(3):
        w[j] = _fma(frame[6 + j], f[2], _fma(frame[3 + j], f[1], frame[j] * f[0]))


@jit
def _contact_force(frame, efc_force, adr, dim, i, w):
    """World force of contact i into w[:3] (frame.T @ f, in `transposed_product`'s order) and its
    normal component into w[3]; f as mj_contactForce gives it on an elliptic cone (the contact's
    efc forces, zero without any)."""
    f0 = f1 = f2 = 0.0
    a = adr[i]
    if a >= 0:
        f0 = efc_force[a]
        if dim[i] > 1:
            f1 = efc_force[a + 1]
            f2 = efc_force[a + 2]
    for j in range(3):
        w[j] = _fma(frame[i, 6 + j], f2, _fma(frame[i, 3 + j], f1, frame[i, j] * f0))
    w[3] = f0


@jit
def tactile(geom, frame, pos, efc_force, adr, dim, slot_of, knife, sums, force, normal, point):
    """`Sensors._tactile`'s loop: per slot, in contact order, the sums of the force on the tactile
    geom, of the normal force and of normal force * point; then force, normal and point of every
    touched slot (`sums`: scratch, a row of 8 per slot)."""
    w = np.zeros(4)
    sums[:] = 0.0
    for i in range(geom.shape[0]):
        g1, g2 = geom[i, 0], geom[i, 1]
        s1, s2 = slot_of[g1], slot_of[g2]
        if s1 >= 0 and knife[g2]:
            slot, sign = s1, -1.0  # the contact force acts from geom1 on geom2
        elif s2 >= 0 and knife[g1]:
            slot, sign = s2, 1.0
        else:
            continue
        _contact_force(frame, efc_force, adr, dim, i, w)
        f_n = w[3]
        sums[slot, 0] += sign * w[0]
        sums[slot, 1] += sign * w[1]
        sums[slot, 2] += sign * w[2]
        sums[slot, 3] += f_n
        sums[slot, 4] += f_n * pos[i, 0]
        sums[slot, 5] += f_n * pos[i, 1]
        sums[slot, 6] += f_n * pos[i, 2]
        sums[slot, 7] = 1.0
    for slot in range(sums.shape[0]):
        if sums[slot, 7] != 0.0:
            force[slot, 0], force[slot, 1], force[slot, 2] = sums[slot, 0], sums[slot, 1], sums[slot, 2]
            f_n = sums[slot, 3]
            normal[slot] = f_n
            if f_n > 0:
                point[slot, 0] = sums[slot, 4] / f_n
                point[slot, 1] = sums[slot, 5] / f_n
                point[slot, 2] = sums[slot, 6] / f_n


@jit
def truth(geom, frame, efc_force, adr, dim, group_of, knife, sums, others):
    """`ContactTruth.forces`'s loop: sums[group] += the force on the knife, in contact order; the
    other links' geoms touching it into others[:k] (k returned, repeats kept)."""
    w = np.zeros(4)
    k = 0
    for i in range(geom.shape[0]):
        g1, g2 = geom[i, 0], geom[i, 1]
        if knife[g2] and group_of[g1] >= 0:
            group, sign, other = group_of[g1], 1.0, g1
        elif knife[g1] and group_of[g2] >= 0:
            group, sign, other = group_of[g2], -1.0, g2
        else:
            continue
        _contact_force(frame, efc_force, adr, dim, i, w)
        sums[group, 0] += sign * w[0]
        sums[group, 1] += sign * w[1]
        sums[group, 2] += sign * w[2]
        if group == 3:
            others[k] = other
            k += 1
    return k
