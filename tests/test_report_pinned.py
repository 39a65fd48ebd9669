"""The default chef episode is pinned bit for bit: every time-series field (SHA-256) and the metrics.

Optimisations and refactors must leave it unchanged. After a change that is meant to change the
episode (physics tuning, controller gains, new phases), regenerate the pin with one command and
say so in the commit:

    PYTHONPATH=src python benchmarks/pin_report.py --update
"""

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("pin_report", ROOT / "benchmarks" / "pin_report.py")
pin_report = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(pin_report)


def test_default_chef_episode_matches_the_pin():
    pinned = json.loads(pin_report.PIN.read_text())
    diff = pin_report.differences(pinned, pin_report.fingerprint())
    assert not diff, "the default episode changed (regenerate with benchmarks/pin_report.py --update " \
                     "only if that was intended):\n" + "\n".join(diff)
