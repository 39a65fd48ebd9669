"""The contour γ of the knife in its plane of symmetry Π (Xue & Jia, Sec. II, Fig. 3a).

γ is the closed outline of blade ∪ handle, counter-clockwise seen from +z, built from the
ideal curves (segments, the parabolic spine of a pointed tip in `profile`, the semicircular butt of an oval
handle); each piece and each sample is tagged 'blade' or 'handle'.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from knifegrip.geometry.curves import ClosedCurve, CurvePiece, EllipseArc, QuadraticBezier, Segment
from knifegrip.geometry.knife_spec import KnifeSpec
from knifegrip.geometry.profile import knife_profile, point_p0, tip_bezier

__all__ = ["KnifeContour", "knife_outline", "knife_contour"]


def knife_outline(spec: KnifeSpec) -> ClosedCurve:
    """The analytic contour γ of `spec` in Π, counter-clockwise, starting at the handle's bottom.

    Pieces: handle bottom, heel step (if H_b ≠ h_h), edge (pointed: one segment from the heel
    up to p0, then the spine's parabola down from the heel side, traversed from p0; square:
    the straight edge and the front edge), straight spine, handle top, butt (semicircle or
    flat end).
    """
    p = knife_profile(spec)
    hs, ye, xs, xp = p.y_spine, p.y_edge, p.x_straight_handle, p.x_point
    pieces: list[CurvePiece] = [Segment(np.array([xs, -hs]), np.array([0.0, -hs]), "handle")]
    if not np.isclose(ye, -hs, rtol=0.0, atol=1e-12):
        # below the handle the step bounds the blade; above it (short blade) the handle
        pieces.append(Segment(np.array([0.0, -hs]), np.array([0.0, ye]), "blade" if ye < -hs else "handle"))
    if spec.blade.tip == "pointed":
        top = tip_bezier(spec)  # heel side first: reversed, to run counter-clockwise
        pieces.append(Segment(np.array([0.0, ye]), point_p0(spec)[:2], "blade"))
        pieces.append(QuadraticBezier(top[2], top[1], top[0], "blade"))
        pieces.append(Segment(top[0], np.array([0.0, hs]), "blade"))
    else:
        pieces.append(Segment(np.array([0.0, ye]), np.array([xp, ye]), "blade"))
        pieces.append(Segment(np.array([xp, ye]), np.array([xp, hs]), "blade"))
        pieces.append(Segment(np.array([xp, hs]), np.array([0.0, hs]), "blade"))
    pieces.append(Segment(np.array([0.0, hs]), np.array([xs, hs]), "handle"))
    if spec.handle.shape == "oval":
        pieces.append(EllipseArc(np.array([xs, 0.0]), hs, hs, np.pi / 2, 3 * np.pi / 2, "handle"))
    else:
        pieces.append(Segment(np.array([xs, hs]), np.array([xs, -hs]), "handle"))
    return ClosedCurve(tuple(pieces))


@dataclass(frozen=True, eq=False)
class KnifeContour:
    """Samples of γ with analytic outward normals; no sample sits on a corner."""

    curve: ClosedCurve
    """The analytic contour the samples come from."""
    points: np.ndarray
    """(N, 2) [m] in Π (knife-frame x, y)."""
    normals: np.ndarray
    """(N, 2) outward unit normals."""
    parts: np.ndarray
    """(N,) 'blade' or 'handle'."""
    arclength: np.ndarray
    """(N,) [m] along γ from its start, increasing."""
    corners: np.ndarray
    """(M, 2) [m] the corners of γ (normal undefined there)."""

    def part(self, name: str) -> np.ndarray:
        """Boolean mask (N,) of the samples on part `name` ('blade' or 'handle')."""
        return self.parts == name


def knife_contour(spec: KnifeSpec, *, samples_per_mm: float = 5.0) -> KnifeContour:
    """Sample γ of `spec` about `samples_per_mm` times per millimetre of arclength.

    Raises:
        ValueError: if `samples_per_mm` is not positive.
    """
    if not samples_per_mm > 0:
        raise ValueError(f"samples_per_mm must be positive (got {samples_per_mm})")
    curve = knife_outline(spec)
    s = curve.sample(1e-3 / samples_per_mm)
    tags = np.array([piece.tag for piece in curve.pieces])
    return KnifeContour(
        curve=curve,
        points=s.points,
        normals=s.normals,
        parts=tags[s.piece],
        arclength=s.arclength,
        corners=curve.corners(),
    )
