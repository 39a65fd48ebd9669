"""Phase 1 on seeded random kitchen knives at the default parameters: does the strategy generalise?

    .venv/bin/python benchmarks/random_knives.py [--knives 16] [--seed 1000] [--phases all [--disturbance]] > table.md

Each knife is drawn from the ranges of real kitchen knives (../shared/reference/knives.md): steel blade
80-300 mm long, 15-100 mm high, 1.5-6 mm thick, pointed or square tip; handle 90-145 mm long,
18-30 mm high, 12-25 mm thick, oval or box, 600-1400 kg/m³; a draw heavier than 0.45 kg is drawn
again (`MAX_MASS`) from the same generator. Each runs phase 1 once
(μ = 1, μ_board = 0.05, η = 0.005) on two workers. The script prints one markdown table: pass, or
refused before lifting with the strategy's reason, or a controller failure with its reason.
With ``--phases all`` each knife runs the whole episode of `knifegrip run` instead (its knife
written to a knife file), and the table gives issue 4's metrics: the grasp, the phase-2 motion,
the lift, the hold drift, with ``--disturbance`` the smallest disturbance limit over the
knife's weight (forces) and over weight × 0.05 m (torques), and the phase-1 planner's wall time
(`plan_pinch`, a refusal's included).
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from knifegrip.geometry import BladeSpec, HandleSpec, KnifeSpec


MAX_MASS = 0.45
"""Heaviest knife drawn [kg]; heavier draws are drawn again."""


def random_knife(seed: int) -> KnifeSpec:
    """A kitchen knife drawn from the ranges in the module docstring (redrawn while too heavy)."""
    from knifegrip.geometry import mass_properties  # noqa: PLC0415

    rng = np.random.default_rng(seed)
    while True:
        handle_height, handle_thickness = rng.uniform(0.018, 0.030), rng.uniform(0.012, 0.025)
        spec = KnifeSpec(
            name=f"random-{seed}",
            blade=BladeSpec(length=rng.uniform(0.08, 0.30), height=rng.uniform(0.015, 0.10),
                            thickness=rng.uniform(0.0015, 0.0060), tip=str(rng.choice(["pointed", "square"])),
                            density=7800.0),
            handle=HandleSpec(length=rng.uniform(0.09, 0.145), height=handle_height, thickness=handle_thickness,
                              shape=str(rng.choice(["oval", "box"])), density=rng.uniform(600.0, 1400.0)),
        )
        if mass_properties(spec).mass <= MAX_MASS:
            return spec


def one(seed: int) -> str:
    from knifegrip.geometry import mass_properties  # noqa: PLC0415 (in the worker)
    from knifegrip.report.pivot_report import PivotLimits, judge, pivot_metrics  # noqa: PLC0415
    from knifegrip.phases.pivot_settings import PivotSettings  # noqa: PLC0415
    from knifegrip.phases.pivot_run import run_pivot  # noqa: PLC0415
    from knifegrip.world.scene import SceneConfig, compile_scene  # noqa: PLC0415

    spec = random_knife(seed)
    run = run_pivot(compile_scene(SceneConfig(knife=spec)), PivotSettings())
    m = pivot_metrics(run)
    ok, reason = judge(run, m, PivotLimits())
    b, h = spec.blade, spec.handle
    lo, hi = m["squeeze_window_N"]
    slip = m.get("tip_slip_max_m")
    verdict = "pass" if ok else ("refused" if reason.startswith("refused before lifting") else "**fails**")
    return (f"| {label} | {b.tip} | {h.shape} | {1000 * b.length:.0f} × {1000 * b.height:.0f} | "
            f"{1000 * h.length:.0f} × {1000 * h.height:.0f} × {1000 * h.thickness:.0f} | {mass_properties(spec).mass:.3f} | "
            f"{lo:.2f}–{hi:.2f} | {run.squeeze:.2f} | {'–' if slip is None else f'{1000 * slip:.1f}'} | "
            f"{m['torque_saturation_fraction']:.3f} | {verdict} | {'' if ok else reason[:110]} |")


def timed_planning() -> list[float]:
    """Wall times [s] of every `plan_pinch` call from now on in this process (phase 1's planning,
    refusals included), appended to the returned list: the planner as `pivot_phases` calls it."""
    import time  # noqa: PLC0415 (in the worker)

    import knifegrip.phases.pivot_phases as phases  # noqa: PLC0415

    times: list[float] = []
    plan = getattr(phases.plan_pinch, "__wrapped__", phases.plan_pinch)

    def timed(*args, **kwargs):
        start = time.perf_counter()
        try:
            return plan(*args, **kwargs)
        finally:
            times.append(time.perf_counter() - start)

    timed.__wrapped__ = plan
    phases.plan_pinch = timed
    return times


def one_episode(seed: int, disturbance: bool, pinch_family: str = "auto") -> str:
    """The table row of random knife `seed`'s whole episode (`knife_row`)."""
    return knife_row(random_knife(seed), str(seed), disturbance, pinch_family)


EPISODE_HEADER = ("| {first} | tip | handle | blade [mm] | handle [mm] | pinch | verdict | grasp | phase-2 motion mm / ° "
                  "| lift mm | hold drift mm / ° | least limit / target (force / torque) | planning s | reason |\n"
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
"""The header of `knife_row`'s table, its first column named `first`."""


def knife_row(spec: KnifeSpec, label: str, disturbance: bool, pinch_family: str = "auto") -> str:
    """One markdown row: `spec`'s whole default episode (its knife written to a knife file),
    issue 4's metrics and the planner's wall time; `label` is the row's first cell."""
    import tempfile  # noqa: PLC0415 (in the worker)
    from pathlib import Path  # noqa: PLC0415

    import tomli_w  # noqa: PLC0415

    from knifegrip.episode import run_scenario  # noqa: PLC0415
    from knifegrip.report.grasp_report import GraspLimits, disturbance_minima, knife_weight  # noqa: PLC0415
    from knifegrip.scenario import Scenario  # noqa: PLC0415

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{spec.name}.toml"
        path.write_text(tomli_w.dumps(spec.model_dump(mode="json")))
        scenario = Scenario(knife=str(path), phases="all", disturbance=disturbance, pivot={"pinch_family": pinch_family})
        planning = timed_planning()
        r = run_scenario(scenario, out=None)
    m, b, h = r["metrics"], spec.blade, spec.handle
    weight = knife_weight(r)
    verdict = "pass" if r["success"] else ("refused" if r["reason"].startswith("refused before lifting")
                                           else f"**fails** ({r['failure_phase']})")

    def mm_deg(a: str, b: str) -> str:
        return "–" if m.get(a) is None else f"{1000 * m[a]:.1f} / {m[b]:.1f}"

    limits = m.get("disturbance_limits") or {}
    if limits:
        force, torque = disturbance_minima(limits)
        force_goal, torque_goal = GraspLimits().disturbance_targets(weight)
        ratios = f"{force / force_goal:.1f} / {torque / torque_goal:.1f}"
    else:
        ratios = "–"
    lift = "–" if m.get("lift_height_m") is None else f"{1000 * m['lift_height_m']:.0f}"
    return (f"| {label} | {b.tip} | {h.shape} | {1000 * b.length:.0f} × {1000 * b.height:.0f} | "
            f"{1000 * h.length:.0f} × {1000 * h.height:.0f} × {1000 * h.thickness:.0f} | {r['pinch'].get('family', '–') if r.get('pinch') else '–'} | "
            f"{verdict} | {m.get('grasp_type') or '–'} | {mm_deg('phase2_knife_motion_m', 'phase2_knife_motion_deg')} | "
            f"{lift} | {mm_deg('hold_drift_m', 'hold_drift_deg')} | {ratios} | {sum(planning):.1f} | "
            f"{'' if r['success'] else r['reason'][:110]} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--knives", type=int, default=16)
    parser.add_argument("--seed", type=int, default=1000, help="the first knife's seed; the others follow")
    parser.add_argument("--phases", choices=("pivot", "all"), default="pivot",
                        help="phase 1 only (default) or the whole episode")
    parser.add_argument("--disturbance", action="store_true", help="with --phases all: the disturbance test too")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--pinch-family", default="auto", choices=("auto", "search", "palm", "fingers"),
                        help="with --phases all: the scenario's pivot.pinch_family (default auto)")
    args = parser.parse_args()
    seeds = range(args.seed, args.seed + args.knives)
    if args.phases == "all":
        print(EPISODE_HEADER.format(first="seed"))
        jobs, extra = one_episode, [[args.disturbance] * args.knives, [args.pinch_family] * args.knives]
    else:
        print("| seed | tip | handle | blade [mm] | handle [mm] | mass [kg] | window [N] | squeeze [N] | slip [mm] "
              "| saturation | verdict | reason |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        jobs, extra = one, []
    with ProcessPoolExecutor(args.workers) as pool:
        for line in pool.map(jobs, seeds, *extra):
            print(line, flush=True)


if __name__ == "__main__":
    main()
