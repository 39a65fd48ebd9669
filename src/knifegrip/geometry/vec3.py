"""Products of single 3-vectors for the 500 Hz loop.

`numpy.cross` spends ~10 us per call on axis handling for two (3,) arrays; these do the same
floating-point operations in the same order on Python floats, so their results are bit for bit
those of numpy (tested), in ~1 us.
"""

from __future__ import annotations

import math

import numpy as np


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for two (3,) float arrays, equal bit for bit to ``numpy.cross(a, b)``."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))


def rotation_angle_deg(R: np.ndarray) -> float:
    """The angle of the rotation R (3x3) [deg], in [0, 180]: atan2(|axis part|, cos part), as
    accurate near 0 and 180 as the rotation vector's norm (scipy's `as_rotvec`), to rounding."""
    (a, b, c), (d, e, f), (g, h, i) = R.tolist()
    sin = 0.5 * math.sqrt((h - f) ** 2 + (c - g) ** 2 + (d - b) ** 2)
    return math.degrees(math.atan2(sin, 0.5 * (a + e + i - 1.0)))


__all__ = ["cross3", "rotation_angle_deg"]
