"""The memory and wall time of whole `knifegrip run`s, as a user starts them.

    PYTHONPATH=src .venv/bin/python benchmarks/run_memory.py [--repeats N] [--json] [-- RUN ARGS...]

Each repeat runs ``python -m knifegrip.cli run --out <fresh dir> --quiet RUN ARGS`` (the defaults:
a full episode with the disturbance test, the plots, report.html and the final picture) in a
process of its own and reports its wall time and the largest resident set of the run's
processes (``getrusage(RUSAGE_CHILDREN).ru_maxrss``: the largest of the run's process and the
processes it started — the picture's, the plots' and the disturbance test's forked workers,
which share the run's pages until they write them — not their sum). Wall time depends on
what else the machine runs; measure on an idle one.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path


def one_run(args: list[str]) -> dict:
    """Wall time [s] and peak RSS [MB] of one run in a fresh process (its own child of a fresh
    measuring process, so that ru_maxrss counts only that run)."""
    probe = (
        "import resource, subprocess, sys, time\n"
        "t = time.perf_counter()\n"
        "rc = subprocess.run(sys.argv[1:]).returncode\n"
        "wall = time.perf_counter() - t\n"
        "print(wall, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, rc)\n"
    )
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "knifegrip.cli", "run", "--out", str(Path(tmp) / "run"), "--quiet", *args]
        out = subprocess.run([sys.executable, "-c", probe, *cmd], capture_output=True, text=True, check=True,
                             env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")})
    wall, kb, rc = out.stdout.split()
    return {"wall_s": float(wall), "peak_rss_mb": int(kb) / 1024, "exit_status": int(rc)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--json", action="store_true", help="print the runs as JSON")
    parser.add_argument("run_args", nargs="*", help="arguments of knifegrip run (after --)")
    ns = parser.parse_args()
    runs = [one_run(ns.run_args) for _ in range(ns.repeats)]
    if ns.json:
        print(json.dumps({"runs": runs, "cpus": os.cpu_count()}, indent=2))
        return 0
    for r in runs:
        print(f"wall {r['wall_s']:6.1f} s   peak {r['peak_rss_mb']:5.0f} MB   exit {r['exit_status']}")
    if len(runs) > 1:
        print(f"median wall {statistics.median(r['wall_s'] for r in runs):.1f} s, "
              f"largest peak {max(r['peak_rss_mb'] for r in runs):.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
