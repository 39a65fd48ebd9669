"""MuJoCo's C functions on raw addresses, for the loop's kernels (`knifegrip.jit`).

A kernel calls these by name with the model's and data's addresses (`MjModel._address`,
`MjData._address`) and numpy arrays; compiled, each is a direct call of the C function
(`knifegrip._kernels` declares it by name); interpreted, these Python twins make the same call
through ctypes. Either way the same C code computes the same numbers as the bindings.
"""

from __future__ import annotations

import ctypes
import glob
import os

import mujoco
import numpy as np

LIBRARY = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))[0]
"""The shared library the bindings load (the wheel's)."""

MODEL_DATA = ("mj_kinematics", "mj_comPos", "mj_crb", "mj_comVel", "mj_passive")
"""(m, d) functions."""
WITH_ARRAYS = ("mj_rne", "mj_jac", "mj_jacDot", "mj_jacSite", "mj_fullM", "mj_getState")
"""(m, d, ...) functions with arrays and ints."""
ARRAYS_ONLY = ("mju_mat2Quat", "mju_subQuat")
RETURNS_FLOAT = ("mj_geomDistance",)
"""(m, d, ints, a float, an array) functions that return a float (mjtNum)."""

_lib = ctypes.CDLL(LIBRARY)
_P, _I, _D = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
_ARGS = {**{n: [_P, _P] for n in MODEL_DATA}, "mj_rne": [_P, _P, _I, _P], "mj_jac": [_P, _P, _P, _P, _P, _I],
         "mj_jacDot": [_P, _P, _P, _P, _P, _I], "mj_jacSite": [_P, _P, _P, _P, _I], "mj_fullM": [_P, _P, _P], "mj_getState": [_P, _P, _P, _I],
         "mju_mat2Quat": [_P, _P], "mju_subQuat": [_P, _P, _P], "mj_geomDistance": [_P, _P, _I, _I, _D, _P]}
"""The C signatures (mujoco.h): pointers, ints and doubles."""
ARITY = {name: len(args) for name, args in _ARGS.items()}
for _name, _args in _ARGS.items():
    getattr(_lib, _name).argtypes = _args
    getattr(_lib, _name).restype = _D if _name in RETURNS_FLOAT else None


def _a(x: np.ndarray | None) -> int | None:
    return None if x is None else x.ctypes.data


def mj_kinematics(m: int, d: int) -> None:
    _lib.mj_kinematics(m, d)


def mj_comPos(m: int, d: int) -> None:  # noqa: N802
    _lib.mj_comPos(m, d)


def mj_crb(m: int, d: int) -> None:
    _lib.mj_crb(m, d)


def mj_comVel(m: int, d: int) -> None:  # noqa: N802
    _lib.mj_comVel(m, d)


def mj_passive(m: int, d: int) -> None:
    _lib.mj_passive(m, d)


def mj_rne(m: int, d: int, flg_acc: int, result: np.ndarray) -> None:
    _lib.mj_rne(m, d, int(flg_acc), _a(result))


def mj_jac(m: int, d: int, jacp: np.ndarray, jacr: np.ndarray | None, point: np.ndarray, body: int) -> None:
    _lib.mj_jac(m, d, _a(jacp), _a(jacr), _a(point), int(body))


def mj_jacDot(m: int, d: int, jacp: np.ndarray, jacr: np.ndarray, point: np.ndarray, body: int) -> None:  # noqa: N802
    _lib.mj_jacDot(m, d, _a(jacp), _a(jacr), _a(point), int(body))


def mj_jacSite(m: int, d: int, jacp: np.ndarray, jacr: np.ndarray, site: int) -> None:  # noqa: N802
    _lib.mj_jacSite(m, d, _a(jacp), _a(jacr), int(site))


def mj_fullM(m: int, d: int, dst: np.ndarray) -> None:  # noqa: N802
    _lib.mj_fullM(m, d, _a(dst))


def mj_geomDistance(m: int, d: int, geom1: int, geom2: int, distmax: float, fromto: np.ndarray | None) -> float:  # noqa: N802
    return _lib.mj_geomDistance(m, d, int(geom1), int(geom2), float(distmax), _a(fromto))


def mj_getState(m: int, d: int, state: np.ndarray, sig: int) -> None:  # noqa: N802
    _lib.mj_getState(m, d, _a(state), int(sig))


def mju_mat2Quat(quat: np.ndarray, mat: np.ndarray) -> None:  # noqa: N802
    _lib.mju_mat2Quat(_a(quat), _a(mat))


def mju_subQuat(res: np.ndarray, qa: np.ndarray, qb: np.ndarray) -> None:  # noqa: N802
    _lib.mju_subQuat(_a(res), _a(qa), _a(qb))


__all__ = [*MODEL_DATA, *WITH_ARRAYS, *ARRAYS_ONLY, *RETURNS_FLOAT, "LIBRARY"]
