"""Resting pose K0 of the knife on a horizontal board (Xue & Jia, Sec. II-A, Fig. 3b).

The knife starts lying flat (Π parallel to the board, up-direction d = +z of the knife
frame) and rolls quasi-statically downhill on the height of its centre of mass above its
lowest point, h(d) = c·d − min_v v·d, until c projects inside the support polygon: a local
minimum of h. Each roll is exact: about the support point or edge nearest to c's projection,
by the smallest angle that brings a new vertex down. The vertices are those of
`knife_solids`, so the pose agrees with the simulated meshes; c is the ideal centre of mass.

A pointed knife whose blade is thinner than its handle lies tilted on the handle's side and
on the lowest point of its blade; with the profile's point near the handle's centre line
(`profile.TIP_DROP_FRACTION`) that is p0, and the built-ins rest on it with the centre of
mass well inside the support (`support_margin` ≥ 1 mm), as in Fig. 3b. A user knife that
rests off its point reports `point_on_board = False`; `on_point=True` then rocks it onto p0
(rolling about axes through p0 only), a pose that needs the pinch to hold it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

from knifegrip.geometry.knife_spec import KnifeSpec
from knifegrip.geometry.mass import mass_properties
from knifegrip.geometry.profile import point_p0
from knifegrip.geometry.solids import knife_solids

__all__ = ["RestingPose", "resting_pose", "rest_height", "CONTACT_TOL"]

CONTACT_TOL = 1e-9  # [m] a vertex this close to the board touches it
_MAX_ROLLS = 1000


@dataclass(frozen=True, eq=False)
class RestingPose:
    """The knife at rest on the board z = 0 (world z up)."""

    up: np.ndarray
    """(3,) world +z expressed in the knife frame (the d that minimises h)."""
    rotation: np.ndarray
    """(3, 3) knife frame → world: p_world = rotation @ p_knife + position."""
    position: np.ndarray
    """(3,) [m] world position of the knife-frame origin; its x, y are 0."""
    com_height: float
    """h(d) [m], height of the centre of mass above the board."""
    contacts: np.ndarray
    """(k, 3) [m] solid vertices touching the board, in the knife frame."""
    contact_parts: tuple[str, ...]
    """Which solids touch the board ('blade', 'handle')."""
    point_on_board: bool
    """Whether the knife's point p0 touches the board (square tip: the whole front edge)."""
    point_height: float
    """[m] height above the board of the lowest of p0's two face points (0 if on the board)."""
    support_margin: float
    """[m] distance of the centre of mass's projection inside the support polygon (the convex
    hull of `contacts` projected on the board): positive inside, negative outside, ≈ 0 for a
    marginal rest that rocks (a support of one or two points is at most 0)."""

    def quaternion(self) -> np.ndarray:
        """The rotation as a unit quaternion (w, x, y, z), MuJoCo's convention, w ≥ 0."""
        r = self.rotation
        w = np.sqrt(max(0.0, 1 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
        x = np.copysign(np.sqrt(max(0.0, 1 + r[0, 0] - r[1, 1] - r[2, 2])) / 2, r[2, 1] - r[1, 2])
        y = np.copysign(np.sqrt(max(0.0, 1 - r[0, 0] + r[1, 1] - r[2, 2])) / 2, r[0, 2] - r[2, 0])
        z = np.copysign(np.sqrt(max(0.0, 1 - r[0, 0] - r[1, 1] + r[2, 2])) / 2, r[1, 0] - r[0, 1])
        q = np.array([w, x, y, z])
        return q / np.linalg.norm(q)


@functools.lru_cache(maxsize=64)
def _vertices(spec: KnifeSpec) -> tuple[np.ndarray, np.ndarray]:
    """Convex-hull vertices of each solid (k, 3) [m] and the part index (k,) of each (read-only)."""
    points, parts = [], []
    for k, solid in enumerate(knife_solids(spec)):
        pts = solid.hull_points()
        pts = pts[ConvexHull(pts).vertices]
        points.append(pts)
        parts.append(np.full(len(pts), k))
    vertices, index = np.vstack(points), np.concatenate(parts)
    vertices.flags.writeable = index.flags.writeable = False
    return vertices, index


def rest_height(spec: KnifeSpec, up: np.ndarray) -> float:
    """h(d) = c·d − min_v v·d [m] for a unit up-direction d (3,) in the knife frame."""
    d = np.asarray(up, dtype=float) / np.linalg.norm(up)
    vertices, _ = _vertices(spec)
    return float(mass_properties(spec).com @ d - np.min(vertices @ d))


def _nearest_in_hull(points: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, bool]:
    """Nearest point of conv(points) (m, 2) to q (2,), and whether q lies inside."""
    scale = max(float(np.ptp(points, axis=0).max()), 1e-12)
    centred = points - points.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    if len(points) >= 3 and sv[-1] > 1e-9 * scale:
        ring = points[ConvexHull(points).vertices]  # counter-clockwise
        edges = np.roll(ring, -1, axis=0) - ring
        side = edges[:, 0] * (q - ring)[:, 1] - edges[:, 1] * (q - ring)[:, 0]
        if np.all(side >= -1e-12 * scale):
            return q.copy(), True
        segments = list(zip(ring, np.roll(ring, -1, axis=0)))
    elif len(points) >= 2 and sv[0] > 1e-12:
        along = centred @ vt[0]
        segments = [(points[np.argmin(along)], points[np.argmax(along)])]
    else:
        p = points[0]
        return p.copy(), bool(np.linalg.norm(q - p) <= 1e-12)
    best, best_dist = segments[0][0], np.inf
    for a, b in segments:
        e = b - a
        t = float(np.clip(np.dot(q - a, e) / np.dot(e, e), 0.0, 1.0))
        cand = a + t * e
        dist = float(np.linalg.norm(q - cand))
        if dist < best_dist:
            best, best_dist = cand, dist
    return best, bool(best_dist <= 1e-12 * scale)


def _support_margin(points: np.ndarray, q: np.ndarray) -> float:
    """Signed distance [m] of q (2,) inside conv(points) (m, 2): > 0 inside, < 0 outside."""
    nearest, inside = _nearest_in_hull(points, q)
    if not inside:
        return -float(np.linalg.norm(q - nearest))
    scale = max(float(np.ptp(points, axis=0).max()), 1e-12)
    _, sv, _ = np.linalg.svd(points - points.mean(axis=0), full_matrices=False)
    if len(points) < 3 or sv[-1] <= 1e-9 * scale:
        return 0.0  # on a support point or line: no margin
    ring = points[ConvexHull(points).vertices]  # counter-clockwise
    edges = np.roll(ring, -1, axis=0) - ring
    side = (edges[:, 0] * (q - ring)[:, 1] - edges[:, 1] * (q - ring)[:, 0]) / np.linalg.norm(edges, axis=1)
    return float(side.min())


def _plane_basis(d: np.ndarray) -> np.ndarray:
    """Two orthonormal vectors (2, 3) perpendicular to d."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(d, helper)
    e1 /= np.linalg.norm(e1)
    return np.array([e1, np.cross(d, e1)])


def _nearest_in_cone(rays: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, bool]:
    """Nearest point to q (2,) of the convex cone spanned by `rays` (m, 2), and whether q is in it."""
    lengths = np.linalg.norm(rays, axis=1)
    rays = rays[lengths > 1e-12]
    if len(rays) == 0:
        return np.zeros(2), bool(np.linalg.norm(q) <= 1e-12)
    angles = np.sort(np.arctan2(rays[:, 1], rays[:, 0]))
    gaps = np.diff(np.concatenate([angles, [angles[0] + 2 * np.pi]]))
    k = int(np.argmax(gaps))
    if gaps[k] < np.pi - 1e-12:  # rays in no half-plane: the cone is the whole plane
        return q.copy(), True
    start = angles[(k + 1) % len(angles)]  # wedge from `start` counter-clockwise over `width`
    width = 2 * np.pi - gaps[k]
    rel = np.mod(np.arctan2(q[1], q[0]) - start, 2 * np.pi)
    if rel <= width + 1e-12 or np.linalg.norm(q) <= 1e-12:
        return q.copy(), True
    best = np.zeros(2)
    for angle in (start, start + width):
        u = np.array([np.cos(angle), np.sin(angle)])
        cand = max(float(q @ u), 0.0) * u
        if np.linalg.norm(q - cand) < np.linalg.norm(q - best):
            best = cand
    return best, False


def _roll(vertices: np.ndarray, target: np.ndarray, d: np.ndarray, *, anchor: np.ndarray | None = None) -> np.ndarray:
    """Roll from up-direction d, lowering `target`, until it projects inside the support.

    With `anchor` (a point of the solid on the board), every roll keeps the anchor on the
    board, and the rolling stops once `target` projects inside the cone that the other
    support points span from the anchor.
    """
    for _ in range(_MAX_ROLLS):
        heights = vertices @ d
        low = heights.min()
        support = vertices[heights - low <= CONTACT_TOL]
        basis = _plane_basis(d)
        if anchor is None:
            nearest, inside = _nearest_in_hull(support @ basis.T, basis @ target)
        else:
            origin = basis @ anchor
            near, inside = _nearest_in_cone(support @ basis.T - origin, basis @ target - origin)
            nearest = origin + near
        if inside:
            return d
        pivot = low * d + nearest @ basis  # on the board, below the nearest point
        offset = (basis @ target - nearest) @ basis
        r = offset / np.linalg.norm(offset)
        a = (vertices - pivot) @ d
        b = (vertices - pivot) @ r
        falls = (a > CONTACT_TOL) & (b > 0)
        theta = float(np.min(np.arctan2(a[falls], b[falls]))) if np.any(falls) else np.pi / 2
        if anchor is None and target @ d - low <= CONTACT_TOL:
            return d  # the target itself reached the board
        d = d * np.cos(theta) - r * np.sin(theta)
        d /= np.linalg.norm(d)
    raise RuntimeError(f"the knife did not come to rest in {_MAX_ROLLS} rolls")  # pragma: no cover


def _rotation(d: np.ndarray, yaw: float) -> np.ndarray:
    """Knife → world rotation with world z = d, the knife's x axis heading along world x at yaw 0."""
    ref = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 1 - 1e-9 else np.array([0.0, 1.0, 0.0])
    xw = ref - (ref @ d) * d
    xw /= np.linalg.norm(xw)
    align = np.array([xw, np.cross(d, xw), d])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ align


def resting_pose(spec: KnifeSpec, *, yaw: float = 0.0, on_point: bool = False) -> RestingPose:
    """The resting pose K0 reached from lying flat, turned by `yaw` [rad] about world z.

    The lowest vertex is at z = 0; at yaw 0 the knife's x axis projects onto world +x.

    Args:
        spec: the knife.
        yaw: rotation about world z [rad].
        on_point: if the free rest leaves p0 in the air, rock the knife down onto its point
            and return the lowest pose with p0 on the board (Fig. 3b's K0). That pose needs a
            small holding force (the pinch); released, the knife rolls back to the free rest.
    """
    vertices, parts = _vertices(spec)
    com = mass_properties(spec).com
    d = _roll(vertices, com, np.array([0.0, 0.0, 1.0]))
    p0 = point_p0(spec)
    half = spec.blade.thickness / 2
    tips = [p0 + np.array([0.0, 0.0, z]) for z in (-half, half)]
    if on_point and min(t @ d for t in tips) - np.min(vertices @ d) > CONTACT_TOL:
        tip = min(tips, key=lambda t: float(t @ d))
        vertices = np.vstack([vertices, tip])  # on the hull (a vertex or a front-edge midpoint)
        parts = np.append(parts, 0)
        d = _roll(vertices, tip, d)
        d = _roll(vertices, com, d, anchor=tip)
    heights = vertices @ d
    low = heights.min()
    touching = heights - low <= CONTACT_TOL
    point_height = float(min(t @ d for t in tips) - low)
    names = [solid.name for solid in knife_solids(spec)]
    contacts = np.unique(vertices[touching], axis=0)
    basis = _plane_basis(d)
    return RestingPose(
        up=d,
        rotation=_rotation(d, yaw),
        position=np.array([0.0, 0.0, -low]),
        com_height=float(com @ d - low),
        contacts=contacts,
        contact_parts=tuple(sorted({names[k] for k in parts[touching]})),
        point_on_board=point_height <= CONTACT_TOL,
        point_height=point_height if point_height > CONTACT_TOL else 0.0,
        support_margin=_support_margin(contacts @ basis.T, basis @ com),
    )
