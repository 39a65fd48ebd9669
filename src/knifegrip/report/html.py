"""`report.html`: one self-contained page per run, from its `report.json` and the files beside it.

The page holds the scenario, the phase timeline, the metrics with pass or fail against the
thresholds of `knifegrip.report.pivot_report.PivotLimits` and, for phase 2, issue 4's
criteria (`knifegrip.report.grasp_report.GraspLimits`), the plots (embedded as base64 PNG),
a picture of the final state (`final_grasp.png`, embedded) and a link to `episode.mp4` when
the run wrote one. It loads nothing from the network. Written with a jinja2 template
(`templates/report.html.j2`, autoescaped: knife names come from user files).
"""

from __future__ import annotations

import base64
import json
from pathlib import Path
from typing import Any

from jinja2 import Environment, PackageLoader, StrictUndefined, select_autoescape

from knifegrip.report.grasp_report import knife_weight
from knifegrip.report.thresholds import grasp_limits_of, grasp_thresholds, limits_of, thresholds

REPORT_HTML = "report.html"
FINAL_GRASP_PNG = "final_grasp.png"
VIDEO_MP4 = "episode.mp4"
PHASE_COLOURS = ("#8fb3de", "#e7b67a", "#93c98d", "#cf9bd3", "#d9d27a", "#8fcfcf", "#e59a9a")


def _number(value: float) -> str:
    return f"{value:.4g}"


def _text(value: Any) -> str:
    """A JSON value as a short string."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return _number(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    if isinstance(value, dict):
        return json.dumps(value)
    return str(value)


def _flatten(value: Any, prefix: str = "") -> list[tuple[str, str]]:
    """(dotted key, text) rows of a nested JSON object."""
    if not isinstance(value, dict):
        return [(prefix, _text(value))]
    rows = []
    for key, sub in value.items():
        rows += _flatten(sub, f"{prefix}.{key}" if prefix else str(key))
    return rows


def _data_uri(path: Path, mime: str) -> str:
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _metric_rows(report: dict) -> list[dict[str, Any]]:
    metrics = dict(report.get("metrics") or {})
    for key, value in (metrics.get("disturbance_limits") or {}).items():
        metrics[f"disturbance_limits.{key}"] = value
    rows, checked = [], set()
    weight = knife_weight(report)
    judged = [th for th in thresholds(limits_of(report)) if th.key in metrics]
    if metrics.get("grasp_type") is not None:  # phase 2 ran: what of it ran (a null is a phase not run)
        judged += [th for th in grasp_thresholds(grasp_limits_of(report), weight) if metrics.get(th.key) is not None]
    for th in judged:
        value = metrics[th.key]
        text = th.op in ("is", "==") or value is None
        shown = _text(value) if text else f"{_number(value * th.scale)} {th.unit}".rstrip()
        # a metric the judge does not check is information: no limit beside it, no verdict to misread
        rows.append({"label": th.label, "key": th.key, "value": shown, "limit": th.limit_text() if th.judged else "",
                     "verdict": ("pass" if th.passes(value) else "fail") if th.judged else "information"})
        checked.add(th.key)
    checked.add("disturbance_limits")
    for key, value in metrics.items():
        if key not in checked and not key.startswith("disturbance_limits."):
            rows.append({"label": "", "key": key, "value": _text(value), "limit": "", "verdict": ""})
    return rows


def _phase_rows(report: dict) -> list[dict[str, Any]]:
    phases = report.get("phases") or []
    total = sum(max(p["t_end"] - p["t_start"], 0.0) for p in phases) or 1.0
    return [
        {**p, "duration": p["t_end"] - p["t_start"], "width": 100.0 * max(p["t_end"] - p["t_start"], 0.0) / total,
         "colour": PHASE_COLOURS[k % len(PHASE_COLOURS)]}
        for k, p in enumerate(phases)
    ]


def _sections(report: dict) -> list[tuple[str, list[tuple[str, str]]]]:
    """The key-value tables of the page: what the run depended on and what it ran on."""
    scenario = report.get("scenario") or report.get("params") or {}
    run = {"timing": report.get("timing"), "versions": report.get("versions")}
    sections = [("Scenario", _flatten(scenario)), ("Knife", _flatten(report.get("knife") or {}))]
    for title, key in (("Pinch", "pinch"), ("Squeeze window", "squeeze_window")):
        if report.get(key):
            sections.append((title, _flatten(report[key])))
    sections.append(("Run", _flatten({k: v for k, v in run.items() if v})))
    return sections


def _environment() -> Environment:
    return Environment(loader=PackageLoader("knifegrip.report", "templates"),
                       autoescape=select_autoescape(["html", "j2"]), undefined=StrictUndefined,
                       trim_blocks=True, lstrip_blocks=True)


def write_html_report(report: dict, out_dir: Path) -> Path:
    """Write `out_dir/report.html` for `report` (the content of report.json) and the files in `out_dir`.

    Returns:
        The path of the page.
    """
    from knifegrip.report.plots import PHASE2_PLOTS, PLOTS  # noqa: PLC0415 (matplotlib is slow to import; sweeps never need it)

    out_dir = Path(out_dir)
    plots = [{"name": name, "title": name.removesuffix(".png").replace("_", " "),
              "uri": _data_uri(out_dir / name, "image/png")}
             for name in (*PLOTS, *PHASE2_PLOTS) if (out_dir / name).is_file()]
    grasp = out_dir / FINAL_GRASP_PNG
    render_note = (report.get("final_grasp") or {}).get("error") or "no picture of the final state was rendered"
    page = _environment().get_template("report.html.j2").render(
        title=f"knifegrip: {(report.get('knife') or {}).get('name', 'run')}",
        success=bool(report.get("success")),
        reason=report.get("reason", ""),
        phases=_phase_rows(report),
        metrics=_metric_rows(report),
        sections=_sections(report),
        plots=plots,
        final_grasp=_data_uri(grasp, "image/png") if grasp.is_file() else None,
        final_grasp_note=render_note,
        video=VIDEO_MP4 if (out_dir / VIDEO_MP4).is_file() else None,
        outputs=report.get("outputs") or [],
    )
    path = out_dir / REPORT_HTML
    path.write_text(page, encoding="utf-8")
    return path


__all__ = ["FINAL_GRASP_PNG", "REPORT_HTML", "VIDEO_MP4", "write_html_report"]
