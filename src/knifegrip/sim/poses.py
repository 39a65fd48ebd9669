"""Palm trajectories of phase 2: a quintic turn about a fixed world point plus a translation."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from knifegrip.control.arm_controller import PoseTarget
from knifegrip.geometry.vec3 import cross3
from knifegrip.planning.timing import quintic_profile


def rotation_matrix(rotvec: np.ndarray) -> np.ndarray:
    """exp([r]x) of a rotation vector r [rad] (3x3)."""
    r = np.asarray(rotvec, dtype=float)
    angle = float(np.linalg.norm(r))
    quat, mat = np.array([1.0, 0.0, 0.0, 0.0]), np.empty(9)
    if angle > 0.0:
        mujoco.mju_axisAngle2Quat(quat, r / angle, angle)
    mujoco.mju_quat2Mat(mat, quat)
    return mat.reshape(3, 3)


@dataclass(frozen=True)
class TurnAbout:
    """Rest-to-rest move of a frame: turn by `rotvec` about the world point `center` and
    translate by `displacement`, both along one quintic profile s(t) over `duration`:

        p(t) = center + s dp + exp(s [r]x) (p_start - center),   R(t) = exp(s [r]x) R_start,

    with exact velocity and acceleration (the axis is fixed in the world)."""

    center: np.ndarray
    start_position: np.ndarray
    start_rotation: np.ndarray
    rotvec: np.ndarray
    displacement: np.ndarray
    duration: float
    start_time: float

    def __call__(self, t: float) -> PoseTarget:
        s, sd, sdd = quintic_profile(min(max(t - self.start_time, 0.0), self.duration), self.duration)
        r, dp = np.asarray(self.rotvec, float), np.asarray(self.displacement, float)
        turn = rotation_matrix(s * r)
        q = turn @ (self.start_position - self.center)
        w, wd = sd * r, sdd * r
        return PoseTarget(position=self.center + s * dp + q, rotation=turn @ self.start_rotation,
                          linear_velocity=sd * dp + cross3(w, q), angular_velocity=w,
                          linear_acceleration=sdd * dp + cross3(wd, q) + cross3(w, cross3(w, q)),
                          angular_acceleration=wd)

    @property
    def end_time(self) -> float:
        return self.start_time + self.duration


def still(position: np.ndarray, rotation: np.ndarray) -> PoseTarget:
    """A target at rest."""
    return PoseTarget(position=np.array(position, dtype=float), rotation=np.array(rotation, dtype=float))


__all__ = ["TurnAbout", "rotation_matrix", "still"]
