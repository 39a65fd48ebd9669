"""Hybrid force/position control of the thumb and index fingertips (paper II-G).

Each finger i controls the point of its fingertip cap that the placement put on the handle
(fixed in the distal link), toward the desired contact point p_i,d(t) of the knife's desired
pose, with the desired contact force f_i,d(t) of II-D as feed-forward:

    index (position control):  F_2 = f_2,d + K_p e_2 + K_i ∫e_2 - K_d v_2
    thumb (force along n_1, position across):
        F_1 = S⊥ (K_p e_1 + K_i ∫e_1 - K_d v_1)
              + n_1 (F_d + K_f,p (F_d - F) + K_f,i ∫(F_d - F)) - K_d,n (n_1·v_1) n_1
              + S⊥ f_1,d
    tau_i = J_i^T F_i + N_i            (N_i: the finger's rows of c(q, qd))

with S⊥ = I - n_1 n_1^T the selection of the position-controlled directions (the paper's
S_1v), n_1 the handle's inward normal at p_1 (the thumb pushes along it) and F the sensed
normal force of the thumb's tip (tactile). The paper writes the same law through the finger's
reduced dynamics, tau = M_h H^-1 (alpha - Hdot qd) + N_h + J_h^T w, with acceleration gains;
for a fingertip of a few tens of grams M_h turns K_f,p = 500 1/s^2 into a stiffness of
≈ 10 N/m, far below the ≈ 5000 N/m the pivot needed in MuJoCo (pivot_findings.md: 500 N/m
let the knife roll out). The gains here are therefore stiffnesses [N/m] and dampings
[N s/m] at the fingertip (docs/decisions.md).

The wrist and the other fingers hold their joints (PD plus bias compensation).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from knifegrip.control.robot_model import RobotModel
from knifegrip.control.sensing import Reading, as_slice


@dataclass(frozen=True)
class FingerGains:
    """Fingertip gains (Cartesian, world axes)."""

    kp: float = 5000.0
    """Position stiffness [N/m]."""
    kd: float = 8.0
    """Damping of a free fingertip [N s/m] (explicit at 500 Hz, a free fingertip rings above
    ~100)."""
    kd_holding: float = 80.0
    """Damping once the knife is held (pivot, hold) [N s/m]. The knife yawing on the two
    fingertips' stiffness is a ~4 Hz mode that `kd` alone damps at ~2 %; the sway it excites
    lifts the point off the board in hops."""
    ki: float = 0.0
    """Integral gain on the fingertip position error [N/(m s)]. Off by default: during the
    pivot the episode's steering integrates the error of the knife itself, and a fingertip
    integral (2e4 was tried) adds phase lag to the knife's ~4 Hz yaw mode on the fingertips
    (nakiri: 5.5 -> 3.9 mm slip without it, paring and utility no longer drop the knife)."""
    force_kp: float = 0.3
    """Proportional gain on the thumb's normal-force error [-]."""
    force_ki: float = 20.0
    """Integral gain on the thumb's normal-force error [1/s]."""
    force_kd: float = 2.0
    """Damping of the thumb along its normal [N s/m]."""
    integral_limit: float = 2e-4
    """Bound on each entry of ∫e dt [m s] (anti-windup)."""
    force_integral_limit: float = 0.3
    """Bound on ∫(F_d - F) dt [N s]."""


@dataclass(frozen=True)
class FingertipPoint:
    """A point fixed to a finger's distal link and the joints that move it."""

    body_id: int
    local_point: np.ndarray
    """Point in the distal body frame [m]."""
    hand_columns: np.ndarray
    """Indices, into the hand's joint vector, of the joints that move this finger."""
    tactile_slot: int
    """Row of `Reading.tactile_*` of this fingertip's geom."""


@dataclass
class FingerCommand:
    """Desired contact for one control tick (world frame)."""

    thumb_point: np.ndarray
    index_point: np.ndarray
    thumb_normal: np.ndarray
    """Unit direction the thumb pushes along (the handle's inward normal at p1)."""
    thumb_force: float | None
    """Desired normal force of the thumb [N]; None: position control along the normal too."""
    thumb_feedforward: np.ndarray
    """Desired thumb force on the knife (3,) [N]; only its part across the normal is used."""
    index_feedforward: np.ndarray
    """Desired index force on the knife (3,) [N]."""
    thumb_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    """Desired velocity of the thumb's contact point [m/s]."""
    index_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))


class PinchController:
    """Thumb under normal-force control, index under position control, the rest held."""

    def __init__(
        self,
        robot: RobotModel,
        thumb: FingertipPoint,
        index: FingertipPoint,
        hold_ref: np.ndarray,
        *,
        gains: FingerGains = FingerGains(),
        hold_gains: tuple[float, float] = (2.0, 0.05),
        wrist_gains: tuple[float, float] = (30.0, 0.5),
        wrist_columns: np.ndarray = np.array([0, 1]),
    ) -> None:
        self._robot = robot
        self.thumb, self.index = thumb, index
        self.hold_ref = np.asarray(hold_ref, dtype=float).copy()
        self.gains = gains
        n_hand = len(robot.layout.hand_dof)
        self._hold_kp = np.full(n_hand, hold_gains[0])
        self._hold_kd = np.full(n_hand, hold_gains[1])
        self._hold_kp[wrist_columns], self._hold_kd[wrist_columns] = wrist_gains
        active = np.concatenate([thumb.hand_columns, index.hand_columns])
        self._hold_kp[active] = 0.0
        self._hold_kd[active] = 0.0
        self._int_th = [0.0, 0.0, 0.0]  # ∫e dt of each fingertip [m s]
        self._int_ff = [0.0, 0.0, 0.0]
        self._int_force = 0.0
        self._last_time: float | None = None
        self._n_hand = n_hand
        self._finger_index = {t.body_id: (as_slice(t.hand_columns), as_slice(robot.layout.hand_dof[t.hand_columns]))
                              for t in (thumb, index)}
        self.last_points: tuple[np.ndarray, np.ndarray] = (np.zeros(3), np.zeros(3))
        self.last_thumb_force = 0.0

    def reset_integrators(self) -> None:
        self._int_th = [0.0, 0.0, 0.0]
        self._int_ff = [0.0, 0.0, 0.0]
        self._int_force = 0.0
        self._last_time = None

    def _point(self, tip: FingertipPoint) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World point, velocity and hand-joint Jacobian (3, n_hand) of a fingertip point."""
        data = self._robot.data
        rot = data.xmat[tip.body_id].reshape(3, 3)
        point = data.xpos[tip.body_id] + rot @ tip.local_point
        jac = self._robot.point_jacobian_translation(point, tip.body_id)
        vel = jac @ data.qvel
        # Only the finger's own joints push on its tip: the wrist is held, the arm is the
        # arm controller's.
        hand_jac = np.zeros((3, self._n_hand))
        columns, dofs = self._finger_index[tip.body_id]
        hand_jac[:, columns] = jac[:, dofs]
        return point, vel, hand_jac

    def joint_torques(self, reading: Reading, command: FingerCommand, *, robot_updated: bool = False) -> np.ndarray:
        """Hand joint torques (all hand joints, followers included) for one tick."""
        if not robot_updated:
            self._robot.update(reading)
        g = self.gains
        dt = 0.0 if self._last_time is None else reading.time - self._last_time
        self._last_time = reading.time
        lay = self._robot.layout
        tau = self._robot.bias()[lay.index.hand_dof].copy()
        tau += self._hold_kp * (self.hold_ref - reading.hand_q) - self._hold_kd * reading.hand_qd

        p_th, v_th, j_th = self._point(self.thumb)
        p_ff, v_ff, j_ff = self._point(self.index)
        self.last_points = (p_th, p_ff)

        # Element-wise arithmetic on Python floats (the same IEEE operations, in the same order,
        # as numpy's on 3-vectors, without ~0.5 us of call overhead each); products stay numpy.
        n = command.thumb_normal
        kp, ki, kd = g.kp, g.ki, g.kd
        e, self._int_th = _error_and_integral(command.thumb_point, p_th, self._int_th, dt, g.integral_limit)
        measured = float(reading.tactile_normal_force[self.thumb.tactile_slot])
        self.last_thumb_force = measured
        f_th = np.array([kp * x + ki * i - kd * (v - vd) + f for x, i, v, vd, f in zip(  # position law + f_1,d
            e, self._int_th, v_th.tolist(), command.thumb_velocity.tolist(), command.thumb_feedforward.tolist())])
        if command.thumb_force is not None:  # else closing: position control in every direction
            error = command.thumb_force - measured
            self._int_force = min(max(self._int_force + error * dt, -g.force_integral_limit), g.force_integral_limit)
            normal_force = command.thumb_force + g.force_kp * error + g.force_ki * self._int_force
            f_th = _across(n) @ f_th
            f_th += n * (max(normal_force, 0.0) - g.force_kd * float(n @ (v_th - command.thumb_velocity)))

        e, self._int_ff = _error_and_integral(command.index_point, p_ff, self._int_ff, dt, g.integral_limit)
        f_ff = np.array([f + kp * x + ki * i - kd * (v - vd) for f, x, i, v, vd in zip(
            command.index_feedforward.tolist(), e, self._int_ff, v_ff.tolist(), command.index_velocity.tolist())])

        tau += j_th.T @ f_th + j_ff.T @ f_ff
        return tau


def _across(n: np.ndarray) -> np.ndarray:
    """I - n n^T (3x3), the same operations as ``np.eye(3) - np.outer(n, n)`` on floats."""
    a, b, c = n.tolist()
    ab, ac, bc = a * b, a * c, b * c
    return np.array(((1.0 - a * a, 0.0 - ab, 0.0 - ac), (0.0 - b * a, 1.0 - b * b, 0.0 - bc),
                     (0.0 - c * a, 0.0 - c * b, 1.0 - c * c)))


def _error_and_integral(target: np.ndarray, point: np.ndarray, integral: list[float], dt: float,
                        limit: float) -> tuple[list[float], list[float]]:
    """e = target - point [m] and the integral after this tick, clipped to ±limit [m s], on
    floats: the same operations as ``np.clip(integral + e * dt, -limit, limit)`` (NaN kept)."""
    e = [a - b for a, b in zip(target.tolist(), point.tolist())]
    lo = -limit
    sums = [i + x * dt for i, x in zip(integral, e)]
    return e, [limit if v > limit else lo if v < lo else v for v in sums]


__all__ = ["FingerCommand", "FingerGains", "FingertipPoint", "PinchController"]
