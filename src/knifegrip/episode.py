"""One episode from a `Scenario`: build the scene, run the phases, judge, and write the outputs.

`run_scenario` is what `knifegrip run` and sweeps call. Its report is plain JSON data and holds
the resolved scenario, so ``knifegrip run --config DIR/report.json`` repeats the run bit for bit.
What a run writes into its directory::

    report.json       the report (below)
    scenario.toml     the resolved scenario, defaults included (`scenario_to_toml`)
    scene.xml         the compiled scene as MJCF
    timeseries.npz    every control tick (`knifegrip.record.episode_log`; phases = "grasp", "lift"
                      or "all" append phase 2's rows, `knifegrip.record.grasp_timeseries`)
    *.png             the plots (unless outputs.plots is false)
    episode.mp4       the video, if outputs.video (`knifegrip.report.video`)
    final_grasp.png   the final state from outputs.camera, unless outputs.html is false
    report.html       one self-contained page of all of the above, unless outputs.html is false

Report keys: success, reason, sensing (the sensor-model profile and, unless "ideal", its resolved
numbers), failure_phase (the phase that ended a failed episode, "invariants"
when phase 1 ran but failed the judge), phases [{name, success, t_start, t_end, reason}], metrics, knife,
params, scenario, timing {wall_s (the episode, phase 2 included), sim_s, realtime_factor[, disturbance_wall_s, video_wall_s]}, versions
(`versions()`, with the platform fingerprint), outputs,
final_grasp (with outputs.html); phase 1 adds pinch and squeeze_window.
"""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path

import mujoco
import numpy as np

from knifegrip import __version__
from knifegrip.control.sensor_models import SensorModelSettings
from knifegrip.geometry import mass_properties
from knifegrip.phases.machine import TickObserver
from knifegrip.phases.observers import fan_out
from knifegrip.provenance import fingerprint_id, platform_fingerprint
from knifegrip.record.episode_log import EpisodeLog
from knifegrip.report.grasp_report import judge_grasp
from knifegrip.report.knife_summary import knife_summary
from knifegrip.report.outputs import RunOutputs, finish_plots, start_plots
from knifegrip.scenario import Scenario, scenario_to_toml
from knifegrip.world.scene import Scene, compile_scene

TIMING_KEYS = ("timing",)
"""Report keys that measure the machine, not the episode (they differ between identical runs)."""


def versions() -> dict:
    """The software the run used, and the platform fingerprint its bits depend on
    (`knifegrip.provenance`: BLAS kernels, the CPU numba compiles for, library versions) with its
    id. On one machine a rerun has the same fingerprint, so it stays in the part of the report a
    rerun must reproduce (not in `TIMING_KEYS`): a rerun elsewhere differs there first."""
    fingerprint = platform_fingerprint()
    return {"knifegrip": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
            "python": platform.python_version(), "platform": platform.platform(),
            "platform_fingerprint": fingerprint, "platform_fingerprint_id": fingerprint_id(fingerprint)}


def run_scenario(scenario: Scenario, out: Path | None = None, *, observer: TickObserver | None = None,
                 view_speed: float | None = None, workers: int = 1) -> dict:
    """Run the episode of `scenario` and return its report (see the module docstring).

    Args:
        out: the directory to write into (created); None renders and writes nothing (sweeps).
        observer: called every control tick of phase 1 (`knifegrip.phases.machine.TickObserver`),
            beside the video and the viewer; it only reads.
        view_speed: play the episode live in MuJoCo's viewer at this multiple of real time and
            wait for its window to be closed before returning; None (default): no viewer. Not a
            scenario field, so a rerun from a report never opens a window.
        workers: processes the disturbance test forks to run its directions in parallel
            (`knifegrip.fork_map.available_cores()` for all this process may use); its
            result does not depend on it, so it is not a scenario field either.

    Never raises for a failed grasp: ``report["success"]`` is False and ``"reason"`` says why.

    Raises:
        InputError: a knife file that cannot be read, an input the scene rejects, no display for
            the viewer, no offscreen rendering for the video (all before the episode starts).
    """
    built = compile_scene(scenario.scene_config())
    params = {"mu": scenario.mu, "mu_board": scenario.mu_board, "eta": scenario.eta, "seed": scenario.seed,
              "knife_yaw_deg": scenario.knife_yaw_deg, "knife_offset_m": list(scenario.knife_offset_m),
              "squeeze_N": scenario.squeeze_N, "phases": scenario.phases}
    with RunOutputs(built.model, out, scenario.outputs, view_speed=view_speed) as outputs:
        if scenario.phases == "settle":
            settle = _settle_report(built, params, outputs.observer, scenario.sensing.to_settings(), scenario.seed)
            report, log, meta = settle, None, None
        else:
            report, log, meta = _pivot_report(built, scenario, params, fan_out(observer, outputs.observer), workers)
        report["sensing"] = scenario.sensing.to_settings().resolved()
        report["scenario"] = scenario.model_dump(mode="json")
        report["versions"] = versions()
        report["outputs"] = ["report.json", "scenario.toml", "scene.xml"]
        if out is not None:
            out = Path(out)
            out.mkdir(parents=True, exist_ok=True)
            plots = None
            if log is not None:
                log.save(out / "timeseries.npz", meta=meta)
                report["outputs"].append("timeseries.npz")
                if scenario.outputs.plots:  # drawn in a process of their own, beside the final picture
                    plots = start_plots(out)
            outputs.finish(report)
            if plots is not None:
                report["outputs"] += finish_plots(plots)
        report = json.loads(json.dumps(report, default=_json_default))
        if out is not None:
            (out / "report.json").write_text(json.dumps(report, indent=2))
            (out / "scenario.toml").write_text(scenario_to_toml(scenario))
            (out / "scene.xml").write_text(built.spec.to_xml())
            outputs.write_html(report)
    return report


def _json_default(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _timing(wall_s: float, sim_s: float) -> dict:
    return {"wall_s": wall_s, "sim_s": sim_s, "realtime_factor": sim_s / wall_s if wall_s > 0 else None}


def _last_failed(records) -> str:
    """The last failed phase; "invariants" when every phase ran (the judge failed them)."""
    failed = [p.name for p in records if not p.success]
    return failed[-1] if failed else "invariants"


def _pivot_report(built: Scene, scenario: Scenario, params: dict,
                  observer: TickObserver | None, workers: int = 1) -> tuple[dict, EpisodeLog, dict]:
    from knifegrip.report.pivot_report import judge, pivot_metrics  # noqa: PLC0415
    from knifegrip.phases.pivot_run import run_pivot  # noqa: PLC0415

    knife = built.config.knife
    result = run_pivot(built, scenario.pivot_settings(), observer=observer)
    metrics = pivot_metrics(result)
    success, reason = judge(result, metrics, scenario.limits.to_limits())
    records = list(result.phases)
    # The phase that ended the episode: the judge's invariants when phase 1 ran to its end but
    # failed them (phase 2 still runs on such a pivot, and its undone release attempt also fails).
    failure_phase = None if success else _last_failed(result.phases)
    phase2 = None
    log = result.log
    meta_extra: dict = {}
    wall_s, search_s = result.wall_s, 0.0
    if scenario.phases in PHASE2_STOPS and result.success:
        from knifegrip.phases.grasp_run import run_power_grasp  # noqa: PLC0415

        start = time.perf_counter()
        grasp = run_power_grasp(built, result, scenario.grasp.to_settings(), observer=observer,
                                stop_after=PHASE2_STOPS[scenario.phases])
        wall_s += time.perf_counter() - start
        records += grasp.phases
        from knifegrip.record.grasp_timeseries import merge_logs  # noqa: PLC0415

        log = merge_logs(result.log, grasp.log, grasp.log.link_names, mass_properties(knife).com)
        meta_extra["link_names"] = grasp.log.link_names
        phase2 = {"success": grasp.success, "reason": grasp.reason, "grasp_type": grasp.grasp_type,
                  "release_attempt": grasp.release_attempt, **grasp.metrics}
        if success and not grasp.success:
            success, reason = False, f"phase 2: {grasp.reason}"
            failure_phase = _last_failed(grasp.phases)
        weight = mass_properties(knife).mass * float(np.linalg.norm(built.model.opt.gravity))
        grasp_limits = scenario.limits.to_grasp_limits()
        if grasp.success and scenario.disturbance and scenario.phases == "all":
            from knifegrip.phases.disturbance import disturbance_limits, targets_for  # noqa: PLC0415

            start = time.perf_counter()
            targets = targets_for(*grasp_limits.disturbance_targets(weight))
            phase2.update(disturbance_limits(grasp.episode, targets, workers=workers))
            search_s = time.perf_counter() - start
        if success and grasp.success:
            # the power grasp's criteria on the grasp the phases formed (report/grasp_report.py)
            ok, why, at = judge_grasp(phase2, weight, grasp_limits)
            if not ok:
                success, reason, failure_phase = False, f"phase 2: {why}", at
                phase2["success"], phase2["reason"] = False, why
            else:
                reason = f"phases 1 and 2 completed ({grasp.grasp_type} grasp): every invariant and criterion held"
        result.sim_s = float(result.extra["state"]["data"].time)
    phases = [{"name": p.name, "success": p.success, "t_start": p.t_start, "t_end": p.t_end, "reason": p.reason}
              for p in records]
    meta = {"knife": knife.name, "p0": result.p0.tolist(), "params": params, **meta_extra}
    window, strength = result.extra.get("window"), result.extra.get("strength")
    report = {
        "success": success,
        "reason": reason,
        "failure_phase": failure_phase,
        "phases": phases,
        "metrics": metrics,
        "knife": knife_summary(knife),
        "params": params,
        "pinch": result.plan.summary() if result.plan else None,
        "squeeze_window": None if window is None else {
            "f_min_N": window.f_min, "f_max_N": window.f_max, "feasible": window.feasible, "reason": window.reason,
            "lower_limit": window.lower_limit, "upper_limit": window.upper_limit,
            "paper_model": {"f_min_N": window.paper_f_min, "f_max_N": window.paper_f_max, "feasible": window.paper_feasible},
            "hand_strength": None if strength is None else {
                "f_max_N": strength.force, "finger": strength.finger, "motor": strength.motor}},
        "timing": _timing(wall_s, result.sim_s) | ({"disturbance_wall_s": search_s} if search_s else {}),
    }
    if phase2 is not None:
        report["phase2"] = phase2
    # issue 4's names are always there; null for a phase that did not run (or failed before it)
    metrics.update({k: (phase2 or {}).get(k) for k in PHASE2_METRICS})
    return report, log, meta


PHASE2_STOPS = {"grasp": "grasp", "lift": "hold", "all": "hold"}
"""`Scenario.phases` values that run phase 2, and where `run_power_grasp` stops for each."""


PHASE2_METRICS = ("grasp_type", "power_grasp_links", "phase2_knife_motion_m", "phase2_knife_motion_deg",
                  "lift_height_m", "hold_drift_m", "hold_drift_deg", "present_pose_error_deg", "disturbance_limits",
                  "phase2_mujoco_warnings")
"""Phase-2 results copied from `report["phase2"]` into `report["metrics"]` (the names of issue 4)."""


def _settle_report(built: Scene, params: dict, observer: TickObserver | None,
                   sensing: SensorModelSettings | None = None, seed: int = 0) -> dict:
    from knifegrip.phases.settle import hold_and_settle  # noqa: PLC0415
    from knifegrip.control.wiring import wire  # noqa: PLC0415

    start = time.perf_counter()
    data = built.make_data()
    settle = hold_and_settle(built, data, wire(built, sensing, seed), duration=0.5, observer=observer)
    wall = time.perf_counter() - start
    below = float(built.model.body_subtreemass[built.model.body("ft_sensor").id])
    weight = below * float(np.linalg.norm(built.model.opt.gravity))
    ok = bool(settle.knife_motion_m < 1e-3 and settle.warnings == 0)
    return {
        "success": ok,
        "reason": "knife settled under the held robot" if ok else "the knife did not settle",
        "failure_phase": None if ok else "settle",
        "phases": [{"name": "settle", "success": ok, "t_start": 0.0, "t_end": settle.duration_s, "reason": ""}],
        "metrics": {
            "settle_knife_motion_m": settle.knife_motion_m,
            "settle_knife_rotation_deg": settle.knife_rotation_deg,
            "ft_static_force_N": settle.ft_force_world.tolist(),
            "ft_static_relative_error": abs(settle.ft_force_world[2] - weight) / weight,
            "point_on_board": built.placement.point_on_board,
            "mujoco_warnings": settle.warnings,
        },
        "knife": knife_summary(built.config.knife),
        "params": params,
        "timing": _timing(wall, float(data.time)),
    }


__all__ = ["TIMING_KEYS", "run_scenario", "versions"]
