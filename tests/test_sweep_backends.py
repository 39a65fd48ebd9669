"""The local pool and Ray run the same episodes and give the same results (timing aside)."""

import json
import tomllib

import pytest

from knifegrip.sweep.local_pool import run_local
from knifegrip.sweep.plan import plan_sweep
from knifegrip.sweep.spec import sweep_from_mapping

pytestmark = pytest.mark.xdist_group("test_sweep_backends")
"""On one xdist worker: both tests read `local_results` (two all-phase episodes)."""

SETTLE = """
[base]
phases = "settle"
[axes]
knife = { values = ["chef", "cleaver"] }
mu = { values = [0.5, 2.0] }
"""
PIVOT = """
seed = 3
runs = 2
[base]
knife = "chef"                # inside its squeeze window over the whole range: the pivot runs
disturbance = false           # phases 1 and 2 in the workers; the disturbance search (40 s an
                              # episode, the same code in any process) reruns in test_cli.py
[axes]
mu = { range = [1.0, 2.0] }
knife_yaw_deg = { range = [-10, 10] }
"""


def _planned():
    return [r for text in (SETTLE, PIVOT) for r in plan_sweep(sweep_from_mapping(tomllib.loads(text)))]


def _comparable(outcomes) -> dict[str, str]:
    """Each run's report without what measures the machine (timing), as canonical JSON."""
    out = {}
    for o in outcomes:
        assert o.status != "error", o.error
        report = {k: v for k, v in o.report.items() if k not in ("timing", "versions")}
        out[o.run_id] = json.dumps(report, sort_keys=True)
    return out


@pytest.fixture(scope="module")
def local_results() -> dict[str, str]:
    return _comparable(run_local(_planned(), workers=2))


def test_the_local_pool_runs_every_scenario(local_results) -> None:
    planned = _planned()
    assert set(local_results) == {r.run_id for r in planned} and len(planned) == 6
    for run in planned:
        report = json.loads(local_results[run.run_id])
        assert report["scenario"] == run.scenario.model_dump(mode="json")
        names = [p["name"] for p in report["phases"]]
        assert names == ["settle"] if run.scenario.phases == "settle" else names[:3] == ["settle", "approach", "descend"]
        failed = [p for p in report["phases"] if not p["success"]]
        if not report["success"] and names[-1] != "hold":  # stopped early: the phase it stopped in says why
            assert failed == [report["phases"][-1]] and failed[0]["reason"] == report["reason"]


def test_ray_gives_the_local_pools_results_bit_for_bit(local_results) -> None:
    pytest.importorskip("ray")
    from knifegrip.sweep.ray_backend import run_ray

    assert _comparable(run_ray(_planned(), workers=2)) == local_results
