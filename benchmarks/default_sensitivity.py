"""Does a default decide a verdict? Each tunable default at ×0.5 and ×1.5, on every built-in knife.

    .venv/bin/python benchmarks/default_sensitivity.py [--workers N] [--knives K ...] [--keys KEY ...] [--write FILE]

A default that no verdict depends on needs no model; one whose ±50 % flips a built-in's verdict must be
derived from one. For every KEY (a scenario field by its dotted key, or a field of the library's
`GraspSettings` that the scenario does not expose, as ``GraspSettings.<field>``) and factor, each
built-in knife runs the whole default episode (all phases, the disturbance test, no files written),
the value scaled and clipped to the range the scenario accepts (the table says where it was
clipped). Printed: per key, the verdicts that differ from the defaults' with the failing phase and
its reason. ``--write FILE`` also writes the table there (docs/default_sensitivity.md).
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

KNIVES = ("chef", "santoku", "paring", "utility", "bread", "cleaver", "nakiri")
KEYS = (
    "grasp.wrap_speed", "grasp.wrap_squeeze_N", "grasp.cage_margin_deg", "grasp.tighten_wrap_torque_Nm",
    "grasp.lift_squeeze_N", "grasp.lift_wrap_torque_Nm", "grasp.lift_duration", "grasp.present_duration",
    "grasp.hold_stiffness_Nm_per_rad", "GraspSettings.seat_speed", "pivot.kappa", "pivot.psi_overshoot_deg",
    "pivot.seat_deg", "pivot.phi_deg", "pivot.steer_ki_per_newton", "timing.t01", "timing.t12",
)  # fmt: skip
FACTORS = (0.5, 1.5)
LIBRARY = "GraspSettings."


def default_of(key: str) -> float:
    """The default value of `key`."""
    from knifegrip.phases.grasp_settings import GraspSettings  # noqa: PLC0415
    from knifegrip.scenario import Scenario  # noqa: PLC0415

    if key.startswith(LIBRARY):
        return float(getattr(GraspSettings(), key.removeprefix(LIBRARY)))
    node = Scenario()
    for part in key.split("."):
        node = getattr(node, part)
    return float(node)


def accepted(key: str, value: float) -> bool:
    """Whether the scenario accepts `value` at `key`."""
    from knifegrip.errors import InputError  # noqa: PLC0415
    from knifegrip.scenario import Scenario, override  # noqa: PLC0415

    try:
        override(Scenario(), {key: value})
    except InputError:
        return False
    return True


def scaled(key: str, factor: float) -> tuple[float, bool]:
    """(`key`'s default × `factor`, or the nearest value to it the scenario accepts, bisected toward
    the default; whether it was clipped)."""
    default = default_of(key)
    value = default * factor
    if key.startswith(LIBRARY) or accepted(key, value):
        return value, False
    ok, bad = default, value
    for _ in range(30):
        mid = 0.5 * (ok + bad)
        ok, bad = (mid, bad) if accepted(key, mid) else (ok, mid)
    return ok, True


def one(knife: str, key: str | None, value: float | None) -> tuple[str, str | None, float | None, dict]:
    """The default episode of `knife` with `key` at `value` (None: the defaults): its verdict."""
    import knifegrip.scenario_sections as sections  # noqa: PLC0415
    from knifegrip.episode import run_scenario  # noqa: PLC0415
    from knifegrip.scenario import Scenario, override  # noqa: PLC0415

    scenario = Scenario(knife=knife, phases="all", disturbance=True)
    if key is not None and key.startswith(LIBRARY):
        sections._GRASP = replace(sections._GRASP, **{key.removeprefix(LIBRARY): value})  # a what-if of this worker
    elif key is not None:
        scenario = override(scenario, {key: value})
    t = time.perf_counter()
    report = run_scenario(scenario, out=None, workers=1)
    verdict = {"success": report["success"], "phase": report.get("failure_phase") or "",
               "reason": report.get("reason", "")[:90], "wall_s": time.perf_counter() - t}
    return knife, key, value, verdict


def table(knives: tuple[str, ...], keys: tuple[str, ...], results: dict) -> str:
    base = {k: results[(k, None, None)] for k in knives}
    failing = [k for k, v in base.items() if not v["success"]]
    lines = [f"At the defaults {len(knives) - len(failing)} of {len(knives)} built-ins pass"
             + (f" ({', '.join(failing)} fail)." if failing else "."), "",
             "| default | value | ×0.5 | ×1.5 |", "|---|---|---|---|"]
    for key in keys:
        cells = []
        for factor in FACTORS:
            value, clipped = scaled(key, factor)
            flips = [f"{k} {'✓' if r['success'] else '✗ ' + r['phase'] + ': ' + r['reason']}"
                     for k in knives for r in [results[(k, key, value)]] if r["success"] != base[k]["success"]]
            passed = sum(results[(k, key, value)]["success"] for k in knives)
            note = f"{value:.4g}{' (clipped)' if clipped else ''}: {passed}/{len(knives)} pass"
            cells.append(note + ("; changed: " + "; ".join(flips) if flips else ", no verdict changes"))
        lines.append(f"| `{key}` | {default_of(key):g} | {cells[0]} | {cells[1]} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--knives", nargs="*", default=list(KNIVES), help="built-in knives (default: all seven)")
    parser.add_argument("--keys", nargs="*", default=list(KEYS), help="defaults to vary (default: the list KEYS)")
    parser.add_argument("--write", metavar="FILE", help="also write the table to FILE")
    args = parser.parse_args(argv)
    knives, keys = tuple(args.knives), tuple(args.keys)
    jobs = [(k, None, None) for k in knives]
    jobs += [(k, key, scaled(key, f)[0]) for key in keys for f in FACTORS for k in knives]
    t0 = time.perf_counter()
    results = {}
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for knife, key, value, verdict in pool.map(one, *zip(*jobs)):
            results[(knife, key, value)] = verdict
            print(f"{knife:8s} {key or 'defaults'} = {value} -> {'ok' if verdict['success'] else verdict['phase'] + ': ' + verdict['reason']} "
                  f"({verdict['wall_s']:.0f} s)", file=sys.stderr, flush=True)
    out = table(knives, keys, results)
    out += f"\n{len(jobs)} episodes in {(time.perf_counter() - t0) / 60:.1f} min on {args.workers} workers.\n"
    print(out)
    if args.write:
        with open(args.write, "w") as f:
            f.write("# Which defaults decide a verdict\n\nWritten by `.venv/bin/python benchmarks/default_sensitivity.py "
                    f"--write {args.write}`: every built-in knife's whole default episode (the disturbance test "
                    "included) with one default at ×0.5 or ×1.5 of its value.\n\n" + out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
