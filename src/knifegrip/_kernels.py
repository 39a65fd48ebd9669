"""How `knifegrip.jit` compiles the loop's plain-Python functions (imports numba: import this
module only through `knifegrip.jit.compiled`). Kernels are module-level functions, so that
numba's cache (in ``__pycache__``) finds them again in the next process; no ``fastmath``."""

from __future__ import annotations

import hashlib
import inspect
import types
from pathlib import Path

import numba
from llvmlite import binding as _llvm_binding
from llvmlite import ir
from numba import types as nt
from numba.core.caching import FunctionCache
from numba.extending import intrinsic

from knifegrip import mujoco_c

jit = numba.njit(cache=True)  # for the module's own functions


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


_OVERRIDES: dict = {"_pow": _libm_pow}
"""Globals the compiled code replaces by name: `_pow` is ``math.pow`` in Python (libm's pow)."""

_trees: dict = {}
_OWN_SOURCE = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()
"""This file's hash, in every kernel's cache key: its intrinsics are part of every kernel."""


class _TreeCache(FunctionCache):
    """numba's on-disk cache, keyed also by the source of every function the kernel calls:
    numba itself only checks the kernel's own file, so an edited helper in another file would
    load a stale kernel."""

    def __init__(self, py_func, stamp: str) -> None:
        super().__init__(py_func)
        self._stamp = stamp

    def _index_key(self, sig, codegen):
        return (*super()._index_key(sig, codegen), self._stamp)


def compile_tree(fn):
    """`fn`'s own code compiled, with each plain function of the package that it calls (a
    global of its module) compiled the same way first and put in its place: the same source,
    the same operations in the same order. Cached per process and on disk."""
    if fn in _trees:
        return _trees[fn]
    names, sources = dict(_OVERRIDES), [inspect.getsource(fn), _OWN_SOURCE]
    for name in fn.__code__.co_names:
        helper = fn.__globals__.get(name)
        if name not in names and isinstance(helper, types.FunctionType) and helper.__module__.startswith("knifegrip"):
            names[name] = compile_tree(helper)
            sources.append(names[name].__knifegrip_stamp__)
    scope = dict(fn.__globals__)
    scope.update(names)
    clone = types.FunctionType(fn.__code__, scope, fn.__name__, fn.__defaults__, fn.__closure__)
    clone.__qualname__ = fn.__qualname__
    clone.__module__ = fn.__module__
    stamp = hashlib.sha256("\0".join(sources).encode()).hexdigest()
    compiled = numba.njit(clone)
    compiled._cache = _TreeCache(clone, stamp)
    compiled.__knifegrip_stamp__ = stamp
    _trees[fn] = compiled
    return compiled


@jit
def libm_pow(x, y):
    return _libm_pow(x, y)


# -- MuJoCo's C functions, called from kernels by name ------------------------------------------
# The library the bindings use is made visible to LLVM's linker, and each function is declared by
# name in the kernel's IR (as `pow` above), so cached kernels resolve it when they load: a ctypes
# function in a kernel would be a per-process address, which numba's cache does not store.
# `knifegrip.mujoco_c` holds the interpreted twins (ctypes, the same C functions).
_llvm_binding.load_library_permanently(mujoco_c.LIBRARY)


def _c_args(context, builder, types_, values):
    """LLVM arguments for a C call: addresses (ints) -> void*, float arrays -> double* (their
    data), None -> NULL, floats -> double, other ints -> int."""
    out, kinds = [], []
    for ty, v in zip(types_, values):
        if isinstance(ty, nt.Float):
            kinds.append(ir.DoubleType())
            out.append(v)
        elif isinstance(ty, nt.Array):
            out.append(context.make_array(ty)(context, builder, v).data)
            kinds.append(ir.DoubleType().as_pointer())
        elif isinstance(ty, nt.NoneType):
            kinds.append(ir.DoubleType().as_pointer())
            out.append(ir.Constant(kinds[-1], None))
        elif len(out) < 2:  # the model and data addresses come first
            kinds.append(ir.IntType(8).as_pointer())
            out.append(builder.inttoptr(v, kinds[-1]))
        else:
            kinds.append(ir.IntType(32))
            out.append(builder.trunc(v, kinds[-1]) if v.type.width > 32 else v)
    return out, kinds


def _c_function(name: str, arity: int, arrays_only: bool = False, returns_float: bool = False):
    """An intrinsic calling the C function `name` with the kernel's `arity` arguments (see
    `_c_args`; `arrays_only`: every argument is a float array, the mju_ functions;
    `returns_float`: it returns an mjtNum, else nothing)."""

    def typed(args):
        def codegen(context, builder, signature, llargs):
            if arrays_only:
                vals = [context.make_array(t)(context, builder, v).data for t, v in zip(signature.args, llargs)]
                kinds = [ir.DoubleType().as_pointer()] * len(vals)
            else:
                vals, kinds = _c_args(context, builder, signature.args, llargs)
            fn = builder.module.globals.get(name)
            if fn is None:
                result = ir.DoubleType() if returns_float else ir.VoidType()
                fn = ir.Function(builder.module, ir.FunctionType(result, kinds), name=name)
            value = builder.call(fn, vals)
            return value if returns_float else context.get_dummy_value()

        return (nt.float64 if returns_float else nt.void)(*args), codegen

    params = ", ".join(f"a{i}" for i in range(arity))  # intrinsics take no *args: one of this arity
    scope = {"typed": typed}
    exec(f"def {name}(typingctx, {params}):\n    return typed(({params},))\n", scope)  # noqa: S102
    return intrinsic(scope[name])


for _name, _arity in mujoco_c.ARITY.items():
    _OVERRIDES[_name] = _c_function(_name, _arity, arrays_only=_name.startswith("mju_"),
                                    returns_float=_name in mujoco_c.RETURNS_FLOAT)
