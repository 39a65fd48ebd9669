"""The palm's goal for the power grasp (paper III-C, t5 → t6).

The paper turns the palm about the little finger's distal link p5 until its frame is aligned
with the knife frame, R_h(t6) = R(t2). Its frames are not this package's: here the palm frame
has x across the palm (toward the thumb), −y the palm normal and z along the fingers, and the
knife frame x along the knife (butt → point). What the paper's alignment means for the hand is
that the handle lies *across* the palm, parallel to the knuckle line, so that closing the
fingers wraps them around it. That fixes one axis and leaves the turn about the handle free;
`aligned_palm_rotation` takes the smallest turn that does it, so the fingers 3-5 that already
wrap the handle (and keep their tips where they are while the palm turns) are asked to move
as little as possible.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def aligned_palm_rotation(palm_rot: np.ndarray, knife_rot: np.ndarray) -> np.ndarray:
    """The palm orientation (world, 3x3) nearest `palm_rot` whose across-the-palm axis (palm x)
    lies along the knife's long axis (knife x, either sense: the nearer one)."""
    across = palm_rot[:, 0]
    handle = knife_rot[:, 0] if across @ knife_rot[:, 0] >= 0.0 else -knife_rot[:, 0]
    return shortest_turn(across, handle) @ palm_rot


def shortest_turn(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation matrix of the smallest turn taking the unit vector `a` onto the unit vector
    `b` (scipy's `align_vectors` with one pair: the turn about a × b)."""
    turn, _ = Rotation.align_vectors(np.asarray(b, dtype=float)[None], np.asarray(a, dtype=float)[None])
    return turn.as_matrix()


__all__ = ["aligned_palm_rotation", "shortest_turn"]
