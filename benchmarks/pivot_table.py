"""Phase-1 metrics for every built-in knife at the defaults, and the chef parameter grid.

    .venv/bin/python benchmarks/pivot_table.py [builtins|grid] > table.md

Prints one markdown table (the closing note of the pivot issue and the README use it).
"""

from __future__ import annotations

import itertools
import sys
from concurrent.futures import ProcessPoolExecutor

from knifegrip.geometry import BUILTIN_KNIVES, resolve_knife
from knifegrip.phases.pivot_run import run_pivot
from knifegrip.phases.pivot_settings import PivotSettings
from knifegrip.report.pivot_report import PivotLimits, judge, pivot_metrics
from knifegrip.world.contact import ContactSettings
from knifegrip.world.scene import SceneConfig, compile_scene


def one(case: tuple[str, float, float, float, float]) -> str:
    knife, mu, mu_board, eta, slip_limit = case
    scene = compile_scene(SceneConfig(knife=resolve_knife(knife), contact=ContactSettings(mu=mu, mu_board=mu_board, eta=eta)))
    run = run_pivot(scene, PivotSettings())
    m = pivot_metrics(run)
    ok, reason = judge(run, m, PivotLimits(tip_slip_m=slip_limit))
    lo, hi = m["squeeze_window_N"]

    def f(key: str, scale: float = 1.0, fmt: str = ".2f") -> str:
        v = m.get(key)
        return "–" if v is None else format(v * scale, fmt)

    return (f"| {knife} | {mu:g} | {mu_board:g} | {eta:g} | {lo:.2f}–{hi:.2f} | {m['squeeze_N']:.2f} | "
            f"{f('tip_slip_max_m', 1000, '.1f')} | {f('f0_min_N')} | {f('pinch_contact_lost_s', 1000, '.0f')} | "
            f"{f('pivot_angle_error_deg', 1, '.1f')} | {m.get('handle_palm_contact', '–')} | {f('force_rms_error_N')} | "
            f"{f('torque_saturation_fraction', 1, '.3f')} | {'pass' if ok else 'fail: ' + reason} |")


def main() -> None:
    which = sys.argv[1] if len(sys.argv) > 1 else "builtins"
    if which == "builtins":
        cases = [(k, 1.0, 0.05, 0.005, 0.005) for k in BUILTIN_KNIVES]
    else:
        cases = [("chef", mu, mb, eta, 0.010) for mu, mb, eta in itertools.product((0.5, 1.0, 2.0), (0.0, 0.1), (0.005, 0.02, 0.05))]
    print("| knife | μ | μ_board | η | window [N] | squeeze [N] | tip slip [mm] | f0 min [N] | contact lost [ms] | ψ error [°] | handle on hand | force RMS err [N] | saturation | verdict |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    with ProcessPoolExecutor(max_workers=2) as pool:
        for row in pool.map(one, cases):
            print(row, flush=True)


if __name__ == "__main__":
    main()
