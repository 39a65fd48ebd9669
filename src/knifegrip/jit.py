"""Optional compiled kernels (numba) for the hot loop: bit for bit the Python code they replace.

Three pieces of the 500 Hz loop are scalar code that a compiler can reproduce exactly, IEEE
operation for IEEE operation: the desired-force solve (`knifegrip.mechanics.contact_forces._solve`,
compiled from its own source), and the contact loops of the tactile sensor
(`knifegrip.control.sensing.Sensors`) and of the judge's contact forces
(`knifegrip.sim.truth.ContactTruth`). What makes them exact:

* no ``fastmath``: LLVM then neither reorders nor contracts a * b + c into an FMA;
* the one numpy product in the contact loops, ``frame.T @ w`` (3x3; numpy hands the transposed,
  column-major frame to OpenBLAS's gemv), is three sequential fused multiply-adds per entry with
  the OpenBLAS kernels numpy uses here; the kernels call ``llvm.fma`` in that order (`_fma`).
  That is a property of the BLAS build and the CPU, so it is checked when the kernels are loaded
  (`_products_match`, 256 random frames against numpy): where it fails, the contact loops stay
  Python (`kernel` returns None for them) and only the force solve, which has no product, is
  compiled. The tests check it on random and on every recorded contact of an episode;
* ``x ** 2`` in Python is libm's ``pow(x, 2.0)``, which is not always ``x * x``; LLVM would fold a
  ``pow`` with a constant 2 into ``x * x``, so the kernels call libm's ``pow`` marked
  ``nobuiltin`` (`_libm_pow`);
* ``max``/``min`` on floats follow Python's order of comparisons in numba.

Whether they are used: ``KNIFEGRIP_JIT=1`` in the environment (or `enable()`), and numba
installed (``pip install knifegrip[fast]``); off by default. The reason is the process: importing
numba and loading the cached kernels costs ≈ 0.5-0.6 s and ≈ 110 MB of resident memory (LLVM)
once per process, more than the kernels save on one episode (≈ 0.12 s of ≈ 1.7 s, −7 %;
docs/performance.md, round 3), while a sweep's long-lived workers, which run hundreds of episodes
each, gain on every one (`knifegrip.sweep` turns them on in its workers when numba is there).
Either way the episode is the same bit for bit.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable

_ENV = "KNIFEGRIP_JIT"
_state: dict[str, bool | None] = {"enabled": None}


def available() -> bool:
    """Whether numba can be imported (without importing it)."""
    return importlib.util.find_spec("numba") is not None


def enabled() -> bool:
    """Whether the compiled kernels are used (decided once per process, see `enable`)."""
    if _state["enabled"] is None:
        _state["enabled"] = os.environ.get(_ENV, "").strip().lower() in ("1", "true", "yes", "on") and available()
    return bool(_state["enabled"])


def enable(on: bool = True) -> bool:
    """Use (or stop using) the compiled kernels from now on in this process; returns whether they
    are used (False when numba is missing). Objects built before keep their choice."""
    _state["enabled"] = bool(on) and available()
    return bool(_state["enabled"])


def use_in_worker() -> bool:
    """In a sweep's worker process: use the kernels unless ``KNIFEGRIP_JIT`` says no (0, false,
    no, off) or numba is missing; a worker runs many episodes, so the start-up pays back."""
    if os.environ.get(_ENV, "").strip().lower() in ("0", "false", "no", "off"):
        return enable(False)
    return enable(True)


_kernels: dict[str, Callable] = {}


def kernel(name: str) -> Callable | None:
    """The compiled kernel `name` ("solve", "tactile", "truth"), compiled or loaded from numba's
    cache on first use; None for the contact loops where numpy's 3x3 product is not the kernels'
    (see the module docstring)."""
    if name not in _kernels:
        _kernels.update(_build())
        if not _products_match(_kernels["transposed_product"]):
            _kernels["tactile"] = _kernels["truth"] = None
    return _kernels[name]


def _products_match(product: Callable, count: int = 256) -> bool:
    """Whether the kernels' frame.T @ f is numpy's, bit for bit, on `count` random frames."""
    import numpy as np  # noqa: PLC0415

    rng = np.random.default_rng(0)
    out = np.zeros(3)
    for _ in range(count):
        frame, f = rng.standard_normal(9), rng.standard_normal(3)
        product(frame, f, out)
        if out.tobytes() != (frame.reshape(3, 3).T @ f).tobytes():
            return False
    return True


def _build() -> dict[str, Callable]:
    from knifegrip import _kernels  # noqa: PLC0415 (imports numba)

    return {"solve": _kernels.solve, "tactile": _kernels.tactile, "truth": _kernels.truth,
            "pow": _kernels.libm_pow, "transposed_product": _kernels.transposed_product}


__all__ = ["available", "enable", "enabled", "kernel", "use_in_worker"]
