"""Compiled kernels (numba) for the hot loop: the same source, the same bits, interpreted or compiled.

The loop's arithmetic (the controllers' laws, the actuation's clipping, the force solve, the
contact loops) is written once, as plain Python functions over numpy arrays and floats whose
products have a fixed, explicit order (`knifegrip.geometry.fixed_order`: no BLAS). `compiled`
hands back such a function compiled by numba from its own code, with every plain function it
calls compiled the same way (`knifegrip._kernels.compile_tree`): no second implementation.
What makes the two agree bit for bit (tests/test_jit.py checks it kernel by kernel):

* no ``fastmath``: LLVM then neither reorders nor contracts a * b + c into an FMA;
* ``x ** 2`` in Python is libm's ``pow(x, 2.0)``, which is not always ``x * x``; LLVM would fold a
  ``pow`` with a constant 2 into ``x * x``, so the kernels call libm's ``pow`` marked
  ``nobuiltin`` where the source says ``_pow`` (`_kernels._libm_pow`);
* ``max``/``min`` on floats follow Python's order of comparisons in numba;
* no numpy product (``@``, ``dot``) inside a kernel: numba would hand it to BLAS, whose order is
  not the interpreter's loop (`knifegrip.geometry.fixed_order` spells the products out).

Used by default; ``KNIFEGRIP_JIT=0`` (false, no, off) runs the same functions interpreted, for
debugging (slower: the kernels' loops are plain Python then). numba is a dependency: the
compiled loop is the product's speed, and results never depend on whether it is used. The
price is per process: importing numba and loading the cached kernels costs ≈ 0.5 s and
≈ 110 MB of resident memory once (docs/performance.md).
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable

_ENV = "KNIFEGRIP_JIT"
_OFF = ("0", "false", "no", "off")
_state: dict[str, bool | None] = {"enabled": None}


def available() -> bool:
    """Whether numba can be imported (without importing it)."""
    return importlib.util.find_spec("numba") is not None


def enabled() -> bool:
    """Whether the compiled kernels are used (decided once per process, see `enable`): yes
    unless ``KNIFEGRIP_JIT`` says no or numba is missing."""
    if _state["enabled"] is None:
        _state["enabled"] = os.environ.get(_ENV, "").strip().lower() not in _OFF and available()
    return bool(_state["enabled"])


def enable(on: bool = True) -> bool:
    """Use (or stop using) the compiled kernels from now on in this process; returns whether they
    are used (False when numba is missing). Objects built before keep their choice."""
    _state["enabled"] = bool(on) and available()
    return bool(_state["enabled"])


def use_in_worker() -> bool:
    """In a sweep's worker process: use the kernels unless ``KNIFEGRIP_JIT`` says no (0, false,
    no, off) or numba is missing (compiled is the default everywhere; kept for the workers)."""
    if os.environ.get(_ENV, "").strip().lower() in _OFF:
        return enable(False)
    return enable(True)


def compiled(fn: Callable) -> Callable:
    """`fn` compiled from its own source when the kernels are used, else `fn` itself: the same
    numbers either way (see the module docstring). Compiled once per process, loaded from
    numba's cache after the first process."""
    if not enabled():
        return fn
    kernel = _compiled.get(fn)
    if kernel is None:
        from knifegrip import _kernels  # noqa: PLC0415 (imports numba)

        kernel = _compiled[fn] = _kernels.compile_tree(fn)
    return kernel


_compiled: dict[Callable, Callable] = {}


__all__ = ["available", "compiled", "enable", "enabled", "use_in_worker"]
