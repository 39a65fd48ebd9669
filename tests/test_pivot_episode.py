"""Full phase-1 episodes at the default parameters (chef in detail, paring and nakiri judged), from the log."""

import numpy as np
import pytest

from knifegrip.geometry import resolve_knife
from knifegrip.report.pivot_report import PivotLimits, judge, pivot_metrics
from knifegrip.sim.pivot_episode import PHASES, PivotSettings, run_pivot
from knifegrip.sim.scene import SceneConfig, compile_scene


@pytest.fixture(scope="module")
def chef_run():
    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    run = run_pivot(scene, PivotSettings())
    return run, pivot_metrics(run)


def test_every_phase_runs_in_order(chef_run):
    run, _ = chef_run
    assert run.success, run.reason
    assert [p.name for p in run.phases] == list(PHASES)


def test_pinch_does_not_disturb_the_knife_before_the_pivot(chef_run):
    _, m = chef_run
    assert m["knife_motion_before_pivot_m"] < 1e-3


def test_board_supports_the_point_until_the_handle_meets_the_hand(chef_run):
    _, m = chef_run
    assert m["f0_min_N"] > 0.0


def test_fingers_never_lose_the_handle(chef_run):
    _, m = chef_run
    assert m["pinch_contact_lost_s"] <= 0.010


def test_pivot_ends_at_psi_with_the_handle_on_the_hand(chef_run):
    _, m = chef_run
    assert m["pivot_angle_error_deg"] <= 3.0
    assert m["handle_palm_contact"]


def test_squeeze_is_inside_its_window(chef_run):
    run, m = chef_run
    lo, hi = m["squeeze_window_N"]
    assert lo < m["squeeze_N"] < hi
    # the commanded squeeze is what the thumb measures during the pivot (force control)
    log = run.log
    pivot = log.phase[: log.n] == PHASES.index("pivot")
    assert abs(np.mean(log.thumb_normal[: log.n][pivot]) - m["squeeze_N"]) < 0.1 * m["squeeze_N"]


def test_point_stays_within_the_slip_limit(chef_run):
    # The pivot issue's target at the default parameters (measured: 1.7 mm).
    _, m = chef_run
    assert m["tip_slip_max_m"] <= 0.005
    assert m["tip_lift_max_m"] < 0.002


def test_no_motor_saturates(chef_run):
    _, m = chef_run
    assert m["torque_saturation_fraction"] == 0.0


@pytest.mark.parametrize("name", ["paring", "nakiri"])
def test_small_and_square_tipped_knives_meet_every_invariant(name):
    # The lightest handle (paring, squeeze window 0.34-0.61 N) and a square tip that meets the
    # board with a corner (nakiri): the judge checks slip <= 5 mm, board support, pinch contact,
    # psi and the handle on the hand, exactly as for the chef.
    run = run_pivot(compile_scene(SceneConfig(knife=resolve_knife(name))), PivotSettings())
    metrics = pivot_metrics(run)
    ok, reason = judge(run, metrics, PivotLimits())
    assert ok, reason
