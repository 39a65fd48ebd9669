"""One dynamic phase-1 episode with a pinch family from palm_pinch_search.py, and where the handle ends.

    PYTHONPATH=src python benchmarks/palm_pinch_episode.py --knife chef --a -15 --b 10 --c -15 \\
        --fractions 0.15 0.25 [--posture default] [--align]
    PYTHONPATH=src python benchmarks/palm_pinch_episode.py --knife chef --default [--phase2]

Runs `run_pivot` with `PivotSettings.plan_options` set to the family (ℓ and knife directions
from (a, b, c) as in palm_pinch_search.py, posture, the ℓ positions in order), judges it with
the pivot report's limits, and prints, at the end of the episode (the pivot's hold), the
handle's distance to the palm boxes and to the little finger's metacarpal, its tilt out of the
palm plane, heel and butt in the palm frame, and the hand links touching the handle. With
`--phase2` it continues into phase 2 until the grasp is formed (wrap, cage, the paper's release
attempt, tighten) and prints whether the release held and the links touching at the end.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import palm_pinch_search as search  # noqa: E402

from knifegrip.geometry import handle_end, resolve_knife  # noqa: E402
from knifegrip.phases.pivot_run import run_pivot  # noqa: E402
from knifegrip.phases.pivot_settings import PivotSettings  # noqa: E402
from knifegrip.report.pivot_report import judge, pivot_metrics  # noqa: E402
from knifegrip.world.scene import SceneConfig, compile_scene  # noqa: E402


def end_measures(scene, data) -> dict:
    """Handle relative to the palm in the live end state (read only)."""
    m = scene.model
    handle = m.geom("knife_handle").id
    palm = m.body("rh_palm").id
    knife = scene.knife_body_id

    def dist(name: str) -> float:
        return 1000 * float(mujoco.mj_geomDistance(m, data, handle, m.geom(name).id, 0.2, None))

    rp, pp = data.xmat[palm].reshape(3, 3), data.xpos[palm]
    kr, kp = data.xmat[knife].reshape(3, 3), data.xpos[knife]
    ends = np.array([kp, kp + kr @ handle_end(scene.config.knife)])
    touching = sorted({m.geom(int(g)).name for c in data.contact[: data.ncon]
                       for g in (c.geom1, c.geom2) if handle in (c.geom1, c.geom2) and int(g) != handle})
    return {
        "palm_gap_mm": min(dist("rh_C_palm0"), dist("rh_C_palm1")),
        "lfmc_gap_mm": dist("rh_C_lfmetacarpal"),
        "tilt_deg": float(np.degrees(np.arcsin(min(1.0, abs(kr[:, 0] @ rp[:, 1]))))),
        "heel_palm_mm": (1000 * (ends[0] - pp) @ rp).round(1).tolist(),
        "butt_palm_mm": (1000 * (ends[1] - pp) @ rp).round(1).tolist(),
        "handle_touching": touching,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--knife", default="chef")
    ap.add_argument("--default", action="store_true", help="the planner's own family (no plan_options)")
    ap.add_argument("--a", type=float)
    ap.add_argument("--b", type=float)
    ap.add_argument("--c", type=float)
    ap.add_argument("--fractions", type=float, nargs="+")
    ap.add_argument("--posture", default="default", choices=sorted(search.POSTURES))
    ap.add_argument("--align", action="store_true")
    ap.add_argument("--phase2", action="store_true",
                    help="continue with phase 2 up to the formed grasp (run_power_grasp(stop_after='grasp'))")
    args = ap.parse_args()
    options = None
    if not args.default:
        line, point = search.line_and_point(args.a, args.b, args.c)
        options = {"line_in_palm": line, "point_in_palm": point, "posture": search.POSTURES[args.posture],
                   "candidates": tuple(args.fractions), "align_line": args.align}
    scene = compile_scene(SceneConfig(knife=resolve_knife(args.knife)))
    run = run_pivot(scene, PivotSettings(plan_options=options))
    metrics = pivot_metrics(run)
    ok, reason = judge(run, metrics)
    out = {"knife": args.knife, "family": vars(args), "success": run.success, "reason": run.reason,
           "judged_ok": ok, "judge_reason": reason, "wall_s": run.wall_s}
    if run.plan is not None:
        s = run.plan.summary()
        g = run.plan.geometry
        out["plan"] = {**s, "palm_gap_m": g.palm_gap, "tilt_deg": float(np.degrees(g.handle_palm_tilt))}
    keys = ("squeeze_N", "psi_deg", "tip_slip_max_m", "tip_lift_max_m", "f0_min_N", "pinch_contact_lost_s",
            "pivot_angle_final_deg", "pivot_angle_error_deg", "handle_palm_contact", "stopped_at_touch",
            "torque_saturation_fraction", "squeeze_window_N")
    out["metrics"] = {k: metrics.get(k) for k in keys}
    if "state" in run.extra:
        out["end"] = end_measures(scene, run.extra["state"]["data"])
    if args.phase2 and run.success:
        from knifegrip.phases.grasp_settings import GraspSettings
        from knifegrip.phases.grasp_run import run_power_grasp

        grasp = run_power_grasp(scene, run, GraspSettings(), stop_after="grasp")
        out["phase2"] = {"success": grasp.success, "grasp_type": grasp.grasp_type, "reason": grasp.reason,
                         "phases": [[p.name, p.success, p.reason] for p in grasp.phases],
                         "release_attempt": grasp.release_attempt,
                         "power_grasp_links": grasp.metrics.get("power_grasp_links"),
                         "phase2_knife_motion_mm_deg": [1000 * grasp.metrics.get("phase2_knife_motion_m", np.nan),
                                                        grasp.metrics.get("phase2_knife_motion_deg")]}
    print(json.dumps(out, indent=1, default=lambda v: v.tolist() if isinstance(v, np.ndarray) else float(v)))


if __name__ == "__main__":
    main()
