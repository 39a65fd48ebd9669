"""Phase 1 on seeded random kitchen knives at the default parameters: does the strategy generalise?

    .venv/bin/python benchmarks/random_knives.py [--knives 16] [--seed 1000] > table.md

Each knife is drawn from the ranges of real kitchen knives (../shared/reference/knives.md): steel blade
80-300 mm long, 15-90 mm high, 1.5-3 mm thick, pointed or square tip; handle 90-140 mm long,
18-30 mm high, 12-25 mm thick, oval or box, 600-1400 kg/m³. Each runs phase 1 once
(μ = 1, μ_board = 0.05, η = 0.005) on two workers. The script prints one markdown table: pass, or
refused before lifting with the strategy's reason, or a controller failure with its reason.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from knifegrip.geometry import BladeSpec, HandleSpec, KnifeSpec


def random_knife(seed: int) -> KnifeSpec:
    """A kitchen knife drawn from the ranges in the module docstring."""
    rng = np.random.default_rng(seed)
    handle_height, handle_thickness = rng.uniform(0.018, 0.030), rng.uniform(0.012, 0.025)
    return KnifeSpec(
        name=f"random-{seed}",
        blade=BladeSpec(length=rng.uniform(0.08, 0.30), height=rng.uniform(0.015, 0.09),
                        thickness=rng.uniform(0.0015, 0.0030), tip=str(rng.choice(["pointed", "square"])),
                        density=7800.0),
        handle=HandleSpec(length=rng.uniform(0.09, 0.14), height=handle_height, thickness=handle_thickness,
                          shape=str(rng.choice(["oval", "box"])), density=rng.uniform(600.0, 1400.0)),
    )


def one(seed: int) -> str:
    from knifegrip.geometry import mass_properties  # noqa: PLC0415 (in the worker)
    from knifegrip.report.pivot_report import PivotLimits, judge, pivot_metrics  # noqa: PLC0415
    from knifegrip.sim.pivot_episode import PivotSettings, run_pivot  # noqa: PLC0415
    from knifegrip.sim.scene import SceneConfig, compile_scene  # noqa: PLC0415

    spec = random_knife(seed)
    run = run_pivot(compile_scene(SceneConfig(knife=spec)), PivotSettings())
    m = pivot_metrics(run)
    ok, reason = judge(run, m, PivotLimits())
    b, h = spec.blade, spec.handle
    lo, hi = m["squeeze_window_N"]
    slip = m.get("tip_slip_max_m")
    verdict = "pass" if ok else ("refused" if reason.startswith("refused before lifting") else "**fails**")
    return (f"| {seed} | {b.tip} | {h.shape} | {1000 * b.length:.0f} × {1000 * b.height:.0f} | "
            f"{1000 * h.length:.0f} × {1000 * h.height:.0f} × {1000 * h.thickness:.0f} | {mass_properties(spec).mass:.3f} | "
            f"{lo:.2f}–{hi:.2f} | {run.squeeze:.2f} | {'–' if slip is None else f'{1000 * slip:.1f}'} | "
            f"{m['torque_saturation_fraction']:.3f} | {verdict} | {'' if ok else reason[:110]} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--knives", type=int, default=16)
    parser.add_argument("--seed", type=int, default=1000, help="the first knife's seed; the others follow")
    args = parser.parse_args()
    print("| seed | tip | handle | blade [mm] | handle [mm] | mass [kg] | window [N] | squeeze [N] | slip [mm] "
          "| saturation | verdict | reason |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    with ProcessPoolExecutor(2) as pool:
        for line in pool.map(one, range(args.seed, args.seed + args.knives)):
            print(line, flush=True)


if __name__ == "__main__":
    main()
