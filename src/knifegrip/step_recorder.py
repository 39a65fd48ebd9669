"""An episode's physics steps, recorded from outside and replayed open loop (`knifegrip bench`).

`recording` swaps `mujoco.mj_step` and `mujoco.mj_setState` for a `StepRecorder` for the
duration of a block, so that every step the episode takes through them is seen, whichever file
it lives in: time stamped (wall and thread CPU clocks), its ``ctrl`` and applied forces kept, with
the initial integration state, every state the episode restores and the final one. `instrumented`
runs a scenario that way and splits its time into set-up, planning, controller ticks, physics
and the finish; `replay` steps the recorded ``ctrl`` again on fresh data, which retraces the
episode bit for bit (the simulation is deterministic).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import mujoco
import numpy as np

STATE = mujoco.mjtState.mjSTATE_INTEGRATION
"""The state the recorder saves and restores (MuJoCo's integration state)."""


class StepRecorder:
    """Wraps `mujoco.mj_step` and `mujoco.mj_setState` while recording (see `recording`): the
    steps and restores of the episode's data are time stamped and recorded, others pass."""

    def __init__(self) -> None:
        self._step, self._set = mujoco.mj_step, mujoco.mj_setState
        self.data: mujoco.MjData | None = None
        self.model: mujoco.MjModel | None = None
        self.n = 0
        self.ctrl = self.start = self.end = self.exit = self.enter = None
        """Wall clock [s] of every step: mj_step's start and end, the recorder's exit, and its entry
        (before its own bookkeeping: a tick's controller time runs from exit k-1 to entry k)."""
        self.cpu = None
        """The same four (start, end, exit, entry) in the thread's CPU time [s] (not counting waits
        for a core)."""
        self.control: np.ndarray | None = None
        """Step k followed a control tick (the observer was called since step k-1)."""
        self.tick_phase: list[str] = []
        """Phase name of every step (that of the last control tick)."""
        self.initial = self.final = None
        self.restores: dict[int, np.ndarray] = {}
        """Step index -> the integration state set just before that step."""
        self.applied: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        """Step index -> (qfrc_applied, xfrc_applied) where they changed before that step."""
        self._phase = ""
        self._ticked = False
        self._last_applied: tuple[np.ndarray, np.ndarray] | None = None

    def observe(self, data: mujoco.MjData, phase: str, log, tick: int) -> None:
        if self.data is None:
            self.data, self.model = data, None
        self._phase, self._ticked = phase, True

    def _grow(self, model: mujoco.MjModel) -> None:
        cap = 4096 if self.ctrl is None else 2 * len(self.start)
        old = self.n
        ctrl = np.zeros((cap, model.nu))
        arrays = [np.zeros(cap) for _ in range(4)]
        cpu = np.zeros((4, cap))
        control = np.zeros(cap, dtype=bool)
        if self.ctrl is not None:
            ctrl[:old] = self.ctrl[:old]
            for new, cur in zip(arrays, (self.start, self.end, self.exit, self.enter)):
                new[:old] = cur[:old]
            cpu[:, :old] = self.cpu[:, :old]
            control[:old] = self.control[:old]
        self.ctrl, (self.start, self.end, self.exit, self.enter), self.control = ctrl, arrays, control
        self.cpu = cpu

    def mj_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if data is not self.data:
            self._step(model, data)
            return
        entered, entered_cpu = time.perf_counter(), time.thread_time()
        k = self.n
        if k == 0:
            self.model = model
            size = mujoco.mj_stateSize(model, STATE)
            self.initial, self.final = np.zeros(size), np.zeros(size)
            mujoco.mj_getState(model, data, self.initial, STATE)
        if self.ctrl is None or k == len(self.start):
            self._grow(model)
        applied = (data.qfrc_applied, data.xfrc_applied)
        if self._last_applied is None or any(not np.array_equal(a, b) for a, b in zip(applied, self._last_applied)):
            self._last_applied = tuple(a.copy() for a in applied)
            if k > 0 or any(np.any(a) for a in applied):
                self.applied[k] = self._last_applied
        t0 = time.perf_counter()  # the CPU clock inside the wall bracket: the wall gaps stay clean
        c0 = time.thread_time()
        self._step(model, data)
        c1 = time.thread_time()
        t1 = time.perf_counter()
        self.ctrl[k] = data.ctrl
        self.control[k] = self._ticked
        self._ticked = False
        self.tick_phase.append(self._phase)
        mujoco.mj_getState(model, data, self.final, STATE)
        self.start[k], self.end[k], self.enter[k] = t0, t1, entered
        self.cpu[0, k], self.cpu[1, k], self.cpu[3, k] = c0, c1, entered_cpu
        self.n = k + 1
        self.cpu[2, k] = time.thread_time()
        self.exit[k] = time.perf_counter()

    def mj_setState(self, model: mujoco.MjModel, data: mujoco.MjData, state, spec) -> None:  # noqa: N802
        self._set(model, data, state, spec)
        if data is self.data and self.n > 0:
            full = np.zeros(mujoco.mj_stateSize(model, STATE))
            mujoco.mj_getState(model, data, full, STATE)
            self.restores[self.n] = full
            self._last_applied = None  # the restored state brings its own applied forces


@contextmanager
def recording() -> Iterator[StepRecorder]:
    """A `StepRecorder` in place of `mujoco.mj_step` and `mujoco.mj_setState` for the block."""
    recorder = StepRecorder()
    mujoco.mj_step, mujoco.mj_setState = recorder.mj_step, recorder.mj_setState
    try:
        yield recorder
    finally:
        mujoco.mj_step, mujoco.mj_setState = recorder._step, recorder._set


@dataclass
class Instrumented:
    """An episode run under the recorder: its wall time split into set-up, planning, the control
    loop (controller ticks and steps) and the finish [s], the ticks' costs [us], the recorder."""

    wall_s: float
    setup_s: float
    planning_s: float
    finish_s: float
    controller_us: np.ndarray
    """Non-physics time of every regular tick [us]."""
    phase_us: dict[str, float]
    """Median non-physics time of a regular tick, by phase [us]."""
    step_us: float
    """Median time of one mj_step inside the episode [us]."""
    cpu_controller_us: np.ndarray
    """Thread CPU time of every regular tick without physics [us]."""
    cpu_loop_us_per_step: float
    """The control loop's CPU time per step (physics and regular ticks; an irregular tick counted
    at the median) [us]."""
    recorder: StepRecorder
    report: dict


def run_episode(scen, observer=None) -> dict:
    """`run_scenario(scen)` writing nothing, with `observer` (the report)."""
    from knifegrip.episode import run_scenario  # noqa: PLC0415

    return run_scenario(scen, out=None, observer=observer)


def instrumented(scen) -> Instrumented:
    """Run the scenario `scen` (`run_scenario`, no outputs) under the step recorder.

    Raises:
        RuntimeError: the episode stepped fewer than two times through `mujoco.mj_step`.
    """
    with recording() as rec:
        t0 = time.perf_counter()
        report = run_episode(scen, observer=rec.observe)
        wall = time.perf_counter() - t0
    n = rec.n
    if n < 2:
        raise RuntimeError(f"the step recorder saw {n} steps: the episode no longer steps through mujoco.mj_step")
    gap = 1e6 * (rec.enter[1:n] - rec.exit[: n - 1])  # tick k = 1..n-1, without physics
    phase = np.array(rec.tick_phase)
    control = rec.control[:n]
    restored = np.zeros(n, dtype=bool)
    restored[[k for k in rec.restores if k < n]] = True
    # regular: a control tick right after a control tick of the same phase, nothing restored
    regular = control[1:] & control[:-1] & (phase[1:] == phase[:-1]) & ~restored[1:]
    median = float(np.median(gap[regular]))
    planning = float(np.sum(gap[~regular] - median)) * 1e-6
    setup = rec.enter[0] - t0 - 1e-6 * median
    finish = t0 + wall - rec.exit[n - 1]
    by_phase = {}
    for name in dict.fromkeys(phase[1:][regular]):  # in order of appearance
        by_phase[str(name)] = float(np.median(gap[regular & (phase[1:] == name)]))
    step = float(np.median(rec.end[:n] - rec.start[:n])) * 1e6
    cpu_start, cpu_end, cpu_exit, cpu_enter = rec.cpu[:, :n]
    cpu_gap = 1e6 * (cpu_enter[1:] - cpu_exit[:-1])
    cpu_median = float(np.median(cpu_gap[regular]))
    cpu_loop = (1e6 * float(np.sum(cpu_end - cpu_start)) + float(np.sum(cpu_gap[regular]))
                + cpu_median * (1 + int(np.count_nonzero(~regular)))) / n
    return Instrumented(wall, setup, planning, finish, gap[regular], by_phase, step, cpu_gap[regular], cpu_loop,
                         rec, report)


def replay(rec: StepRecorder, each: Callable[[mujoco.MjData], None] | None = None) -> tuple[float, bool, float]:
    """Open-loop replay of the recorded ctrl (and restores, applied forces): seconds for all
    steps, whether it retraced, and the thread's CPU seconds. `each(data)`, if given, is called
    before every step (its time is included)."""
    model = rec.model
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, rec.initial, STATE)
    ctrl, step, n = rec.ctrl, mujoco.mj_step, rec.n
    events = sorted(set(rec.restores) | set(rec.applied))
    bounds = [0, *[k for k in events if 0 < k < n], n]
    c0 = time.thread_time()
    t0 = time.perf_counter()
    for a, b in zip(bounds[:-1], bounds[1:]):
        if a in rec.restores:
            mujoco.mj_setState(model, data, rec.restores[a], STATE)
        if a in rec.applied:
            data.qfrc_applied[:], data.xfrc_applied[:] = rec.applied[a]
        for k in range(a, b):
            data.ctrl[:] = ctrl[k]
            if each is not None:
                each(data)
            step(model, data)
    wall = time.perf_counter() - t0
    cpu = time.thread_time() - c0
    final = np.zeros_like(rec.final)
    mujoco.mj_getState(model, data, final, STATE)
    return wall, bool(np.array_equal(final, rec.final)), cpu


__all__ = ["STATE", "Instrumented", "StepRecorder", "instrumented", "recording", "replay", "run_episode"]
