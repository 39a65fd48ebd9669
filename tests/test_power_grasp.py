"""Phase 2 on the chef knife: the wrap (III-A) and the cage (III-B) on the live end of phase 1."""

from __future__ import annotations

import numpy as np
import pytest

from knifegrip.phases.grasp_run import run_power_grasp
from knifegrip.phases.grasp_settings import GraspSettings
from knifegrip.phases.pivot_run import run_pivot
from knifegrip.phases.pivot_settings import PivotSettings
from knifegrip.scenario import Scenario
from knifegrip.world.scene import compile_scene

pytestmark = pytest.mark.xdist_group("test_power_grasp")
"""On one xdist worker: the module's tests share the chef's phase 2; with the cradle test of
test_pivot_episode.py, which reads the μ = 0.5 phase 1 that the roll-torque test continues."""


@pytest.fixture(scope="module")
def chef_phase2(default_chef_pivot):
    """Phase 2 continuing conftest's default chef phase 1 (the only user of its live state)."""
    scenario = Scenario(knife="chef")
    scene, pivot = default_chef_pivot
    assert scene.config == scenario.scene_config() and scenario.pivot_settings() == PivotSettings()
    assert pivot.success, pivot.reason
    return pivot, run_power_grasp(scene, pivot, GraspSettings(try_release=False))


def test_wrap_touches_the_handle_with_ring_and_little_fingers_and_keeps_the_pinch(chef_phase2):
    _, grasp = chef_phase2
    wrap = next(p for p in grasp.phases if p.name == "wrap")
    assert wrap.success, wrap.reason
    assert {"rh_C_thdistal", "rh_C_ffdistal"} <= set(grasp.metrics["wrap_links"])
    # the wrapped fingertips chatter (in contact on alternate ticks, decisions.md), so a single
    # tick need not show them: the links touching in the wrap's last 0.1 s
    rows = grasp.log.rows("wrap")[-50:]
    links = {grasp.log.link_names[k] for k in np.flatnonzero((grasp.log.link_force[rows] > 0.01).any(axis=0))}
    assert any(n.startswith("rh_C_rf") for n in links) and any(n.startswith("rh_C_lf") for n in links)


def test_the_point_stays_on_the_board_through_the_wrap(chef_phase2):
    pivot, grasp = chef_phase2
    rows = grasp.log.rows("wrap")
    assert np.max(grasp.log.tip[rows, 2] - pivot.p0[2]) < 0.002
    # issue 4: the knife "remains still" (5 mm, 5 deg vs the board); the wrap alone, on the
    # fallback route (the failed release attempt is undone and counted separately)
    assert grasp.metrics["wrap_knife_motion_m"] < 0.005
    assert grasp.metrics["wrap_knife_motion_deg"] < 5.0


def test_the_tighten_keeps_the_knife_still_on_the_board(chef_phase2):
    """The fallback's phase 5 (squeeze 14 N, the wrap pressing) happens on the board too."""
    _, grasp = chef_phase2
    tighten = next(p for p in grasp.phases if p.name == "tighten")
    assert tighten.success, tighten.reason
    assert grasp.metrics["tighten_knife_motion_m"] < 0.005 and grasp.metrics["tighten_knife_motion_deg"] < 5.0
    assert grasp.metrics["phase2_knife_motion_m"] >= grasp.metrics["tighten_knife_motion_m"]


def test_cage_brings_xi_below_atan_mu(chef_phase2):
    _, grasp = chef_phase2
    cage = next(p for p in grasp.phases if p.name == "cage")
    assert cage.success, cage.reason
    assert np.tan(np.radians(grasp.metrics["cage"]["xi_end_deg"])) < 1.0


def test_the_fallback_pinch_lifts_the_knife_clear_of_the_board_without_losing_it(chef_phase2):
    _, grasp = chef_phase2
    lift = next(p for p in grasp.phases if p.name == "lift")
    assert lift.success, lift.reason  # the phase's own check: within 1 cm / 10 deg of the palm
    assert grasp.metrics["lift_height_m"] >= 0.10  # issue 4: lowest knife point 10 cm above the board
    assert grasp.metrics["lift_drift_m"] < 0.01 and grasp.metrics["lift_drift_deg"] < 10.0
    assert {"rh_C_thdistal", "rh_C_ffdistal"} <= set(grasp.metrics["lift_links"])


def test_present_reaches_the_cutting_ready_pose_and_the_hold_keeps_it(chef_phase2):
    _, grasp = chef_phase2
    present = next(p for p in grasp.phases if p.name == "present")
    assert present.success, present.reason  # within 1 cm / 10 deg of the palm since the lift began
    assert grasp.metrics["present_pose_error_deg"] <= 10.0  # issue 4: vertical, edge down, spine level
    assert abs(grasp.metrics["present_turn"]["about_pinch_line_deg"]) < 1.0  # the heading that spares ℓ
    hold = next(p for p in grasp.phases if p.name == "hold_present")
    assert hold.success, hold.reason
    assert hold.t_end - hold.t_start >= 2.0 - 1e-9
    assert grasp.metrics["hold_drift_m"] < 0.005 and grasp.metrics["hold_drift_deg"] < 3.0  # issue 4
    assert grasp.metrics["min_board_gap_m"] >= 0.10
    # issue 4's power grasp: the palm (its little-finger edge, on the chef) and all five digits
    # hold the handle at the end of phase 5, the thumb opposing the index across it
    assert grasp.success and grasp.grasp_type == "power"
    assert grasp.metrics["grasp_route"] == "pinch kept, fingers 3-5 and palm wrapped"
    assert grasp.metrics["grasp_shape"] == "palm and 5 digits (th ff mf rf lf)"
    links = set(grasp.metrics["power_grasp_links"])
    assert "rh_C_lfmetacarpal" in links and {"rh_C_thdistal", "rh_C_ffdistal"} <= links
    # a power grasp after the tighten: no palm seat, no rewrap (those are for the paring's kind)
    assert not {"palm_seat", "rewrap"} & {p.name for p in grasp.phases} and "seat" not in grasp.metrics


def test_present_turn_ends_cutting_ready_and_spares_the_pinch_line():
    from scipy.spatial.transform import Rotation

    from knifegrip.phases.grasp_phases import pose_error_deg, present_turn

    R = Rotation.from_rotvec([0.4, -0.3, 0.2]).as_matrix()
    line = np.array([0.0, -0.95, 0.31]) / np.linalg.norm([0.0, -0.95, 0.31])
    rv = present_turn(R, line)
    assert max(pose_error_deg(Rotation.from_rotvec(rv).as_matrix() @ R).values()) < 1e-6
    assert abs(np.degrees((R.T @ rv) @ line)) < 1.0


def _state(ep):
    import mujoco

    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    out = np.empty(mujoco.mj_stateSize(ep.model, spec))
    mujoco.mj_getState(ep.model, ep.data, out, spec)
    return out


def test_a_disturbance_trial_starts_from_and_returns_to_the_held_state_bit_for_bit(chef_phase2):
    from knifegrip.phases.disturbance import DisturbanceSettings, survives

    ep = chef_phase2[1].episode
    snap, before, rows = ep.snapshot(), _state(ep), ep.log.n
    first = survives(ep, snap, "-z_N", 1.0, DisturbanceSettings())
    assert np.array_equal(_state(ep), before) and ep.log.n == rows and not ep.data.xfrc_applied.any()
    assert survives(ep, snap, "-z_N", 1.0, DisturbanceSettings()) == first


def test_the_trial_tells_a_held_knife_from_a_knocked_out_one(chef_phase2):
    from knifegrip.phases.disturbance import DisturbanceSettings, survives

    ep = chef_phase2[1].episode
    snap = ep.snapshot()
    assert survives(ep, snap, "+x_N", 0.0, DisturbanceSettings())["ok"]
    knocked = survives(ep, snap, "-z_N", 20.0, DisturbanceSettings())
    assert not knocked["ok"] and (knocked["moved_m"] > 0.01 or knocked["turned_deg"] > 10.0)


def test_a_trial_whose_simulation_diverges_is_not_survived_and_leaves_the_held_state_bit_for_bit(chef_phase2):
    from knifegrip.phases.disturbance import DisturbanceSettings, survives

    ep = chef_phase2[1].episode
    snap, before = ep.snapshot(), _state(ep)
    # 1000 N m about the handle: ~10^8 rad/s^2 on the chef knife; MuJoCo resets its data
    blown = survives(ep, snap, "+rx_Nm", 1000.0, DisturbanceSettings())
    assert blown["unstable"] and not blown["ok"]
    assert np.array_equal(_state(ep), before)
    assert not survives(ep, snap, "+x_N", 0.0, DisturbanceSettings())["unstable"]


@pytest.mark.parametrize("workers", [1, 3])
def test_each_search_answers_the_verdict_and_stops_where_it_is_decided(monkeypatch, workers):
    from knifegrip.phases import disturbance

    true_limit = {d: 0.3 + 0.7 * k for k, d in enumerate(disturbance.DIRECTIONS)}
    targets = {d: 1.0 + 0.25 * (k % 5) for k, d in enumerate(disturbance.DIRECTIONS)}
    calls = []

    def fake(ep, snap, direction, magnitude, settings):
        calls.append((direction, magnitude))
        return {"ok": magnitude <= true_limit[direction], "unstable": magnitude > 1.9}

    monkeypatch.setattr(disturbance, "survives", fake)

    class Ep:
        def snapshot(self):
            return None

    s = disturbance.DisturbanceSettings(max_force=5.0, max_torque=2.0)
    out = disturbance.disturbance_limits(Ep(), targets, s, workers=workers)
    for d, value in out["disturbance_limits"].items():
        top, target, failed = (s.max_force if d.endswith("_N") else s.max_torque), targets[d], out["disturbance_failed_at"][d]
        assert (value >= target) == (true_limit[d] >= target)  # the verdict is the true one
        if true_limit[d] >= top:
            assert value == top and failed is None and d in out["disturbance_capped"]
            continue
        assert value <= true_limit[d] < failed and d not in out["disturbance_capped"]
        assert failed - value <= s.resolution * target or value >= s.decisive * target
    if workers == 1:  # the trials ran here: every one counted, the diverged ones listed
        assert out["disturbance_trials"] == len(calls) < 12 * 9
        assert out["disturbance_unstable_trials"] == [[d, m] for d, m in calls if m > 1.9]
    assert out == disturbance.disturbance_limits(Ep(), targets, s, workers=1) | {"disturbance_workers": out["disturbance_workers"]}


def test_restoring_a_snapshot_replays_the_uninterrupted_episode_bit_for_bit(chef_phase2):
    ep = chef_phase2[1].episode
    rows = ep.log.n
    ep.tick("hold_present", ep.palm_target)  # a plain step (other tests may have left a restored state)
    snap = ep.snapshot()

    def ten_ticks():
        out = []
        for _ in range(10):
            ep.tick("hold_present", ep.palm_target)
            out.append(np.concatenate([ep.data.qpos, ep.data.qvel, ep.data.ctrl, ep.reading.tactile_normal_force]))
        return np.array(out)

    straight = ten_ticks()
    ep.restore(snap)
    replay = ten_ticks()
    ep.restore(snap)
    ep.log.n = rows
    assert np.array_equal(straight, replay)


def test_the_time_series_holds_phase_two_after_phase_one(chef_phase2, tmp_path):
    from knifegrip.geometry import mass_properties
    from knifegrip.report.plots import contact_timeline
    from knifegrip.record.episode_log import load_timeseries
    from knifegrip.record.grasp_timeseries import merge_logs
    from knifegrip.phases.grasp_run import PHASES2

    pivot, grasp = chef_phase2
    knife = Scenario(knife="chef").scene_config().knife
    log = merge_logs(pivot.log, grasp.log, grasp.log.link_names, mass_properties(knife).com)
    n1, n2 = pivot.log.n, grasp.log.n
    assert log.n == n1 + n2 and log.phase_names == tuple(pivot.log.phase_names) + PHASES2
    for name in pivot.log.fields:  # phase 1's rows are copied unchanged
        assert np.array_equal(log[name][:n1], pivot.log[name][:n1], equal_nan=log[name].dtype.kind == "f")
    assert np.array_equal(log.t[n1:n1 + n2], grasp.log.t[:n2])
    assert np.array_equal(log["link_force"][n1:n1 + n2], grasp.log.link_force[:n2])
    assert np.isnan(log["link_force"][:n1]).all()
    assert log.thumb_contact[n1:n1 + n2].all()  # the thumb never leaves on the fallback route
    ts = load_timeseries(log.save(tmp_path / "timeseries.npz", meta={"link_names": grasp.log.link_names}))
    assert [name for name, _, _ in ts.phase_segments()][-1] == "hold_present"
    assert contact_timeline(ts) is not None


def test_a_release_that_holds_goes_on_to_reorient_and_is_undone_when_that_moves_the_knife():
    # The utility knife at the defaults: with thumb and index open, the palm and fingers 3-5 keep
    # the knife (0.9 mm / 2.1° relative to the board), so the paper's reorient (III-C) starts;
    # fingers 3-5 hold their tips, but the turning palm's proximal links drag the knife with the
    # hand past issue 4's 5 mm / 5° stillness bound. The what-if (`try_release`) undoes the
    # attempt and carries on from the caged state, the pinch kept.
    scenario = Scenario(knife="utility")
    scene = compile_scene(scenario.scene_config())
    pivot = run_pivot(scene, scenario.pivot_settings())
    assert pivot.success, pivot.reason
    run = run_power_grasp(scene, pivot, GraspSettings(try_release=True, power_route=True), stop_after="grasp")
    names = [p.name for p in run.phases]
    assert names[names.index("release") + 1] == "reorient"
    reorient = next(p for p in run.phases if p.name == "reorient")
    assert run.release_attempt["held"] and not reorient.success
    assert "relative to the board" in reorient.reason and "restored the caged state" in reorient.reason
    assert not run.release_attempt["power"]["formed"]
    m = run.metrics  # the undone attempt counts in the phase-2 motion:
    # the reading the reorient failed on (past 5 mm or 5°) is in its motion, though no log row holds it
    assert m["reorient_knife_motion_m"] > 0.005 or m["reorient_knife_motion_deg"] > 5.0
    assert m["phase2_knife_motion_deg"] == max(m[f"{p}_knife_motion_deg"] for p in
                                               ("wrap", "release", "reorient", "enclose", "tighten"))
    # the route carried on from the caged state, pinch kept: the palm and five digits hold it
    assert run.success and run.grasp_type == "power"
    assert {"rh_C_thdistal", "rh_C_ffdistal", "rh_C_palm0"} <= set(run.metrics["power_grasp_links"])


def test_the_lift_squeeze_keeps_the_friction_of_mu_one_up_to_the_thumbs_strength(monkeypatch):
    from types import SimpleNamespace

    import knifegrip.phases.grasp_phases as gp
    from knifegrip.mechanics.pinch_strength import PinchStrength

    s = GraspSettings()
    strength = {"force": 30.0}
    monkeypatch.setattr(gp, "pinch_strength", lambda *a, **k: PinchStrength(strength["force"], "thumb", "rh_THJ2"))
    robot = SimpleNamespace(model=None, data=SimpleNamespace(qpos=np.zeros(3)), layout=SimpleNamespace(hand_dof=None))
    ep = SimpleNamespace(mu=1.0, palm_target=SimpleNamespace(rotation=np.eye(3)), robot=robot, wiring=SimpleNamespace(actuators=None),
                         pinch=SimpleNamespace(thumb=None), cmd_palm={"thumb_normal": np.array([0.0, 0.0, 1.0])})
    assert gp.lift_squeeze(ep, s) == s.lift_squeeze  # at mu >= 1: unchanged, no strength asked
    ep.mu = 0.5
    assert gp.lift_squeeze(ep, s) == pytest.approx(2.0 * s.lift_squeeze)  # mu F kept
    strength["force"] = 15.6
    assert gp.lift_squeeze(ep, s) == pytest.approx(15.6)  # what the thumb can press
    strength["force"] = 9.0
    assert gp.lift_squeeze(ep, s) == s.lift_squeeze  # never below the mu = 1 squeeze
    from dataclasses import replace
    assert gp.lift_squeeze(ep, replace(s, lift_friction_ref=None)) == s.lift_squeeze



def test_the_hold_stiffens_the_wrap_about_its_posture_without_changing_its_press(chef_phase2):
    """From the hold on, fingers 3-5's pressed joints hold their posture with the stiffness
    `GraspSettings.hold_stiffness`; stiffening (here once more, to 50 N m/rad) keeps every torque
    at the posture it is made in and gives the joints that slope about it."""
    from dataclasses import replace

    ep = chef_phase2[1].episode
    pinch, snap = ep.pinch, ep.snapshot()
    held = np.flatnonzero(pinch._hold_kp == GraspSettings().hold_stiffness)
    assert held.size >= 5  # J3 and J2 of the middle, ring and little fingers at least
    command, q = ep.pinch_command(ep.palm_target), ep.reading.hand_q.copy()

    def torques(q):
        return pinch.joint_torques(replace(ep.reading, hand_q=q), command, robot_updated=True)

    torques(q)  # at this reading's time: the integrators do not move in the calls below
    before = torques(q)
    pinch.stiffen_held(held, 50.0, q)
    assert np.allclose(torques(q), before, rtol=1e-12, atol=1e-12)
    opened = q.copy()
    opened[held] -= 0.01
    rise = torques(opened) - torques(q)
    assert np.allclose(rise[held], 50.0 * 0.01, rtol=1e-9)
    others = np.setdiff1d(np.arange(q.size), held)
    assert np.allclose(rise[others], 0.0, atol=1e-12)
    ep.restore(snap)


def test_the_chef_at_mu_half_resists_issue_4s_roll_torque_about_its_handle(chef_mu_half_pivot):
    """Issue 4's hardest target: at μ = 0.5 (the cradle pinch) the held chef comes back from a +rx
    pulse (roll about the handle) of m‖g‖ × 0.05 m, with the hold's stiffened wrap
    (`hold_stiffness`); with the wrap's own soft PD the roll got through at 0.082 N m (docs/results.md)."""
    from knifegrip.geometry import mass_properties
    from knifegrip.report.grasp_report import STANDARD_GRAVITY, GraspLimits
    from knifegrip.phases.disturbance import DisturbanceSettings, survives

    scenario, scene, pivot = chef_mu_half_pivot  # the only test that continues its live state (conftest)
    assert scenario == Scenario(knife="chef", mu=0.5)
    assert pivot.success, pivot.reason
    grasp = run_power_grasp(scene, pivot, scenario.grasp.to_settings())
    assert grasp.success and grasp.grasp_type == "power", grasp.reason
    weight = mass_properties(scene.config.knife).mass * STANDARD_GRAVITY
    _, torque = GraspLimits().disturbance_targets(weight)
    ep = grasp.episode
    trial = survives(ep, ep.snapshot(), "+rx_Nm", torque, DisturbanceSettings())
    assert trial["ok"] and not trial["unstable"], trial
