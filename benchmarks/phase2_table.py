"""Phase 2 (issue 4) for every built-in knife at the defaults and the chef at μ = 0.5 and 2.

    .venv/bin/python benchmarks/phase2_table.py [--set KEY=VALUE ...] [--workers N] [CASE ...] > table.md

A CASE is ``knife:mu`` (e.g. ``chef:2``); without any, the issue's nine cases. ``--set`` changes
a scenario field by its dotted key for every case (``--set pivot.pinch_family=palm``). Each runs the whole
episode of `knifegrip run --knife K --mu M` (all phases, the disturbance test, no files written) on
two workers and prints one markdown table of issue 4's metrics, with the disturbance limits below
their targets (the scenario's `limits`: m‖g‖ for forces, m‖g‖ × 0.05 m for torques), the disturbance
trials whose simulation diverged and any MuJoCo warning of phase 2 named in the last column.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor

from knifegrip.scenario import parse_assignment

CASES = ("chef:1", "santoku:1", "paring:1", "utility:1", "bread:1", "cleaver:1", "nakiri:1", "chef:0.5", "chef:2")
FORCES = ("+x_N", "-x_N", "+y_N", "-y_N", "+z_N", "-z_N")
TORQUES = ("+rx_Nm", "-rx_Nm", "+ry_Nm", "-ry_Nm", "+rz_Nm", "-rz_Nm")


def one(case: str, changes: dict | None = None) -> dict:
    from knifegrip.episode import run_scenario  # noqa: PLC0415 (in the worker)
    from knifegrip.scenario import Scenario, override  # noqa: PLC0415

    knife, mu = case.split(":")
    scenario = override(Scenario(knife=knife, mu=float(mu), phases="all", disturbance=True), changes or {})
    return run_scenario(scenario, out=None)


def _mm_deg(m: dict, prefix: str) -> str:
    a, b = m.get(f"{prefix}_knife_motion_m"), m.get(f"{prefix}_knife_motion_deg")
    return "–" if a is None else f"{1000 * a:.1f} / {b:.1f}"


def row(case: str, report: dict) -> str:
    from knifegrip.report.grasp_report import knife_weight  # noqa: PLC0415
    from knifegrip.report.thresholds import grasp_limits_of  # noqa: PLC0415

    m, p2 = report["metrics"], report.get("phase2") or {}
    force_goal, torque_goal = grasp_limits_of(report).disturbance_targets(knife_weight(report))
    limits = m.get("disturbance_limits") or {}
    below = [k for k in FORCES if limits.get(k) is not None and limits[k] < force_goal]
    below += [k for k in TORQUES if limits.get(k) is not None and limits[k] < torque_goal]
    below += [f"diverged: {d} {v:g}" for d, v in p2.get("disturbance_unstable_trials") or []]
    if p2.get("phase2_mujoco_warnings"):
        below.append(f"{p2['phase2_mujoco_warnings']} MuJoCo warnings")

    def num(key: str, scale: float = 1.0, fmt: str = ".0f") -> str:
        v = m.get(key)
        return "–" if v is None else format(scale * v, fmt)

    links = " ".join(m.get("power_grasp_links") or []) or "–"
    forces = " ".join(f"{limits[k]:.2f}" for k in FORCES if k in limits) or "–"
    torques = " ".join(f"{limits[k]:.3f}" for k in TORQUES if k in limits) or "–"
    drift = "–" if m.get("hold_drift_m") is None else f"{1000 * m['hold_drift_m']:.2f} / {m['hold_drift_deg']:.2f}"
    verdict = "✓" if report["success"] else f"✗ {report['failure_phase']}: {report['reason'][:70]}"
    motions = " · ".join(_mm_deg(p2, k) for k in ("wrap", "release", "tighten"))
    return (f"| {case} | {verdict} | {m.get('grasp_type') or '–'} | {links} | {motions} | "
            f"{_mm_deg(m, 'phase2')} | {num('lift_height_m', 1000)} | {num('present_pose_error_deg', 1, '.1f')} | "
            f"{drift} | {forces} | {torques} | {' '.join(below)} |")


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("cases", nargs="*", metavar="CASE", help="knife:mu (default: the issue's nine cases)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="change a scenario field by its dotted key for every case (repeatable)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    args = parser.parse_args(argv)
    changes = dict(parse_assignment(item) for item in args.set)
    cases = args.cases or list(CASES)
    print("| case | ok | grasp | links at end of phase 5 | wrap · release · tighten mm / ° | phase-2 motion mm / ° "
          "| lift mm | pose err ° | hold drift mm / ° | +x −x +y −y +z −z [N] | +rx −rx +ry −ry +rz −rz [N m] "
          "| below target · diverged trials |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    with ProcessPoolExecutor(args.workers) as pool:
        for case, report in zip(cases, pool.map(one, cases, [changes] * len(cases))):
            print(row(case, report), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
