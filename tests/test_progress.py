"""The live progress line: what it shows, and that it redraws at most MAX_RATE_HZ per wall second."""

import io

import numpy as np
from rich.console import Console

from knifegrip.phases.pivot_run import PHASES
from knifegrip.progress import CHECK_EVERY, MAX_RATE_HZ, LiveProgress, progress_line
from knifegrip.record.episode_log import EpisodeLog


def _log(n: int) -> EpisodeLog:
    log = EpisodeLog(n, phase_names=PHASES)
    for i in range(n):
        log.t[i] = 0.002 * i
        log.f0[i] = 0.5
        log.thumb_normal[i] = 2.75
        log.pivot_angle[i] = np.radians(12.5) if i >= n // 2 else np.nan
        log.commit(i)
    return log


def test_line_shows_phase_time_rate_and_signals() -> None:
    log = _log(1000)
    text = progress_line("pivot", log, 900, wall_s=0.9).plain
    assert text.startswith("pivot")
    assert "t  1.80 s" in text and "2.00x real time" in text
    assert "f0  0.50 N" in text and "thumb  2.75 N" in text and "pivot 12.50°" in text
    before = progress_line("approach", log, 10, wall_s=0.0).plain
    assert "pivot     –" in before and "–  real time" in before  # NaN and no elapsed time: a dash


def test_redraws_at_most_max_rate_per_wall_second() -> None:
    log = _log(5000)
    wall = {"now": 0.0}
    console = Console(file=io.StringIO(), force_terminal=True, width=100)
    seen = []
    with LiveProgress(console, clock=lambda: wall["now"]) as live:
        for tick in range(5000):
            wall["now"] = tick * 0.0005  # 4x real time: 2.5 s of wall for 10 s simulated
            live(None, "pivot", log, tick)
            seen.append(live.draws)
    wall_s = 4999 * 0.0005
    assert live.draws <= wall_s * MAX_RATE_HZ + 1
    assert live.draws >= wall_s * MAX_RATE_HZ * 0.9  # and it does keep redrawing
    # it only looks at the clock every CHECK_EVERY ticks
    assert all(seen[i] == seen[i - 1] for i in range(1, 5000) if i % CHECK_EVERY)
    assert "pivot 12.50°" in console.file.getvalue()
