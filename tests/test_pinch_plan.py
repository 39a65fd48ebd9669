"""The pinch plan of phase 1 (posture, pivot path, squeeze window, strength) from a model of the
world alone: planned on the compiled scene at its keyframe, the simulation never stepped."""

import dataclasses

import numpy as np
import pytest

from knifegrip.geometry import mass_properties, resolve_knife
from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.planning.pinch_plan import (
    MIN_WINDOW_RATIO,
    PinchPlanSettings,
    SqueezeRefusal,
    attemptable,
    plan_pinch,
    squeeze_of,
)
from knifegrip.world.motors import ActuatorMap
from knifegrip.world.scene import SceneConfig, compile_scene
from knifegrip.world.shadow_hand import COUPLED_JOINTS, HAND_JOINTS
from knifegrip.world.ur10 import UR10_JOINTS


@pytest.fixture(scope="module")
def chef_plan():
    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    data = scene.make_data()  # the keyframe: the robot at home, the knife resting at K0
    knife = scene.knife_body_id
    motors = ActuatorMap.from_model(scene.model, arm_joints=UR10_JOINTS, hand_joints=HAND_JOINTS,
                                    coupled=COUPLED_JOINTS)
    contact = scene.config.contact
    params = ContactForceParams(mass=mass_properties(scene.config.knife).mass, mu=contact.mu, eta=contact.eta,
                                kappa=0.8)
    planned = plan_pinch(scene, motors, params, PinchPlanSettings(), data.xpos[knife].copy(),
                         data.xmat[knife].reshape(3, 3).copy(), data.qpos.copy(), np.array(scene.config.arm_home))
    assert data.time == 0.0  # nothing was stepped
    return planned


def test_the_chef_pinch_plans_an_attemptable_window_below_the_hands_strength(chef_plan):
    window = chef_plan.window
    assert attemptable(window) and window.f_max >= MIN_WINDOW_RATIO * window.f_min
    assert window.f_max <= chef_plan.strength.force
    assert window.f_min < squeeze_of(window) < window.f_max
    assert chef_plan.path.t01 == PinchPlanSettings().t01 and chef_plan.path.t12 == PinchPlanSettings().t12
    assert chef_plan.plan.pinch.edge_angle is None  # the level pinch: no fallback needed


def test_a_requested_squeeze_is_taken_and_a_narrow_window_refused(chef_plan):
    window = chef_plan.window
    assert squeeze_of(window, 2.5) == 2.5
    narrow = dataclasses.replace(window, f_max=1.1 * window.f_min)
    with pytest.raises(SqueezeRefusal, match="narrower than the thumb force's tracking error"):
        squeeze_of(narrow)
    assert squeeze_of(narrow, 2.5) == 2.5  # a requested squeeze is never refused


def _planning_inputs(knife: str, mu: float = 1.0, eta: float = 0.005):
    from knifegrip.world.contact import ContactSettings

    scene = compile_scene(SceneConfig(knife=resolve_knife(knife), contact=ContactSettings(mu=mu, eta=eta)))
    data = scene.make_data()
    k = scene.knife_body_id
    motors = ActuatorMap.from_model(scene.model, arm_joints=UR10_JOINTS, hand_joints=HAND_JOINTS,
                                    coupled=COUPLED_JOINTS)
    params = ContactForceParams(mass=mass_properties(scene.config.knife).mass, mu=mu, eta=eta, kappa=0.8)
    return scene, motors, params, data.xpos[k].copy(), data.xmat[k].reshape(3, 3).copy(), data.qpos.copy()


def test_the_window_bound_contains_the_planned_window(chef_plan):
    # the bound is the window of the shortest pivot any plan may take, without the motors: the
    # plan's own window (its longer pivot, the motors' bound) lies inside it, up to its sampling
    from knifegrip.planning.pinch_plan import BOUND_SLACK, window_bound

    scene, _, params, k_pos, k_rot, _ = _planning_inputs("chef")
    bound = window_bound(scene, params, PinchPlanSettings(), k_pos, k_rot, chef_plan.plan.pinch)
    assert bound.f_min <= chef_plan.window.f_min / BOUND_SLACK and bound.f_max >= chef_plan.window.f_max


def test_a_knife_whose_torsion_closes_every_window_is_refused_before_any_posture_and_by_the_full_plan_alike():
    # a box-handled knife at eta = 0.05 m, mu = 0.5 (the paper's far corner): every pinch's board
    # bound 2 eta F < tau_g lies below its cone bound; the bound says so first, the plan agrees
    from knifegrip.planning.grasp_plan import GraspPlanError

    scene, motors, params, k_pos, k_rot, qpos = _planning_inputs("nakiri", mu=0.5, eta=0.05)
    arm = np.array(scene.config.arm_home)
    with pytest.raises(SqueezeRefusal, match="no pinch of the handle leaves a squeeze window"):
        plan_pinch(scene, motors, params, PinchPlanSettings(), k_pos, k_rot, qpos, arm)
    try:
        full = plan_pinch(scene, motors, params, PinchPlanSettings(window_first=False), k_pos, k_rot, qpos, arm)
    except GraspPlanError:
        return  # refused on kinematics: no attempt either
    assert not attemptable(full.window)


def test_a_cradle_pinch_planned_from_its_neighbours_posture_is_the_one_planned_cold():
    # the cradle fallback starts each pair's posture solve from the nearest pair's (PostureSeeds):
    # the solve converges to the same optimum, so the plan is the cold plan's up to the solve's
    # tolerance (the chef at mu = 0.5, whose palm cradles the fallback plans)
    from knifegrip.planning.grasp_plan import PostureSeeds
    from knifegrip.planning.pinch_plan import plan_one_pinch

    scene, motors, params, k_pos, k_rot, qpos = _planning_inputs("chef", mu=0.5)
    arm, settings = np.array(scene.config.arm_home), PinchPlanSettings()
    seeds = PostureSeeds()
    args = (scene, motors, params, settings, k_pos, k_rot, qpos, arm)
    plan_one_pinch(*args, cradle=(0.0, np.radians(4.0)), approach=False, seeds=seeds)
    seeded = plan_one_pinch(*args, cradle=(0.0, np.radians(6.0)), approach=False, seeds=seeds)
    cold = plan_one_pinch(*args, cradle=(0.0, np.radians(6.0)), approach=False)
    assert seeded.plan.behind_heel == cold.plan.behind_heel
    assert np.abs(seeded.plan.grasp.q - cold.plan.grasp.q).max() < 1e-4  # rad
    assert abs(seeded.psi - cold.psi) < np.radians(0.01)
    assert seeded.window.f_min == pytest.approx(cold.window.f_min, rel=1e-3)
    assert seeded.window.f_max == pytest.approx(cold.window.f_max, rel=1e-3)


@pytest.mark.parametrize("knife, mu, eta", [("nakiri", 0.5, 0.05), ("chef", 0.6, 0.03), ("paring", 1.5, 0.04)])
def test_the_prospect_answers_as_every_pinchs_full_bound_would(knife, mu, eta):
    # window_prospect bounds a pinch in full only where its paper bounds leave it a chance; its
    # verdict and its reason (the widest bound's) are those of bounding every pinch in full
    from knifegrip.planning.pinch_plan import BOUND_SLACK, prospect_pinches, window_bound, window_prospect

    scene, _, params, k_pos, k_rot, _ = _planning_inputs(knife, mu=mu, eta=eta)
    settings = PinchPlanSettings()
    best = None
    for behind, pinch, what in prospect_pinches(scene, settings, k_rot, float(k_pos[2] - scene.config.board.top_z)):
        w = window_bound(scene, params, settings, k_pos, k_rot, pinch)
        ratio = w.f_max / w.f_min if w.feasible else 0.0
        if ratio >= BOUND_SLACK * MIN_WINDOW_RATIO:
            best = None
            break
        if best is None or ratio > best[0]:
            why = w.reason if not w.feasible else (f"its window {w.f_min:.3g}-{w.f_max:.3g} N is narrower than "
                                                     f"the thumb force's tracking error (a factor {MIN_WINDOW_RATIO:g})")
            best = (ratio, f"ℓ {1000 * behind:.0f} mm behind the heel, {what}: {why}")
    expected = "" if best is None else (
        f"no pinch of the handle leaves a squeeze window (the widest even on the shortest pivot: {best[1]})")
    assert window_prospect(scene, params, settings, k_pos, k_rot) == expected


@pytest.mark.parametrize("lowering_deg", [(0.0, 4.0), (4.0, 6.0)])
def test_a_cradle_pinch_whose_bound_is_not_worth_planning_plans_no_attemptable_window(lowering_deg):
    # the cradle fallback plans only crossings whose window bound is worth planning: the bound
    # contains the window of any posture of the pinch, so a pinch it rules out, planned in full
    # anyway, leaves no window to attempt (the chef at mu = 0.6, eta = 0.01; ℓ 20 % behind the heel)
    from knifegrip.planning.grasp_plan import GraspPlanError, palm_rotation_for
    from knifegrip.planning.handle_pinch import cradle_pinch
    from knifegrip.planning.pinch_plan import bound_worth_planning, plan_one_pinch

    scene, motors, params, k_pos, k_rot, qpos = _planning_inputs("chef", mu=0.6, eta=0.01)
    settings = PinchPlanSettings(behind_heel_fraction=0.2)
    spec, lowering = scene.config.knife, tuple(np.radians(lowering_deg))
    pinch = cradle_pinch(spec, k_rot, float(k_pos[2] - scene.config.board.top_z), 0.2 * spec.handle.length,
                         palm_rotation_for(k_rot)[1], lowering)
    assert not bound_worth_planning(scene, params, settings, k_pos, k_rot, pinch)
    try:
        planned = plan_one_pinch(scene, motors, params, settings, k_pos, k_rot, qpos, np.array(scene.config.arm_home),
                                 cradle=lowering, approach=False)
    except GraspPlanError:
        return  # no posture passes the kinematic checks: nothing to attempt either
    assert planned.plan.behind_heel == pytest.approx(0.2 * spec.handle.length)
    assert not attemptable(planned.window)
