"""Connects a compiled scene to the control layer: sensor layout, private robot model, motors.

It sits in control because what it builds is control's (the sensing boundary, the controller's
private model) from the cell's description (`knifegrip.world`: the scene's names, the robot's
joints, its motors); the phases and the sweeps take a `Wiring` and never the names.
"""

from __future__ import annotations

from dataclasses import dataclass

from knifegrip.control.robot_model import RobotModel
from knifegrip.control.sensing import SensorLayout, Sensors
from knifegrip.control.sensor_models import SensorModelSettings, build_model
from knifegrip.world.motors import ActuatorMap
from knifegrip.world.scene import FORCE_SENSOR, KNIFE_BODY, TORQUE_SENSOR, Scene
from knifegrip.world.shadow_hand import COUPLED_JOINTS, HAND_JOINTS, hand_collision_geoms
from knifegrip.world.ur10 import UR10_JOINTS


@dataclass(frozen=True)
class Wiring:
    """What a controller needs to run on a scene, built once per episode."""

    sensors: Sensors
    robot: RobotModel
    actuators: ActuatorMap


def wire(scene: Scene, sensing: SensorModelSettings | None = None, seed: int = 0) -> Wiring:
    """Sensors, private robot model and actuator map for `scene`; `sensing`: the sensor models
    (`knifegrip.control.sensor_models`; None or the ideal profile: exact sensing, no model),
    their generator seeded with `seed`."""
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
        sensors=Sensors(model, layout, None if sensing is None else build_model(sensing, seed)),
        robot=RobotModel(model, layout),
        actuators=ActuatorMap.from_model(
            model, arm_joints=UR10_JOINTS, hand_joints=HAND_JOINTS, coupled=COUPLED_JOINTS
        ),
    )


__all__ = ["Wiring", "wire"]
