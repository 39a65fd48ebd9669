"""Fingertips held in place while the palm moves (paper III-C, t5 → t6).

"Fingers 3, 4, 5 have their tip positions maintained while joint angles changing passively to
accommodate the palm motion." A real hand does this with fingertip position control: each tick,
the fingertip's sensed position (forward kinematics of the joint encoders) is compared with
where it was when the hold began, and the finger's joint targets move by a damped
least-squares step that cancels the error. The step is added to the targets, so whatever
press the joint targets carried into the handle (the wrap's) is kept.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from knifegrip.control.robot_model import RobotModel


@dataclass(frozen=True)
class TipChain:
    """One finger: its distal link and the joints that move its tip."""

    body_id: int
    """The distal link whose centre of mass is the held point."""
    columns: np.ndarray
    """Hand-vector columns of the finger's joints."""
    coupling: np.ndarray
    """(len(columns), k): columns = coupling @ free joints (J1 follows J2 one to one)."""

    @classmethod
    def finger(cls, body_id: int, joints: tuple[str, ...], column: Mapping[str, int]) -> TipChain:
        """A Shadow Hand finger from its joint names (…J2, J1: J1 coupled to J2, as the
        tendon-driven hand and the model's equality have it) and the hand vector's columns."""
        free = [n for n in joints if not n.endswith("J1")]
        coupling = np.array([[1.0 if n == f or (n.endswith("J1") and f == n[:-1] + "2") else 0.0 for f in free]
                             for n in joints])
        return cls(body_id, np.array([column[n] for n in joints]), coupling)


class TipHold:
    """Joint-target corrections that keep each chain's tip where it was at `start`."""

    def __init__(self, robot: RobotModel, chains: tuple[TipChain, ...], *, gain: float = 0.1,
                 damping: float = 0.005) -> None:
        """`gain`: share of the error corrected per tick [1]; `damping`: DLS λ [m]."""
        self._robot = robot
        self._chains = chains
        self._gain, self._damping2 = gain, damping * damping
        self._hand_dof = np.asarray(robot.layout.hand_dof)
        self._goals: list[np.ndarray] = []

    def start(self) -> None:
        """Hold the tips where the sensed state has them now (after `RobotModel.update`)."""
        self._goals = [self._robot.data.xipos[c.body_id].copy() for c in self._chains]

    def error(self) -> float:
        """Largest tip distance from its goal now [m]."""
        d = self._robot.data
        return max(float(np.linalg.norm(d.xipos[c.body_id] - g)) for c, g in zip(self._chains, self._goals))

    def correct(self, joint_ref: np.ndarray) -> None:
        """Move `joint_ref` (hand vector, in place) by this tick's step toward the goals."""
        d = self._robot.data
        for chain, goal in zip(self._chains, self._goals):
            point = d.xipos[chain.body_id]
            jac = self._robot.point_jacobian_translation(point, chain.body_id)
            j = jac[:, self._hand_dof[chain.columns]] @ chain.coupling
            step = j.T @ np.linalg.solve(j @ j.T + self._damping2 * np.eye(3), goal - point)
            joint_ref[chain.columns] += self._gain * (chain.coupling @ step)


__all__ = ["TipChain", "TipHold"]
