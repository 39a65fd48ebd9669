"""Choice of the thumb-index pinch p1, p2 on the handle (Xue & Jia, Sec. II, II-B).

Rule: among the antipodal pairs of γ with both points on the handle, take the continuum
across the handle's height (top and bottom straight edges, ℓ parallel to y) and pick the
pair whose antipodal line ℓ crosses the handle `behind_heel` metres behind the heel
(default 0.35·L_h), clamped so both contacts stay `PINCH_EDGE_CLEARANCE` (5 mm) from the
rounded butt and from the heel. Both contacts lie on the middle line z = 0 of the handle's
top and bottom faces, the farthest from the faces' edges. p1 is the spine-side contact
(y = +h_h/2), p2 the edge-side one, so ℓ from p2 to p1 is the knife frame's +y.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from knifegrip.errors import ParameterError
from knifegrip.geometry.antipodal import AntipodalFamily, AntipodalPair, antipodal_pairs
from knifegrip.geometry.contour import knife_outline
from knifegrip.geometry.knife_spec import PINCH_EDGE_CLEARANCE, KnifeSpec
from knifegrip.geometry.profile import knife_profile

__all__ = ["choose_pinch_pair", "pinch_at", "pinch_pair_at", "Pinch", "DEFAULT_BEHIND_HEEL_FRACTION"]

DEFAULT_BEHIND_HEEL_FRACTION = 0.35  # of L_h; pivot_findings.md: ℓ 45-50 mm from the butt on 120 mm
_ACROSS = 1e-12  # |n · ŷ| ≥ 1 − this: the pair runs across the handle's height


def choose_pinch_pair(spec: KnifeSpec, *, behind_heel: float | None = None) -> AntipodalPair:
    """The antipodal pinch p1 (spine side), p2 (edge side) on the handle, in Π [m].

    Args:
        spec: the knife.
        behind_heel: distance [m] from the heel (x = 0) back to where ℓ crosses the handle;
            None for 0.35·L_h. Clamped to keep both contacts 5 mm from the butt and the heel.

    Raises:
        ParameterError: `behind_heel` is not a finite number in (0, L_h).
    """
    h = spec.handle
    if behind_heel is None:
        behind_heel = DEFAULT_BEHIND_HEEL_FRACTION * h.length
    if not (np.isfinite(behind_heel) and 0.0 < behind_heel < h.length):
        raise ParameterError(
            f"behind_heel must be between 0 and the handle length {h.length:g} m (got {behind_heel})."
        )
    pair = _pair_behind_heel(spec, float(behind_heel))
    return replace(pair, p1=pair.p1.copy(), p2=pair.p2.copy(), n1=pair.n1.copy(), n2=pair.n2.copy())  # the cache's stays intact


@lru_cache(maxsize=1024)
def _pair_behind_heel(spec: KnifeSpec, behind_heel: float) -> AntipodalPair:
    """`choose_pinch_pair`'s pair, cached per knife and crossing: the planner asks for pinches at
    one crossing for many section angles (the root finding costs ~10 ms)."""
    far = -knife_profile(spec).x_straight_handle - PINCH_EDGE_CLEARANCE  # KnifeSpec guarantees far ≥ near
    x = -float(np.clip(behind_heel, PINCH_EDGE_CLEARANCE, far))
    family = _across_height(spec)
    xa, xb = family.first.p1[0], family.last.p1[0]
    s = float(brentq(lambda u: family.pair_at(u).p1[0] - x, 0.0, 1.0, xtol=1e-15)) if xa != xb else 0.0
    pair = family.pair_at(s)
    return pair if pair.p1[1] > pair.p2[1] else pair.swapped()


@lru_cache(maxsize=64)
def _across_height(spec: KnifeSpec) -> AntipodalFamily:
    """The handle's continuum of antipodal pairs whose line ℓ runs along y.

    Cached per knife (specs are frozen, families immutable): the grasp planner asks for pinches
    of one knife at many section angles, and the search costs ~0.1 s."""
    found = antipodal_pairs(knife_outline(spec), part="handle")
    for family in found.families:
        if abs(family.first.n1[1]) >= 1 - _ACROSS and abs(family.last.n1[1]) >= 1 - _ACROSS:
            return family
    raise RuntimeError(f"knife {spec.name}: no antipodal pairs across the handle's height")  # pragma: no cover


@dataclass(frozen=True)
class Pinch:
    """The thumb-index pinch on the handle, in the knife frame [m].

    p1 is the spine-side contact, p2 = the point of the handle's section opposite p1 through
    the section's centre. n1, n2 are the handle's inward unit normals there; the fingertip's
    outward normal at p_i must equal n_i. For ``section_angle = 0`` this is the antipodal pair
    of `choose_pinch_pair` (ℓ along y, n1 = -n2 along ℓ). For a tilted section (angle t) of
    an elliptic handle, p1 = (x, a cos t, b sin t), p2 = (x, -a cos t, -b sin t): the section's
    central symmetry keeps n1 = -n2, but ℓ = p2 - p1 leans from n2 by `lean` (a couple-free
    squeeze needs |lean| < atan μ, the pair is then inside both friction cones).
    """

    p1: np.ndarray
    p2: np.ndarray
    n1: np.ndarray
    n2: np.ndarray
    section_angle: float
    """t [rad]: 0 across the handle's height, positive turning p1 toward +z."""
    edge_angle: float | None = None
    """Section angle of the edge-side contact when it is not the spine-side one's opposite
    (`pinch_pair_at`) [rad]; None: the centrally symmetric pair of `pinch_at`."""

    @property
    def width(self) -> float:
        return float(np.linalg.norm(self.p2 - self.p1))

    @property
    def lean(self) -> float:
        """Angle between ℓ (p1 → p2) and n1 [rad]; 0 for an exact antipodal pair."""
        u = (self.p2 - self.p1) / self.width
        return float(np.arccos(np.clip(u @ self.n1, -1.0, 1.0)))


def pinch_at(spec: KnifeSpec, *, behind_heel: float | None = None, section_angle: float = 0.0) -> Pinch:
    """The pinch whose line ℓ crosses the handle `behind_heel` behind the heel, at section angle t.

    A box handle has flat faces: a nonzero t moves both contacts along z on the faces instead
    (z = ±(b/2)·sin t keeps them well inside the faces), ℓ stays antipodal.

    Raises:
        ParameterError: `behind_heel` out of range, or |t| ≥ 60° (the contact would leave the
            handle's sides for its top and bottom).
    """
    if not (np.isfinite(section_angle) and abs(section_angle) < np.radians(60.0)):
        raise ParameterError(f"section_angle must be within ±60° (got {np.degrees(section_angle):g}°).")
    pair = choose_pinch_pair(spec, behind_heel=behind_heel)
    x = float(pair.p1[0])
    a, b = spec.handle.height / 2, spec.handle.thickness / 2
    t = float(section_angle)
    if spec.handle.shape == "box":
        z = b / 2 * np.sin(t)
        p1, p2 = np.array([x, a, z]), np.array([x, -a, z])
        n1 = np.array([0.0, -1.0, 0.0])
    else:
        p1 = np.array([x, a * np.cos(t), b * np.sin(t)])
        p2 = np.array([x, -p1[1], -p1[2]])
        outward = np.array([0.0, np.cos(t) / a, np.sin(t) / b])
        n1 = -outward / np.linalg.norm(outward)
    return Pinch(p1=p1, p2=p2, n1=n1, n2=-n1, section_angle=t)


def pinch_pair_at(spec: KnifeSpec, *, behind_heel: float | None = None, spine_angle: float,
                  edge_angle: float) -> Pinch:
    """A pinch whose two contacts sit at independent section angles of an elliptic handle.

    The spine-side contact is `pinch_at`'s p1 at `spine_angle`, the edge-side one its p2 at
    `edge_angle`; equal angles give `pinch_at`'s centrally symmetric pair. With unequal angles
    n1 != -n2: the squeeze's two normal forces no longer cancel, which lets both contacts sit
    on the handle's lower half, where the squeeze cradles the handle (planning.grasp_plan, rule 2).

    Raises:
        ParameterError: a box handle (its flat faces keep every pair antipodal), or an angle
            outside ±60° (see `pinch_at`).
    """
    if spec.handle.shape == "box":
        raise ParameterError("pinch_pair_at needs an elliptic handle (a box handle's pairs are antipodal).")
    spine = pinch_at(spec, behind_heel=behind_heel, section_angle=spine_angle)
    edge = pinch_at(spec, behind_heel=behind_heel, section_angle=edge_angle)
    return Pinch(p1=spine.p1, p2=edge.p2, n1=spine.n1, n2=edge.n2, section_angle=spine.section_angle,
                 edge_angle=edge.section_angle)
