"""Palm trajectories of phase 2: a quintic turn about a fixed world point plus a translation."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from knifegrip import jit
from knifegrip.control.arm_controller import PoseTarget
from knifegrip.geometry.fixed_order import cross, mat3_mat3, mat3_vec, rotvec_to_mat
from knifegrip.planning.timing import quintic, quintic_profile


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

    def __post_init__(self) -> None:
        # the fixed inputs of `_turn_about` packed once: rotvec | displacement | center | start | R_start
        packed = np.concatenate([np.asarray(v, dtype=float).reshape(-1) for v in (
            self.rotvec, self.displacement, self.center, self.start_position, self.start_rotation)])
        object.__setattr__(self, "_packed", packed)  # a cache, not a field (frozen dataclass)
        object.__setattr__(self, "_kernel", jit.compiled(_turn_about_at))
        quintic_profile(0.0, self.duration)  # the duration checked once (ParameterError), not every tick

    def __call__(self, t: float) -> PoseTarget:
        out = np.empty(24)  # position | rotation (row-major) | v | omega | a | omegadot
        self._kernel(t, self.start_time, self.duration, self._packed, out)
        return PoseTarget(position=out[0:3], rotation=out[3:12].reshape(3, 3), linear_velocity=out[12:15],
                          angular_velocity=out[15:18], linear_acceleration=out[18:21], angular_acceleration=out[21:24])

    @property
    def end_time(self) -> float:
        return self.start_time + self.duration


def _turn_about_at(t, start_time, duration, packed, out) -> None:
    """`_turn_about` at time t [s]: the quintic profile of `quintic_profile` (t clamped to the
    move, then s, s' and s'' as it scales them)."""
    s, ds, dds = quintic(min(max(t - start_time, 0.0), duration) / duration)
    _turn_about(s, ds / duration, dds / (duration * duration), packed, out)


def _turn_about(s, sd, sdd, packed, out) -> None:
    """`TurnAbout`'s pose, twist and acceleration at profile values s, s', s'' into `out`
    (packed: rotvec r, displacement dp, center, start position, start rotation row-major):
    p = center + s dp + q, q = exp(s [r]x)(p_start - center); R = exp(s [r]x) R_start;
    v = s' dp + w x q; a = s'' dp + wd x q + w x (w x q), with w = s' r, wd = s'' r."""
    r, dp, center, start, rot0 = packed[0:3], packed[3:6], packed[6:9], packed[9:12], packed[12:21]
    turn, arm, q, w, wd, c1, c2, c3 = np.empty(9), np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3), \
        np.empty(3), np.empty(3)
    for i in range(3):
        arm[i] = s * r[i]
    rotvec_to_mat(arm, turn)
    for i in range(3):
        arm[i] = start[i] - center[i]
        w[i] = sd * r[i]
        wd[i] = sdd * r[i]
    mat3_vec(turn, arm, q)
    mat3_mat3(turn, rot0, out[3:12])
    cross(w, q, c1)
    cross(wd, q, c2)
    cross(w, c1, c3)
    for i in range(3):
        out[i] = center[i] + s * dp[i] + q[i]
        out[12 + i] = sd * dp[i] + c1[i]
        out[15 + i] = w[i]
        out[18 + i] = sdd * dp[i] + c2[i] + c3[i]
        out[21 + i] = wd[i]


def still(position: np.ndarray, rotation: np.ndarray) -> PoseTarget:
    """A target at rest."""
    return PoseTarget(position=np.array(position, dtype=float), rotation=np.array(rotation, dtype=float))


__all__ = ["TurnAbout", "rotation_matrix", "still"]
