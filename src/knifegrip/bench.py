"""`knifegrip bench`: what one episode costs, and how much of it is MuJoCo.

The episode is the one `knifegrip run` runs: ``run_scenario(Scenario(knife=...), out=None)``,
the scenario's defaults (its ``phases``, today phase 1, "pivot"; ``--phases all`` adds phase 2
through its public entry point, inside `run_scenario`), no video, no outputs written, and the
disturbance search only with ``--disturbance``. In one process, after a warm-up, each repeat runs,
interleaved:

* **episode** (a): that call, timed around it, nothing watching;
* **instrumented episode**: the same call with ``mujoco.mj_step`` and ``mujoco.mj_setState``
  wrapped (the module attributes are swapped for the duration of the call, so every phase that
  steps through ``mujoco.mj_step`` is seen, whichever file it lives in) and a tick observer (the
  episode's public `TickObserver`) that names the phase of every control tick. Steps of the
  episode's own `MjData` (the one the observer is given) are time stamped and their ``ctrl`` and
  applied forces recorded, with the initial integration state (``mjSTATE_INTEGRATION``), every
  state the episode restores (phase 2 rewinds once, from a saved state) and the final state. The
  time between the end of step k-1 and the start of step k (the recorder's own bookkeeping on
  either side left out) is the **controller** cost of tick k:
  sensing, robot model, arm and finger control, desired forces, actuation, truth forces and
  logging, i.e. everything that is not physics. Ticks where the phase changes also plan (the grasp
  plan at settle -> approach takes a large fraction of a second), and steps after a restore or
  without a control tick are the episode's bookkeeping: both are counted as **planning**, not as
  controller ticks;
* **physics** (b): the recorded ``ctrl`` sequence (with the restores and applied forces, if any)
  replayed open loop through ``mj_step`` from the recorded initial state on fresh data; the
  simulation being deterministic, it retraces the episode, which is checked (final integration
  states equal bit for bit);
* the desired-force solve (``solve_contact_forces`` at a pivot instant) and the placement solve
  (``PlacementSolver.solve`` of the grasp posture) on their own;
* **logging** (phase 1): writing every field of every row of the phase-1 time series into a fresh
  ``EpisodeLog`` by item assignment, as the runner does each tick, plus the judge's contact
  forces (``ContactTruth.forces``, timed on the episode's states in a second replay);
  ``log_fraction`` is their sum over ``episode_us_per_step``. The runner's few lines that derive
  logged values (point, centre of mass, contact flags) are not in it: see the component profile
  (benchmarks/profile_components.py).

The ``cpu_*`` figures are the same quantities in the CPU time of the episode's thread
(``time.thread_time``: the episode's steps and ticks as the instrumented run time-stamps them,
the replay's steps): on a shared machine a process waits for a core now and then (a 4 ms time
slice lands in ~1 % of the ticks at a load average above the core count), which the wall clock
counts and the thread's CPU clock does not. (The process's CPU clock would also count OpenBLAS's
worker threads, which spin on the other core for a while after the planning's larger products.)
A busy sibling core still slows the thread itself (shared caches), so these compare runs made
at different loads better, not perfectly.

Per-step numbers exclude planning, set-up (scene compilation, ``wire``, first reading: everything
before the first step) and the finish (metrics, judge and report after the last step):
``episode_us_per_step`` is (episode wall - planning - set-up - finish) / steps, and
``realtime_factor`` is the control loop's (simulated time stepped / that loop time);
``realtime_factor_with_planning`` divides by the whole wall time. Each figure is the median over
the repeats.
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import statistics
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from knifegrip import __version__
from knifegrip.errors import InputError

STATE = mujoco.mjtState.mjSTATE_INTEGRATION
FORCE_SOLVES = 2000
"""Calls of the desired-force solve timed per repeat."""

HIGHER_IS_BETTER = {"realtime_factor", "realtime_factor_with_planning"}
COMPARED = (
    "episode_us_per_step", "physics_us_per_step", "ratio", "realtime_factor", "realtime_factor_with_planning",
    "controller_us_p50", "controller_us_p95", "controller_us_p99", "planning_s", "setup_s", "finish_s",
    "episode_wall_s", "force_solve_us", "placement_solve_ms", "log_write_us_per_tick", "truth_forces_us_per_tick",
    "log_fraction", "peak_rss_mb",
    "physics_in_episode_us_per_step",
    "cpu_episode_us_per_step", "cpu_physics_us_per_step", "cpu_ratio", "cpu_controller_us_p50", "cpu_controller_us_p99",
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The bench's command-line options (shared by `knifegrip bench` and benchmarks/bench.py)."""
    p.add_argument("--repeats", type=int, default=5, help="timed repeats after the warm-up (>= 5 for the medians)")
    p.add_argument("--knife", default="chef", help="built-in knife name or a knife file (.toml)")
    p.add_argument("--phases", choices=("pivot", "all"), default=None,
                   help="the scenario's phases (default: that of `knifegrip run`, the scenario default)")
    p.add_argument("--disturbance", action="store_true",
                   help="with --phases all: include the disturbance search (off unless asked)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--save", metavar="F.json", help="also write the JSON object to F.json")
    p.add_argument("--compare", nargs=2, metavar=("OLD.json", "NEW.json"),
                   help="print the speed-ups between two saved results (runs nothing)")


def scenario(knife: str = "chef", phases: str | None = None, disturbance: bool = False):
    """The scenario the bench runs: `knifegrip run`'s defaults, this knife, no outputs, no video,
    the disturbance search only if asked."""
    from knifegrip.scenario import Scenario  # noqa: PLC0415

    fields: dict = {"knife": knife, "disturbance": disturbance}
    if phases is not None:
        fields["phases"] = phases
    return Scenario(**fields)


class _StepRecorder:
    """Wraps `mujoco.mj_step` and `mujoco.mj_setState` while recording (see `_recording`): the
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
def _recording() -> Iterator[_StepRecorder]:
    recorder = _StepRecorder()
    mujoco.mj_step, mujoco.mj_setState = recorder.mj_step, recorder.mj_setState
    try:
        yield recorder
    finally:
        mujoco.mj_step, mujoco.mj_setState = recorder._step, recorder._set


@dataclass
class _Instrumented:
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
    recorder: _StepRecorder
    report: dict


def _run(scen, observer=None) -> dict:
    from knifegrip.episode import run_scenario  # noqa: PLC0415

    return run_scenario(scen, out=None, observer=observer)


def _episode(scen) -> tuple[float, dict]:
    t0 = time.perf_counter()
    report = _run(scen)
    return time.perf_counter() - t0, report


def _instrumented(scen) -> _Instrumented:
    with _recording() as rec:
        t0 = time.perf_counter()
        report = _run(scen, observer=rec.observe)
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
    return _Instrumented(wall, setup, planning, finish, gap[regular], by_phase, step, cpu_gap[regular], cpu_loop,
                         rec, report)


def _replay(rec: _StepRecorder, each: Callable[[mujoco.MjData], None] | None = None) -> tuple[float, bool, float]:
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


def _truth_cost(scene, rec: _StepRecorder) -> float:
    """Seconds per tick of the judge's contact forces (`ContactTruth.forces`) on the episode's
    states, from a second replay (only the truth calls are timed)."""
    from knifegrip.record.truth import ContactTruth  # noqa: PLC0415

    truth = ContactTruth(rec.model, scene.knife_body_id)
    spent = [0.0]

    def timed(data: mujoco.MjData) -> None:
        t0 = time.perf_counter()
        truth.forces(data)
        spent[0] += time.perf_counter() - t0

    _replay(rec, timed)
    return spent[0] / rec.n


def _force_solve_case(scene, run) -> Callable[[], object]:
    """`solve_contact_forces` as the pivot calls it, half-way along the path."""
    from knifegrip.geometry import mass_properties  # noqa: PLC0415
    from knifegrip.mechanics.contact_forces import ContactForceParams, solve_contact_forces  # noqa: PLC0415

    mp = mass_properties(scene.config.knife)
    c = scene.config.contact
    params = ContactForceParams(mass=mp.mass, mu=c.mu, eta=c.eta, kappa=0.8)
    path = run.path
    s = path.sample(0.5 * (path.t1 + path.duration))
    n1, n2 = s.R @ run.plan.pinch.n1, s.R @ run.plan.pinch.n2
    kw = dict(r0=s.p0 - s.c, r1=s.p1 - s.c, r2=s.p2 - s.c, n1=n1, n2=n2, Q=s.R @ mp.inertia @ s.R.T,
              omega=s.omega, omega_dot=s.omega_dot, relative_spin=float(s.omega @ path.world_frame.rotation[:, 0]))
    return lambda: solve_contact_forces(params, **kw)


def _placement_case(scene, run) -> Callable[[], object]:
    """The grasp posture's `PlacementSolver.solve`, from the knife pose the plan saw."""
    from knifegrip.geometry import mass_properties  # noqa: PLC0415
    from knifegrip.phases.pivot_run import PHASES  # noqa: PLC0415
    from knifegrip.planning.placement import PlacementSolver  # noqa: PLC0415
    from knifegrip.world.ur10 import UR10_JOINTS  # noqa: PLC0415

    log, plan = run.log, run.plan
    k = int(np.argmax(log.phase[: log.n] == PHASES.index("approach")))  # the planning tick
    rot = log.R[k]
    pos = log.c[k] - rot @ mass_properties(scene.config.knife).com
    pinch = plan.pinch
    targets = tuple((pos + rot @ p, rot @ n) for p, n in ((pinch.p1, pinch.n1), (pinch.p2, pinch.n2)))
    home = scene.make_data().qpos.copy()
    solver = PlacementSolver(scene.model, home)
    model = scene.model
    arm = home[model.jnt_qposadr[[model.joint(name).id for name in UR10_JOINTS]]]
    return lambda: solver.solve(targets, plan.palm_rotation, arm)


def _log_writes(run) -> float:
    """Seconds to write every committed row of the run's log into a fresh EpisodeLog."""
    from knifegrip.record.episode_log import EpisodeLog  # noqa: PLC0415

    src = run.log
    fresh = EpisodeLog(src.capacity, phase_names=src.phase_names, fields=src.fields)
    pairs = [(fresh[name], src[name]) for name in src.fields]
    t0 = time.perf_counter()
    for i in range(src.n):
        for dst, values in pairs:
            dst[i] = values[i]
        fresh.commit(i)
    return time.perf_counter() - t0


def _timed(fn: Callable[[], object], count: int) -> float:
    t0 = time.perf_counter()
    for _ in range(count):
        fn()
    return (time.perf_counter() - t0) / count


def measure(knife: str = "chef", repeats: int = 5, progress: Callable[[str], None] | None = None, *,
            phases: str | None = None, disturbance: bool = False) -> dict:
    """Run the benchmark and return its result (see the module docstring)."""
    from knifegrip.phases.pivot_run import run_pivot  # noqa: PLC0415
    from knifegrip.world.scene import compile_scene  # noqa: PLC0415

    if repeats < 1:
        raise InputError(f"--repeats must be at least 1 (got {repeats}).")
    say = progress or (lambda _msg: None)
    scen = scenario(knife, phases, disturbance)
    scene = compile_scene(scen.scene_config())
    say("warm-up")
    warm = _instrumented(scen)
    _replay(warm.recorder)
    pivot = run_pivot(scene, scen.pivot_settings())  # phase 1 alone: the solves' inputs and its log
    force, placement = _force_solve_case(scene, pivot), _placement_case(scene, pivot)
    _timed(force, 100)
    _timed(placement, 1)
    _log_writes(pivot)
    n = warm.recorder.n
    sim_s = n * float(scene.model.opt.timestep)
    rows: dict[str, list[float]] = {k: [] for k in COMPARED if k != "peak_rss_mb"}
    identical = True
    by_phase: dict[str, list[float]] = {}
    for r in range(repeats):
        say(f"repeat {r + 1}/{repeats}")
        wall, report = _episode(scen)
        inst = _instrumented(scen)
        replay_s, same, replay_cpu_s = _replay(inst.recorder)
        identical &= same and inst.recorder.n == n and report["success"] == warm.report["success"]
        loop_s = wall - inst.planning_s - inst.setup_s - inst.finish_s
        episode_us, physics_us = 1e6 * loop_s / n, 1e6 * replay_s / n
        log_us = 1e6 * _log_writes(pivot) / pivot.log.n
        truth_us = 1e6 * _truth_cost(scene, inst.recorder)
        for key, value in (
            ("episode_us_per_step", episode_us), ("physics_us_per_step", physics_us),
            ("ratio", episode_us / physics_us), ("realtime_factor", sim_s / loop_s),
            ("realtime_factor_with_planning", sim_s / wall), ("episode_wall_s", wall),
            ("planning_s", inst.planning_s), ("setup_s", inst.setup_s), ("finish_s", inst.finish_s),
            ("controller_us_p50", float(np.percentile(inst.controller_us, 50))),
            ("controller_us_p95", float(np.percentile(inst.controller_us, 95))),
            ("controller_us_p99", float(np.percentile(inst.controller_us, 99))),
            ("force_solve_us", 1e6 * _timed(force, FORCE_SOLVES)),
            ("placement_solve_ms", 1e3 * _timed(placement, 1)),
            ("log_write_us_per_tick", log_us), ("truth_forces_us_per_tick", truth_us),
            ("log_fraction", (log_us + truth_us) / episode_us),
            ("physics_in_episode_us_per_step", inst.step_us),
            ("cpu_episode_us_per_step", inst.cpu_loop_us_per_step),
            ("cpu_physics_us_per_step", 1e6 * replay_cpu_s / n),
            ("cpu_ratio", inst.cpu_loop_us_per_step / (1e6 * replay_cpu_s / n)),
            ("cpu_controller_us_p50", float(np.percentile(inst.cpu_controller_us, 50))),
            ("cpu_controller_us_p99", float(np.percentile(inst.cpu_controller_us, 99))),
        ):
            rows[key].append(value)
        for name, value in inst.phase_us.items():
            by_phase.setdefault(name, []).append(value)
    result: dict = {key: statistics.median(values) for key, values in rows.items()}
    result["controller_us_p50_by_phase"] = {k: statistics.median(v) for k, v in by_phase.items()}
    result.update(
        peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        replay_identical=identical, n_steps=n, sim_s=sim_s, knife=knife, repeats=repeats,
        phases=scen.phases, disturbance=bool(scen.phases == "all" and scen.disturbance),
        restores=len(warm.recorder.restores), success=bool(warm.report["success"]),
        mujoco_version=mujoco.__version__, numpy_version=np.__version__,
        knifegrip_version=__version__, python=platform.python_version(), platform=platform.platform(),
        processor=_cpu_name(), date=time.strftime("%Y-%m-%d %H:%M:%S"),
    )
    return result


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def _load(path: str) -> dict:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError) as err:
        raise InputError(f"cannot read bench result {path} ({err}).") from None


def compare(old: dict, new: dict) -> list[tuple[str, float, float, float]]:
    """(key, old, new, speed-up) for every compared key in both; speed-up > 1 is better."""
    rows = []
    for key in COMPARED:
        if key in old and key in new and old[key] and new[key]:
            a, b = float(old[key]), float(new[key])
            rows.append((key, a, b, b / a if key in HIGHER_IS_BETTER else a / b))
    return rows


def _print_result(result: dict) -> None:
    from rich.console import Console  # noqa: PLC0415
    from rich.table import Table  # noqa: PLC0415

    table = Table(title=f"knifegrip bench: {result['knife']}, phases {result.get('phases', 'pivot')}, "
                        f"{result['n_steps']} steps of 2 ms, "
                        f"medians of {result['repeats']} repeats")
    table.add_column("measure")
    table.add_column("value", justify="right")
    for key in COMPARED:
        table.add_row(key, f"{result[key]:.4g}")
    for name, value in result["controller_us_p50_by_phase"].items():
        table.add_row(f"controller_us_p50 in {name}", f"{value:.4g}")
    table.add_row("replay_identical", str(result["replay_identical"]))
    Console().print(table)
    print(f"mujoco {result['mujoco_version']}, {result['processor']}, {result['platform']}")


def _print_comparison(rows: list[tuple[str, float, float, float]], old: str, new: str) -> None:
    from rich.console import Console  # noqa: PLC0415
    from rich.table import Table  # noqa: PLC0415

    table = Table(title=f"{old} -> {new} (speed-up > 1: better)")
    for col in ("measure", "old", "new", "speed-up"):
        table.add_column(col, justify="left" if col == "measure" else "right")
    for key, a, b, s in rows:
        table.add_row(key, f"{a:.4g}", f"{b:.4g}", f"{s:.2f}x")
    Console().print(table)


def run(args: argparse.Namespace) -> int:
    """The `knifegrip bench` command."""
    if args.compare:
        old, new = args.compare
        _print_comparison(compare(_load(old), _load(new)), old, new)
        return 0
    import sys  # noqa: PLC0415

    quiet = args.json
    if args.disturbance and args.phases != "all":
        raise InputError("--disturbance needs --phases all (the disturbance search follows phase 2).")
    result = measure(args.knife, args.repeats, phases=args.phases, disturbance=args.disturbance,
                     progress=None if quiet else (lambda m: print(f"bench: {m}", file=sys.stderr)))
    text = json.dumps(result, indent=2)
    if args.save:
        Path(args.save).parent.mkdir(parents=True, exist_ok=True)
        Path(args.save).write_text(text + "\n")
    if args.json:
        print(text)
    else:
        _print_result(result)
    return 0 if result["replay_identical"] else 1


__all__ = ["add_arguments", "compare", "measure", "run"]
