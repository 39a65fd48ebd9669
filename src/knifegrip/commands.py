"""What each `knifegrip` sub-command does (the parser lives in `knifegrip.cli`)."""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from dataclasses import asdict
from pathlib import Path

import mujoco
import numpy as np

from knifegrip import __version__
from knifegrip.errors import InputError
from knifegrip.geometry import (
    KnifeSpec,
    BUILTIN_KNIVES,
    choose_pinch_pair,
    handle_end,
    mass_properties,
    resolve_knife,
)
from knifegrip.sim.contact import ContactSettings


def dispatch(args: argparse.Namespace) -> int:
    handlers = {"knives": knives, "scene": scene, "run": run, "plot": plot}
    return handlers[args.command](args)


def _contact(args: argparse.Namespace) -> ContactSettings:
    given = {k: getattr(args, k) for k in ("mu", "mu_board", "eta") if getattr(args, k) is not None}
    return ContactSettings(**given)


def knife_summary(spec: KnifeSpec) -> dict:
    """Mass properties and the chosen antipodal pinch of one knife, as plain JSON data."""
    props = mass_properties(spec)
    pair = choose_pinch_pair(spec)
    moments, _ = props.principal()
    return {
        "name": spec.name,
        "mass_kg": props.mass,
        "com_m": props.com.tolist(),
        "inertia_kgm2": props.inertia.tolist(),
        "principal_inertia_kgm2": moments.tolist(),
        "antipodal_m": [[*pair.p1.tolist(), 0.0], [*pair.p2.tolist(), 0.0]],
        "handle_end_m": handle_end(spec).tolist(),
        "blade": spec.blade.model_dump(),
        "handle": spec.handle.model_dump(),
    }


def knives(args: argparse.Namespace) -> int:
    specs = [BUILTIN_KNIVES[n] for n in BUILTIN_KNIVES] + [resolve_knife(f) for f in args.file]
    rows = [knife_summary(s) for s in specs]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    from rich.console import Console  # noqa: PLC0415
    from rich.table import Table  # noqa: PLC0415

    table = Table(title="knives (knife frame: x butt->point, y toward the spine, origin at the heel)")
    for col in ("name", "mass [g]", "com [mm]", "principal inertia [kg mm^2]", "pinch p1 / p2 [mm]"):
        table.add_column(col)
    for r in rows:
        mm = lambda v: "(" + ", ".join(f"{1e3 * x:.1f}" for x in v) + ")"  # noqa: E731
        table.add_row(
            r["name"],
            f"{1e3 * r['mass_kg']:.1f}",
            mm(r["com_m"]),
            ", ".join(f"{1e6 * x:.1f}" for x in r["principal_inertia_kgm2"]),
            f"{mm(r['antipodal_m'][0])} / {mm(r['antipodal_m'][1])}",
        )
    Console().print(table)
    return 0


def scene(args: argparse.Namespace) -> int:
    from knifegrip.sim.scene import SceneConfig, compile_scene  # noqa: PLC0415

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

    require_display()
    import mujoco.viewer  # noqa: PLC0415

    mujoco.viewer.launch(model, data)


def run(args: argparse.Namespace) -> int:
    """An episode: phase 1 (approach, pinch, pivot) by default, or only the settling check."""
    from knifegrip.sim.scene import SceneConfig, compile_scene  # noqa: PLC0415

    out = Path(args.out)
    knife = resolve_knife(args.knife)
    contact = _contact(args)
    if args.squeeze is not None and not (np.isfinite(args.squeeze) and args.squeeze > 0):
        raise InputError(f"--squeeze must be a positive force in newtons (got {args.squeeze}).")
    config = SceneConfig(knife=knife, contact=contact, knife_yaw_deg=args.knife_yaw,
                         knife_offset_m=(args.knife_offset[0], args.knife_offset[1]))
    out.mkdir(parents=True, exist_ok=True)
    built = compile_scene(config)
    outputs = _outputs(built, out, args)
    params = {"mu": contact.mu, "mu_board": contact.mu_board, "eta": contact.eta, "seed": args.seed,
              "knife_yaw_deg": args.knife_yaw, "knife_offset_m": list(args.knife_offset),
              "squeeze_N": args.squeeze, "phases": args.phases}
    if args.phases == "settle":
        report = _settle_report(built, knife, params, observer=outputs)
    else:
        report = _pivot_report(built, knife, params, args, out, observer=outputs)
    report["versions"] = {"knifegrip": __version__, "mujoco": mujoco.__version__,
                          "python": platform.python_version(), "platform": platform.platform()}
    outputs.finish(report)
    (out / "report.json").write_text(json.dumps(report, indent=2, default=_json_default))
    (out / "scene.xml").write_text(built.spec.to_xml())
    if args.json:
        print(json.dumps(report, indent=2, default=_json_default))
    elif not args.quiet:
        _print_summary(report, out)
    outputs.close()
    return 0 if report["success"] else 1


def _outputs(built, out: Path, args: argparse.Namespace):
    """The observer and writer of the outputs the `run` flags ask for (report.html always)."""
    from knifegrip.report.outputs import OutputOptions, RunOutputs  # noqa: PLC0415

    return RunOutputs(built.model, out, OutputOptions(video=args.video, camera=args.camera, view=args.view, speed=args.speed))


def plot(args: argparse.Namespace) -> int:
    """Regenerate the plots and report.html of a run directory from its time series."""
    from knifegrip.report.outputs import regenerate  # noqa: PLC0415

    written = regenerate(Path(args.dir))
    if not args.quiet:
        print(f"wrote {args.dir}/: " + ", ".join(p.name for p in written))
    return 0


def _json_default(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _print_summary(report: dict, out: Path) -> None:
    verdict = "success" if report["success"] else "FAILED"
    print(f"{verdict}: {report['reason']}")
    for ph in report["phases"]:
        print(f"  {ph['name']:<9} {ph['t_start']:6.2f} -> {ph['t_end']:6.2f} s  {'ok' if ph['success'] else 'failed: ' + ph['reason']}")
    m = report["metrics"]
    for key in ("tip_slip_max_m", "f0_min_N", "pinch_contact_lost_s", "pivot_angle_error_deg", "handle_palm_contact",
                "force_rms_error_N", "squeeze_N", "squeeze_window_N", "knife_motion_before_pivot_m"):
        if key in m:
            print(f"  {key:<28} {m[key]}")
    t = report["timing"]
    print(f"  {t['sim_s']:.2f} s simulated in {t['wall_s']:.2f} s ({t['realtime_factor']:.2f}x real time)")
    print(f"wrote {out}/: " + ", ".join(report.get("outputs", ["report.json"])))


def _pivot_report(built, knife: KnifeSpec, params: dict, args: argparse.Namespace, out: Path, observer=None) -> dict:
    from knifegrip.report.pivot_report import PivotLimits, judge, pivot_metrics  # noqa: PLC0415
    from knifegrip.report.plots import plot_timeseries  # noqa: PLC0415
    from knifegrip.sim.pivot_episode import PivotSettings, run_pivot  # noqa: PLC0415

    result = run_pivot(built, PivotSettings(squeeze=args.squeeze), observer=observer)
    metrics = pivot_metrics(result)
    limits = PivotLimits(tip_slip_m=args.tip_slip_limit)
    success, reason = judge(result, metrics, limits)
    phases = [{"name": p.name, "success": p.success, "t_start": p.t_start, "t_end": p.t_end, "reason": p.reason}
              for p in result.phases]
    meta = {"knife": knife.name, "p0": result.p0.tolist(), "params": params}
    result.log.save(out / "timeseries.npz", meta=meta)
    plots = [p.name for p in plot_timeseries(result.log.timeseries(meta=meta), out)]
    window = result.extra.get("window")
    return {
        "success": success,
        "reason": reason,
        "phases": phases,
        "metrics": metrics,
        "knife": {**knife_summary(knife), "name": knife.name, "mass_kg": mass_properties(knife).mass},
        "params": params,
        "limits": asdict(limits),
        "pinch": result.plan.summary() if result.plan else None,
        "squeeze_window": None if window is None else {
            "f_min_N": window.f_min, "f_max_N": window.f_max, "feasible": window.feasible, "reason": window.reason,
            "lower_limit": window.lower_limit, "upper_limit": window.upper_limit,
            "paper_model": {"f_min_N": window.paper_f_min, "f_max_N": window.paper_f_max, "feasible": window.paper_feasible}},
        "timing": {"wall_s": result.wall_s, "sim_s": result.sim_s,
                   "realtime_factor": result.sim_s / result.wall_s if result.wall_s > 0 else None},
        "outputs": ["report.json", "timeseries.npz", "scene.xml", *plots],
    }


def _settle_report(built, knife: KnifeSpec, params: dict, observer=None) -> dict:
    from knifegrip.sim.settle import hold_and_settle  # noqa: PLC0415
    from knifegrip.sim.wiring import wire  # noqa: PLC0415

    start = time.perf_counter()
    data = built.make_data()
    settle = hold_and_settle(built, data, wire(built), duration=0.5, observer=observer)
    wall = time.perf_counter() - start
    below = float(built.model.body_subtreemass[built.model.body("ft_sensor").id])
    weight = below * float(np.linalg.norm(built.model.opt.gravity))
    ok = bool(settle.knife_motion_m < 1e-3 and settle.warnings == 0)
    return {
        "success": ok,
        "reason": "knife settled under the held robot" if ok else "the knife did not settle",
        "phases": [{"name": "settle", "success": ok, "t_start": 0.0, "t_end": settle.duration_s, "reason": ""}],
        "metrics": {
            "settle_knife_motion_m": settle.knife_motion_m,
            "settle_knife_rotation_deg": settle.knife_rotation_deg,
            "ft_static_force_N": settle.ft_force_world.tolist(),
            "ft_static_relative_error": abs(settle.ft_force_world[2] - weight) / weight,
            "point_on_board": built.placement.point_on_board,
            "mujoco_warnings": settle.warnings,
        },
        "knife": knife_summary(knife),
        "params": params,
        "timing": {"wall_s": wall, "sim_s": float(data.time), "realtime_factor": float(data.time) / wall if wall > 0 else None},
        "outputs": ["report.json", "scene.xml"],
    }
