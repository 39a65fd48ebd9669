"""Issue 4's criteria for phase 2, judged on the phase-2 record of a report.

Phase 2 ends with a grasp that completed its phases (`run_power_grasp`); whether that grasp is
what the issue asks for is judged here, from its metrics alone: the knife still on the board
through phases 1-5 (5 mm, 5°), a power grasp (the palm and four digits, the thumb among them), a
lift of at least 10 cm, a hold that drifts less than 5 mm and 3°, and every disturbance limit at
least the knife's weight m‖g‖ (forces) and m‖g‖ × 0.05 m (torques). Only what ran is judged:
`--phases grasp` has no lift, `--no-disturbance` no limits.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GraspLimits:
    """Issue 4's thresholds (the defaults)."""

    phase2_motion_m: float = 0.005
    phase2_motion_deg: float = 5.0
    """Largest knife motion relative to the board in phases 1-5 of issue 4 (wrap to tighten)."""
    min_lift_m: float = 0.10
    hold_drift_m: float = 0.005
    hold_drift_deg: float = 3.0
    power_grasp: bool = True
    """Whether a grasp other than "power" fails the episode."""
    disturbance_force_weights: float = 1.0
    """Each force limit must be at least this many times the knife's weight m‖g‖."""
    disturbance_torque_arm_m: float = 0.05
    """Each torque limit must be at least m‖g‖ times this arm [m]."""

    def disturbance_targets(self, weight_N: float) -> tuple[float, float]:
        """The least force limit [N] and the least torque limit [N m] for a knife of weight `weight_N`."""
        return self.disturbance_force_weights * weight_N, self.disturbance_torque_arm_m * weight_N


STANDARD_GRAVITY = 9.81
"""[m/s²], the scene's gravity (`SceneConfig`)."""


def knife_weight(report: dict) -> float:
    """m‖g‖ of a report's knife [N]."""
    return (report.get("knife") or {}).get("mass_kg", 0.0) * STANDARD_GRAVITY


def disturbance_minima(limits: dict) -> tuple[float, float]:
    """The smallest force limit [N] and the smallest torque limit [N m] of `disturbance_limits`."""
    forces = [v for k, v in limits.items() if k.endswith("_N")]
    torques = [v for k, v in limits.items() if k.endswith("_Nm")]
    return min(forces), min(torques)


def mujoco_warned(count: int, where: str) -> str:
    """The reason an episode fails when MuJoCo raised `count` warnings in `where` (a phase)."""
    return (f"MuJoCo raised {count} warning{'s' if count != 1 else ''} in {where} (a diverged step resets the "
            "simulation): its outcome is not physics")


def judge_grasp(phase2: dict, weight_N: float, limits: GraspLimits = GraspLimits()) -> tuple[bool, str, str | None]:
    """(ok, reason, phase at fault) for a phase 2 whose phases completed.

    `phase2` is the report's ``phase2`` record, `weight_N` the knife's m‖g‖. The first criterion
    that fails gives the reason, in one sentence, and the phase it belongs to.
    """
    warned = phase2.get("phase2_mujoco_warnings", 0)
    if warned:
        return False, mujoco_warned(warned, "phase 2"), phase2.get("phase2_warned_in")
    moved, turned = phase2.get("phase2_knife_motion_m"), phase2.get("phase2_knife_motion_deg")
    if moved is not None and (moved > limits.phase2_motion_m or turned > limits.phase2_motion_deg):
        return False, (f"the knife moved {1000 * moved:.1f} mm / {turned:.1f}° relative to the board before the "
                       f"grasp was formed (limit {1000 * limits.phase2_motion_m:g} mm / {limits.phase2_motion_deg:g}°)"), "tighten"
    grasp = phase2.get("grasp_type")
    if limits.power_grasp and grasp is not None and grasp != "power":
        shape = phase2.get("grasp_shape") or ""
        return False, f"the grasp is a {grasp}, not a power grasp{f' ({shape})' if shape else ''}", "tighten"
    lift = phase2.get("lift_height_m")
    if lift is not None and lift < limits.min_lift_m:
        return False, f"the lift left the knife {1000 * lift:.0f} mm above the board (at least {1000 * limits.min_lift_m:g} mm)", "lift"
    drift_m, drift_deg = phase2.get("hold_drift_m"), phase2.get("hold_drift_deg")
    if drift_m is not None and (drift_m >= limits.hold_drift_m or drift_deg >= limits.hold_drift_deg):
        return False, (f"the knife drifted {1000 * drift_m:.1f} mm / {drift_deg:.1f}° in the hold "
                       f"(limit {1000 * limits.hold_drift_m:g} mm / {limits.hold_drift_deg:g}°)"), "hold_present"
    found = phase2.get("disturbance_limits")
    if found:
        force_min, torque_min = disturbance_minima(found)
        force_goal, torque_goal = limits.disturbance_targets(weight_N)
        if force_min < force_goal or torque_min < torque_goal:
            low = [k for k, v in found.items() if v < (force_goal if k.endswith("_N") else torque_goal)]
            return False, (f"the grasp resists less than its targets ({force_goal:.3g} N, {torque_goal:.3g} N m) "
                           f"in {', '.join(low)}"), "disturbance"
    return True, "", None


__all__ = ["STANDARD_GRAVITY", "GraspLimits", "disturbance_minima", "judge_grasp", "knife_weight", "mujoco_warned"]
