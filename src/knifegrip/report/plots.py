"""PNG plots of an episode's time series (see `knifegrip.record.episode_log`).

Every plot shades and names the phases, draws desired values dashed and actual values solid,
and leaves NaN ("not applicable") as gaps. A plot whose fields are all missing from the log is
not written; a plot missing only some of its fields draws the rest.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import NDArray

from knifegrip.record.episode_log import TimeSeries
from knifegrip.record.grasp_links import CONTACT_N

DPI: int = 110
FIGSIZE: tuple[float, float] = (8.0, 5.0)
"""Figure size [in]."""
PIVOT_PHASE: str = "pivot"
"""Phase whose first tick is the reference position of the tip in the slip plot."""

_BAND_COLOURS = ("#e8eef7", "#f7efe4", "#e9f4e8", "#f3e8f4", "#f4f4e2")
_DES = {"linestyle": "--", "linewidth": 1.2}
_ACT = {"linestyle": "-", "linewidth": 1.2}


def _time(ts: TimeSeries) -> tuple[NDArray[np.float64], str]:
    if "t" in ts:
        return np.asarray(ts["t"], dtype=float), "time [s]"
    return np.arange(ts.n, dtype=float), "tick"


LABEL_ROWS = 3
"""Rows of phase names above a plot: a name that fits in none of them is left out (its band stays)."""
_CHAR_WIDTH = 0.62
"""A character's width over the font size (a sans-serif font's average) [-]."""


def _shade_phases(ax: Axes, ts: TimeSeries, x: NDArray[np.float64], *, label: bool, fontsize: float = 8.0) -> None:
    """Shade each phase run on `ax`, and name it at the top when `label` (`_label_phases`)."""
    bands = []
    for name, start, stop in ts.phase_segments():
        # A band runs to the first sample of the next phase so adjacent bands meet.
        x0, x1 = x[start], x[min(stop, ts.n - 1)]
        if not (np.isfinite(x0) and np.isfinite(x1)):
            continue
        colour = _BAND_COLOURS[ts.phase_names.index(name) % len(_BAND_COLOURS)]
        ax.axvspan(x0, x1, color=colour, zorder=0, linewidth=0)
        bands.append((name, float(x0), float(x1)))
    if label:
        _label_phases(ax, bands, fontsize)


def _label_phases(ax: Axes, bands: list[tuple[str, float, float]], fontsize: float) -> None:
    """Name each band (name, x0, x1) above `ax`, centred on it, in the lowest of `LABEL_ROWS`
    rows where it overlaps no other name; short phases side by side no longer run together."""
    lo, hi = ax.get_xlim()
    width_pt = ax.get_position().width * ax.figure.get_figwidth() * 72.0
    per_pt = (hi - lo) / width_pt if width_pt > 0 else 0.0
    rows: list[list[tuple[float, float]]] = [[] for _ in range(LABEL_ROWS)]
    for name, x0, x1 in bands:
        centre, half = 0.5 * (x0 + x1), 0.5 * (len(name) + 1) * _CHAR_WIDTH * fontsize * per_pt
        for row, taken in enumerate(rows):
            if all(centre + half <= a or centre - half >= b for a, b in taken):
                taken.append((centre - half, centre + half))
                ax.annotate(name, (centre, 1.0), xycoords=("data", "axes fraction"), ha="center", va="bottom",
                            xytext=(0.0, 2.0 + row * (fontsize + 2.0)), textcoords="offset points",
                            fontsize=fontsize, annotation_clip=False)
                break


def _norm(ts: TimeSeries, name: str) -> NDArray[np.float64] | None:
    return np.linalg.norm(ts[name], axis=1) if name in ts else None


def _get(ts: TimeSeries, name: str, scale: float = 1.0) -> NDArray[np.float64] | None:
    return np.asarray(ts[name], dtype=float) * scale if name in ts else None


Series = list[tuple[str, NDArray[np.float64] | None, dict[str, object]]]
"""(legend label, values or None when missing, line style) of the lines on one axes."""


def _figure(
    ts: TimeSeries, title: str, panels: list[tuple[str, Series]]
) -> Figure | None:
    """One figure with a panel per (y label, lines); None when no panel has any line."""
    panels = [(ylabel, [s for s in lines if s[1] is not None]) for ylabel, lines in panels]
    panels = [(ylabel, lines) for ylabel, lines in panels if lines]
    if not panels:
        return None
    x, xlabel = _time(ts)
    fig = Figure(figsize=FIGSIZE, dpi=DPI)
    FigureCanvasAgg(fig)
    # Fixed margins and legends outside the axes: constrained layout and loc="best" would
    # triple the drawing time, and the figures all have the same simple layout.
    fig.subplots_adjust(left=0.09, right=0.77, bottom=0.1, top=0.86, hspace=0.12)
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    if np.isfinite(x).any() and np.nanmax(x) > np.nanmin(x):  # one row: matplotlib's own limits
        axes[0].set_xlim(float(np.nanmin(x)), float(np.nanmax(x)))  # before the names are placed
    for row, (ax, (ylabel, lines)) in enumerate(zip(axes, panels)):
        _shade_phases(ax, ts, x, label=row == 0)
        for label, y, style in lines:
            ax.plot(x, y, label=label, **style)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    axes[-1].set_xlabel(xlabel)
    fig.suptitle(title)
    return fig


def contact_forces(ts: TimeSeries) -> Figure | None:
    """Desired vs actual f0, thumb normal force, |f1| and |f2| [N]."""
    return _figure(ts, "Contact forces", [
        ("board f0 [N]", [("f0 desired", _get(ts, "f0_des"), {**_DES, "color": "C0"}),
                          ("f0", _get(ts, "f0"), {**_ACT, "color": "C0"})]),
        ("thumb normal [N]", [("desired", _get(ts, "thumb_normal_des"), {**_DES, "color": "C1"}),
                              ("actual", _get(ts, "thumb_normal"), {**_ACT, "color": "C1"})]),
        ("|f| [N]", [("|f1| thumb desired", _norm(ts, "f1_des"), {**_DES, "color": "C2"}),
                     ("|f1| thumb", _norm(ts, "f1"), {**_ACT, "color": "C2"}),
                     ("|f2| index desired", _norm(ts, "f2_des"), {**_DES, "color": "C3"}),
                     ("|f2| index", _norm(ts, "f2"), {**_ACT, "color": "C3"})]),
    ])


def pivot_angle(ts: TimeSeries) -> Figure | None:
    """Desired vs actual rotation about the pivot axis, and their difference [deg]."""
    des, act = _get(ts, "pivot_angle_des", 180 / np.pi), _get(ts, "pivot_angle", 180 / np.pi)
    err = act - des if des is not None and act is not None else None
    return _figure(ts, "Pivot angle about ℓ since K1", [
        ("angle [deg]", [("desired", des, {**_DES, "color": "C0"}),
                         ("actual", act, {**_ACT, "color": "C0"})]),
        ("actual − desired [deg]", [("error", err, {**_ACT, "color": "C3"})]),
    ])


def _pivot_start(ts: TimeSeries, pivot_phase: str) -> int | None:
    """First row of `pivot_phase` with a finite tip; else the first finite tip row; else None."""
    finite = np.all(np.isfinite(ts["tip"]), axis=1)
    if "phase" in ts and pivot_phase in ts.phase_names:
        in_pivot = np.flatnonzero((ts["phase"] == ts.phase_names.index(pivot_phase)) & finite)
        if in_pivot.size:
            return int(in_pivot[0])
    rows = np.flatnonzero(finite)
    return int(rows[0]) if rows.size else None


def _in_phase(ts: TimeSeries, row: int, name: str) -> bool:
    return "phase" in ts and name in ts.phase_names and int(ts["phase"][row]) == ts.phase_names.index(name)


def tip_slip(ts: TimeSeries, *, pivot_phase: str = PIVOT_PHASE) -> Figure | None:
    """Horizontal distance of the knife point from where it was at the start of the pivot [mm]."""
    if "tip" not in ts:
        return None
    ref = _pivot_start(ts, pivot_phase)
    if ref is None:
        return None
    d = (np.asarray(ts["tip"], dtype=float) - ts["tip"][ref]) * 1e3
    if "board_gap" in ts:  # phase 2: leave out the ticks with the knife off the board (lifted)
        d[np.asarray(ts["board_gap"], dtype=float) > 0.005] = np.nan
    where = f"first tick of {pivot_phase!r}" if _in_phase(ts, ref, pivot_phase) else "first sample"
    return _figure(ts, f"Knife point slip on the board (from its position at the {where})", [
        ("horizontal [mm]", [("√(dx²+dy²)", np.hypot(d[:, 0], d[:, 1]), {**_ACT, "color": "k"})]),
        ("component [mm]", [("dx", d[:, 0], {**_ACT, "color": "C0"}),
                            ("dy", d[:, 1], {**_ACT, "color": "C1"})]),
    ])


def arm_tracking(ts: TimeSeries) -> Figure | None:
    """Palm position error [mm] and orientation error [deg] of the arm controller."""
    pos_err = None
    if "palm_pos" in ts and "palm_pos_des" in ts:
        pos_err = np.linalg.norm(ts["palm_pos"] - ts["palm_pos_des"], axis=1) * 1e3
    return _figure(ts, "Arm tracking", [
        ("palm position error [mm]", [("|p − p_des|", pos_err, {**_ACT, "color": "C0"})]),
        ("palm orientation error [deg]", [("rotation error", _get(ts, "palm_rot_err", 180 / np.pi),
                                           {**_ACT, "color": "C1"})]),
    ])


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Maximal runs of True in row order as (start, stop), stop exclusive."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()))


def contact_timeline(ts: TimeSeries) -> Figure | None:
    """Which hand link touches the knife when, one lane per link, the phases shaded.

    Phase-2 rows use the per-link normal forces (`link_force` > 0.01 N); phase-1 rows, which
    log no per-link force, the thumb / index / other-link flags. Rows in row order: after a
    restored attempt (phase 2's release) the time runs back and its lane segments overlap."""
    if "link_force" not in ts:
        return None
    names = list(ts.meta.get("link_names") or [])
    force = np.asarray(ts["link_force"], dtype=float)
    if force.ndim != 2 or force.shape[1] != len(names):
        return None
    phase1 = ~np.all(np.isfinite(force), axis=1)
    touch = np.where(np.isfinite(force), force, 0.0) > CONTACT_N
    flags = {"rh_C_thdistal": "thumb_contact", "rh_C_ffdistal": "index_contact"}
    lanes: list[tuple[str, NDArray[np.bool_]]] = []
    for k, name in enumerate(names):
        lane = touch[:, k].copy()
        if name in flags and flags[name] in ts:
            lane |= phase1 & np.asarray(ts[flags[name]], dtype=bool)
        if lane.any():
            lanes.append((name.removeprefix("rh_C_"), lane))
    if "palm_contact" in ts and (phase1 & np.asarray(ts["palm_contact"], dtype=bool)).any():
        lanes.append(("other link (phase 1)", phase1 & np.asarray(ts["palm_contact"], dtype=bool)))
    if not lanes:
        return None
    x, xlabel = _time(ts)
    dt = float(np.median(np.diff(x))) if len(x) > 1 else 1.0
    fig = Figure(figsize=(FIGSIZE[0], max(3.0, 1.2 + 0.3 * len(lanes))), dpi=DPI)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.2, right=0.97, bottom=0.12, top=0.76)
    ax = fig.subplots()
    ax.set_xlim(float(np.nanmin(x)), float(np.nanmax(x)) + dt)
    _shade_phases(ax, ts, x, label=True, fontsize=7.0)
    for row, (name, lane) in enumerate(lanes):
        spans = [(x[a], x[b - 1] - x[a] + dt) for a, b in _runs(lane)]
        ax.broken_barh(spans, (row - 0.35, 0.7), color=f"C{row % 10}")
    ax.set_yticks(range(len(lanes)), [name for name, _ in lanes], fontsize=8)
    ax.set_ylim(-0.6, len(lanes) - 0.4)
    ax.invert_yaxis()
    ax.set_xlabel(xlabel)
    ax.grid(True, axis="x", alpha=0.3)
    fig.suptitle(f"Contacts of the hand links with the knife (normal force > {CONTACT_N:g} N)", y=0.99)
    return fig


PLOTS: dict[str, Callable[[TimeSeries], Figure | None]] = {
    "contact_forces.png": contact_forces,
    "pivot_angle.png": pivot_angle,
    "tip_slip.png": tip_slip,
    "arm_tracking.png": arm_tracking,
}
"""File name -> the function drawing it."""

PHASE2_PLOTS: dict[str, Callable[[TimeSeries], Figure | None]] = {
    "contact_timeline.png": contact_timeline,
}
"""Plots of a log with phase 2's fields (`knifegrip.record.grasp_timeseries`); others skip them."""


def plot_timeseries(ts: TimeSeries, out_dir: Path) -> list[Path]:
    """Write every plot of :data:`PLOTS` that `ts` has fields for into `out_dir` (created if needed).

    Returns:
        The paths written, in :data:`PLOTS` then :data:`PHASE2_PLOTS` order; empty when the
        log has no rows.
    """
    if ts.n == 0:
        return []
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, draw in {**PLOTS, **PHASE2_PLOTS}.items():
        fig = draw(ts)
        if fig is None:
            continue
        path = out_dir / name
        fig.savefig(path, dpi=DPI)
        written.append(path)
    return written


if __name__ == "__main__":  # `knifegrip.report.outputs.start_plots`'s process (report/offload.py)
    from knifegrip import errors
    from knifegrip.record.episode_log import load_timeseries
    from knifegrip.report import offload

    directory = Path(offload.job())
    try:
        names = [p.name for p in plot_timeseries(load_timeseries(directory / "timeseries.npz"), directory)]
    except errors.KnifegripError as err:
        offload.fail(str(err))
    print("\n".join(names))
