"""Connects a compiled scene to the control layer: sensor layout, private robot model, motors."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco

from knifegrip.control.actuation import ActuatorMap
from knifegrip.control.robot_model import RobotModel
from knifegrip.control.sensing import SensorLayout, Sensors
from knifegrip.sim.scene import FORCE_SENSOR, KNIFE_BODY, TORQUE_SENSOR, Scene
from knifegrip.sim.shadow_hand import COUPLED_JOINTS, HAND_JOINTS
from knifegrip.sim.ur10 import UR10_JOINTS


@dataclass(frozen=True)
class Wiring:
    """What a controller needs to run on a scene, built once per episode."""

    sensors: Sensors
    robot: RobotModel
    actuators: ActuatorMap


def hand_collision_geoms(model: mujoco.MjModel) -> list[str]:
    """Names of the Shadow Hand's collision geoms: each one has tactile sensing."""
    return [model.geom(i).name for i in range(model.ngeom) if model.geom(i).name.startswith("rh_C_")]


def wire(scene: Scene) -> Wiring:
    """Sensors, private robot model and actuator map for `scene`."""
    model = scene.model
    layout = SensorLayout.from_model(
        model,
        arm_joints=UR10_JOINTS,
        hand_joints=HAND_JOINTS,
        force_sensor=FORCE_SENSOR,
        torque_sensor=TORQUE_SENSOR,
        knife_body=KNIFE_BODY,
        tactile_geoms=hand_collision_geoms(model),
    )
    return Wiring(
        sensors=Sensors(model, layout),
        robot=RobotModel(model, layout),
        actuators=ActuatorMap.from_model(
            model, arm_joints=UR10_JOINTS, hand_joints=HAND_JOINTS, coupled=COUPLED_JOINTS
        ),
    )
