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

import numpy as np
from scipy.optimize import brentq

from knifegrip.errors import ParameterError
from knifegrip.geometry.antipodal import AntipodalFamily, AntipodalPair, antipodal_pairs
from knifegrip.geometry.contour import knife_outline
from knifegrip.geometry.knife_spec import PINCH_EDGE_CLEARANCE, KnifeSpec
from knifegrip.geometry.profile import knife_profile

__all__ = ["choose_pinch_pair", "DEFAULT_BEHIND_HEEL_FRACTION"]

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
    h, p = spec.handle, knife_profile(spec)
    if behind_heel is None:
        behind_heel = DEFAULT_BEHIND_HEEL_FRACTION * h.length
    if not (np.isfinite(behind_heel) and 0.0 < behind_heel < h.length):
        raise ParameterError(
            f"behind_heel must be between 0 and the handle length {h.length:g} m (got {behind_heel})."
        )
    far = -p.x_straight_handle - PINCH_EDGE_CLEARANCE  # KnifeSpec guarantees far ≥ near
    x = -float(np.clip(behind_heel, PINCH_EDGE_CLEARANCE, far))
    family = _across_height(spec)
    xa, xb = family.first.p1[0], family.last.p1[0]
    s = float(brentq(lambda u: family.pair_at(u).p1[0] - x, 0.0, 1.0, xtol=1e-15)) if xa != xb else 0.0
    pair = family.pair_at(s)
    return pair if pair.p1[1] > pair.p2[1] else pair.swapped()


def _across_height(spec: KnifeSpec) -> AntipodalFamily:
    """The handle's continuum of antipodal pairs whose line ℓ runs along y."""
    found = antipodal_pairs(knife_outline(spec), part="handle")
    for family in found.families:
        if abs(family.first.n1[1]) >= 1 - _ACROSS and abs(family.last.n1[1]) >= 1 - _ACROSS:
            return family
    raise RuntimeError(f"knife {spec.name}: no antipodal pairs across the handle's height")  # pragma: no cover
