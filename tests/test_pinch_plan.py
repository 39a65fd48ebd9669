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
