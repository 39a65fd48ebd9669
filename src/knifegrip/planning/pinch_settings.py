"""What the pinch plan depends on besides the scene and the knife's pose."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

SEARCH = "search"
"""The pinch "family" that is no family: the continuous search of `pinch_search`."""


@dataclass(frozen=True)
class PinchPlanSettings:
    """What the pinch plan depends on besides the scene and the knife's pose (phase 1's
    `PivotSettings.pinch_plan()` gives them)."""

    phi_deg: float = 3.0
    """Tilt φ of K0 -> K1 [deg] (paper II-A)."""
    corner_phi_deg: float = 8.0
    """φ of a pivot onto one corner of a square tip [deg]."""
    psi_overshoot_deg: float = 0.5
    """How far past the handle's first touch of the hand the path goes [deg]."""
    behind_heel_fraction: float | None = None
    """Where ℓ crosses the handle, as a fraction of its length behind the heel; None: searched."""
    pinch_families: tuple[str, ...] = ("palm", SEARCH, "fingers")
    """How the pinch is found, in order: fixed pinch families (`grasp_plan.PINCH_FAMILIES`: "palm",
    "fingers") and `SEARCH` (the continuous search of `pinch_search`), each tried where those before
    it plan no pinch that passes the kinematic checks (the search: or refuses on its window);
    `SEARCH` alone: the search only. The default searches before "fingers", whose pivot ends with the
    handle under the proximal phalanges, where phase 2 reaches only the fallback pinch-wrap."""
    plan_options: Mapping[str, Any] | None = None
    """Keywords for `plan_grasp` (one family) in place of `pinch_families`; None: those."""
    t01: float = 1.0
    """Duration of K0 -> K1 [s]."""
    t12: float = 3.0
    """Duration of K1 -> K2 [s]."""
    cradle_fallback: bool = True
    """Fixed families only: where the level pinch's window is not `attemptable`, plan the cradle
    pinches (`CRADLE_LOWERING_DEG`) and take the widest attemptable window among them (the search
    has the contacts' section angles among its variables)."""
    window_first: bool = True
    """Before any posture is solved, bound the squeeze window of every pinch the planner could
    take (`window_prospect`) and refuse at once if none can be attempted; off when the squeeze
    is forced (the window is then not asked)."""
    search_seed: int = 0
    """Seed of the search's quasi-random samples (`pinch_search`)."""

    @property
    def searched(self) -> bool:
        """Whether the pinch is searched (`SEARCH`) rather than taken from fixed families."""
        return self.plan_options is None and self.pinch_families == (SEARCH,)

    @property
    def search_fallback(self) -> bool:
        """Whether the search follows fixed families that refuse on kinematics."""
        return self.plan_options is None and SEARCH in self.pinch_families and not self.searched


__all__ = ["SEARCH", "PinchPlanSettings"]
