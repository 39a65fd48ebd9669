"""How far one episode may differ from the same episode on another platform.

On one platform an episode is deterministic, bit for bit (`knifegrip.provenance`). Across
platforms whose BLAS kernels round differently, the same scenario gives an episode that differs
in the last bits at first and, through the planner and the contact dynamics, by measurable
amounts at the end; the verdict must not change. `EPISODE_TOLERANCES` says by how much each
reported quantity may differ, and `compare_episodes` applies it.

An *episode summary* is plain JSON data with the keys ``success``, ``reason``, ``phases`` (a list of
``[name, t_start, t_end, success, reason]``, or of report.json's dicts with those keys),
``n_ticks``, ``squeeze`` and ``metrics`` (report.json's phase-1 metrics); other keys (e.g. the
time series' SHA-256) are not compared here. ``benchmarks/pin_report.py`` makes them.

Every tolerance was measured (docs/reproducibility.md): the default chef phase-1 episode under
four OpenBLAS kernel families and with the knife's start perturbed by at most 0.05 mm and 0.05°
(eight draws); each tolerance is at least twice the largest spread (largest minus smallest) of
its quantity over those runs, rounded up to 1, 2 or 5 times a power of ten.
"""

from __future__ import annotations

import fnmatch
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Tolerance:
    """How far a quantity may move: ``|now - reference| <= max(abs, rel * |reference|)``.

    Both zero: exactly equal (booleans, counts, texts). ``doc`` says where the numbers come from.
    """

    abs: float = 0.0
    """Absolute tolerance, in the quantity's unit."""
    rel: float = 0.0
    """Relative tolerance [1]."""
    unit: str = ""
    doc: str = ""

    def allows(self, reference: Any, now: Any) -> bool:
        """Whether `now` is within this tolerance of `reference` (None only equals None, NaN only NaN;
        booleans and texts only themselves)."""
        if reference is None or now is None or isinstance(reference, (bool, str)) or isinstance(now, (bool, str)):
            return reference == now and type(reference) is type(now)
        a, b = float(reference), float(now)
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return abs(b - a) <= max(self.abs, self.rel * abs(a))


EXACT = Tolerance(doc="a verdict, a count or a flag: the same on every platform")
"""Compared exactly."""

_SPREAD = "spread over 4 kernel families / 8 perturbed starts"

EPISODE_TOLERANCES: dict[str, Tolerance] = {
    # -- the verdict and the schedule
    "success": EXACT,
    "reason": EXACT,
    "phases": EXACT,
    "phases.*.success": EXACT,
    "phases.pivot.t_end": Tolerance(abs=0.4, unit="s", doc=f"{_SPREAD}: 0.126 / 0.166 s (where the handle meets "
                                    "the hand ends the pivot); 2 x 0.166 s = 0.332 s, rounded up"),
    "phases.hold.t_*": Tolerance(abs=0.4, unit="s", doc="the hold starts where the pivot ends and lasts a fixed 0.3 s: "
                                 "as phases.pivot.t_end"),
    "phases.*.t_*": Tolerance(doc="settle to the pivot's start: fixed durations of the schedule; spread 0 s in "
                              "every run (sums of the 2 ms tick), so exact"),
    "n_ticks": Tolerance(abs=200, unit="ticks", doc=f"{_SPREAD}: 63 / 83 ticks of 2 ms (the pivot's end); "
                         "2 x 83 = 166, rounded up"),
    # -- planned from the settled knife, before the hand moves: relative
    "squeeze": Tolerance(rel=0.004, doc=f"{_SPREAD}: 1.7e-3 / 1.7e-3 of 3.33 N, where ψ falls on one or the "
                         "other of two 0.25° grid steps (one ψ: within 1e-5); 2 x 1.7e-3, rounded up"),
    "metrics.squeeze_N": Tolerance(rel=0.004, doc="the chosen squeeze: as `squeeze`"),
    "metrics.squeeze_window_N[[]0[]]": Tolerance(rel=2e-4, doc=f"{_SPREAD}: 5.9e-5 / 7.1e-5 of 1.54 N (F_min); "
                                                 "2 x 7.1e-5, rounded up"),
    "metrics.squeeze_window_N[[]1[]]": Tolerance(rel=0.008, doc=f"{_SPREAD}: 3.5e-3 / 3.5e-3 of 7.2 N (F_max, which "
                                                 "moves with ψ's grid step); 2 x 3.5e-3, rounded up"),
    "metrics.psi_deg": Tolerance(abs=0.5, unit="deg", doc=f"{_SPREAD}: 0.25 / 0.25° (ψ, the first contact of the "
                                 "handle with the hand, is searched on a 0.25° grid: 32.5° or 32.75°); 2 x 0.25°"),
    # -- after contact dynamics: physical units
    "metrics.knife_motion_before_pivot_m": Tolerance(abs=2e-4, unit="m", doc=f"{_SPREAD}: 0.020 / 0.084 mm; "
                                                     "2 x 0.084 mm, rounded up"),
    "metrics.mujoco_warnings": EXACT,
    "metrics.torque_saturation_fraction": Tolerance(abs=0.003, doc=f"{_SPREAD}: 4.8e-4 / 1.2e-3 of the ticks "
                                                    "(0-6 of 4200); 2 x 1.2e-3, rounded up"),
    "metrics.tip_slip_max_m": Tolerance(abs=3e-4, unit="m", doc=f"{_SPREAD}: 0.079 / 0.113 mm (of 0.39-0.50 mm); "
                                        "2 x 0.113 mm, rounded up"),
    "metrics.tip_lift_max_m": Tolerance(abs=2e-4, unit="m", doc=f"{_SPREAD}: 0.045 / 0.086 mm; 2 x 0.086 mm, "
                                        "rounded up"),
    "metrics.f0_min_N": Tolerance(abs=2e-3, unit="N", doc=f"{_SPREAD}: 3.3e-4 / 5.9e-4 N (all runs 5.9e-4 N, of "
                                  "0.272 N, with the sparse-Jacobian physics); 2 x 5.9e-4 N, rounded up"),
    "metrics.board_contact_lost_s": Tolerance(doc="0 s in every run: the point never lost the board"),
    "metrics.f0_min_hold_N": Tolerance(doc="0 N in every run: the point leaves the board in the hold"),
    "metrics.pinch_contact_lost_s": Tolerance(doc="0 s in every run: the pinch never opened"),
    "metrics.pivot_angle_final_deg": Tolerance(abs=0.7, unit="deg", doc=f"{_SPREAD}: 0.24 / 0.29° (all runs "
                                               "0.32°); 2 x 0.32°, rounded up"),
    "metrics.pivot_angle_error_deg": Tolerance(abs=0.4, unit="deg", doc=f"{_SPREAD}: 0.13 / 0.18°; 2 x 0.18°, "
                                               "rounded up"),
    "metrics.pivot_tracking_error_max_deg": Tolerance(abs=0.04, unit="deg", doc=f"{_SPREAD}: 0.011 / 0.016° "
                                                      "(all runs 0.017°); 2 x 0.017°, rounded up"),
    "metrics.handle_palm_contact": EXACT,
    "metrics.stopped_at_touch": EXACT,
    "metrics.force_rms_error_N": Tolerance(abs=0.06, unit="N", doc=f"{_SPREAD}: 0.013 / 0.027 N (of 0.36 N); "
                                           "2 x 0.027 N, rounded up"),
    "metrics.thumb_force_rms_error_N": Tolerance(abs=0.02, unit="N", doc=f"{_SPREAD}: 0.004 / 0.006 N; "
                                                 "2 x 0.0063 N, rounded up"),
    "metrics.arm_position_error_max_m": Tolerance(abs=2e-4, unit="m", doc=f"{_SPREAD}: 0.051 / 0.065 mm; "
                                                  "2 x 0.065 mm, rounded up"),
    "metrics.arm_orientation_error_max_deg": Tolerance(abs=0.01, unit="deg", doc=f"{_SPREAD}: 0.0015 / 0.0046°; "
                                                       "2 x 0.0046°, rounded up"),
}
"""Quantity pattern (`fnmatch`, as `episode_quantities` names them; the first match applies) ->
its tolerance, measured on the default chef phase-1 episode (docs/reproducibility.md).
Quantities planned before the hand moves are relative; those after contact dynamics absolute, in
physical units; each ``doc`` gives the spread it covers, over the kernel families / over the
perturbed starts."""


def episode_quantities(summary: Mapping[str, Any]) -> dict[str, Any]:
    """The compared quantities of an episode summary, by dotted name: ``success``, ``reason``,
    ``phases`` (the names, comma-separated), ``phases.<name>.success``, ``phases.<name>.t_start``
    and ``.t_end`` [s], ``n_ticks``, ``squeeze`` [N], ``metrics.<name>`` (``metrics.<name>[i]``
    for a list)."""
    phases = [_phase(p) for p in summary.get("phases", [])]
    out: dict[str, Any] = {"success": summary.get("success"), "reason": summary.get("reason"),
                           "phases": ",".join(name for name, *_ in phases)}
    for name, t_start, t_end, success in phases:
        out.update({f"phases.{name}.success": success, f"phases.{name}.t_start": t_start,
                    f"phases.{name}.t_end": t_end})
    out.update({"n_ticks": summary.get("n_ticks"), "squeeze": summary.get("squeeze")})
    for key, value in (summary.get("metrics") or {}).items():
        if isinstance(value, (list, tuple)):
            out.update({f"metrics.{key}[{i}]": v for i, v in enumerate(value)})
        else:
            out[f"metrics.{key}"] = value
    return out


def tolerance_of(name: str) -> Tolerance | None:
    """The tolerance of a quantity (`episode_quantities`' name); None when the table has none."""
    return next((tol for pattern, tol in EPISODE_TOLERANCES.items() if fnmatch.fnmatchcase(name, pattern)), None)


def compare_episodes(reference: Mapping[str, Any], now: Mapping[str, Any]) -> list[str]:
    """One line per quantity of `now` that disagrees with `reference` beyond its tolerance (a
    changed verdict included), or that only one of them has, or that has no tolerance in
    `EPISODE_TOLERANCES`; empty when they agree."""
    ref, cur = episode_quantities(reference), episode_quantities(now)
    lines = []
    for name in list(ref) + [n for n in cur if n not in ref]:
        tol = tolerance_of(name)
        if name not in ref or name not in cur:
            lines.append(f"{name}: only in the {'reference' if name in ref else 'episode'}")
        elif tol is None:
            lines.append(f"{name}: no tolerance stated (knifegrip.tolerances.EPISODE_TOLERANCES)")
        elif not tol.allows(ref[name], cur[name]):
            lines.append(f"{name}: reference {_text(ref[name])}, now {_text(cur[name])}" + _allowed(tol, ref[name], cur[name]))
    return lines


def _allowed(tol: Tolerance, reference: Any, now: Any) -> str:
    if tol == EXACT or isinstance(reference, (bool, str)) or reference is None or now is None:
        return " (must be equal)"
    return f" (differ by {abs(float(now) - float(reference)):.3g} {tol.unit}; allowed {_bound(tol)})".replace("  ", " ")


def _bound(tol: Tolerance) -> str:
    parts = ([f"{tol.abs:g} {tol.unit}".strip()] if tol.abs else []) + ([f"{tol.rel:g} relative"] if tol.rel else [])
    return " or ".join(parts) or "none"


def _phase(phase: Any) -> tuple[str, Any, Any, Any]:
    if isinstance(phase, Mapping):
        return phase["name"], phase.get("t_start"), phase.get("t_end"), phase.get("success")
    name, t_start, t_end, success, *_ = phase
    return name, t_start, t_end, success


def _text(value: Any) -> str:
    return json.dumps(value)


__all__ = ["EPISODE_TOLERANCES", "EXACT", "Tolerance", "compare_episodes", "episode_quantities", "tolerance_of"]
