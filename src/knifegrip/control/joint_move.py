"""A rest-to-rest joint move of the arm under computed torque, the hand's joints PD to a posture.

Phase 1's approach, descend and close move the robot between planned postures this way: the arm
along a quintic profile in joint space, tau_a = M_a (qdd_d + K_p e + K_d e_dot) + N_a, and each
hand joint toward its posture with gravity compensation and a soft PD. It reads a `Reading` and
the controller's private robot model, nothing else.
"""

from __future__ import annotations

import numpy as np

from knifegrip.control.robot_model import RobotModel
from knifegrip.control.sensing import Reading
from knifegrip.planning.timing import quintic_profile


class JointMove:
    """Computed torque of the arm along a quintic joint move; hand joints PD to a posture."""

    def __init__(self, robot: RobotModel, q_start, q_end, hand_start, hand_end, t0: float, duration: float) -> None:
        """Move the arm from `q_start` to `q_end` [rad] and the hand from `hand_start` to
        `hand_end` [rad] over `duration` [s] from time `t0` [s] (at rest before and after)."""
        self._robot = robot
        self.q0, self.q1 = np.asarray(q_start, float), np.asarray(q_end, float)
        self.h0, self.h1 = np.asarray(hand_start, float), np.asarray(hand_end, float)
        self.t0, self.T = t0, duration
        self.kp, self.kd = 400.0, 40.0
        """The arm's joint gains [1/s^2, 1/s]."""
        self.hkp, self.hkd = 2.0, 0.05
        """The hand's joint PD [N m/rad, N m s/rad]."""
        self._arm_block = np.ix_(robot.layout.arm_dof, robot.layout.arm_dof)

    def torques(self, reading: Reading, *, hand: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """The arm's joint torques and (with `hand`) the hand's [N m] at `reading` (the robot model
        updated to it)."""
        robot = self._robot
        lay = robot.layout
        s, sd, sdd = quintic_profile(min(max(reading.time - self.t0, 0.0), self.T), self.T)
        dq = self.q1 - self.q0
        q_d, qd_d, qdd_d = self.q0 + s * dq, sd * dq, sdd * dq
        mass = robot.mass_matrix()[self._arm_block]
        bias = robot.bias()
        acc = qdd_d + self.kp * (q_d - reading.arm_q) + self.kd * (qd_d - reading.arm_qd)
        arm = mass @ acc + bias[lay.index.arm_dof]
        h_d = self.h0 + s * (self.h1 - self.h0)
        hand_tau = bias[lay.index.hand_dof] + self.hkp * (h_d - reading.hand_q) - self.hkd * reading.hand_qd if hand else None
        return arm, hand_tau


__all__ = ["JointMove"]
