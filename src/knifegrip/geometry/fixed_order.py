"""Small products in a fixed, explicit evaluation order, for the 500 Hz loop's kernels.

numpy hands products to OpenBLAS, whose order of operations depends on the layout, the size
and the CPU (docs/performance.md), so no compiled code can reproduce them bit for bit.
These helpers spell the order out instead: every sum runs left to right from 0.0, one rounded
multiply and one rounded add per term, no fused multiply-add. They are plain Python over numpy
arrays and floats, and `knifegrip.jit.compiled` compiles the loop's kernels, helpers included,
from this same source; without fastmath LLVM neither contracts nor reorders, so the
interpreted and the compiled code give the same bits (tests/test_jit.py).

Conventions: results go into `out` (no allocation); shapes are not checked (the callers'
shapes are fixed when they are built).
"""

from __future__ import annotations

import math

import numpy as np


def dot(a: np.ndarray, b: np.ndarray) -> float:
    """sum_i a[i] b[i]."""
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


def matvec(a: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = a @ x, a (m, n)."""
    for i in range(a.shape[0]):
        s = 0.0
        for j in range(a.shape[1]):
            s += a[i, j] * x[j]
        out[i] = s


def matvec_t_cols(a: np.ndarray, cols: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out[k] = sum_i a[i, cols[k]] x[i]: a.T @ x on the columns `cols` of a."""
    for k in range(cols.shape[0]):
        c = cols[k]
        s = 0.0
        for i in range(a.shape[0]):
            s += a[i, c] * x[i]
        out[k] = s


def gram_cols(a: np.ndarray, cols: np.ndarray, reg: float, out: np.ndarray) -> None:
    """out = A A^T + reg I with A = a[:, cols] (the rows' dot products over the columns)."""
    m = a.shape[0]
    for i in range(m):
        for j in range(i + 1):
            s = 0.0
            for k in range(cols.shape[0]):
                s += a[i, cols[k]] * a[j, cols[k]]
            if i == j:
                s += reg
            out[i, j] = s
            out[j, i] = s


def cholesky_solve(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> bool:
    """out = a^-1 b for a symmetric positive definite a (n, n), overwritten with its Cholesky
    factor L (lower triangle, a = L L^T); False (out untouched) when a pivot is not > 0."""
    n = a.shape[0]
    for j in range(n):
        d = a[j, j]
        for k in range(j):
            d -= a[j, k] * a[j, k]
        if not d > 0.0:  # also NaN
            return False
        d = math.sqrt(d)
        a[j, j] = d
        for i in range(j + 1, n):
            s = a[i, j]
            for k in range(j):
                s -= a[i, k] * a[j, k]
            a[i, j] = s / d
    for i in range(n):  # L y = b
        s = b[i]
        for k in range(i):
            s -= a[i, k] * out[k]
        out[i] = s / a[i, i]
    for i in range(n - 1, -1, -1):  # L^T x = y
        s = out[i]
        for k in range(i + 1, n):
            s -= a[k, i] * out[k]
        out[i] = s / a[i, i]
    return True


def mat3_vec(m9: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = M x for a 3x3 M stored row-major in 9 entries (MuJoCo's xmat rows)."""
    for i in range(3):
        out[i] = (0.0 + m9[3 * i] * x[0]) + m9[3 * i + 1] * x[1] + m9[3 * i + 2] * x[2]


def quat_to_mat(q: np.ndarray, out: np.ndarray) -> None:
    """out = the rotation matrix of the unit quaternion q (w, x, y, z), row-major in 9 entries
    (the formula of MuJoCo's mju_quat2Mat)."""
    if q[0] == 1.0 and q[1] == 0.0 and q[2] == 0.0 and q[3] == 0.0:
        for i in range(9):
            out[i] = 1.0 if i % 4 == 0 else 0.0
        return
    q00, q01, q02, q03 = q[0] * q[0], q[0] * q[1], q[0] * q[2], q[0] * q[3]
    q11, q12, q13 = q[1] * q[1], q[1] * q[2], q[1] * q[3]
    q22, q23, q33 = q[2] * q[2], q[2] * q[3], q[3] * q[3]
    out[0] = q00 + q11 - q22 - q33
    out[4] = q00 - q11 + q22 - q33
    out[8] = q00 - q11 - q22 + q33
    out[1] = 2.0 * (q12 - q03)
    out[2] = 2.0 * (q13 + q02)
    out[3] = 2.0 * (q12 + q03)
    out[5] = 2.0 * (q23 - q01)
    out[6] = 2.0 * (q13 - q02)
    out[7] = 2.0 * (q23 + q01)


def mat3_mat3(a9: np.ndarray, b9: np.ndarray, out: np.ndarray) -> None:
    """out = A B for 3x3 matrices stored row-major in 9 entries (out must not alias a or b)."""
    for i in range(3):
        for j in range(3):
            out[3 * i + j] = (0.0 + a9[3 * i] * b9[j]) + a9[3 * i + 1] * b9[3 + j] + a9[3 * i + 2] * b9[6 + j]


def rotvec_to_mat(r: np.ndarray, out: np.ndarray) -> None:
    """out = exp([r]x), row-major in 9 entries: the quaternion of axis r/|r| and angle |r| (as
    MuJoCo's mju_axisAngle2Quat builds it), then `quat_to_mat`."""
    angle = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    q = np.zeros(4)
    if angle == 0.0:
        q[0] = 1.0
    else:
        half = math.sin(angle * 0.5)
        q[0] = math.cos(angle * 0.5)
        for i in range(3):
            q[1 + i] = r[i] / angle * half
    quat_to_mat(q, out)


def rotation_angle_deg(m: np.ndarray) -> float:
    """The angle of the rotation m (3x3) [deg], in [0, 180]: atan2(|axis part|, cos part), as
    accurate near 0 and 180 as the rotation vector's norm (scipy's `as_rotvec`), to rounding."""
    x, y, z = m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]
    sin = 0.5 * math.sqrt(x * x + y * y + z * z)
    return math.degrees(math.atan2(sin, 0.5 * (m[0, 0] + m[1, 1] + m[2, 2] - 1.0)))


def cross(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """out = a x b (3-vectors; out must not alias a or b)."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


__all__ = ["cholesky_solve", "cross", "dot", "gram_cols", "mat3_mat3", "mat3_vec", "matvec", "quat_to_mat", "rotation_angle_deg", "rotvec_to_mat", "matvec_t_cols"]
