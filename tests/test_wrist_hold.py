"""The wrist's hold gains follow from the hand's inertia and the arm's bandwidth (control/wrist_hold.py)."""

import numpy as np
import pytest

from knifegrip.control.wiring import wire
from knifegrip.control.wrist_hold import WRIST_COLUMNS, WRIST_DAMPING_RATIO, WRIST_SEPARATION, wrist_hold_gains
from knifegrip.geometry import resolve_knife
from knifegrip.world.scene import SceneConfig, compile_scene


@pytest.fixture(scope="module")
def robot():
    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    wiring = wire(scene)
    wiring.robot.update(wiring.sensors.read(scene.make_data()))
    return wiring.robot


def test_each_wrist_joint_is_a_critically_damped_mode_faster_than_the_arm_by_the_separation(robot):
    kp, kd = wrist_hold_gains(robot, 1000.0)
    dofs = np.asarray(robot.layout.hand_dof)[WRIST_COLUMNS]
    inertia = np.diag(robot.mass_matrix())[dofs]
    omega = np.sqrt(kp / inertia)
    np.testing.assert_allclose(omega, WRIST_SEPARATION * np.sqrt(1000.0), rtol=1e-12)
    zeta = (kd + robot.model.dof_damping[dofs]) / (2.0 * np.sqrt(kp * inertia))
    np.testing.assert_allclose(zeta, WRIST_DAMPING_RATIO, rtol=1e-12)
    # the hold stays explicit-stable at 500 Hz (damping impulse per step well below the inertia)
    assert np.all((kd + robot.model.dof_damping[dofs]) * 0.002 < inertia)


def test_a_slower_arm_gets_a_softer_wrist(robot):
    fast, _ = wrist_hold_gains(robot, 1000.0)
    slow, _ = wrist_hold_gains(robot, 250.0)
    np.testing.assert_allclose(slow, fast / 4.0, rtol=1e-12)
