"""Combining per-tick observers of an episode (`knifegrip.phases.machine.TickObserver`).

An episode takes one observer; a run may want several at once (the live progress line, the
video, the viewer). `fan_out` makes one of them::

    run_pivot(scene, settings, observer=fan_out(progress, video, viewer))

Each observer only reads `data`, so their order changes nothing in the episode.
"""

from __future__ import annotations

import mujoco

from knifegrip.phases.machine import TickObserver
from knifegrip.record.episode_log import EpisodeLog


def fan_out(*observers: TickObserver | None) -> TickObserver | None:
    """One observer that calls each of `observers` in order with the same arguments.

    None entries are dropped: the result is None when none is left (the episode then pays
    nothing per tick) and the observer itself when one is left.
    """
    given = tuple(o for o in observers if o is not None)
    if len(given) <= 1:
        return given[0] if given else None

    def each(data: mujoco.MjData, phase: str, log: EpisodeLog, tick: int) -> None:
        for observer in given:
            observer(data, phase, log, tick)

    return each


__all__ = ["fan_out"]
