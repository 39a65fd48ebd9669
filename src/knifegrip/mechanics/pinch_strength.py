"""How hard the pinch can squeeze: the fingers' motors bound the squeeze window from above.

The squeeze window of II-D (`knifegrip.mechanics.squeeze_window`) knows the knife, the contacts and
the board, not the hand. A finger presses F along the handle's normal with the joint torques
J^T n F, and the Shadow Hand's small motors run out long before the board bound of a heavy knife.
On the cleaver at the defaults the window's geometric mean, 11.0 N, kept the index's FFJ2 motor
clipped on every tick of the pivot. The index then no longer held the handle where its position
control put it.

`pinch_strength` computes, at the planned grasp posture, the largest normal force each fingertip
can press with while every motor stays within `STRENGTH_MARGIN` of its range. The gravity torque
of the posture is counted; the rest of the range is kept for the tangential loads and the feedback.
The smaller of the two fingertips' bounds is the upper bound of the squeeze.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from knifegrip.world.fingertip import FingertipPoint
from knifegrip.world.motors import ActuatorMap

STRENGTH_MARGIN = 0.8
"""Share of a motor's range the squeeze may use [1]: the same 20 % reserve as the desired forces'
friction margin κ = 0.8, here for the tangential loads and the feedback."""


@dataclass(frozen=True)
class PinchStrength:
    """The largest squeeze the pinch's motors allow at a posture.

    Attributes:
        force: the smaller fingertip's bound [N].
        finger: the fingertip that sets it.
        motor: the model's name of the motor that binds first.
    """

    force: float
    finger: str
    motor: str

    def reason(self) -> str:
        return (f"the {self.finger}'s motor {self.motor} reaches {STRENGTH_MARGIN:.0%} of its range at "
                f"F = {self.force:.3g} N in the pinch posture")


def pinch_strength(model: mujoco.MjModel, qpos: np.ndarray, tips: Sequence[tuple[str, FingertipPoint, np.ndarray]],
                   hand_dof: np.ndarray, actuators: ActuatorMap, *, margin: float = STRENGTH_MARGIN) -> PinchStrength:
    """The largest normal force every fingertip can press at the posture `qpos` (see the module).

    Args:
        tips: (name, fingertip, unit direction it pushes the handle along in world) per finger.
        hand_dof: the model's dof index of each hand joint (`SensorLayout.hand_dof`).
    """
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)  # at rest: qfrc_bias is the posture's gravity torque
    gravity_hand = np.zeros(actuators.n_hand)
    best = PinchStrength(math.inf, "", "")
    for name, tip, normal in tips:
        dofs = hand_dof[tip.hand_columns]
        point = data.xpos[tip.body_id] + data.xmat[tip.body_id].reshape(3, 3) @ tip.local_point
        jacp = np.zeros((3, model.nv))
        mujoco.mj_jac(model, data, jacp, None, point, tip.body_id)
        per_newton = np.zeros(actuators.n_hand)
        per_newton[tip.hand_columns] = jacp[:, dofs].T @ normal
        gravity_hand[:] = 0.0
        gravity_hand[tip.hand_columns] = data.qfrc_bias[dofs]
        unit = actuators.motor_torques(np.zeros(actuators.n_arm), per_newton) * actuators.scale
        held = actuators.motor_torques(np.zeros(actuators.n_arm), gravity_hand) * actuators.scale
        for k in np.flatnonzero(np.abs(unit) > 1e-12):
            limit = margin * (actuators.high[k] if unit[k] > 0 else actuators.low[k])
            force = (limit - held[k]) / unit[k]
            if force < best.force:
                best = PinchStrength(float(force), name, model.actuator(int(actuators.motor_ids[k])).name)
    return best


__all__ = ["STRENGTH_MARGIN", "PinchStrength", "pinch_strength"]
