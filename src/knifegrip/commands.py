"""What each `knifegrip` sub-command does (the parser lives in `knifegrip.cli`)."""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from datetime import datetime
from pathlib import Path

import mujoco

from knifegrip.errors import InputError
from knifegrip.geometry import BUILTIN_KNIVES, resolve_knife
from knifegrip.report.knife_summary import knife_summary, knife_table
from knifegrip.scenario import Scenario, load_scenario, override, parse_assignment, scenario_to_toml
from knifegrip.world.contact import ContactSettings


def dispatch(args: argparse.Namespace) -> int:
    handlers = {"knives": knives, "scene": scene, "run": run, "plot": plot, "sweep": sweep, "summarize": summarize,
                "bench": bench}
    return handlers[args.command](args)


def bench(args: argparse.Namespace) -> int:
    from knifegrip import bench as bench_module  # noqa: PLC0415

    return bench_module.run(args)


def _contact(args: argparse.Namespace) -> ContactSettings:
    given = {k: getattr(args, k) for k in ("mu", "mu_board", "eta") if getattr(args, k) is not None}
    return ContactSettings(**given)


def knives(args: argparse.Namespace) -> int:
    specs = [BUILTIN_KNIVES[n] for n in BUILTIN_KNIVES] + [resolve_knife(f) for f in args.file]
    rows = [knife_summary(s) for s in specs]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    from rich.console import Console  # noqa: PLC0415

    Console().print(knife_table(rows))
    return 0


def scene(args: argparse.Namespace) -> int:
    from knifegrip.world.scene import SceneConfig, compile_scene  # noqa: PLC0415

    built = compile_scene(SceneConfig(knife=resolve_knife(args.knife), contact=_contact(args)))
    data = built.make_data()
    if args.export:
        Path(args.export).parent.mkdir(parents=True, exist_ok=True)
        Path(args.export).write_text(built.spec.to_xml())
        print(f"wrote {args.export}")
    if args.render:
        Path(args.render).parent.mkdir(parents=True, exist_ok=True)
        from knifegrip.report.render import render_final_grasp  # noqa: PLC0415

        render_final_grasp(built.model, data, Path(args.render), args.camera)
        print(f"wrote {args.render}")
    if args.view:
        _view(built.model, data)
    if not (args.export or args.render or args.view):
        m = built.model
        print(f"scene {built.spec.modelname}: nq {m.nq}, nv {m.nv}, nu {m.nu}, "
              f"{m.nbody} bodies, {m.ngeom} geoms; use --export, --render or --view")
    return 0


def _view(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    from knifegrip.report.viewer import require_display  # noqa: PLC0415

    require_display("use --render for a picture")
    import mujoco.viewer  # noqa: PLC0415

    mujoco.viewer.launch(model, data)


def run(args: argparse.Namespace) -> int:
    """An episode of the scenario given by --config and the flags (phase 1 by default)."""
    from knifegrip.episode import run_scenario  # noqa: PLC0415

    scenario = scenario_from_args(args)
    if args.print_config:
        print(scenario_to_toml(scenario), end="")
        return 0
    view_speed = _view_speed(args)
    workers = _workers(args)
    out = run_directory(args.out, scenario, force=args.force)
    if args.quiet or args.json:
        report = run_scenario(scenario, out, view_speed=view_speed, workers=workers)
    else:
        report = _run_with_progress(scenario, out, view_speed, workers)
    if args.json:
        print(json.dumps(report, indent=2))
    elif not args.quiet:
        from rich.console import Console  # noqa: PLC0415

        from knifegrip.report.summary import summary  # noqa: PLC0415

        Console().print(summary(report, out))
    return 0 if report["success"] else 1


def _view_speed(args: argparse.Namespace) -> float | None:
    """The viewer's playback speed of --view/--speed (None: no viewer).

    Raises:
        InputError: --speed without --view.
    """
    if args.speed is not None and not args.view:
        raise InputError("--speed sets the viewer's playback speed; it needs --view.")
    if not args.view:
        return None
    return 1.0 if args.speed is None else args.speed


def run_directory(out: str | None, scenario: Scenario, *, force: bool = False, now: datetime | None = None) -> Path:
    """The directory a run writes into, ready for it: `out`, or a new runs/<knife>-<date>-<time>.
    A run never shares a directory with another one's files, whose plots and time series would
    sit beside its report (and `knifegrip plot` would mix them): an existing `out` must be empty,
    or, with `force`, hold a run, which is removed first.

    Raises:
        InputError: `out` is a file, holds files and `force` is not given, or holds files that
            are not a run's (no report.json or scenario.toml) even with `force`.
    """
    if out is None:
        stamp = (now or datetime.now()).strftime("%Y%m%d-%H%M%S")
        base = Path("runs") / f"{resolve_knife(scenario.knife).name}-{stamp}"
        path, k = base, 1
        while path.exists():
            k += 1
            path = base.with_name(f"{base.name}-{k}")
        return path
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise InputError(f"--out {out} is a file, not a directory.")
    if path.is_dir() and any(path.iterdir()):
        if not force:
            raise InputError(f"--out {out} already holds files; a run never shares its directory: "
                             "give another --out, or --force to replace the run there.")
        if not ((path / "report.json").exists() or (path / "scenario.toml").exists()):
            raise InputError(f"--out {out} holds files but no run (no report.json or scenario.toml); "
                             "--force only replaces a run: give another --out.")
        shutil.rmtree(path)
    return path


def _workers(args: argparse.Namespace) -> int:
    """--workers, or every core this process may use.

    Raises:
        InputError: a count below 1.
    """
    from knifegrip.fork_map import available_cores  # noqa: PLC0415

    if args.workers is None:
        return available_cores()
    if args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}.")
    return args.workers


def _run_with_progress(scenario: Scenario, out: Path, view_speed: float | None, workers: int) -> dict:
    """The episode with its live line on stderr, drawn only when stderr is a terminal (as rich
    sees it: TTY_COMPATIBLE=1 or FORCE_COLOR force it): a log file or CI output gets no
    carriage-return redraws, and stdout stays the summary's (or the JSON's) alone."""
    from rich.console import Console  # noqa: PLC0415

    from knifegrip.episode import run_scenario  # noqa: PLC0415
    from knifegrip.progress import LiveProgress  # noqa: PLC0415

    console = Console(stderr=True)
    if not console.is_terminal:
        return run_scenario(scenario, out, view_speed=view_speed, workers=workers)
    with LiveProgress(console) as live:
        return run_scenario(scenario, out, observer=live, view_speed=view_speed, workers=workers)


RUN_FLAGS = {"knife": "knife", "mu": "mu", "mu_board": "mu_board", "eta": "eta", "seed": "seed",
             "phases": "phases", "squeeze": "squeeze_N", "knife_yaw": "knife_yaw_deg",
             "knife_offset": "knife_offset_m", "tip_slip_limit": "limits.tip_slip_m",
             "video": "outputs.video", "camera": "outputs.camera", "disturbance": "disturbance"}
"""`knifegrip run` flag (argparse dest) -> the scenario key it overrides."""


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The scenario of --config (or the defaults) with every given flag and --set applied."""
    base = load_scenario(args.config) if args.config else Scenario()
    changes: dict[str, object] = {key: getattr(args, dest) for dest, key in RUN_FLAGS.items()
                                  if getattr(args, dest) is not None}
    if "knife" in changes:
        changes["knife"] = _absolute_knife_file(str(changes["knife"]))
    changes.update(parse_assignment(item) for item in args.set)
    return override(base, changes, source="command line") if changes else base


def _absolute_knife_file(knife: str) -> str:
    """A knife file's absolute path (the report then reruns from any directory); names unchanged."""
    path = Path(knife)
    return str(path.resolve()) if knife.lower().endswith(".toml") or path.is_file() else knife


def plot(args: argparse.Namespace) -> int:
    """Regenerate the plots and report.html of a run directory from its time series."""
    from knifegrip.report.outputs import regenerate  # noqa: PLC0415

    written = regenerate(Path(args.dir))
    if not args.quiet:
        print(f"wrote {args.dir}/: " + ", ".join(p.name for p in written))
    return 0


def sweep(args: argparse.Namespace) -> int:
    """The runs of a sweep file, each stored in the database as it finishes (exit 130 on Ctrl-C)."""
    from knifegrip.sweep.plan import plan_sweep  # noqa: PLC0415
    from knifegrip.sweep.runner import make_backend, run_sweep  # noqa: PLC0415
    from knifegrip.sweep.spec import load_sweep  # noqa: PLC0415
    from knifegrip.sweep.store import ResultStore  # noqa: PLC0415

    spec = load_sweep(args.config)
    planned = plan_sweep(spec, runs=args.runs)
    backend = make_backend(args.backend, workers=args.workers, address=args.address)
    with ResultStore(args.out) as store:
        tally = run_sweep(planned, store, backend, resume=args.resume, quiet=args.quiet)
        store.set_meta({"sweep_file": str(args.config), "sweep_text": Path(args.config).read_text(),
                        "seed": str(spec.seed), "planned_runs": str(len(planned))})
    done = ", ".join(f"{n} {status}" for status, n in sorted(tally.counts.items())) or "nothing to run"
    if tally.interrupted:
        print(f"interrupted: {done} stored in {args.out}; --resume runs the rest", file=sys.stderr)
        return 130
    if not args.quiet:
        print(f"{tally.planned} runs planned, {tally.skipped} already stored; {done}; wrote {args.out}")
    return 0


def summarize(args: argparse.Namespace) -> int:
    """summary.md, heat maps, runs.csv and runs.parquet of a sweep database."""
    from knifegrip.sweep.summary import summarize as write_summary  # noqa: PLC0415

    db = Path(args.db)
    out = Path(args.out) if args.out else db.with_name(f"{db.stem}_summary")
    files = write_summary(db, out)
    print(f"wrote {out}/: " + ", ".join(p.name for p in files))
    return 0
