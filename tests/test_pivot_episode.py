"""Full phase-1 episodes at the default parameters (chef in detail, paring and nakiri judged), from the log."""

import numpy as np
import pytest
from starts import perturbed_starts, shifted, start_id

from knifegrip.geometry import resolve_knife
from knifegrip.phases.pivot_run import PHASES, run_pivot
from knifegrip.phases.pivot_settings import PivotSettings
from knifegrip.planning.grasp_plan import PINCH_FAMILIES
from knifegrip.report.pivot_report import PivotLimits, judge, pivot_metrics
from knifegrip.world.scene import SceneConfig, compile_scene


@pytest.fixture(scope="module")
def chef_run(default_chef_pivot):
    """The default chef episode (conftest: the run the pin test and test_jit read too)."""
    _, run = default_chef_pivot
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


def test_no_motor_saturates_while_the_knife_pivots(chef_run):
    # From the preload on no motor reaches its limit. (With the "palm" pinch the close's first 8 ms
    # touch one, as the fingertips start from rest toward the pinch.)
    run, _ = chef_run
    log = run.log
    closing = log.phase[: log.n] <= PHASES.index("close")
    assert not log.saturated[: log.n][~closing].any()


@pytest.mark.parametrize("name", ["paring", "nakiri"])
def test_small_and_square_tipped_knives_meet_every_invariant(name):
    # The lightest handle (paring, squeeze window 0.34-0.61 N) and a square tip that meets the
    # board with a corner (nakiri): the judge checks slip <= 5 mm, board support, pinch contact,
    # psi and the handle on the hand, exactly as for the chef.
    run = run_pivot(compile_scene(SceneConfig(knife=resolve_knife(name))), PivotSettings())
    metrics = pivot_metrics(run)
    ok, reason = judge(run, metrics, PivotLimits())
    assert ok, reason


def _sweep_scene(knife: str, mu: float, mu_board: float, eta: float, yaw: float, offset: tuple[float, float]):
    """The scene of one run of sweeps/paper_ranges.toml (its drawn values, in full precision)."""
    from knifegrip.world.contact import ContactSettings

    return compile_scene(SceneConfig(knife=resolve_knife(knife), contact=ContactSettings(mu=mu, mu_board=mu_board, eta=eta),
                                     knife_yaw_deg=yaw, knife_offset_m=offset))


# A light knife at a small squeeze (sweep run 197): the thumb pushes along its normal through a
# ~10 mm lever and closes the last millimetre slower than the preload ramps, so the pivot must
# wait until both fingertips feel the pinch.
_SLOW_PINCH = ("paring", 1.6246789216499615, 0.0781070814915798, 0.005794968373117554, -13.516311523487175,
               (-0.015927234244285014, -0.005885251973657017))
# Sweep run 241 (bread, "fingers" pinch): the handle had not reached the hand at ψ + 0.5°.
_LATE_TOUCH = ("bread", 1.9393837125899516, 0.019964949800157762, 0.023084605988880305, -15.43463366498029,
               (0.0026244533515461174, 0.008906089578697082))

# Sweep runs 76 and 153 (cleaver, grippy boards): with the paper's arm damping (K_d = 20) the palm
# swayed in roll with the knife at 5-11 Hz, and the point walked 31 and 12-14 mm across the board.
_GRIPPY_CLEAVERS = [
    ("cleaver", 1.8944123436409797, 0.08734802733413756, 0.011098445168330626, 11.672003185823577,
     (0.00701385077992045, -0.0031358577045198545)),
    ("cleaver", 1.3482256881375914, 0.0937429217870874, 0.005844479112835204, 14.626538474805827,
     (0.018498924409721774, 0.0016930600593658973)),
]


@pytest.mark.parametrize("case", _GRIPPY_CLEAVERS, ids=["run76", "run153"])
def test_a_cleaver_on_a_grippy_board_pivots_on_one_corner_without_walking(case):
    run = run_pivot(_sweep_scene(*case), PivotSettings())
    m = pivot_metrics(run)
    ok, reason = judge(run, m, PivotLimits())  # the default-parameter limits: slip <= 5 mm
    assert ok, reason
    from knifegrip.geometry import pivot_point_candidates

    _, spine_corner, _ = pivot_point_candidates(resolve_knife("cleaver"))
    np.testing.assert_array_equal(run.extra["point_k"], spine_corner)  # not the front edge's midpoint


FINGERS = PivotSettings(plan_options=PINCH_FAMILIES["fingers"])
"""The pinch family these sweep runs were drawn with (the first default): the cases
below that showed a mechanism on it keep testing that mechanism on it."""

# Sweep run 138 (cleaver, "fingers" pinch): frozen at the first touch, the handle rested on the
# ring finger with no preload and the contact flickered off through the judge's last 0.1 s.
_RESTING_HANDLE = ("cleaver", 1.1105334923113674, 0.014817868771045174, 0.005494138295623702, 5.5675732826350774,
                   (-0.01073473244140298, 0.01824262239632778))


def test_the_pivot_seats_the_handle_past_the_first_touch():
    settings = FINGERS
    assert settings.seat_deg > 0.0
    seated = run_pivot(_sweep_scene(*_RESTING_HANDLE), settings)
    m = pivot_metrics(seated)
    ok, reason = judge(seated, m, PivotLimits(tip_slip_m=0.010))
    assert ok, reason
    assert m["handle_palm_contact"] and m["pivot_angle_error_deg"] <= 3.0
    assert _held_share(seated) == 1.0  # seated: the handle bears on the hand through the judge's last 0.1 s
    # Without the seat the contact is left to chance: it flickers on one BLAS kernel family (held in
    # under half of that last 0.1 s with Haswell's kernels) and holds on another (SkylakeX), so only
    # the seated run's contact is a promise.


def _held_share(run) -> float:
    """The share of the judge's last 0.1 s in which the handle touches the hand."""
    t, n = run.log.t, run.log.n
    return float(np.mean(run.log.palm_contact[:n][t[:n] > t[n - 1] - 0.1 + 1e-9]))


def test_the_pivot_starts_only_once_both_fingertips_feel_the_pinch():
    run = run_pivot(_sweep_scene(*_SLOW_PINCH), PivotSettings())
    assert run.success, run.reason
    log, start = run.log, next(p.t_start for p in run.phases if p.name == "pivot")
    k = int(np.searchsorted(log.t[: log.n], start))
    assert log.thumb_contact[k] and log.index_contact[k]
    preload = next(p for p in run.phases if p.name == "preload")
    assert preload.t_end - preload.t_start > PivotSettings().timing.preload  # it waited


def test_a_pinch_that_never_closes_ends_the_episode_with_its_reason():
    from dataclasses import replace

    settings = PivotSettings()
    run = run_pivot(_sweep_scene(*_SLOW_PINCH), replace(settings, timing=replace(settings.timing, preload_timeout=0.0)))
    assert not run.success
    assert run.reason.startswith("the pinch did not close")
    assert run.phases[-1].name == "preload" and not run.phases[-1].success
    assert "pivot" not in [p.name for p in run.phases]


def test_a_touch_not_felt_at_the_planned_end_is_searched_for_slowly():
    # The pivot goes on slowly about the same axis, stops at the touch, and the handle ends on the hand.
    run = run_pivot(_sweep_scene(*_LATE_TOUCH), FINGERS)
    m = pivot_metrics(run)
    planned_end = run.path.t01 + run.path.t12
    assert run.path.t23 > 0.0  # the search ran
    assert run.extra["stopped_at_touch_s"] > planned_end  # and found the touch
    assert m["handle_palm_contact"]
    assert m["pivot_angle_error_deg"] <= 3.0 and m["f0_min_N"] >= 0.0


def test_a_knife_no_pinch_fits_is_refused_before_anything_moves():
    # A slim knife whose blade is no taller than its handle (21 mm): its light blade puts the
    # centre of mass so near the pinch line that gravity's torque about it cannot keep the point
    # on the board at any squeeze (the board bound is below zero). The strategy has no solution: a refusal, which the sweep summary counts
    # apart from the controller's failures.
    from knifegrip.geometry import BladeSpec, HandleSpec, KnifeSpec
    from knifegrip.sweep.results import INFEASIBLE_PREFIX

    slim = KnifeSpec(name="slim", blade=BladeSpec(length=0.127, height=0.021, thickness=0.0017, tip="pointed"),
                     handle=HandleSpec(length=0.111, height=0.021, thickness=0.019, shape="oval", density=1400.0))
    run = run_pivot(compile_scene(SceneConfig(knife=slim)), PivotSettings())
    assert not run.success
    assert run.reason.startswith(INFEASIBLE_PREFIX + ": ") and "board bound" in run.reason
    assert [p.name for p in run.phases] == ["settle"]
    assert run.knife_motion_before_pivot_m == 0.0


@pytest.mark.xdist_group("test_power_grasp")  # whose roll-torque test continues the same run (conftest)
def test_the_chef_at_low_friction_pivots_in_a_cradle_pinch(chef_mu_half_pivot):
    # mu = 0.5: the level pinch's window is empty (creep bound 9.32 N above the board bound 7.2 N;
    # forced at 6.5 N the index crept 2.8 mm up the handle and slid off at psi = 14 deg). Both
    # contacts lower on the section open the window, and the pivot meets every invariant in it.
    from knifegrip.world.contact import ContactSettings
    from knifegrip.planning.pinch_plan import MIN_WINDOW_RATIO

    scenario, scene, run = chef_mu_half_pivot  # shared with test_power_grasp (conftest)
    assert scene.config == SceneConfig(knife=resolve_knife("chef"), contact=ContactSettings(mu=0.5))
    assert scenario.pivot_settings() == PivotSettings()
    assert run.success, run.reason
    assert run.plan.pinch.edge_angle is not None
    lo, hi = run.squeeze_window
    assert hi >= MIN_WINDOW_RATIO * lo and lo < run.squeeze < hi
    m = pivot_metrics(run)
    assert m["handle_palm_contact"] and m["pinch_contact_lost_s"] == 0.0
    assert m["tip_slip_max_m"] < 0.005


def test_the_cradle_fallback_leaves_the_low_friction_chef_refused_when_off():
    from knifegrip.world.contact import ContactSettings

    scene = compile_scene(SceneConfig(knife=resolve_knife("chef"), contact=ContactSettings(mu=0.5)))
    run = run_pivot(scene, PivotSettings(cradle_fallback=False))
    assert not run.success and run.reason.startswith("refused before lifting: The creep bound")
    assert run.plan.pinch.edge_angle is None


_DEFAULTS = (1.0, 0.05, 0.005, 0.0, (0.0, 0.0))  # mu, mu_board, eta, yaw, offset of `knifegrip run`
_PASSING = {
    "chef": (("chef", *_DEFAULTS), PivotSettings(), PivotLimits()),
    "paring": (("paring", *_DEFAULTS), PivotSettings(), PivotLimits()),
    "nakiri": (("nakiri", *_DEFAULTS), PivotSettings(), PivotLimits()),
    "chef_mu_half": (("chef", 0.5, *_DEFAULTS[1:]), PivotSettings(), PivotLimits()),  # the rolled palm cradle
    "run76": (_GRIPPY_CLEAVERS[0], PivotSettings(), PivotLimits()),
    "run153": (_GRIPPY_CLEAVERS[1], PivotSettings(), PivotLimits()),
    "slow_pinch": (_SLOW_PINCH, PivotSettings(), PivotLimits()),
    "resting_handle": (_RESTING_HANDLE, FINGERS, PivotLimits(tip_slip_m=0.010)),
}
"""Every phase-1 case above whose test asserts a pass: its scene, settings and the limits it is judged by."""


@pytest.mark.parametrize("start", perturbed_starts(), ids=start_id)
@pytest.mark.parametrize("case", list(_PASSING))
def test_every_passing_case_passes_from_perturbed_starts(case, start):
    (knife, mu, mu_board, eta, yaw, offset), settings, limits = _PASSING[case]
    yaw, offset = shifted(yaw, offset, start)
    run = run_pivot(_sweep_scene(knife, mu, mu_board, eta, yaw, offset), settings)
    ok, reason = judge(run, pivot_metrics(run), limits)
    assert ok, reason


def test_a_long_slim_blade_keeps_its_point_still_as_the_pivot_takes_over_the_pinch():
    # A slicing knife (250 x 30 x 2 mm blade): at the pivot's start the path is re-planned about
    # the contacts the pads sense, which sit up to a millimetre from where the fingertips were
    # aimed. The fingertips keep their aim (carried with the knife): stepping it onto the sensed
    # contacts shoved the knife and swept its point 10.7 mm across the board (limit 5 mm).
    from knifegrip.geometry import BladeSpec, HandleSpec, KnifeSpec

    slicing = KnifeSpec(name="slicing", blade=BladeSpec(length=0.25, height=0.03, thickness=0.002, tip="pointed"),
                        handle=HandleSpec(length=0.12, height=0.022, thickness=0.018, shape="oval"))
    run = run_pivot(compile_scene(SceneConfig(knife=slicing)), PivotSettings())
    m = pivot_metrics(run)
    assert run.success, run.reason
    assert m["tip_slip_max_m"] < PivotLimits().tip_slip_m

