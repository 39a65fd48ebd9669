"""Phase-1 metrics, judged from the logged ground truth, and the invariants they must meet."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from knifegrip.phases.pivot_run import PHASES, PivotRun
from knifegrip.record.episode_log import EpisodeLog
from knifegrip.report.grasp_report import mujoco_warned


@dataclass(frozen=True)
class PivotLimits:
    """The invariants of the pivot issue (defaults: its thresholds at the default parameters)."""

    tip_slip_m: float = 0.005
    contact_loss_s: float = 0.010
    pivot_angle_error_deg: float = 3.0
    knife_motion_before_pivot_m: float = 0.001
    torque_saturation_fraction: float = 0.0
    """Largest fraction of ticks with a motor at its torque limit (reported; `judge` does not check it)."""


def _longest_run(mask: np.ndarray) -> int:
    best = run = 0
    for v in mask:
        run = run + 1 if v else 0
        best = max(best, run)
    return best


def pivot_metrics(run: PivotRun) -> dict:
    """The report's metrics (SI units), computed over the logged trajectory."""
    log: EpisodeLog = run.log
    n = log.n
    phase = log.phase[:n]
    t = log.t[:n]
    dt = float(np.median(np.diff(t))) if n > 1 else 0.002
    k_pivot, k_hold = PHASES.index("pivot"), PHASES.index("hold")
    pivot = phase == k_pivot
    after = (phase == k_pivot) | (phase == k_hold)
    metrics: dict = {
        "squeeze_N": run.squeeze,
        "squeeze_window_N": list(run.squeeze_window),
        "psi_deg": float(np.degrees(run.extra.get("psi_geometry", np.nan))),
        "knife_motion_before_pivot_m": run.knife_motion_before_pivot_m,
        "mujoco_warnings": run.warnings,
        "torque_saturation_fraction": float(np.mean(log.saturated[:n])) if n else 0.0,
    }
    if not pivot.any():
        return metrics
    # The pivot ends when the handle touches the hand (tactile stop) or the path ends.
    # The pivot ends at the first tick the handle touches a non-pinching hand link (truth).
    touching = np.flatnonzero(pivot & log.palm_contact[:n])
    until_touch = pivot & (np.arange(n) < touching[0]) if len(touching) else pivot
    stop = run.extra.get("stopped_at_touch_s")
    tip = log.tip[:n]
    start = tip[np.argmax(pivot)]
    slip = np.linalg.norm(tip[after, :2] - start[:2], axis=1)
    forces_err = np.concatenate(
        [
            (log.f0[:n] - log.f0_des[:n])[until_touch, None],
            log.f1[:n][until_touch] - log.f1_des[:n][until_touch],
            log.f2[:n][until_touch] - log.f2_des[:n][until_touch],
        ],
        axis=1,
    )
    lost = ~(log.thumb_contact[:n] & log.index_contact[:n])
    final = float(log.pivot_angle[n - 1])
    tail = max(1, int(round(0.1 / dt)))
    metrics.update(
        {
            "tip_slip_max_m": float(slip.max()),
            "tip_lift_max_m": float(np.max(tip[after, 2] - start[2])),
            "f0_min_N": float(log.f0[:n][until_touch].min()),
            "board_contact_lost_s": _longest_run(log.f0[:n][until_touch] <= 0.0) * dt,
            "f0_min_hold_N": float(log.f0[:n][after & ~until_touch].min()) if (after & ~until_touch).any() else None,
            "pinch_contact_lost_s": _longest_run(lost[after]) * dt,
            "pivot_angle_final_deg": float(np.degrees(final)),
            "pivot_angle_error_deg": float(abs(np.degrees(final) - metrics["psi_deg"])),
            "pivot_tracking_error_max_deg": float(np.degrees(np.nanmax(np.abs(log.pivot_angle[:n] - log.pivot_angle_des[:n])[pivot]))),
            "handle_palm_contact": bool(len(touching) > 0 and np.any(log.palm_contact[n - tail : n])),
            "stopped_at_touch": stop is not None,
            "force_rms_error_N": float(np.sqrt(np.nanmean(np.sum(forces_err**2, axis=1)))),
            "thumb_force_rms_error_N": float(np.sqrt(np.nanmean((log.thumb_normal[:n] - log.thumb_normal_des[:n])[pivot] ** 2))),
            "arm_position_error_max_m": float(np.nanmax(np.linalg.norm(log.palm_pos[:n] - log.palm_pos_des[:n], axis=1)[after])),
            "arm_orientation_error_max_deg": float(np.degrees(np.nanmax(log.palm_rot_err[:n][after]))),
        }
    )
    return metrics


def judge(run: PivotRun, metrics: dict, limits: PivotLimits = PivotLimits()) -> tuple[bool, str]:
    """Whether every invariant held; if not, the first that broke, in one sentence."""
    if not run.success:
        return False, run.reason
    if "tip_slip_max_m" not in metrics:
        return False, "the pivot never started"
    checks = [
        (metrics["mujoco_warnings"] == 0, mujoco_warned(metrics["mujoco_warnings"], "phase 1")),
        (metrics["knife_motion_before_pivot_m"] <= limits.knife_motion_before_pivot_m,
         f"the knife moved {1000 * metrics['knife_motion_before_pivot_m']:.2f} mm before the pivot (limit {1000 * limits.knife_motion_before_pivot_m:.1f} mm)"),
        (metrics["tip_slip_max_m"] <= limits.tip_slip_m,
         f"the point slid {1000 * metrics['tip_slip_max_m']:.1f} mm on the board (limit {1000 * limits.tip_slip_m:.0f} mm)"),
        # f0 = 0 for single 2 ms steps happens while the point stays on the board (the
        # contact switching between vertices of the point's mesh); losing the support means
        # longer: the same debounce as the pinch's contact loss.
        (metrics["board_contact_lost_s"] <= limits.contact_loss_s,
         f"the board stopped supporting the point during the pivot (f0 = 0 for {1000 * metrics['board_contact_lost_s']:.0f} ms)"),
        (metrics["pinch_contact_lost_s"] <= limits.contact_loss_s,
         f"a pinching finger lost the handle for {1000 * metrics['pinch_contact_lost_s']:.0f} ms"),
        (metrics["pivot_angle_error_deg"] <= limits.pivot_angle_error_deg,
         f"the pivot ended {metrics['pivot_angle_error_deg']:.1f}° from ψ"),
        (metrics["handle_palm_contact"], "the handle does not touch the hand at the end of the pivot"),
    ]
    for ok, reason in checks:
        if not ok:
            return False, reason
    return True, "pivot completed: every invariant held"


__all__ = ["PivotLimits", "judge", "pivot_metrics"]
