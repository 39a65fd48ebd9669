"""Products of single 3-vectors for the 500 Hz loop.

`numpy.cross` spends ~10 us per call on axis handling for two (3,) arrays; these do the same
floating-point operations in the same order on Python floats, so their results are bit for bit
those of numpy (tested), in ~1 us.
"""

from __future__ import annotations

import numpy as np


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for two (3,) float arrays, equal bit for bit to ``numpy.cross(a, b)``."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))


__all__ = ["cross3"]
