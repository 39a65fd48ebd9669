"""Episode plots: every PNG is written and valid, on full, partial and single-phase logs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from knifegrip.record.episode_log import TIMESERIES_FIELDS, EpisodeLog, TimeSeries, load_timeseries
from knifegrip.report.plots import DPI, FIGSIZE, PLOTS, plot_timeseries

PHASES = ("settle", "squeeze", "pivot")
DT = 0.002  # control period [s]


def _sinusoidal_pivot(n: int = 600) -> EpisodeLog:
    """Settle, squeeze, then a pivot by 30° about the z axis through a fixed point on the board.

    Desired values exist only in the pivot phase (NaN elsewhere); the actual angle lags the
    desired one slightly and the point creeps 0.5 mm in x, so every plot has something to show.
    """
    log = EpisodeLog(n, phase_names=PHASES)
    i = np.arange(n)
    t = i * DT
    start = n // 3
    pivot = i >= start
    s = np.where(pivot, (i - start) / (n - start), 0.0)
    angle_des = np.radians(30) * 0.5 * (1 - np.cos(np.pi * s))
    angle = np.radians(30) * 0.5 * (1 - np.cos(np.pi * np.clip(s - 0.02, 0, 1)))
    log.t[:] = t
    log.phase[:] = np.where(i < n // 6, 0, np.where(pivot, 2, 1))
    log.pivot_angle[:] = angle
    log.pivot_angle_des[pivot] = angle_des[pivot]
    log.f0[:] = 2.0 + 0.3 * np.sin(2 * np.pi * t)
    log.f0_des[pivot] = 2.0
    log.thumb_normal[:] = 4.0 + 0.2 * np.cos(2 * np.pi * t)
    log.thumb_normal_des[pivot] = 4.0
    log.f1[:] = np.c_[log.thumb_normal[:], np.zeros(n), np.full(n, 0.5)]
    log.f1_des[pivot] = (4.0, 0.0, 0.5)
    log.f2[:] = -log.f1[:]
    log.f2_des[pivot] = (-4.0, 0.0, -0.5)
    log.tip[:] = np.c_[0.4 + 5e-4 * s, np.full(n, 0.1), np.zeros(n)]
    log.palm_pos_des[:] = np.c_[0.5 + 0.05 * np.sin(angle_des), np.full(n, 0.2), np.full(n, 0.3)]
    log.palm_pos[:] = log.palm_pos_des[:] + 1e-3 * np.sin(5 * t)[:, None]
    log.palm_rot_err[:] = np.radians(0.5) * np.abs(np.sin(3 * t))
    log.board_contact[:] = True
    log.commit(n - 1)
    return log


def _assert_valid_pngs(paths: list[Path], names: list[str]) -> None:
    assert [p.name for p in paths] == names
    w, h = FIGSIZE[0] * DPI, FIGSIZE[1] * DPI
    for path in paths:
        with Image.open(path) as img:
            assert img.format == "PNG"
            img.verify()
        with Image.open(path) as img:
            assert abs(img.width - w) <= 2 and abs(img.height - h) <= 2, (path.name, img.size)


def test_every_plot_is_written_and_the_arrays_are_left_alone(tmp_path: Path) -> None:
    ts = load_timeseries(_sinusoidal_pivot().save(tmp_path / "ts.npz"))
    before = {name: ts[name].copy() for name in ts}
    paths = plot_timeseries(ts, tmp_path / "plots")
    _assert_valid_pngs(paths, list(PLOTS))
    assert list(ts) == list(TIMESERIES_FIELDS)
    for name in ts:
        assert ts[name].tobytes() == before[name].tobytes(), name


def test_a_single_phase_log_with_nan_gaps_is_plotted(tmp_path: Path) -> None:
    log = _sinusoidal_pivot(200)
    log.phase[:] = 2
    log.f0[50:80] = np.nan
    log.tip[:10] = np.nan  # the slip reference is then the first finite tip of the pivot
    _assert_valid_pngs(plot_timeseries(log.timeseries(), tmp_path), list(PLOTS))


def _subset(ts: TimeSeries, names: set[str]) -> TimeSeries:
    return TimeSeries({k: np.array(ts[k]) for k in ts if k in names}, phase_names=ts.phase_names,
                      meta=ts.meta, n=ts.n, field_info=ts.field_info)


def test_missing_fields_skip_lines_or_whole_plots(tmp_path: Path) -> None:
    ts = _subset(_sinusoidal_pivot(120).timeseries(), {"t", "phase", "f0", "pivot_angle"})
    _assert_valid_pngs(plot_timeseries(ts, tmp_path), ["contact_forces.png", "pivot_angle.png"])


def test_no_time_and_no_phase_still_plots_against_ticks(tmp_path: Path) -> None:
    ts = _subset(_sinusoidal_pivot(120).timeseries(), {"tip", "palm_rot_err"})
    _assert_valid_pngs(plot_timeseries(ts, tmp_path), ["tip_slip.png", "arm_tracking.png"])


@pytest.mark.parametrize("n", [0, 1])
def test_empty_and_one_row_logs(tmp_path: Path, n: int) -> None:
    log = _sinusoidal_pivot(10)
    log.n = n
    paths = plot_timeseries(log.timeseries(), tmp_path)
    assert len(paths) == (0 if n == 0 else len(PLOTS))


def test_the_names_of_short_phases_side_by_side_never_overlap():
    from matplotlib.text import Annotation

    from knifegrip.report.plots import contact_forces

    names = ("settle", "approach", "descend", "close", "preload", "pivot", "hold", "wrap", "cage", "tighten", "lift",
             "present", "hold_present")
    lengths = (150, 1000, 500, 300, 200, 1900, 150, 1800, 900, 500, 2100, 5000, 1000)  # ticks, as an episode's
    n = sum(lengths)
    log = EpisodeLog(n, phase_names=names)
    log.t[:] = np.arange(n) * DT
    log.phase[:] = np.repeat(np.arange(len(names)), lengths)
    log.f0[:] = 1.0
    log.thumb_normal[:] = 3.0
    for i in range(n):
        log.commit(i)
    fig = contact_forces(log.timeseries())
    renderer = fig.canvas.get_renderer()
    boxes = [a.get_window_extent(renderer) for a in fig.findobj(Annotation)]
    assert len(boxes) >= 10  # most phases named (one that fits no row keeps its band unnamed)
    for k, a in enumerate(boxes):
        for b in boxes[k + 1:]:
            assert not a.overlaps(b)
