"""The knife's planar profile in Π: the few levels and curves every other module shares.

Knife frame (also the MuJoCo body frame): origin at the heel on the handle's centre line,
x from the butt toward the point, y toward the spine, z normal to Π. The spine is straight
at y_s = h_h/2 from the heel to x_c = L_b − L_c, L_c = min(0.6·L_b, 2.5·H_b); a pointed tip
then drops it down the parabola

    y(u) = y_s − τ·H_b·u²,  x = x_c + u·L_c,  u ∈ [0, 1]   (the quadratic Bézier `tip_bezier`)

tangent to the straight spine at u = 0 (tangent-continuous, convex) to the point
p0 = (L_b, y_p), y_p = y_s − τ·H_b, τ = `TIP_DROP_FRACTION`. The edge is ONE straight line
from the heel's edge corner (0, y_s − H_b) up to p0, rising (1 − τ)·H_b. Spine and edge meet
at p0 at the finite angle atan(2τ·H_b/L_c) + atan((1 − τ)·H_b/L_b): the blade is convex.

Why this shape (real chef, utility and paring knives have their point near the handle's
centre line: the spine curves down to it, knives.md): the knife must rest stably ON its
point (the paper's K0, Fig. 3b). A uniform blade thinner than its handle lies tilted on
the handle's side and on its blade; a pitched elliptic handle touches the board at one
point of its front ring, so the support is that point plus the lowest blade points. A
strictly convex edge arc next to p0 makes p0 alone the lowest blade point, a two-point
support on which the knife rocks (with the edge curving up to p0 the rest had support
margins of 0.01-0.2 mm for any τ in [0.5, 0.9]). With a straight edge from the heel to
p0 the whole edge touches: the support is the triangle of the handle's front contact, the
heel and p0, and a centre of mass ahead of the heel lies well inside it.

Why τ = 0.6: it puts the point just below the handle's centre line, as on real chef and
utility knives (chef −14 mm, santoku −15 mm, utility −8.7 mm, paring −7.3 mm), with a
30° point on the chef's knife; the straight edge then rises 0.4·H_b to the point. With the
built-ins' dimensions every τ in [0.5, 0.7] rests on the point with about the same margin
(the limiting side runs from the handle's contact to p0); τ = 0.6 is mid-range.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from knifegrip.geometry.knife_spec import KnifeSpec

__all__ = [
    "pivot_point_candidates",
    "KnifeProfile",
    "knife_profile",
    "tip_bezier",
    "point_p0",
    "handle_end",
    "TIP_DROP_FRACTION",
]

TIP_CURVE_FRACTION = 0.6  # L_c ≤ 0.6·L_b
TIP_CURVE_PER_HEIGHT = 2.5  # L_c ≤ 2.5·H_b
TIP_DROP_FRACTION = 0.6
"""τ: the spine drops τ·H_b to the point, the straight edge rises (1 − τ)·H_b (module doc)."""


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
    """L_c, length along x of the pointed tip's curved spine (0 for a square tip)."""
    x_butt: float
    """Butt extreme on the axis, −L_h."""
    butt_radius: float
    """Radius of the rounded butt in Π, h_h/2 (0 for a box handle)."""
    y_point: float
    """Height of p0: y_s − τ·H_b for a pointed tip, mid-blade y_s − H_b/2 for a square one."""

    @property
    def x_curve(self) -> float:
        """Where a pointed tip's spine starts to curve down to the point, L_b − L_c [m]."""
        return self.x_point - self.curve_length

    @property
    def x_straight_handle(self) -> float:
        """Back end of the handle's straight top and bottom edges, −L_h + r [m]."""
        return self.x_butt + self.butt_radius


def knife_profile(spec: KnifeSpec) -> KnifeProfile:
    """The derived profile levels of `spec`."""
    b, h = spec.blade, spec.handle
    pointed = b.tip == "pointed"
    curve = min(TIP_CURVE_FRACTION * b.length, TIP_CURVE_PER_HEIGHT * b.height) if pointed else 0.0
    drop = TIP_DROP_FRACTION if pointed else 0.5
    return KnifeProfile(
        y_spine=h.height / 2,
        y_edge=h.height / 2 - b.height,
        x_point=b.length,
        curve_length=curve,
        x_butt=-h.length,
        butt_radius=h.height / 2 if h.shape == "oval" else 0.0,
        y_point=h.height / 2 - drop * b.height,
    )


def tip_bezier(spec: KnifeSpec) -> np.ndarray:
    """Control points (3, 2) [m] of the pointed tip's spine curve, heel side first (ends at p0).

    (The edge of a pointed tip is the straight segment from (0, y_e) to p0.)
    """
    p = knife_profile(spec)
    x0, lc = p.x_curve, p.curve_length
    return np.array([[x0, p.y_spine], [x0 + lc / 2, p.y_spine], [p.x_point, p.y_point]])


def point_p0(spec: KnifeSpec) -> np.ndarray:
    """The knife's point p0 (3,) [m] in the knife frame (Sec. II-A).

    Pointed tip: where the straight edge meets the spine, (L_b, h_h/2 − τ·H_b, 0). Square tip: the
    midpoint of the front edge, (L_b, h_h/2 − H_b/2, 0). Lying on its side, a square tip does not
    touch the board along that edge: the handle, thicker than the blade, tilts it onto one corner,
    whichever the pivot keeps down (`pivot_point_candidates`).
    """
    p = knife_profile(spec)
    return np.array([p.x_point, p.y_point, 0.0])


def pivot_point_candidates(spec: KnifeSpec) -> np.ndarray:
    """The points (k, 3) [m, knife frame] the knife can pivot about on the board, p0 first.

    Pointed tip: p0 alone. Square tip: p0 (the front edge's midpoint), then its spine-side and
    edge-side corners. Lying on its side, the knife rests on the handle and the front edge. The
    pivot either keeps that edge flat on the board (then p0 is the support) or tilts it onto one
    corner; which of these happens depends on the path (`knifegrip.planning.pivot_point`). Using
    the midpoint as r0 in eq. (3) where the knife stands on a corner sets the finger loads wrong:
    on the bread knife the index took 1.5 times its planned tangential load, and the window's
    lower bound came out 1.6 times too low.
    """
    p0 = point_p0(spec)
    if spec.blade.tip != "square":
        return p0[None, :]
    p = knife_profile(spec)
    return np.array([p0, [p.x_point, p.y_spine, 0.0], [p.x_point, p.y_edge, 0.0]])


def handle_end(spec: KnifeSpec) -> np.ndarray:
    """The butt's extreme point on the handle axis (3,) [m], (−L_h, 0, 0) (Sec. II-A, K2)."""
    return np.array([-spec.handle.length, 0.0, 0.0])
