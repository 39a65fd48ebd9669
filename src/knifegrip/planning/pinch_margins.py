"""The margins a pinch leaves both phases, each normalised by what it must cover.

Every constraint a pinch must meet is written as a margin m = (value − required) / scale: m ≥ 0
meets it, m = 1 leaves once more its scale to spare. The scale of each is the uncertainty it
stands for, so that margins of different things compare:

* ``posture``: the posture solve meets the contacts (`placement.POSITION_TOLERANCE`,
  `NORMAL_TOLERANCE`), m = 1 − the larger error over its tolerance. The joint limits are the
  solve's hard bounds (`placement.JOINT_MARGIN` inside each range): a pinch they do not allow
  shows here.
* ``board``, ``knife``: the hand's clearance from the board and the non-pinching links' from the
  knife at the pinch, over their requirements (`grasp_plan.MIN_BOARD_CLEARANCE`, 0.5 mm: above
  the arm's tracking error at the pinch; `MIN_KNIFE_CLEARANCE`, 5 mm), which are their scales.
* ``psi``: ψ inside `grasp_plan.PSI_RANGE`, over `PSI_SCALE` (the judge's tolerance on where the
  pivot stops); ``psi_spread``: how sharply the handle meets the hand, (`MAX_PSI_SPREAD` − spread)
  over `MAX_PSI_SPREAD`.
* ``reach``: the least of fingers 3-5's reach into the handle at ψ over `grasp_plan.MIN_REACH`
  (3 mm), its scale; ``palm``: the handle's distance from the palm's power-grasp links at ψ
  against `PALM_SEAT_TRAVEL`, the farthest phase 2 moves the palm onto the handle.
* ``window``: the squeeze window's width against the thumb force's tracking error,
  ln(F_max / F_min) / ln(`MIN_WINDOW_RATIO`) − 1 (F_max includes the motors' strength).

The planner maximises the smallest of them (`PinchMargins.smallest`); a refusal names the
binding one and by how much it is missed (`PinchMargins.shortfall`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from knifegrip.mechanics.squeeze_window import SqueezeWindow
from knifegrip.planning.grasp_plan import (MAX_PSI_SPREAD, MIN_BOARD_CLEARANCE, MIN_KNIFE_CLEARANCE, MIN_REACH,
                                           PSI_RANGE)
from knifegrip.planning.pivot_geometry import PivotGeometry
from knifegrip.planning.placement import NORMAL_TOLERANCE, POSITION_TOLERANCE, Placement

MIN_WINDOW_RATIO = 1.25
"""Least F_max / F_min of a squeeze window the episode attempts: the thumb's normal force tracks
its target with 5-11 % rms error (chef, bread, utility), so the chosen squeeze (the geometric
mean) must have ~12 % to spare on both sides (chef, mu = 0.5: 7.31-8.38 N, dropped)."""
PSI_SCALE = np.radians(3.0)
"""Scale of ψ's margin from the ends of `PSI_RANGE` [rad]: the judge accepts a pivot that stops
within 3° of the planned ψ."""
PALM_SEAT_TRAVEL = 0.003
"""Largest handle-palm gap at ψ the search accepts for a power grasp [m], and its scale: the
pivot ends that close to the palm, and phase 2's palm seat (`GraspSettings.seat_travel`) moves
the palm on until it touches, 0.5-4.4 mm on the built-ins and taller random handles."""
BOARD_SCALE = 0.002
"""Scale of the hand's board clearance [m]: a margin of 1 is 2 mm above `MIN_BOARD_CLEARANCE`."""
FLOOR = -10.0
"""Lowest margin reported: an empty window or a pivot that never meets the hand is this far out
(keeps the search's objective finite)."""
CEILING = 10.0
"""Highest margin reported (a window unbounded above)."""


@dataclass(frozen=True)
class PinchMargins:
    """The normalised margins of one pinch (module docstring) and the raw values they come from."""

    values: dict[str, float]
    """Normalised margin per constraint [1]."""
    raw: dict[str, float]
    """What each was computed from, in SI units (m, rad, or a ratio for the window)."""

    def smallest(self) -> float:
        return min(self.values.values())

    def binding(self) -> str:
        """The constraint with the smallest margin (the first of equals in `MARGIN_ORDER`)."""
        return min(self.values, key=lambda k: (self.values[k], MARGIN_ORDER.index(k)))

    def shortfall(self, name: str | None = None) -> str:
        """One clause on constraint `name` (default the binding one): what it is, what it needs,
        and how much is missing or to spare."""
        name = name or self.binding()
        r, m = self.raw, self.values[name]
        if name == "posture":
            return (f"the posture misses the contacts by {1000 * r['position_error']:.2f} mm and "
                    f"{np.degrees(r['normal_error']):.2f}° (it needs {1000 * POSITION_TOLERANCE:.1f} mm and "
                    f"{np.degrees(NORMAL_TOLERANCE):.0f}°, within the joint limits)")
        if name in ("board", "knife"):
            need = MIN_BOARD_CLEARANCE if name == "board" else MIN_KNIFE_CLEARANCE
            what = "the hand comes within" if name == "board" else "a non-pinching hand link comes within"
            value = r[name]
            return (f"{what} {1000 * value:.1f} mm of the {name}, {_by(need - value)} the {1000 * need:g} mm it needs")
        if name == "psi":
            if not np.isfinite(r["psi"]):
                return "the handle never meets the hand while pivoting"
            lo, hi = np.degrees(PSI_RANGE)
            return f"the pivot stops at ψ = {np.degrees(r['psi']):.1f}°, {_deg(m * PSI_SCALE)} the range {lo:.0f}-{hi:.0f}°"
        if name == "psi_spread":
            return (f"the handle closes its last {1000 * 0.002:.0f} mm to the hand over {np.degrees(r['psi_spread']):.1f}° "
                    f"of pivot (at most {np.degrees(MAX_PSI_SPREAD):.1f}°): where it meets the hand is ill-defined")
        if name == "reach":
            return (f"finger {r['reach_finger']} reaches {1000 * r['reach']:.1f} mm into the handle at ψ, "
                    f"{_by(MIN_REACH - r['reach'])} the {1000 * MIN_REACH:.0f} mm a wrap needs")
        if name == "palm":
            return (f"the handle ends {1000 * r['palm']:.1f} mm from the palm at ψ, {_by(r['palm'] - PALM_SEAT_TRAVEL)} "
                    f"the {1000 * PALM_SEAT_TRAVEL:.0f} mm the palm's seat closes")
        ratio = r["window"]
        return (f"the squeeze window {r['f_min']:.3g}-{r['f_max']:.3g} N spans a factor {ratio:.3g}"
                + (f" ({r['window_reason']})" if r["window_reason"] else "")
                + f", {'short of' if ratio < MIN_WINDOW_RATIO else 'over'} the {MIN_WINDOW_RATIO:g} the thumb force's "
                f"tracking error needs")


MARGIN_ORDER = ("posture", "board", "knife", "psi", "psi_spread", "reach", "palm", "window")
"""The margins, in the order a tie is named."""


def _by(missing: float) -> str:
    return f"{1000 * missing:.1f} mm short of" if missing > 0 else f"{1000 * -missing:.1f} mm beyond"


def _deg(margin: float) -> str:
    return f"{np.degrees(-margin):.1f}° outside" if margin < 0 else f"{np.degrees(margin):.1f}° inside"


def window_margin(window: SqueezeWindow) -> float:
    """ln(F_max / F_min) / ln(`MIN_WINDOW_RATIO`) − 1, within [`FLOOR`, `CEILING`]."""
    if window.f_min <= 0.0 or math.isinf(window.f_max):
        return CEILING
    if not (math.isfinite(window.f_min) and window.f_max > 0.0):
        return FLOOR
    return float(np.clip(math.log(window.f_max / window.f_min) / math.log(MIN_WINDOW_RATIO) - 1.0, FLOOR, CEILING))


def pinch_margins(grasp: Placement, geometry: PivotGeometry | None, window: SqueezeWindow | None) -> PinchMargins:
    """The margins of a pinch from its posture, its pivot geometry and its squeeze window; a
    margin that was not computed (geometry or window None, or no ψ to measure at) is left out,
    so that the smallest is the one that is known to bind (a posture that misses its contacts is
    not checked further)."""
    pos, nrm = float(grasp.position_error_m.max()), float(grasp.normal_error_rad.max())
    values = {"posture": 1.0 - max(pos / POSITION_TOLERANCE, nrm / NORMAL_TOLERANCE)}
    raw: dict = {"position_error": pos, "normal_error": nrm}
    if geometry is not None:
        board, knife = geometry.start_clearance["hand-board"], geometry.start_clearance["hand-knife"]
        values["board"] = (board - MIN_BOARD_CLEARANCE) / BOARD_SCALE
        values["knife"] = (knife - MIN_KNIFE_CLEARANCE) / MIN_KNIFE_CLEARANCE
        psi, spread = geometry.psi, geometry.psi - geometry.psi_near
        raw |= {"board": board, "knife": knife, "psi": psi, "psi_spread": spread}
        if np.isfinite(psi):
            values["psi"] = min(psi - PSI_RANGE[0], PSI_RANGE[1] - psi) / PSI_SCALE
            values["psi_spread"] = (MAX_PSI_SPREAD - spread) / MAX_PSI_SPREAD
            if geometry.reach_margin:
                finger = min(geometry.reach_margin, key=geometry.reach_margin.get)
                reach = geometry.reach_margin[finger]
                values["reach"] = (reach - MIN_REACH) / MIN_REACH
                raw |= {"reach": reach, "reach_finger": finger}
            values["palm"] = (PALM_SEAT_TRAVEL - geometry.power_palm_gap) / PALM_SEAT_TRAVEL
            raw["palm"] = geometry.power_palm_gap
        else:
            values["psi"] = FLOOR
    if window is not None:
        values["window"] = window_margin(window)
        ratio = window.f_max / window.f_min if window.f_min > 0 and math.isfinite(window.f_min) else math.inf
        raw |= {"window": ratio, "f_min": window.f_min, "f_max": window.f_max, "window_reason": window.reason}
    values = {k: float(np.clip(v, FLOOR, CEILING)) for k, v in values.items()}
    return PinchMargins(values=values, raw=raw)


__all__ = ["CEILING", "FLOOR", "MARGIN_ORDER", "MIN_WINDOW_RATIO", "PALM_SEAT_TRAVEL", "PSI_SCALE", "PinchMargins",
           "pinch_margins", "window_margin"]
