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
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from knifegrip import __version__
from knifegrip.errors import InputError
from knifegrip.step_recorder import StepRecorder, instrumented, replay, run_episode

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


def _episode(scen) -> tuple[float, dict]:
    t0 = time.perf_counter()
    report = run_episode(scen)
    return time.perf_counter() - t0, report


def _truth_cost(scene, rec: StepRecorder) -> float:
    """Seconds per tick of the judge's contact forces (`ContactTruth.forces`) on the episode's
    states, from a second replay (only the truth calls are timed)."""
    from knifegrip.record.truth import ContactTruth  # noqa: PLC0415

    truth = ContactTruth(rec.model, scene.knife_body_id)
    spent = [0.0]

    def timed(data: mujoco.MjData) -> None:
        t0 = time.perf_counter()
        truth.forces(data)
        spent[0] += time.perf_counter() - t0

    replay(rec, timed)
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
    warm = instrumented(scen)
    replay(warm.recorder)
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
        inst = instrumented(scen)
        replay_s, same, replay_cpu_s = replay(inst.recorder)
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
