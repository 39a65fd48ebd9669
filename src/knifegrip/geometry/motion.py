"""How far a rigid body moved: between two of its poses, and in a moving frame.

Two measures of the knife, each written once, in the arithmetic the control loop checks with
(the episode stops on them, the metrics report them, the judge compares them with issue 4's
bounds):

* **relative to the board** (the world): how far its probe points (the point and the butt, its
  extreme points along its axis: a rigid motion moves one of them at least as far as it moves
  any other point of the axis) moved from a mark, `probe_motion` [m], and how much it turned,
  `relative_angle_deg` [deg];
* **in the palm**: its pose in a moving frame, `in_frame`, and how far that pose drifted from a
  reference one, `drift` [m, deg].

`in_frame`, `drift` and `relative_angle_deg` are plain Python with a fixed order of operations
(`knifegrip.geometry.fixed_order`), so that `knifegrip.jit.compiled` runs them in the 2 ms loop
with the same bits; `probe_motion` is numpy, as the loop's checks have always computed it.
"""

from __future__ import annotations

import math

import numpy as np

from knifegrip.geometry.fixed_order import rotation_angle_deg


def probe_points(pos: np.ndarray, rot: np.ndarray, probes: np.ndarray) -> np.ndarray:
    """The probe points (body frame, (k, 3) [m]) of a body at (pos [m], rot), world frame (k, 3)."""
    return pos + probes @ rot.T


def probe_motion(pos: np.ndarray, rot: np.ndarray, probes: np.ndarray, start: np.ndarray) -> float:
    """Largest displacement [m] of the probe points of a body now at (pos, rot) from where they
    were, `start` (`probe_points` of the earlier pose)."""
    return float(np.max(np.linalg.norm(pos + probes @ rot.T - start, axis=1)))


def relative_angle_deg(rot: np.ndarray, ref_rot: np.ndarray, turn: np.ndarray) -> float:
    """The angle [deg] of rot ref_rot^T (3x3 each), the turn from `ref_rot` to `rot`; the product
    in a fixed order into `turn` (3x3 scratch), its angle by `rotation_angle_deg`."""
    for i in range(3):
        for j in range(3):
            turn[i, j] = (0.0 + rot[i, 0] * ref_rot[j, 0]) + rot[i, 1] * ref_rot[j, 1] + rot[i, 2] * ref_rot[j, 2]
    return rotation_angle_deg(turn)


def turn_deg(rot: np.ndarray, ref_rot: np.ndarray) -> float:
    """`relative_angle_deg` with its own scratch: how much a body turned from `ref_rot` to `rot` [deg]."""
    return relative_angle_deg(rot, ref_rot, np.empty((3, 3)))


def in_frame(frame_pos, frame_rot9, pos, rot, out_pos, out_rot) -> None:
    """The pose (pos [m], rot 3x3) in a frame at (frame_pos [m], frame_rot9: its rotation
    row-major in 9): out_pos = R^T (x - p) [m], out_rot = R^T K, in a fixed order."""
    d = np.empty(3)
    for i in range(3):
        d[i] = pos[i] - frame_pos[i]
    for i in range(3):  # R^T d and R^T K (R row-major in 9)
        out_pos[i] = (0.0 + frame_rot9[i] * d[0]) + frame_rot9[3 + i] * d[1] + frame_rot9[6 + i] * d[2]
        for j in range(3):
            out_rot[i, j] = (0.0 + frame_rot9[i] * rot[0, j]) + frame_rot9[3 + i] * rot[1, j] \
                + frame_rot9[6 + i] * rot[2, j]


def drift(frame_pos, frame_rot9, pos, rot, ref_pos, ref_rot) -> tuple[float, float]:
    """How far [m] and by how much [deg] a body at (pos, rot) has moved in a frame at
    (frame_pos, frame_rot9) from the pose (ref_pos, ref_rot) it had there (`in_frame`):
    |R^T (x - p) - ref_pos| and the angle of (R^T K) ref_rot^T."""
    here, rel, turn = np.empty(3), np.empty((3, 3)), np.empty((3, 3))
    in_frame(frame_pos, frame_rot9, pos, rot, here, rel)
    moved = 0.0
    for i in range(3):
        moved += (here[i] - ref_pos[i]) * (here[i] - ref_pos[i])
    return math.sqrt(moved), relative_angle_deg(rel, ref_rot, turn)


__all__ = ["drift", "in_frame", "probe_motion", "probe_points", "relative_angle_deg", "turn_deg"]
