"""What an episode's last bits depend on, besides the scenario: the platform fingerprint.

Every episode is deterministic on one machine, but not across machines: the products and solves
on the path from the scene to the episode go through numpy's and scipy's BLAS/LAPACK, whose
OpenBLAS picks its kernels (``architecture``: Haswell, SkylakeX, ...) from the CPU at run time,
and those kernels round differently in the last bits, which the planner amplifies. The hot
loop's kernels are compiled by numba for the host CPU. So two runs of one scenario agree bit for
bit when their fingerprints agree; otherwise they agree within the tolerances of
`knifegrip.tolerances`.

The fingerprint (plain JSON data)::

    blas      {owner: {internal_api, version, architecture, library, threading_layer}} for every
              BLAS/LAPACK library loaded once numpy and scipy.linalg are (threadpoolctl); owner
              "numpy" or "scipy" for the libraries bundled with them, else the file's basename
    cpu       {name, features}: the CPU numba compiles for (llvmlite's host CPU name and its
              feature string), and {numba_cpu_name, numba_cpu_features}: numba's overrides
              (NUMBA_CPU_NAME, NUMBA_CPU_FEATURES), None when unset
    versions  {knifegrip, mujoco, numpy, scipy, numba, llvmlite, python}
    machine   platform.machine(), e.g. "x86_64"
    system    platform.system(), e.g. "Linux"

BLAS thread counts are left out: the episode's products are far too small for OpenBLAS to split
them, and a count limited for a test run would otherwise tell two identical platforms apart.

This is a base module: it imports only the standard library and numpy at the top, and
threadpoolctl, scipy, numba, llvmlite and mujoco when the fingerprint is first taken.
"""

from __future__ import annotations

import functools
import hashlib
import json
import platform
from pathlib import Path
from typing import Any

import numpy as np

from knifegrip import __version__

ID_LENGTH = 12
"""Hex digits of SHA-256 in `fingerprint_id` (48 bits: no two platforms of one project collide)."""


def platform_fingerprint() -> dict[str, Any]:
    """The platform an episode's bits depend on (see the module docstring); a fresh copy each call.

    Taken once per process (the libraries it reports are loaded once it has run).
    """
    return json.loads(_fingerprint_text())


def fingerprint_id(fingerprint: dict[str, Any]) -> str:
    """A short name of `fingerprint`: the first `ID_LENGTH` hex digits of the SHA-256 of its
    canonical JSON (sorted keys, no spaces); equal fingerprints, equal ids."""
    return hashlib.sha256(_canonical(fingerprint).encode()).hexdigest()[:ID_LENGTH]


def blas_architectures(fingerprint: dict[str, Any]) -> dict[str, str | None]:
    """Owner -> the kernel family its BLAS chose (e.g. {"numpy": "Haswell", "scipy": "Haswell"})."""
    return {owner: lib.get("architecture") for owner, lib in fingerprint.get("blas", {}).items()}


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


@functools.cache
def _fingerprint_text() -> str:
    import llvmlite  # noqa: PLC0415
    import llvmlite.binding as llvm  # noqa: PLC0415
    import mujoco  # noqa: PLC0415
    import numba  # noqa: PLC0415
    import scipy  # noqa: PLC0415
    import scipy.linalg  # noqa: F401, PLC0415 (loads scipy's own BLAS/LAPACK)

    fingerprint = {
        "blas": _blas_libraries({"numpy": Path(np.__file__).parent, "scipy": Path(scipy.__file__).parent}),
        "cpu": {"name": llvm.get_host_cpu_name(), "features": llvm.get_host_cpu_features().flatten(),
                "numba_cpu_name": numba.config.CPU_NAME, "numba_cpu_features": numba.config.CPU_FEATURES},
        "versions": {"knifegrip": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
                     "scipy": scipy.__version__, "numba": numba.__version__, "llvmlite": llvmlite.__version__,
                     "python": platform.python_version()},
        "machine": platform.machine(),
        "system": platform.system(),
    }
    return _canonical(fingerprint)


def _blas_libraries(packages: dict[str, Path]) -> dict[str, dict[str, Any]]:
    """Every loaded BLAS/LAPACK library by owner: the package whose directory (or its wheel's
    ``<package>.libs`` beside it) holds the file, else the file's basename."""
    import threadpoolctl  # noqa: PLC0415

    found: dict[str, dict[str, Any]] = {}
    for info in threadpoolctl.threadpool_info():
        if info.get("user_api") != "blas":
            continue
        path = Path(info["filepath"]).resolve()
        owner = next((name for name, root in packages.items()
                      if path.parent in (root.resolve(), root.resolve().with_name(f"{name}.libs"))
                      or root.resolve() in path.parents), path.name)
        found[owner] = {"internal_api": info.get("internal_api"), "version": info.get("version"),
                        "architecture": info.get("architecture"), "library": path.name,
                        "threading_layer": info.get("threading_layer")}
    return dict(sorted(found.items()))


__all__ = ["ID_LENGTH", "blas_architectures", "fingerprint_id", "platform_fingerprint"]
