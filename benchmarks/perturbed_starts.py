"""Each built-in knife's whole episode from perturbed starts: does a pass survive a small change of pose?

    .venv/bin/python benchmarks/perturbed_starts.py [--knives chef,paring] [--draws 5] [--offset-mm 1]
        [--yaw-deg 3] [--phases all|pivot] [--seed 2026] [--workers 2]

For every knife, the default start and `--draws` seeded starts with the knife's initial offset
uniform within ±`--offset-mm` on each board axis and its yaw within ±`--yaw-deg`; each runs the
episode of `knifegrip run` at the defaults (every phase and the disturbance test with
``--phases all``). Prints one markdown row per run and the count of passes; exit 1 if any run
fails.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from knifegrip.geometry import BUILTIN_KNIVES


def one(job: tuple[str, float, float, float, str]) -> tuple:
    knife, yaw, dx, dy, phases = job
    from knifegrip.episode import run_scenario  # noqa: PLC0415 (in the worker)
    from knifegrip.scenario import Scenario  # noqa: PLC0415

    scenario = Scenario.model_validate({"knife": knife, "phases": phases, "knife_yaw_deg": yaw,
                                        "knife_offset_m": [dx, dy], "disturbance": phases == "all"})
    report = run_scenario(scenario)
    return job, report["success"], report["reason"], report["metrics"].get("tip_slip_max_m")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--knives", default=",".join(BUILTIN_KNIVES))
    parser.add_argument("--draws", type=int, default=5)
    parser.add_argument("--offset-mm", type=float, default=1.0)
    parser.add_argument("--yaw-deg", type=float, default=3.0)
    parser.add_argument("--phases", choices=("all", "pivot"), default="all")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--workers", type=int, default=2)
    ns = parser.parse_args()
    rng = np.random.default_rng(ns.seed)
    jobs = []
    for knife in ns.knives.split(","):
        jobs.append((knife, 0.0, 0.0, 0.0, ns.phases))
        for _ in range(ns.draws):
            dx, dy = rng.uniform(-ns.offset_mm, ns.offset_mm, 2) / 1000
            jobs.append((knife, float(rng.uniform(-ns.yaw_deg, ns.yaw_deg)), float(dx), float(dy), ns.phases))
    print("| knife | yaw ° | offset mm | ok | point slip mm | reason |\n|---|---|---|---|---|---|")
    passed = 0
    with ProcessPoolExecutor(ns.workers) as pool:
        for (knife, yaw, dx, dy, _), ok, reason, slip in pool.map(one, jobs):
            passed += ok
            slip_mm = "–" if slip is None else f"{1000 * slip:.2f}"
            print(f"| {knife} | {yaw:+.2f} | {1000 * dx:+.2f}, {1000 * dy:+.2f} | {'✓' if ok else '✗'} | {slip_mm} | "
                  f"{reason[:90]} |", flush=True)
    print(f"\n{passed} of {len(jobs)} pass")
    return 0 if passed == len(jobs) else 1


if __name__ == "__main__":
    sys.exit(main())
