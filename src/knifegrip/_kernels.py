"""How `knifegrip.jit` compiles the loop's plain-Python functions (imports numba: import this
module only through `knifegrip.jit.compiled`). Kernels are module-level functions, so that
numba's cache (in ``__pycache__``) finds them again in the next process; no ``fastmath``."""

from __future__ import annotations

import hashlib
import inspect
import types

import numba
from llvmlite import ir
from numba import types as nt
from numba.core.caching import FunctionCache
from numba.extending import intrinsic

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
    names, sources = dict(_OVERRIDES), [inspect.getsource(fn)]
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
