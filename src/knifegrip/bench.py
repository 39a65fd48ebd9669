"""`knifegrip bench`: what one episode costs, and how much of it is MuJoCo.

In one process, after a warm-up, each repeat runs, interleaved:

* **episode** (a): the default episode, ``run_pivot(compile_scene(SceneConfig(knife)),
  PivotSettings())``, no observer, timed around the call;
* **instrumented episode**: the same episode with ``mj_step`` wrapped (the runner's module
  reference to ``mujoco`` is swapped for a proxy for the duration of the call) to time stamp
  every step and record the ``ctrl`` sequence, the initial and the final integration state
  (``mj_getState(..., mjSTATE_INTEGRATION)``). The time between the end of step k-1 and the start
  of step k is the **controller** cost of tick k: sensing, robot model, arm and finger control,
  desired forces, actuation, truth forces and logging, i.e. everything that is not physics.
  Ticks where the phase changes also plan (the grasp plan at settle -> approach takes seconds);
  they are counted as **planning**, not as controller ticks;
* **physics** (b): the recorded ``ctrl`` sequence replayed open loop through ``mj_step`` from the
  recorded initial state on fresh data; the simulation being deterministic, it retraces the
  episode, which is checked (final integration states equal bit for bit);
* the desired-force solve (``solve_contact_forces`` at a pivot instant) and the placement solve
  (``PlacementSolver.solve`` of the grasp posture) on their own;
* **logging**: writing every field of every row of the recorded time series into a fresh
  ``EpisodeLog`` by item assignment, as the runner does each tick, plus the judge's contact
  forces (``ContactTruth.forces``, timed on the episode's states in a second replay);
  ``log_fraction`` is their sum over ``episode_us_per_step``. The runner's few lines that derive
  logged values (point, centre of mass, contact flags) are not in it: see the component profile
  (benchmarks/profile_components.py).

Per-step numbers exclude planning and set-up (``wire``, first reading): ``episode_us_per_step``
is (episode wall - planning - set-up) / steps, and ``realtime_factor`` is the control loop's
(simulated time / that loop time); ``realtime_factor_with_planning`` divides by the whole wall
time. Each figure is the median over the repeats.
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
    "controller_us_p50", "controller_us_p95", "controller_us_p99", "planning_s", "setup_s", "episode_wall_s",
    "force_solve_us", "placement_solve_ms", "log_write_us_per_tick", "truth_forces_us_per_tick", "log_fraction",
    "peak_rss_mb",
    "physics_in_episode_us_per_step",
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The bench's command-line options (shared by `knifegrip bench` and benchmarks/bench.py)."""
    p.add_argument("--repeats", type=int, default=5, help="timed repeats after the warm-up (>= 5 for the medians)")
    p.add_argument("--knife", default="chef", help="built-in knife name or a knife file (.toml)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--save", metavar="F.json", help="also write the JSON object to F.json")
    p.add_argument("--compare", nargs=2, metavar=("OLD.json", "NEW.json"),
                   help="print the speed-ups between two saved results (runs nothing)")


class _StepRecorder:
    """Stands in for the `mujoco` module inside the runner: `mj_step` is timed and recorded."""

    def __init__(self, model: mujoco.MjModel, capacity: int) -> None:
        self._step = mujoco.mj_step
        size = mujoco.mj_stateSize(model, STATE)
        self.ctrl = np.zeros((capacity, model.nu))
        self.start = np.zeros(capacity)
        self.end = np.zeros(capacity)
        self.exit = np.zeros(capacity)
        self.initial = np.zeros(size)
        self.final = np.zeros(size)
        self.n = 0

    def __getattr__(self, name: str):
        return getattr(mujoco, name)

    def mj_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        k = self.n
        if k == 0:
            mujoco.mj_getState(model, data, self.initial, STATE)
        t0 = time.perf_counter()
        self._step(model, data)
        t1 = time.perf_counter()
        self.ctrl[k] = data.ctrl
        mujoco.mj_getState(model, data, self.final, STATE)
        self.start[k], self.end[k] = t0, t1
        self.n = k + 1
        self.exit[k] = time.perf_counter()


@contextmanager
def _recording(model: mujoco.MjModel, capacity: int) -> Iterator[_StepRecorder]:
    from knifegrip.sim import pivot_episode  # noqa: PLC0415

    recorder = _StepRecorder(model, capacity)
    real = pivot_episode.mujoco
    pivot_episode.mujoco = recorder
    try:
        yield recorder
    finally:
        pivot_episode.mujoco = real


@dataclass
class _Instrumented:
    wall_s: float
    setup_s: float
    planning_s: float
    controller_us: np.ndarray
    """Non-physics time of every regular tick [us]."""
    phase_us: dict[str, float]
    """Median non-physics time of a regular tick, by phase [us]."""
    step_us: float
    """Median time of one mj_step inside the episode [us]."""
    recorder: _StepRecorder
    run: object


def _episode(scene) -> tuple[float, object]:
    from knifegrip.sim.pivot_episode import PivotSettings, run_pivot  # noqa: PLC0415

    t0 = time.perf_counter()
    run = run_pivot(scene, PivotSettings())
    return time.perf_counter() - t0, run


def _instrumented(scene) -> _Instrumented:
    from knifegrip.sim.pivot_episode import PivotSettings, run_pivot  # noqa: PLC0415

    capacity = int(round(20.0 / scene.model.opt.timestep))
    with _recording(scene.model, capacity) as rec:
        t0 = time.perf_counter()
        run = run_pivot(scene, PivotSettings())
        wall = time.perf_counter() - t0
    n = rec.n
    if n == 0 or n != run.log.n:
        raise RuntimeError(f"the step recorder saw {n} steps of a {run.log.n}-tick episode: "
                           "run_pivot no longer steps through its module's mujoco.mj_step")
    gap = 1e6 * (rec.start[1:n] - rec.exit[: n - 1])  # tick k = 1..n-1, without physics
    phase = run.log.phase[:n]
    switch = phase[1:] != phase[:-1]  # tick k starts a phase (its controller also planned)
    regular = gap[~switch]
    median = float(np.median(regular))
    planning = float(np.sum(gap[switch] - median)) * 1e-6
    setup = rec.start[0] - t0 - 1e-6 * median
    names = run.log.phase_names
    by_phase = {names[p]: float(np.median(gap[~switch & (phase[1:] == p)])) for p in np.unique(phase[1:])}
    step = float(np.median(rec.end[:n] - rec.start[:n])) * 1e6
    return _Instrumented(wall, setup, planning, regular, by_phase, step, rec, run)


def _replay(scene, rec: _StepRecorder) -> tuple[float, bool]:
    """Open-loop replay of the recorded ctrl: seconds for all steps, and whether it retraced."""
    model = scene.model
    data = scene.make_data()
    mujoco.mj_setState(model, data, rec.initial, STATE)
    ctrl, step = rec.ctrl, mujoco.mj_step
    t0 = time.perf_counter()
    for k in range(rec.n):
        data.ctrl[:] = ctrl[k]
        step(model, data)
    wall = time.perf_counter() - t0
    final = np.zeros_like(rec.final)
    mujoco.mj_getState(model, data, final, STATE)
    return wall, bool(np.array_equal(final, rec.final))


def _truth_cost(scene, rec: _StepRecorder) -> float:
    """Seconds per tick of the judge's contact forces (`ContactTruth.forces`) on the episode's
    states, from a second replay (only the truth calls are timed)."""
    from knifegrip.sim.truth import ContactTruth  # noqa: PLC0415

    model = scene.model
    data = scene.make_data()
    mujoco.mj_setState(model, data, rec.initial, STATE)
    truth = ContactTruth(model, scene.knife_body_id)
    spent = 0.0
    for k in range(rec.n):
        data.ctrl[:] = rec.ctrl[k]
        t0 = time.perf_counter()
        truth.forces(data)
        spent += time.perf_counter() - t0
        mujoco.mj_step(model, data)
    return spent / rec.n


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
    from knifegrip.sim.placement import PlacementSolver  # noqa: PLC0415
    from knifegrip.sim.pivot_episode import PHASES  # noqa: PLC0415
    from knifegrip.sim.ur10 import UR10_JOINTS  # noqa: PLC0415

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
    from knifegrip.sim.episode_log import EpisodeLog  # noqa: PLC0415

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


def measure(knife: str = "chef", repeats: int = 5, progress: Callable[[str], None] | None = None) -> dict:
    """Run the benchmark and return its result (see the module docstring)."""
    from knifegrip.geometry import resolve_knife  # noqa: PLC0415
    from knifegrip.sim.scene import SceneConfig, compile_scene  # noqa: PLC0415

    if repeats < 1:
        raise InputError(f"--repeats must be at least 1 (got {repeats}).")
    say = progress or (lambda _msg: None)
    scene = compile_scene(SceneConfig(knife=resolve_knife(knife)))
    say("warm-up")
    warm = _instrumented(scene)
    _replay(scene, warm.recorder)
    force, placement = _force_solve_case(scene, warm.run), _placement_case(scene, warm.run)
    _timed(force, 100)
    _timed(placement, 1)
    _log_writes(warm.run)
    n, sim_s = warm.recorder.n, float(warm.run.sim_s)
    rows: dict[str, list[float]] = {k: [] for k in COMPARED if k != "peak_rss_mb"}
    identical = True
    by_phase: dict[str, list[float]] = {}
    for r in range(repeats):
        say(f"repeat {r + 1}/{repeats}")
        wall, run = _episode(scene)
        inst = _instrumented(scene)
        replay_s, same = _replay(scene, inst.recorder)
        identical &= same and run.log.n == n
        loop_s = wall - inst.planning_s - inst.setup_s
        episode_us, physics_us = 1e6 * loop_s / n, 1e6 * replay_s / n
        log_us = 1e6 * _log_writes(run) / n
        truth_us = 1e6 * _truth_cost(scene, inst.recorder)
        for key, value in (
            ("episode_us_per_step", episode_us), ("physics_us_per_step", physics_us),
            ("ratio", episode_us / physics_us), ("realtime_factor", sim_s / loop_s),
            ("realtime_factor_with_planning", sim_s / wall), ("episode_wall_s", wall),
            ("planning_s", inst.planning_s), ("setup_s", inst.setup_s),
            ("controller_us_p50", float(np.percentile(inst.controller_us, 50))),
            ("controller_us_p95", float(np.percentile(inst.controller_us, 95))),
            ("controller_us_p99", float(np.percentile(inst.controller_us, 99))),
            ("force_solve_us", 1e6 * _timed(force, FORCE_SOLVES)),
            ("placement_solve_ms", 1e3 * _timed(placement, 1)),
            ("log_write_us_per_tick", log_us), ("truth_forces_us_per_tick", truth_us),
            ("log_fraction", (log_us + truth_us) / episode_us),
            ("physics_in_episode_us_per_step", inst.step_us),
        ):
            rows[key].append(value)
        for name, value in inst.phase_us.items():
            by_phase.setdefault(name, []).append(value)
    result: dict = {key: statistics.median(values) for key, values in rows.items()}
    result["controller_us_p50_by_phase"] = {k: statistics.median(v) for k, v in by_phase.items()}
    result.update(
        peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        replay_identical=identical, n_steps=n, sim_s=sim_s, knife=knife, repeats=repeats,
        success=bool(warm.run.success), mujoco_version=mujoco.__version__, numpy_version=np.__version__,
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

    table = Table(title=f"knifegrip bench: {result['knife']}, {result['n_steps']} steps of 2 ms, "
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
    result = measure(args.knife, args.repeats,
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
