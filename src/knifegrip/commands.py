"""What each `knifegrip` sub-command does (the parser lives in `knifegrip.cli`)."""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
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
    handlers = {"knives": knives, "scene": scene, "run": run}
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


def _render(model: mujoco.MjModel, data: mujoco.MjData, path: Path, camera: str) -> None:
    try:
        renderer = mujoco.Renderer(model, height=720, width=960)
    except Exception as err:  # no GL context: say so in one sentence
        raise InputError(
            f"cannot render offscreen ({err}); set MUJOCO_GL=egl or MUJOCO_GL=osmesa"
        ) from err
    from PIL import Image  # noqa: PLC0415

    try:
        renderer.update_scene(data, camera=camera)
    except Exception as err:
        names = [model.camera(i).name for i in range(model.ncam)]
        raise InputError(f"unknown camera {camera!r}; the scene has {names}") from err
    Image.fromarray(renderer.render()).save(path)
    renderer.close()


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
        _render(built.model, data, Path(args.render), args.camera)
        print(f"wrote {args.render}")
    if args.view:
        _view(built.model, data)
    if not (args.export or args.render or args.view):
        m = built.model
        print(f"scene {built.spec.modelname}: nq {m.nq}, nv {m.nv}, nu {m.nu}, "
              f"{m.nbody} bodies, {m.ngeom} geoms; use --export, --render or --view")
    return 0


def _view(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    import os  # noqa: PLC0415

    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY") and not os.environ.get(
        "WAYLAND_DISPLAY"
    ):
        raise InputError("--view needs a display (DISPLAY is not set); use --render for a picture")
    import mujoco.viewer  # noqa: PLC0415

    mujoco.viewer.launch(model, data)


def run(args: argparse.Namespace) -> int:
    """The default episode. Until the pivot exists it builds the scene, lets the knife settle
    under the held robot and writes the scene, a picture and a report."""
    from knifegrip.sim.scene import SceneConfig, compile_scene  # noqa: PLC0415
    from knifegrip.sim.settle import hold_and_settle  # noqa: PLC0415
    from knifegrip.sim.wiring import wire  # noqa: PLC0415

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    knife = resolve_knife(args.knife)
    contact = _contact(args)
    start = time.perf_counter()
    built = compile_scene(SceneConfig(knife=knife, contact=contact))
    data = built.make_data()
    settle = hold_and_settle(built, data, wire(built), duration=0.5)
    wall = time.perf_counter() - start
    below = float(built.model.body_subtreemass[built.model.body("ft_sensor").id])
    weight = below * float(np.linalg.norm(built.model.opt.gravity))
    report = {
        "success": bool(settle.knife_motion_m < 1e-3 and settle.warnings == 0),
        "reason": "scene built and knife settled (the pivot and grasp phases are not implemented yet)",
        "phases": [
            {"name": "settle", "success": settle.knife_motion_m < 1e-3, "t_start": 0.0,
             "t_end": settle.duration_s, "reason": ""},
        ],
        "metrics": {
            "settle_knife_motion_m": settle.knife_motion_m,
            "settle_knife_rotation_deg": settle.knife_rotation_deg,
            "ft_static_force_N": settle.ft_force_world.tolist(),
            "ft_static_relative_error": abs(settle.ft_force_world[2] - weight) / weight,
            "point_on_board": built.placement.point_on_board,
            "mujoco_warnings": settle.warnings,
        },
        "knife": knife_summary(knife),
        "params": {"mu": contact.mu, "mu_board": contact.mu_board, "eta": contact.eta,
                   "seed": args.seed},
        "timing": {"wall_s": wall, "sim_s": float(data.time),
                   "realtime_factor": float(data.time) / wall if wall > 0 else None},
        "versions": {"knifegrip": __version__, "mujoco": mujoco.__version__,
                     "python": platform.python_version(), "platform": platform.platform()},
    }
    (out / "report.json").write_text(json.dumps(report, indent=2))
    (out / "scene.xml").write_text(built.spec.to_xml())
    try:
        _render(built.model, data, out / "scene.png", "overview")
    except InputError as err:
        print(f"knifegrip: note: no picture: {err}", file=sys.stderr)
    print(f"wrote {out}/report.json, scene.xml, scene.png")
    return 0 if report["success"] else 1
