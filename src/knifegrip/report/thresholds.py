"""The thresholds a report is judged against, one `Threshold` per row of its metrics table:
phase 1's invariants (`PivotLimits`) and issue 4's criteria for phase 2 (`GraspLimits`)."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from knifegrip.report.grasp_report import GraspLimits
from knifegrip.report.pivot_report import PivotLimits


def _number(value: float) -> str:
    return f"{value:.4g}"


@dataclass(frozen=True)
class Threshold:
    """One invariant of a metric, shown as a row of the metrics table."""

    key: str
    label: str
    op: str
    """"<=", "<", ">", ">=", "is" (identity: True, False) or "==" (a value such as "power")."""
    bound: float | bool
    unit: str = ""
    scale: float = 1.0
    """Display value = SI value x scale."""
    judged: bool = True
    """Whether the episode's judge checks it (False: a limit shown for reference, "reported")."""

    def passes(self, value: Any) -> bool:
        if self.op == "is":
            return value is self.bound
        if self.op == "==":
            return value == self.bound
        if value is None:
            return False
        return {"<=": value <= self.bound, "<": value < self.bound, ">": value > self.bound,
                ">=": value >= self.bound}[self.op]

    def limit_text(self) -> str:
        if self.op == "is":
            return "yes" if self.bound else "no"
        if self.op == "==":
            return str(self.bound)
        sign = {"<=": "≤", "<": "<", ">": ">", ">=": "≥"}[self.op]
        return f"{sign} {_number(self.bound * self.scale)} {self.unit}".rstrip()


def thresholds(limits: PivotLimits) -> tuple[Threshold, ...]:
    """The phase-1 invariants at `limits`, in the order the report shows them."""
    return (
        Threshold("knife_motion_before_pivot_m", "knife motion before the pivot", "<=",
                  limits.knife_motion_before_pivot_m, "mm", 1e3),
        Threshold("tip_slip_max_m", "point slip on the board", "<=", limits.tip_slip_m, "mm", 1e3),
        Threshold("board_contact_lost_s", "longest loss of the board's support (f0 = 0) until the handle meets the hand",
                  "<=", limits.contact_loss_s, "ms", 1e3),
        Threshold("pinch_contact_lost_s", "longest loss of a pinching contact", "<=", limits.contact_loss_s, "ms", 1e3),
        Threshold("pivot_angle_error_deg", "pivot angle error at the end", "<=", limits.pivot_angle_error_deg, "°"),
        Threshold("handle_palm_contact", "handle touches the hand at the end", "is", True),
        Threshold("torque_saturation_fraction", "ticks with a motor at its torque limit", "<=",
                  limits.torque_saturation_fraction, "%", 100.0, judged=False),
        Threshold("mujoco_warnings", "MuJoCo warnings (a diverged step, a full buffer)", "==", 0),
    )


DISTURBANCE_KEYS = ("+x_N", "-x_N", "+y_N", "-y_N", "+z_N", "-z_N",
                    "+rx_Nm", "-rx_Nm", "+ry_Nm", "-ry_Nm", "+rz_Nm", "-rz_Nm")


def grasp_thresholds(limits: GraspLimits, weight_N: float) -> tuple[Threshold, ...]:
    """Issue 4's criteria for phase 2 at `limits`, for a knife of weight `weight_N` (the
    disturbance rows as ``disturbance_limits.<direction>``)."""
    rows = [
        Threshold("phase2_knife_motion_m", "knife motion vs the board, wrap to grasp formed", "<=",
                  limits.phase2_motion_m, "mm", 1e3),
        Threshold("phase2_knife_motion_deg", "knife rotation vs the board, wrap to grasp formed", "<=",
                  limits.phase2_motion_deg, "°"),
        Threshold("lift_height_m", "lowest knife point above the board after the lift", ">=", limits.min_lift_m, "mm", 1e3),
        Threshold("hold_drift_m", "drift in the hold", "<", limits.hold_drift_m, "mm", 1e3),
        Threshold("hold_drift_deg", "rotation in the hold", "<", limits.hold_drift_deg, "°"),
        Threshold("phase2_mujoco_warnings", "MuJoCo warnings in phase 2", "==", 0),
    ]
    if limits.power_grasp:
        rows.insert(2, Threshold("grasp_type", "grasp at the end of phase 5", "==", "power"))
    force_goal, torque_goal = limits.disturbance_targets(weight_N)
    for key in DISTURBANCE_KEYS:
        force = key.endswith("_N")
        bound = force_goal if force else torque_goal
        rows.append(Threshold(f"disturbance_limits.{key}", f"disturbance limit {key.rsplit('_', 1)[0]}", ">=",
                              bound, "N" if force else "N m"))
    return tuple(rows)


def grasp_limits_of(report: dict) -> GraspLimits:
    """The phase-2 criteria a report was judged with (those of its scenario), else the defaults."""
    given = (report.get("scenario") or {}).get("limits") or {}
    known = {f.name for f in fields(GraspLimits)}
    return GraspLimits(**{k: v for k, v in given.items() if k in known})


def limits_of(report: dict) -> PivotLimits:
    """The limits a report was judged with (those of its scenario), else the defaults."""
    given = (report.get("scenario") or {}).get("limits") or {}
    known = {f.name for f in fields(PivotLimits)}
    return PivotLimits(**{k: v for k, v in given.items() if k in known})


__all__ = ["DISTURBANCE_KEYS", "Threshold", "grasp_limits_of", "grasp_thresholds", "limits_of", "thresholds"]
