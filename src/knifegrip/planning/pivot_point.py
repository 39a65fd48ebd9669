"""Which point of the knife stays on the board during the pivot (II-A), when there is a choice.

A square tip meets the board along its front edge, and the pivot's turns may tilt that edge onto one
corner. The path of II-A is planned about a fixed point p0 on the board. Planned about the wrong
point, it would drive another candidate into the board. So each candidate is planned, and the
first one whose path keeps every other candidate out of the board is taken.

A path that keeps the whole edge flat admits every point of it, but the board's force does not stay
at the edge's midpoint. In roll a flat edge is a neutral support: in the sweep the cleaver's force
moved onto its spine-side corner within 0.5 s of the pivot's start, 45 mm from the midpoint the
forces of (3) were planned for, and the knife then rocked on it (runs 64, 135, 153). So the pivot
is planned about the corner on which gravity leans the knife hardest (`lean`). With r0 at that
corner the fingers' desired forces carry the roll moment of a support there; the other corner
lifts and the board's whole force stays on the chosen one (sweep run 153: from 0.3 s into the
pivot to the end).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from knifegrip.planning.pivot_path import PivotPath, plan_pivot

SAMPLES = 41
"""Path samples at which the other candidates' heights are checked [1]."""

PENETRATION_TOLERANCE = 1e-4
"""A candidate this far below the pivot point along the path still counts as out of the board [m]
(the rest pose puts the front edge's points at the same height to within micrometres)."""


def lowest_clearance(path: PivotPath, p0_k: np.ndarray, others_k: np.ndarray) -> float:
    """Least height of the points `others_k` (k, 3) above p0 along the path [m] (inf if k = 0)."""
    if len(others_k) == 0:
        return float("inf")
    R = path.sample_many(np.linspace(0.0, path.duration, SAMPLES)).R
    heights = np.einsum("j,tjk,ik->ti", [0.0, 0.0, 1.0], R, others_k - p0_k)
    return float(heights.min())


def lean(point_k: np.ndarray, c_k: np.ndarray, p1_k: np.ndarray, p2_k: np.ndarray, R0: np.ndarray) -> float:
    """Gravity's moment arm about the axis from `point_k` to the pinch's midpoint, at K0 [m].

    Its size says how firmly the knife's weight presses it into roll about that axis, on a support
    at `point_k` and the pinch. Near zero, the knife is balanced on the axis and rocks freely.
    """
    axis = (p1_k + p2_k) / 2 - point_k
    down_k = np.asarray(R0).T @ np.array([0.0, 0.0, -1.0])
    return float(np.cross(c_k - point_k, down_k) @ axis / np.linalg.norm(axis))


def choose_pivot_point(candidates: ArrayLike, R0: ArrayLike, o0: ArrayLike, c_k: ArrayLike,
                       p1_k: ArrayLike, p2_k: ArrayLike, *, phi: float, psi: float, t01: float,
                       t12: float, corner_phi: float | None = None) -> tuple[np.ndarray, PivotPath, float]:
    """The candidate (knife frame) to pivot about, its path and the phi it was planned with.

    The first candidate whose path keeps the others above the board (within
    PENETRATION_TOLERANCE) is taken; if none does, the one that keeps them highest. A front edge that
    stays flat on the board admits all its points, the midpoint first. When `corner_phi` is given,
    the corner with the largest `lean` is taken instead, if its path keeps the other points out of
    the board. A pivot about a corner is planned with `corner_phi`.
    """
    points = np.atleast_2d(np.asarray(candidates, dtype=float))
    plans = []
    for i, p in enumerate(points):
        path = plan_pivot(R0, o0, p, c_k, p1_k, p2_k, phi=phi, psi=psi, t01=t01, t12=t12)
        plans.append((lowest_clearance(path, p, np.delete(points, i, axis=0)), path))
        if plans[-1][0] >= -PENETRATION_TOLERANCE:
            break
    admissible = plans[-1][0] >= -PENETRATION_TOLERANCE
    i = len(plans) - 1 if admissible else int(np.argmax([c for c, _ in plans]))  # ties: the earlier
    if i == 0 and admissible and len(points) > 1 and corner_phi is not None:
        p1, p2, c = (np.asarray(v, dtype=float) for v in (p1_k, p2_k, c_k))
        j = 1 + int(np.argmax([abs(lean(q, c, p1, p2, R0)) for q in points[1:]]))
        path = plan_pivot(R0, o0, points[j], c_k, p1_k, p2_k, phi=corner_phi, psi=psi, t01=t01, t12=t12)
        if lowest_clearance(path, points[j], np.delete(points, j, axis=0)) >= -PENETRATION_TOLERANCE:
            return points[j].copy(), path, float(corner_phi)
    if i > 0 and corner_phi is not None:
        path = plan_pivot(R0, o0, points[i], c_k, p1_k, p2_k, phi=corner_phi, psi=psi, t01=t01, t12=t12)
        return points[i].copy(), path, float(corner_phi)
    return points[i].copy(), plans[i][1], float(phi)


__all__ = ["PENETRATION_TOLERANCE", "SAMPLES", "choose_pivot_point", "lean", "lowest_clearance"]
