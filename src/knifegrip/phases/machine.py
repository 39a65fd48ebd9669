"""The phase machine: one loop that runs the phases of both halves of an episode.

An episode is a sequence of phases (phase 1: settle, approach, descend, close, preload, pivot,
hold; phase 2: wrap, cage, ..., hold_present), each a small `Phase`: what it does on entry, its
per-tick controller, its completion condition, its failure check and timeout, and what it logs.
The `PhaseMachine` ticks them at the control rate on an `Episode`, the live simulation with its
sensors, motors and log, which owns the cell's side of a tick (torques to the motors, the log's
row, the observer, the physics step, the next reading). One tick::

    done / check / timeout   judged on the state the tick starts from: end the phase, or go on
    control                  this tick's arm and hand torques, from the episode's reading
    advance                  judged after the controller: hand the tick to the next phase of
                             the table (its row is logged under it) or stop before the motors
    end_tick                 the episode's: ctrl, log row (the phase's own with `record`),
                             observer, mj_step, the next reading
    watch                    judged after the step: a failure seen in what the step did

A phase uses the hooks it needs: phase 2's complete before a tick (`done`), phase 1's decide
after the controller (`advance`), as their controllers were written. A new phase is a small
class and one line in its half's table (`PIVOT_PHASES` in `knifegrip.phases.pivot_run`, whose
order `advance` follows; `GRASP_PHASES` in `knifegrip.phases.grasp_run`, whose route
`run_power_grasp` says when it runs). The loop allocates nothing and builds no dict per tick: a
tick is a handful of method calls on its phase.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import mujoco

from knifegrip.record.episode_log import EpisodeLog
from knifegrip.record.grasp_log import GraspLog

TickObserver = Callable[[mujoco.MjData, str, EpisodeLog | GraspLog, int], None]
"""Called once per control tick, after the tick's `ctrl` is set and logged and before the
step, with (data, phase name, log, row of the log). For video, live progress, viewers and
benchmarks: it must only read `data` (the episode's result must not depend on who watches)."""


@dataclass
class PhaseRecord:
    """When a phase ran and how it ended."""

    name: str
    t_start: float
    """Simulation time of its first tick [s]."""
    t_end: float
    """Simulation time it ended at [s]."""
    success: bool = True
    reason: str = ""
    """Its completion note, or why it failed."""


@dataclass(frozen=True)
class Stop:
    """`Phase.advance`'s verdict that ends the run before this tick's torques reach the motors:
    with `failure` ("" : the run completed)."""

    failure: str = ""


NEXT = object()
"""`Phase.advance`'s verdict that hands this tick over to the next phase of the table."""


class Phase:
    """One phase: override the hooks it needs (the defaults do nothing, and never end it)."""

    name: ClassVar[str] = ""
    timeout: float = math.inf
    """[s] after its start with `done` and `check` silent, the phase fails with a timeout."""

    def enter(self, ep: Any, t: float) -> None:
        """On entry, at simulation time `t` [s] (before the controller of its first tick)."""

    def done(self, ep: Any) -> str | None:
        """Completion judged before the tick's controller: a note ends the phase, successfully."""
        return None

    def check(self, ep: Any) -> str:
        """A failure judged before the tick's controller, when `done` is None ("" : none)."""
        return ""

    def control(self, ep: Any) -> None:
        """This tick's controller: arm and hand torques (or ctrl) from `ep`'s reading."""

    def advance(self, ep: Any) -> object | None:
        """Judged after the controller: `NEXT`, a `Stop`, or None (go on)."""
        return None

    def record(self, ep: Any, row: int) -> None:
        """The phase's own entries of the log's row `row` (after the episode's, before commit)."""

    def watch(self, ep: Any) -> str:
        """A failure judged after the step ("" : none)."""
        return ""


class Episode(Protocol):
    """The live simulation a `PhaseMachine` runs phases on."""

    data: mujoco.MjData
    phases: list[PhaseRecord]
    """Every phase run so far, in order (the machine appends)."""

    def running(self) -> bool:
        """Whether another tick may run (a preallocated log has room)."""
        ...

    def end_tick(self, phase: Phase, ran: Phase) -> None:
        """The rest of a tick whose controller `ran` ran, now in `phase`: ctrl, log row (and
        ``ran.record``), observer, step, the next reading."""
        ...

    def phase_ended(self, record: PhaseRecord) -> None:
        """A phase has just ended (its record complete)."""
        ...


class PhaseMachine:
    """Runs phases on an episode; `table` orders them (`NEXT` goes to the following one)."""

    def __init__(self, episode: Episode, table: Sequence[Phase] = ()) -> None:
        self.episode = episode
        self.table = tuple(table)

    def run(self, phase: Phase) -> PhaseRecord:
        """Tick `phase` (and the phases it hands over to) until one ends: done, failed, timed
        out or stopped, or the episode has no room left. Returns the last phase's record."""
        ep = self.episode
        data = ep.data
        record = self._enter(phase)
        while ep.running():
            note = phase.done(ep)
            failure = "" if note is not None else phase.check(ep)
            if note is None and not failure and data.time - record.t_start > phase.timeout:
                failure = f"{phase.name} did not complete within {phase.timeout:.1f} s"
            if note is not None or failure:
                return self._end(record, note if note is not None else failure, not failure)
            phase.control(ep)
            verdict = phase.advance(ep)
            ran = phase
            if verdict is not None:
                if isinstance(verdict, Stop):
                    return self._end(record, verdict.failure, not verdict.failure)
                self._end(record, "", True)
                phase = self.table[self.table.index(phase) + 1]
                record = self._enter(phase)
            ep.end_tick(phase, ran)
            failure = phase.watch(ep)
            if failure:
                return self._end(record, failure, False)
        return self._end(record, record.reason, record.success)

    def _enter(self, phase: Phase) -> PhaseRecord:
        ep = self.episode
        t = float(ep.data.time)
        record = PhaseRecord(name=phase.name, t_start=t, t_end=t)
        ep.phases.append(record)
        phase.enter(ep, t)
        return record

    def _end(self, record: PhaseRecord, reason: str, success: bool) -> PhaseRecord:
        record.t_end = float(self.episode.data.time)
        record.success, record.reason = success, reason
        self.episode.phase_ended(record)
        return record


__all__ = ["NEXT", "Episode", "Phase", "PhaseMachine", "PhaseRecord", "Stop", "TickObserver"]
