"""Fingertips held in place while the palm moves (the paper's reorient, III-C): kinematics only."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from knifegrip.control.tip_hold import TipChain, TipHold
from knifegrip.control.wiring import wire
from knifegrip.geometry import resolve_knife
from knifegrip.world.scene import SceneConfig, compile_scene
from knifegrip.world.shadow_hand import FINGER_JOINTS, HAND_JOINTS

FINGERS = ("mf", "rf", "lf")


@pytest.fixture(scope="module")
def hand():
    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    wiring = wire(scene)
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    reading = wiring.sensors.read(data)
    column = {j: k for k, j in enumerate(HAND_JOINTS)}
    for f in FINGERS:  # bent fingers: a straight one cannot move its tip along itself
        for j in FINGER_JOINTS[f]:
            if j[-2:] in ("J3", "J2", "J1"):
                reading.hand_q[column[j]] = 0.6
    chains = tuple(TipChain.finger(scene.model.body(f"rh_{f}distal").id, FINGER_JOINTS[f], column) for f in FINGERS)
    return wiring.robot, reading, column, chains


def test_j1_follows_j2_one_to_one_and_the_other_joints_are_free():
    column = {j: k for k, j in enumerate(HAND_JOINTS)}
    chain = TipChain.finger(0, FINGER_JOINTS["lf"], column)  # J5 J4 J3 J2 J1
    np.testing.assert_array_equal(chain.coupling, [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 1]])
    np.testing.assert_array_equal(chain.columns, [column[j] for j in FINGER_JOINTS["lf"]])


def test_the_tips_return_to_where_they_were_when_the_wrist_turns(hand):
    robot, reading, column, chains = hand
    robot.update(reading)
    hold = TipHold(robot, chains)
    hold.start()
    ref = reading.hand_q.copy()
    # the palm moves: the wrist turns 0.05 rad; the finger joints then follow their targets exactly
    ref[column["rh_WRJ1"]] += 0.05
    wrist = ref[column["rh_WRJ1"]]
    reading.hand_q[:] = ref
    robot.update(reading)
    moved = hold.error()
    assert moved > 0.003
    for _ in range(200):
        hold.correct(ref)
        reading.hand_q[:] = ref
        robot.update(reading)
    assert hold.error() < 1e-4
    assert ref[column["rh_WRJ1"]] == wrist  # only the fingers' own joints move
    for f in FINGERS:  # the coupling holds on the targets
        assert ref[column[f"rh_{f.upper()}J1"]] == pytest.approx(ref[column[f"rh_{f.upper()}J2"]])
