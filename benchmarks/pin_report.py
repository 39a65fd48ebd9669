"""Pin the default chef phase-1 episode, one pin per platform: every time-series field's SHA-256 and the exact metrics.

    python benchmarks/pin_report.py                        # this platform's episode against the pins
    python benchmarks/pin_report.py --update               # write (or overwrite) this platform's pin
    python benchmarks/pin_report.py --update --reference   # ... and make it the reference pin
    python benchmarks/pin_report.py --json                 # print this platform's episode summary
    python benchmarks/pin_report.py --spread               # measure the spread knifegrip.tolerances covers

A pin, ``tests/data/pins/chef_phase1-<platform id>.json``, holds ``{"platform": the platform
fingerprint (knifegrip.provenance), "episode": fingerprint(), "reference": bool}``. On a platform
that has a pin, the episode must match it bit for bit; on any other, it must have the reference
pin's verdict and every number within `knifegrip.tolerances.EPISODE_TOLERANCES` of it
(``tests/test_report_pinned.py`` runs the same check).

Regenerate the pins after a change that is *meant* to change the episode (physics tuning,
controller gains, new phases) and say so in the commit; a refactor or an optimisation must leave
them untouched. One command per OpenBLAS kernel family; on an x86-64 machine with AVX-512 both
pinned families are at hand (unset OPENBLAS_CORETYPE and OpenBLAS picks SkylakeX there)::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE PYTHONPATH=src python benchmarks/pin_report.py --update --reference
    OPENBLAS_CORETYPE=Haswell OPENBLAS_L2_SIZE=512 PYTHONPATH=src python benchmarks/pin_report.py --update

``--update`` then names the other pins that disagree with the new episode beyond the tolerances:
regenerate them on their platform or delete them. After a change of the episode, run
``--spread`` and check (or re-derive) the tolerances, as docs/reproducibility.md describes.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from knifegrip.provenance import blas_architectures, fingerprint_id, platform_fingerprint
from knifegrip.tolerances import compare_episodes, episode_quantities, tolerance_of

ROOT = Path(__file__).resolve().parents[1]
PINS = ROOT / "tests" / "data" / "pins"
STEM = "chef_phase1"

SPREAD_FAMILIES = ("native", "Haswell", "SkylakeX", "Sandybridge", "Prescott")
"""OpenBLAS kernel families `--spread` runs the episode under: "native" unsets OPENBLAS_CORETYPE
and OPENBLAS_L2_SIZE (OpenBLAS chooses from the CPU), any other name sets OPENBLAS_CORETYPE."""
SPREAD_DRAWS = 8
SPREAD_YAW_DEG = 0.05
"""Largest perturbation of the knife's heading in `--spread` [deg]."""
SPREAD_OFFSET_M = 5e-5
"""Largest perturbation of each of the knife's offsets (x, y) in `--spread` [m]."""


def run_default(*, knife_yaw_deg: float = 0.0, knife_offset_m: tuple[float, float] = (0.0, 0.0)):
    """(scene, run) of the default chef phase-1 episode, or of its knife started at another
    heading [deg] and offset [m]."""
    from knifegrip.geometry import resolve_knife
    from knifegrip.report.pivot_report import pivot_metrics
    from knifegrip.phases.pivot_settings import PivotSettings
    from knifegrip.phases.pivot_run import run_pivot
    from knifegrip.world.scene import SceneConfig, compile_scene

    config = SceneConfig(knife=resolve_knife("chef"), knife_yaw_deg=knife_yaw_deg, knife_offset_m=knife_offset_m)
    scene = compile_scene(config)
    return scene, run_pivot(scene, PivotSettings())


def summarize(run) -> dict:
    """A phase-1 run's summary: verdict, phases, tick count, squeeze, metrics and each time-series
    field's SHA-256 (plain JSON data; the episode summary of `knifegrip.tolerances`)."""
    from knifegrip.report.pivot_report import pivot_metrics

    series = run.log.timeseries()
    hashes = {name: hashlib.sha256(np.ascontiguousarray(arr).tobytes()).hexdigest() for name, arr in series.items()}
    metrics = json.loads(json.dumps(pivot_metrics(run), default=_plain))
    phases = [[p.name, p.t_start, p.t_end, p.success, p.reason] for p in run.phases]
    return {"n_ticks": series.n, "success": run.success, "reason": run.reason, "phases": phases,
            "squeeze": run.squeeze, "metrics": metrics, "timeseries_sha256": hashes}


def fingerprint(*, knife_yaw_deg: float = 0.0, knife_offset_m: tuple[float, float] = (0.0, 0.0)) -> dict:
    """Run the default chef phase-1 episode (`run_default`) and return its summary (`summarize`)."""
    return summarize(run_default(knife_yaw_deg=knife_yaw_deg, knife_offset_m=knife_offset_m)[1])


def differences(pinned: dict, now: dict) -> list[str]:
    """One line per entry of two episode summaries that differs at all (time-series fields by name)."""
    out = []
    for key in sorted(set(pinned) | set(now)):
        if key == "timeseries_sha256":
            a, b = pinned.get(key, {}), now.get(key, {})
            out += [f"timeseries field {f!r} differs" for f in sorted(set(a) | set(b)) if a.get(f) != b.get(f)]
        elif _text(pinned.get(key)) != _text(now.get(key)):  # as text: NaN equals NaN
            out.append(f"{key}: pinned {pinned.get(key)!r}, now {now.get(key)!r}")
    return out


def pin_path(platform_id: str) -> Path:
    return PINS / f"{STEM}-{platform_id}.json"


def load_pins() -> dict[str, dict]:
    """Every pin, by platform id (the id of its ``platform``, whatever the file is called)."""
    pins = [json.loads(p.read_text()) for p in sorted(PINS.glob(f"{STEM}-*.json"))]
    return {fingerprint_id(pin["platform"]): pin for pin in pins}


def reference_pin(pins: dict[str, dict]) -> dict:
    """The one pin marked ``"reference": true``.

    Raises:
        LookupError: none is, or more than one.
    """
    marked = [pin for pin in pins.values() if pin.get("reference")]
    if len(marked) != 1:
        raise LookupError(f"{len(marked)} of the {len(pins)} pins in {PINS} are marked as the reference; "
                          "exactly one must be (pin_report.py --update --reference)")
    return marked[0]


def check(now: dict, platform: dict, pins: dict[str, dict] | None = None) -> tuple[str, list[str]]:
    """Compare an episode summary made on `platform` with the pins: ("bit for bit", differences)
    when a pin was made on this platform, else ("within tolerance of the reference <arch>",
    `compare_episodes` against the reference pin)."""
    pins = load_pins() if pins is None else pins
    own = pins.get(fingerprint_id(platform))
    if own is not None:
        return "bit for bit", differences(own["episode"], now)
    reference = reference_pin(pins)
    families = "/".join(sorted(set(blas_architectures(reference["platform"]).values()) - {None}))
    return f"within tolerance of the reference pin ({families})", compare_episodes(reference["episode"], now)


def update(now: dict, platform: dict, *, reference: bool) -> list[str]:
    """Write this platform's pin (the reference if `reference`, or if its old pin was); return
    a line for each other pin whose episode disagrees with `now` beyond the tolerances."""
    PINS.mkdir(parents=True, exist_ok=True)
    pins = load_pins()
    pid = fingerprint_id(platform)
    keep = reference or bool(pins.get(pid, {}).get("reference"))
    if reference:
        for other_id, pin in pins.items():
            if other_id != pid and pin.get("reference"):
                pin["reference"] = False
                _write(pin_path(other_id), pin)
    _write(pin_path(pid), {"platform": platform, "reference": keep, "episode": now})
    stale = []
    for other_id, pin in pins.items():
        if other_id != pid and (diff := compare_episodes(pin["episode"], now)):
            stale.append(f"{pin_path(other_id).name} disagrees ({len(diff)} quantities, first: {diff[0]}): "
                         "regenerate it on its platform or delete it")
    return stale


def spread(draws: int = SPREAD_DRAWS, seed: int = 0, families: tuple[str, ...] = SPREAD_FAMILIES) -> list[dict]:
    """Episode summaries of `--spread`, each with a "label" and its "kind": the default episode
    under each kernel family (one process each; kind "family"), then in this process the default
    episode and `draws` with the knife's start perturbed uniformly within ±`SPREAD_YAW_DEG` and
    ±`SPREAD_OFFSET_M` in x and y (kind "start")."""
    runs = []
    for family in families:
        env = dict(os.environ)
        if family == "native":
            env.pop("OPENBLAS_CORETYPE", None)
            env.pop("OPENBLAS_L2_SIZE", None)
        else:
            env["OPENBLAS_CORETYPE"] = family
        out = subprocess.run([sys.executable, __file__, "--json"], env=env, check=True, capture_output=True, text=True)
        result = json.loads(out.stdout)
        runs.append({"label": f"{family} ({'/'.join(sorted(set(result['architectures'].values())))})",
                     "kind": "family", **result["episode"]})
    runs.append({"label": "unperturbed, in this process", "kind": "start", **fingerprint()})
    rng = np.random.default_rng(seed)
    for k in range(draws):
        yaw = float(rng.uniform(-SPREAD_YAW_DEG, SPREAD_YAW_DEG))
        offset = (float(rng.uniform(-SPREAD_OFFSET_M, SPREAD_OFFSET_M)), float(rng.uniform(-SPREAD_OFFSET_M, SPREAD_OFFSET_M)))
        runs.append({"kind": "start", "label": f"draw {k}: yaw {yaw:+.4f} deg, offset ({1e3 * offset[0]:+.4f}, {1e3 * offset[1]:+.4f}) mm",
                     **fingerprint(knife_yaw_deg=yaw, knife_offset_m=offset)})
    return runs


def spread_table(runs: list[dict]) -> list[str]:
    """Per numeric quantity of `spread`'s runs: smallest and largest value, their spread (largest -
    smallest) over all runs, over the kernel families alone and over the starts alone, the
    spread relative to the smallest value, the tolerance rule's value (twice the spread, rounded
    up to one significant digit) and the table's tolerance; then the texts and flags that are not
    the same in every run."""
    values: dict[str, list] = {}
    for run in runs:
        for name, value in episode_quantities(run).items():
            values.setdefault(name, []).append(value)
    drawn = [run["kind"] == "start" for run in runs]
    lines = [f"{'quantity':40s} {'min':>13s} {'max':>13s} {'spread':>9s} {'families':>9s} {'starts':>9s} "
             f"{'rel':>8s} {'2x, up':>8s}  table"]
    varying = []
    for name, vals in values.items():
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            if len({_text(v) for v in vals}) > 1:
                varying.append(f"{name}: {sorted({_text(v) for v in vals})}")
            continue
        numbers = [float(v) for v in vals]
        families = [v for v, d in zip(numbers, drawn) if not d]
        starts = [v for v, d in zip(numbers, drawn) if d]
        lo, hi = min(numbers), max(numbers)
        rel = (hi - lo) / abs(lo) if lo else (math.inf if hi != lo else 0.0)
        tol = tolerance_of(name)
        table = "none" if tol is None else f"abs {tol.abs:g} rel {tol.rel:g} {tol.unit}"
        lines.append(f"{name:40s} {lo:13.8g} {hi:13.8g} {hi - lo:9.3g} {max(families) - min(families):9.3g} "
                     f"{max(starts) - min(starts):9.3g} {rel:8.2g} {round_up(2 * (hi - lo)):8.2g}  {table}")
    return lines + (["not the same in every run:", *varying] if varying else ["texts and flags: the same in every run"])


def round_up(x: float) -> float:
    """`x` rounded up to one significant digit (0 for 0): 0.000227 -> 0.0003, 166 -> 200."""
    if x <= 0:
        return 0.0
    power = 10.0 ** math.floor(math.log10(x))
    return math.ceil(x / power * (1 - 1e-12)) * power


def _write(path: Path, pin: dict) -> None:
    path.write_text(json.dumps(pin, indent=1, sort_keys=True) + "\n")


def _text(value) -> str:
    return json.dumps(value, sort_keys=True)


def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--update", action="store_true", help="write (or overwrite) this platform's pin")
    mode.add_argument("--json", action="store_true", help="print this platform's episode summary and fingerprint")
    mode.add_argument("--spread", action="store_true", help="measure the spread the tolerances must cover")
    parser.add_argument("--reference", action="store_true", help="with --update: make this platform's pin the reference")
    parser.add_argument("--draws", type=int, default=SPREAD_DRAWS, help="--spread: perturbed starts (default %(default)s)")
    parser.add_argument("--seed", type=int, default=0, help="--spread: seed of the perturbations (default 0)")
    parser.add_argument("--save", metavar="F.json", help="--spread: also write every run's summary to F.json")
    args = parser.parse_args(argv)
    if args.reference and not args.update:
        parser.error("--reference needs --update")
    if args.spread:
        runs = spread(args.draws, args.seed)
        if args.save:
            Path(args.save).write_text(json.dumps(runs, indent=1) + "\n")
        print("\n".join(["runs:", *(f"  {r['label']}" for r in runs), *spread_table(runs)]))
        return 0
    platform, now = platform_fingerprint(), fingerprint()
    if args.json:
        print(json.dumps({"platform_id": fingerprint_id(platform), "architectures": blas_architectures(platform),
                          "platform": platform, "episode": now}, indent=1))
        return 0
    if args.update:
        stale = update(now, platform, reference=args.reference)
        print(f"wrote {pin_path(fingerprint_id(platform))} ({blas_architectures(platform)})")
        print("\n".join(stale) if stale else "every other pin agrees with it within the tolerances")
        return 0
    how, diff = check(now, platform)
    print("\n".join(diff) if diff else f"the episode matches the pins {how}")
    return 1 if diff else 0


if __name__ == "__main__":
    sys.exit(main())
