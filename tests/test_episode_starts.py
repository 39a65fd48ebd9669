"""Whole episodes whose tests assert a pass also pass from perturbed starts (tests/starts.py).

Phase 2's tests follow one start of each case in detail (test_power_grasp.py: the chef;
test_palm_seat.py: the paring's seat and rewrap; test_grasp_report.py: a relaxed fallback); here each
runs as `knifegrip run` does, through the hold, from two other starts, and every criterion holds."""

from __future__ import annotations

import pytest
from starts import perturbed_starts, start_id

from knifegrip.episode import run_scenario
from knifegrip.scenario import Scenario, override

CASES = {
    "chef": {},
    "paring": {"knife": "paring"},
    "fingers_relaxed": {"pivot.pinch_family": "fingers", "phases": "grasp", "limits.phase2_motion_m": 0.01,
                        "limits.power_grasp": False},
}
"""Scenario fields of each case (over `phases = "lift"`)."""


@pytest.mark.parametrize("start", perturbed_starts(2), ids=start_id)
@pytest.mark.parametrize("case", list(CASES))
def test_the_whole_episode_passes_from_perturbed_starts(case, start):
    yaw, offset = start
    scenario = override(Scenario(phases="lift", knife_yaw_deg=yaw, knife_offset_m=offset), CASES[case])
    report = run_scenario(scenario)
    assert report["success"], report["reason"]
