"""The live progress line of a running episode (rich), fed by the episode's tick observer.

One line, redrawn at most `MAX_RATE_HZ` times per second of wall time: phase, simulated time,
real-time factor, and the signals a person watches during the pivot, read from the
`EpisodeLog` row of the tick (f0, the thumb's normal force, the pivot angle). The observer only
reads the log, never `data`, so it cannot change the episode; between redraws it costs one
integer test per tick and a clock read every `CHECK_EVERY` ticks.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import mujoco
import numpy as np
from rich.console import Console
from rich.live import Live
from rich.text import Text

from knifegrip.record.episode_log import EpisodeLog

MAX_RATE_HZ = 10.0
"""Most redraws per second of wall time."""
CHECK_EVERY = 10
"""Ticks between two reads of the wall clock (20 ms simulated at 2 ms ticks)."""


class LiveProgress:
    """A `TickObserver` that draws one live line on `console`; use it as a context manager.

    Args:
        console: where the line goes (`knifegrip run` passes a stderr console).
        clock: wall clock [s] (injectable for tests).
    """

    def __init__(self, console: Console, *, clock: Callable[[], float] = time.perf_counter) -> None:
        self._console = console
        self._clock = clock
        self._live = Live(console=console, auto_refresh=False, transient=True)
        self._start: float | None = None
        self._last_draw = -math.inf
        self.draws = 0
        """How many times the line was drawn."""

    def __enter__(self) -> LiveProgress:
        self._live.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._live.stop()

    def __call__(self, data: mujoco.MjData, phase: str, log: EpisodeLog, tick: int) -> None:
        if tick % CHECK_EVERY:
            return
        now = self._clock()
        if self._start is None:
            self._start = now
        if now - self._last_draw < 1.0 / MAX_RATE_HZ:
            return
        self._last_draw = now
        self.draws += 1
        self._live.update(progress_line(phase, log, tick, now - self._start), refresh=True)


def progress_line(phase: str, log: EpisodeLog, tick: int, wall_s: float) -> Text:
    """The line for tick `tick` of `log`, `wall_s` seconds of wall time after the episode began."""
    t = float(log.t[tick])
    rtf = f"{t / wall_s:4.2f}x" if wall_s > 0 else "  – "
    line = Text(no_wrap=True, overflow="ellipsis")
    line.append(f"{phase:<8}", style="bold cyan")
    line.append(f" t {t:5.2f} s {rtf} real time")
    for label, value, unit in (("f0", float(log.f0[tick]), " N"),
                               ("thumb", float(log.thumb_normal[tick]), " N"),
                               ("pivot", float(np.degrees(log.pivot_angle[tick])), "°")):
        shown = f"{value:5.2f}" if math.isfinite(value) else "    –"
        line.append(f"  {label} {shown}{unit}")
    return line


__all__ = ["CHECK_EVERY", "MAX_RATE_HZ", "LiveProgress", "progress_line"]
