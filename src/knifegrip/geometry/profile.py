"""The knife's planar profile in Π: the few levels and curves every other module shares.

Knife frame (also the MuJoCo body frame): origin at the heel on the handle's centre line,
x from the butt toward the point, y toward the spine, z normal to Π. The blade's spine is
straight at y = h_h/2; a pointed tip is the parabola

    y_edge(u) = y_spine − H_b·(1 − u²),  x = x_curve + u·L_c,  u ∈ [0, 1],

with L_c = min(0.6·L_b, 2.5·H_b): tangent to the straight edge at u = 0 and meeting the
spine at p0 with the finite angle atan(2·H_b/L_c), so the blade region stays convex. It is
exactly the quadratic Bézier curve with the control points returned by `tip_bezier`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from knifegrip.geometry.knife_spec import KnifeSpec

__all__ = ["KnifeProfile", "knife_profile", "tip_bezier", "point_p0", "handle_end"]

TIP_CURVE_FRACTION = 0.6  # L_c ≤ 0.6·L_b
TIP_CURVE_PER_HEIGHT = 2.5  # L_c ≤ 2.5·H_b


@dataclass(frozen=True)
class KnifeProfile:
    """Derived levels of the profile in Π, all in [m] in the knife frame."""

    y_spine: float
    """Spine (and handle top) level, +h_h/2."""
    y_edge: float
    """Edge level at the heel, h_h/2 − H_b."""
    x_point: float
    """Blade front, L_b."""
    curve_length: float
    """L_c, length along x of the curved part of a pointed edge (0 for a square tip)."""
    x_butt: float
    """Butt extreme on the axis, −L_h."""
    butt_radius: float
    """Radius of the rounded butt in Π, h_h/2 (0 for a box handle)."""

    @property
    def x_curve(self) -> float:
        """Where a pointed edge starts to curve up, L_b − L_c [m]."""
        return self.x_point - self.curve_length

    @property
    def x_straight_handle(self) -> float:
        """Back end of the handle's straight top and bottom edges, −L_h + r [m]."""
        return self.x_butt + self.butt_radius


def knife_profile(spec: KnifeSpec) -> KnifeProfile:
    """The derived profile levels of `spec`."""
    b, h = spec.blade, spec.handle
    curve = (
        min(TIP_CURVE_FRACTION * b.length, TIP_CURVE_PER_HEIGHT * b.height)
        if b.tip == "pointed"
        else 0.0
    )
    return KnifeProfile(
        y_spine=h.height / 2,
        y_edge=h.height / 2 - b.height,
        x_point=b.length,
        curve_length=curve,
        x_butt=-h.length,
        butt_radius=h.height / 2 if h.shape == "oval" else 0.0,
    )


def tip_bezier(spec: KnifeSpec) -> np.ndarray:
    """Control points (3, 2) [m] of the pointed tip's edge curve, heel side first."""
    p = knife_profile(spec)
    x0, lc = p.x_curve, p.curve_length
    return np.array([[x0, p.y_edge], [x0 + lc / 2, p.y_edge], [p.x_point, p.y_spine]])


def point_p0(spec: KnifeSpec) -> np.ndarray:
    """The knife's point p0 (3,) [m] in the knife frame (Sec. II-A).

    Pointed tip: where the edge meets the spine, (L_b, h_h/2, 0). Square tip: the midpoint
    of the front edge, (L_b, h_h/2 − H_b/2, 0), which meets the board as a line contact.
    """
    p = knife_profile(spec)
    y = p.y_spine if spec.blade.tip == "pointed" else p.y_spine - spec.blade.height / 2
    return np.array([p.x_point, y, 0.0])


def handle_end(spec: KnifeSpec) -> np.ndarray:
    """The butt's extreme point on the handle axis (3,) [m], (−L_h, 0, 0) (Sec. II-A, K2)."""
    return np.array([-spec.handle.length, 0.0, 0.0])
