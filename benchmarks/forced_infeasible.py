"""Check the feasibility verdicts of a sweep: rerun refused scenarios with the squeeze forced.

    .venv/bin/python benchmarks/forced_infeasible.py results/paper_ranges.db [--runs 20] > forced.md

Takes the first `--runs` runs (in run order) that the strategy refused before lifting, and runs
each again with ``squeeze_N`` set, so the episode cannot refuse: to the middle (geometric mean) of
the paper's own window when that is open, else to 3 N (a typical pinch of the built-in knives).
A verdict is confirmed when the forced run fails. Two workers; prints one markdown table.
"""

from __future__ import annotations

import argparse
import json
import math
import sqlite3
from concurrent.futures import ProcessPoolExecutor

FALLBACK_SQUEEZE_N = 3.0


def forced_squeeze(report: dict) -> float:
    """The squeeze to force [N]: the paper model's window middle, or the fallback."""
    paper = (report.get("squeeze_window") or {}).get("paper_model") or {}
    lo, hi = paper.get("f_min_N"), paper.get("f_max_N")
    if paper.get("feasible") and lo and hi and lo > 0 and math.isfinite(hi):
        return math.sqrt(lo * hi)
    return FALLBACK_SQUEEZE_N


def rerun(job: tuple[str, dict, float]) -> dict:
    run_id, scenario, squeeze = job
    from knifegrip.episode import run_scenario  # noqa: PLC0415 (in the worker)
    from knifegrip.scenario import scenario_from_mapping  # noqa: PLC0415

    report = run_scenario(scenario_from_mapping({**scenario, "squeeze_N": squeeze}), out=None)
    return {"run_id": run_id, "scenario": scenario, "squeeze": squeeze,
            "success": report["success"], "reason": report["reason"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("db")
    parser.add_argument("--runs", type=int, default=20)
    args = parser.parse_args()
    rows = sqlite3.connect(args.db).execute(
        "select run_id, scenario_json, report_json, reason from runs "
        "where reason like 'refused before lifting%' order by run_index limit ?", (args.runs,)).fetchall()
    jobs = [(rid, json.loads(sc), forced_squeeze(json.loads(rep))) for rid, sc, rep, _ in rows]
    reasons = {rid: reason for rid, _, _, reason in rows}
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(rerun, jobs))
    print("| run | knife | μ | μ_board | η | refused because | forced F [N] | forced outcome |")
    print("|---|---|---|---|---|---|---|---|")
    for r in results:
        s = r["scenario"]
        outcome = "**succeeded** (verdict wrong)" if r["success"] else f"failed: {r['reason']}"
        print(f"| {r['run_id']} | {s['knife']} | {s['mu']:.2f} | {s['mu_board']:.3f} | {s['eta']:.4f} | "
              f"{reasons[r['run_id']][len('refused before lifting: '):][:90]} | {r['squeeze']:.2f} | {outcome[:80]} |")
    wrong = sum(r["success"] for r in results)
    print(f"\n{len(results)} refused runs forced: {len(results) - wrong} failed (verdict confirmed), {wrong} succeeded.")


if __name__ == "__main__":
    main()
