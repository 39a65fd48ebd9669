"""Hold the robot at a joint configuration: gravity compensation plus joint PD.

Used while nothing else is controlled (settling the knife, the home pose). Torques are
clipped to each actuator's limits, as on the real drives.
"""

from __future__ import annotations

import numpy as np

from knifegrip.control.robot_model import RobotModel
from knifegrip.control.sensing import Reading


class JointHold:
    """tau = c(q, qd) + Kp (q_ref - q) - Kd qd on the arm and the hand's actuated joints."""

    def __init__(
        self,
        robot: RobotModel,
        *,
        arm_ref: np.ndarray,
        hand_ref: np.ndarray,
        arm_gains: tuple[float, float] = (400.0, 40.0),
        hand_gains: tuple[float, float] = (2.0, 0.05),
    ) -> None:
        self._robot = robot
        self.arm_ref = np.asarray(arm_ref, dtype=float)
        self.hand_ref = np.asarray(hand_ref, dtype=float)
        self._arm_gains = arm_gains
        self._hand_gains = hand_gains

    def joint_torques(self, reading: Reading) -> tuple[np.ndarray, np.ndarray]:
        """Desired torques on every arm joint and every hand joint (before actuator mapping)."""
        self._robot.update(reading)
        bias = self._robot.bias()
        lay = self._robot.layout
        kp, kd = self._arm_gains
        arm = bias[lay.index.arm_dof] + kp * (self.arm_ref - reading.arm_q) - kd * reading.arm_qd
        kp, kd = self._hand_gains
        hand = bias[lay.index.hand_dof] + kp * (self.hand_ref - reading.hand_q) - kd * reading.hand_qd
        return arm, hand
