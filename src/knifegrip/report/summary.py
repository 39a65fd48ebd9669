"""The compact end-of-run summary (rich): phases, headline metrics against their limits, outputs."""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

from rich.console import Group
from rich.table import Table
from rich.text import Text

from knifegrip.report.grasp_report import disturbance_minima, knife_weight
from knifegrip.report.thresholds import grasp_limits_of, grasp_thresholds


class Headline(NamedTuple):
    """One metric of the summary: report key, label, display scale and unit, and its limit."""

    key: str
    label: str
    scale: float
    unit: str
    limit: str | None = None
    """Key in the scenario's ``limits`` (the metric must be at most that), `POSITIVE`, `NONE`, or None."""


POSITIVE = "> 0"
"""The `Headline.limit` of a metric that must be positive."""
NONE = "= 0"
"""The `Headline.limit` of a count that must be zero."""


HEADLINES = (
    Headline("knife_motion_before_pivot_m", "knife motion before the pivot", 1e3, "mm", "knife_motion_before_pivot_m"),
    Headline("tip_slip_max_m", "point slip", 1e3, "mm", "tip_slip_m"),
    Headline("f0_min_N", "f0 min until the handle meets the hand", 1.0, "N"),
    Headline("board_contact_lost_s", "board support lost (f0 = 0)", 1e3, "ms", "contact_loss_s"),
    Headline("pinch_contact_lost_s", "pinch contact lost", 1e3, "ms", "contact_loss_s"),
    Headline("pivot_angle_error_deg", "pivot angle error from ψ", 1.0, "°", "pivot_angle_error_deg"),
    Headline("handle_palm_contact", "handle on the hand at the end", 1.0, ""),
    Headline("squeeze_N", "squeeze", 1.0, "N"),
    Headline("force_rms_error_N", "contact force RMS error", 1.0, "N"),
    Headline("torque_saturation_fraction", "ticks with a motor at its limit", 100.0, "%"),
    Headline("mujoco_warnings", "MuJoCo warnings", 1.0, "", NONE),
    Headline("settle_knife_motion_m", "knife motion while settling", 1e3, "mm"),
    Headline("ft_static_relative_error", "F/T static error", 100.0, "%"),
)


def _mark(ok: bool) -> Text:
    return Text("ok", style="green") if ok else Text("FAILED", style="bold red")


def summary(report: dict, out: Path | None) -> Group:
    """The summary of a finished run's `report` (written to `out`, if any) as one renderable."""
    phases = Table(title="phases", title_justify="left", box=None, pad_edge=False)
    for col, justify in (("phase", "left"), ("result", "left"), ("start [s]", "right"), ("duration [s]", "right")):
        phases.add_column(col, justify=justify)
    for ph in report["phases"]:
        result = _mark(ph["success"])
        if ph["reason"]:
            result.append(f" {ph['reason']}")
        phases.add_row(ph["name"], result, f"{ph['t_start']:.2f}", f"{ph['t_end'] - ph['t_start']:.2f}")

    metrics = Table(title="metrics", title_justify="left", box=None, pad_edge=False)
    for col, justify in (("metric", "left"), ("value", "right"), ("limit", "right"), ("", "left")):
        metrics.add_column(col, justify=justify)
    limits = report.get("scenario", {}).get("limits", {})
    for h in HEADLINES:
        value = report["metrics"].get(h.key)
        if value is None:
            continue
        limit = limits.get(h.limit) if h.limit else None
        if h.limit == POSITIVE:
            metrics.add_row(h.label, f"{value * h.scale:.2f} {h.unit}", f"> 0 {h.unit}", _mark(value > 0))
            continue
        if h.limit == NONE:
            metrics.add_row(h.label, str(value), "0", _mark(value == 0))
            continue
        if isinstance(value, bool):
            metrics.add_row(h.label, "yes" if value else "no", "", _mark(value) if h.key == "handle_palm_contact" else "")
            continue
        shown = f"{value * h.scale:.2f} {h.unit}" if math.isfinite(value) else "–"
        bound = "" if limit is None else f"≤ {limit * h.scale:g} {h.unit}"
        if h.key == "squeeze_N" and "squeeze_window_N" in report["metrics"]:
            bound = "window {:.2f}–{:.2f} N".format(*report["metrics"]["squeeze_window_N"])
        metrics.add_row(h.label, shown, bound, "" if limit is None else _mark(value <= limit))

    _grasp_rows(metrics, report)

    verdict = Text("success" if report["success"] else "FAILED", style="bold green" if report["success"] else "bold red")
    verdict.append(f": {report['reason']}", style="")
    t = report["timing"]
    rtf = f" ({t['realtime_factor']:.2f}x real time)" if t.get("realtime_factor") else ""
    lines = [verdict, phases, metrics, Text(f"{t['sim_s']:.2f} s simulated in {t['wall_s']:.2f} s{rtf}")]
    if out is not None:
        lines.append(Text(f"wrote {out}/: " + ", ".join(report.get("outputs", []))))
    return Group(*lines)


def _grasp_rows(table: Table, report: dict) -> None:
    """The power grasp's criteria for phase 2, when it ran; the 12 disturbance limits as their
    least force and least torque against the targets, and how many trials found them."""
    m = report["metrics"]
    if m.get("grasp_type") is None:
        return
    weight, limits = knife_weight(report), grasp_limits_of(report)
    for th in grasp_thresholds(limits, weight):
        value = m.get(th.key)
        if value is None or th.key.startswith("disturbance_limits."):
            continue
        shown = str(value) if th.op == "==" else f"{value * th.scale:.2f} {th.unit}"
        table.add_row(th.label, shown, th.limit_text(), _mark(th.passes(value)))
    found = m.get("disturbance_limits")
    if found:
        force, torque = disturbance_minima(found)
        force_goal, torque_goal = limits.disturbance_targets(weight)
        table.add_row("least disturbance force limit (12 directions)", f"{force:.2f} N", f"≥ {force_goal:.3g} N",
                      _mark(force >= force_goal))
        table.add_row("least disturbance torque limit", f"{torque:.3f} N m", f"≥ {torque_goal:.3g} N m",
                      _mark(torque >= torque_goal))
        trials = (report.get("phase2") or {}).get("disturbance_trials")
        if trials is not None:
            workers = report["phase2"].get("disturbance_workers", 1)
            table.add_row("disturbance trials", f"{trials} on {workers} worker{'s' * (workers != 1)}", "", "")


__all__ = ["HEADLINES", "NONE", "POSITIVE", "Headline", "summary"]
