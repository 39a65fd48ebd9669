"""Issue 4's criteria for phase 2: each one fails the episode with its own reason."""

from __future__ import annotations

import pytest

from knifegrip.episode import run_scenario
from knifegrip.report.grasp_report import GraspLimits, judge_grasp
from knifegrip.report.thresholds import DISTURBANCE_KEYS, grasp_thresholds
from knifegrip.scenario import Scenario, override

WEIGHT = 2.0
GOOD = {
    "grasp_type": "power", "grasp_shape": "palm and 5 digits", "phase2_knife_motion_m": 0.004,
    "phase2_knife_motion_deg": 4.9, "lift_height_m": 0.13, "hold_drift_m": 0.001, "hold_drift_deg": 0.5,
    "disturbance_limits": {k: (WEIGHT if k.endswith("_N") else 0.05 * WEIGHT) for k in DISTURBANCE_KEYS},
}


def test_the_defaults_are_the_issues_thresholds():
    assert GraspLimits() == GraspLimits(0.005, 5.0, 0.10, 0.005, 3.0, True, 1.0, 0.05)


def test_a_grasp_at_every_bound_passes():
    assert judge_grasp(GOOD, WEIGHT) == (True, "", None)


@pytest.mark.parametrize(("change", "words", "phase"), [
    ({"phase2_knife_motion_m": 0.0051}, "relative to the board", "tighten"),
    ({"phase2_knife_motion_deg": 5.01}, "relative to the board", "tighten"),
    ({"grasp_type": "fallback pinch-wrap"}, "not a power grasp (palm and 5 digits)", "tighten"),
    ({"lift_height_m": 0.099}, "99 mm above the board", "lift"),
    ({"hold_drift_m": 0.005}, "in the hold", "hold_present"),
    ({"hold_drift_deg": 3.0}, "in the hold", "hold_present"),
    ({"disturbance_limits": {**GOOD["disturbance_limits"], "-rz_Nm": 0.099}}, "in -rz_Nm", "disturbance"),
    ({"disturbance_limits": {**GOOD["disturbance_limits"], "+y_N": 1.99}}, "in +y_N", "disturbance"),
    ({"phase2_mujoco_warnings": 1, "phase2_warned_in": "lift"}, "MuJoCo raised 1 warning in phase 2", "lift"),
])
def test_each_criterion_fails_with_its_reason_and_phase(change, words, phase):
    ok, reason, at = judge_grasp({**GOOD, **change}, WEIGHT)
    assert not ok and words in reason and at == phase


def test_only_what_ran_is_judged_and_the_power_requirement_can_be_lifted():
    ran = {k: GOOD[k] for k in ("grasp_type", "phase2_knife_motion_m", "phase2_knife_motion_deg")}
    assert judge_grasp({**ran, "lift_height_m": None, "hold_drift_m": None, "disturbance_limits": None}, WEIGHT)[0]
    assert judge_grasp({**GOOD, "grasp_type": "fallback pinch-wrap"}, WEIGHT, GraspLimits(power_grasp=False))[0]


def test_a_phase_one_whose_simulation_warned_fails_before_any_other_invariant():
    from types import SimpleNamespace

    from knifegrip.report.pivot_report import judge

    metrics = {"mujoco_warnings": 2, "knife_motion_before_pivot_m": 0.0, "tip_slip_max_m": 0.5,
               "board_contact_lost_s": 0.0, "pinch_contact_lost_s": 0.0, "pivot_angle_error_deg": 0.0,
               "handle_palm_contact": True}
    ok, reason = judge(SimpleNamespace(success=True, reason=""), metrics)
    assert not ok and reason.startswith("MuJoCo raised 2 warnings in phase 1")


def test_the_thresholds_scale_with_the_knifes_weight():
    rows = {th.key: th for th in grasp_thresholds(GraspLimits(), 3.0)}
    assert rows["disturbance_limits.+x_N"].bound == 3.0
    assert rows["disturbance_limits.-ry_Nm"].bound == pytest.approx(0.15)
    assert rows["grasp_type"].passes("power") and not rows["grasp_type"].passes("fallback pinch-wrap")
    assert rows["lift_height_m"].passes(0.10) and not rows["hold_drift_deg"].passes(3.0)
    assert rows["phase2_mujoco_warnings"].passes(0) and not rows["phase2_mujoco_warnings"].passes(1)
    assert "grasp_type" not in {th.key for th in grasp_thresholds(GraspLimits(power_grasp=False), 3.0)}


def test_an_episode_whose_grasp_is_not_a_power_grasp_fails_with_that_reason():
    # the chef on the earlier "fingers" pinch: the pivot ends with the handle under the proximal
    # phalanges, 21-35 mm from the palm, and phase 2 forms the fallback pinch-wrap; its tighten
    # moves the knife about 5 mm on the board, so the stillness bound is relaxed to see the grasp
    # judged (at 5 mm the episode fails on whichever of the two it meets first)
    scenario = override(Scenario(phases="grasp"), {"pivot.pinch_family": "fingers", "limits.phase2_motion_m": 0.01})
    strict = run_scenario(override(scenario, {"limits.phase2_motion_m": 0.005}))
    assert not strict["success"] and strict["reason"].startswith("phase 2: ")
    report = run_scenario(scenario)
    assert report["metrics"]["grasp_type"] == "fallback pinch-wrap"
    assert not report["success"] and report["failure_phase"] == "tighten"
    assert report["reason"].startswith("phase 2: the grasp is a fallback pinch-wrap, not a power grasp")
    relaxed = run_scenario(override(scenario, {"limits.power_grasp": False}))
    assert relaxed["success"], relaxed["reason"]


def test_the_report_page_judges_what_phase_2_ran():
    from knifegrip.report.html import _metric_rows  # noqa: PLC0415

    report = {"knife": {"mass_kg": WEIGHT / 9.81}, "metrics": {**GOOD, "hold_drift_m": None, "hold_drift_deg": None,
                                                              "disturbance_limits": {**GOOD["disturbance_limits"], "+z_N": 1.0}}}
    verdicts = {row["key"]: row["verdict"] for row in _metric_rows(report)}
    assert verdicts["grasp_type"] == "pass" and verdicts["lift_height_m"] == "pass"
    assert verdicts["disturbance_limits.+z_N"] == "fail" and verdicts["disturbance_limits.-z_N"] == "pass"
    assert "hold_drift_m" not in verdicts or verdicts["hold_drift_m"] == ""  # the hold did not run: not judged


def test_the_console_summary_marks_a_warned_run_on_its_warning_rows():
    from rich.console import Console

    from knifegrip.report.summary import summary

    report = {"success": False, "reason": "MuJoCo raised 1 warning in phase 2", "phases": [],
              "metrics": {"mujoco_warnings": 0, **GOOD, "phase2_mujoco_warnings": 1},
              "knife": {"mass_kg": WEIGHT / 9.81}, "timing": {"sim_s": 1.0, "wall_s": 1.0}}
    console = Console(width=200, record=True)
    console.print(summary(report, None))
    rows = {line.split("  ")[0]: line for line in console.export_text().splitlines()}
    assert rows["MuJoCo warnings"].rstrip().endswith("ok")
    assert rows["MuJoCo warnings in phase 2"].rstrip().endswith("FAILED")
