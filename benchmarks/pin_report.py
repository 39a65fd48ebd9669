"""Pin the default chef episode: a SHA-256 of every time-series field and the exact metrics.

    python benchmarks/pin_report.py            # compare the current code with the pin
    python benchmarks/pin_report.py --update   # rewrite tests/data/pinned_chef_report.json

`tests/test_report_pinned.py` runs the same comparison. Regenerate the pin (``--update``) after
a change that is *meant* to change the episode (physics tuning, new phases) and say so in the
commit; a refactor or an optimisation must leave it untouched.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

PIN = Path(__file__).resolve().parents[1] / "tests" / "data" / "pinned_chef_report.json"


def fingerprint() -> dict:
    """Run the default chef episode and return its pinned fingerprint (plain JSON data)."""
    from knifegrip.geometry import resolve_knife
    from knifegrip.report.pivot_report import pivot_metrics
    from knifegrip.phases.pivot_settings import PivotSettings
    from knifegrip.phases.pivot_run import run_pivot
    from knifegrip.world.scene import SceneConfig, compile_scene

    run = run_pivot(compile_scene(SceneConfig(knife=resolve_knife("chef"))), PivotSettings())
    series = run.log.timeseries()
    hashes = {name: hashlib.sha256(np.ascontiguousarray(arr).tobytes()).hexdigest() for name, arr in series.items()}
    metrics = json.loads(json.dumps(pivot_metrics(run), default=_plain))
    phases = [[p.name, p.t_start, p.t_end, p.success, p.reason] for p in run.phases]
    return {"n_ticks": series.n, "success": run.success, "reason": run.reason, "phases": phases,
            "squeeze": run.squeeze, "metrics": metrics, "timeseries_sha256": hashes}


def differences(pinned: dict, now: dict) -> list[str]:
    """One line per pinned entry that differs (time-series fields by name)."""
    out = []
    for key in sorted(set(pinned) | set(now)):
        if key == "timeseries_sha256":
            a, b = pinned.get(key, {}), now.get(key, {})
            out += [f"timeseries field {f!r} differs" for f in sorted(set(a) | set(b)) if a.get(f) != b.get(f)]
        elif _text(pinned.get(key)) != _text(now.get(key)):  # as text: NaN equals NaN
            out.append(f"{key}: pinned {pinned.get(key)!r}, now {now.get(key)!r}")
    return out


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
    parser.add_argument("--update", action="store_true", help=f"rewrite {PIN.name}")
    args = parser.parse_args(argv)
    now = fingerprint()
    if args.update:
        PIN.write_text(json.dumps(now, indent=1, sort_keys=True) + "\n")
        print(f"wrote {PIN}")
        return 0
    diff = differences(json.loads(PIN.read_text()), now)
    print("\n".join(diff) if diff else "the episode matches the pin bit for bit")
    return 1 if diff else 0


if __name__ == "__main__":
    sys.exit(main())
