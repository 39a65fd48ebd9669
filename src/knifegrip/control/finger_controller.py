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

from knifegrip import jit
from knifegrip.control.robot_model import RobotModel
from knifegrip.control.sensing import Reading
from knifegrip.geometry.fixed_order import mat3_vec, matvec
from knifegrip.mujoco_c import mj_jac
from knifegrip.world.fingertip import FingertipPoint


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


def same_press_ref(ref: float, q: float, kp_old: float, kp_new: float) -> float:
    """The reference at which a joint PD of stiffness kp_new presses at the posture q as one of
    stiffness kp_old with reference ref does: kp_new (ref' - q) = kp_old (ref - q)."""
    return q + kp_old * (ref - q) / kp_new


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
        self._last_time: float | None = None
        self._n_hand = n_hand
        lay = robot.layout
        self._hand_dof = np.asarray(lay.hand_dof, dtype=int)
        self._tips = np.array([thumb.body_id, index.body_id])
        self._local = np.array([thumb.local_point, index.local_point], dtype=float)
        self._columns = tuple(np.asarray(t.hand_columns, dtype=int) for t in (thumb, index))
        self._dofs = tuple(self._hand_dof[c] for c in self._columns)
        self._points = np.zeros((2, 3))
        self._jacs = np.zeros((2, 3, robot.nv))
        self._state = np.zeros(_STATE)  # ∫e dt of thumb and index [m s], ∫(F_d - F) dt [N s]
        self._work = np.zeros((4, 3))
        self._packed: tuple[FingerGains | None, np.ndarray] = (None, np.zeros(_GAINS))
        self._tick = jit.compiled(pinch_tick)
        d = robot.data
        self._private = (robot.model._address, d._address, d.xpos, d.xmat, d.qvel, d.qfrc_bias)
        self.last_thumb_force = 0.0

    def stiffen_held(self, columns: np.ndarray, kp: float, q: np.ndarray) -> None:
        """Hold the held joints `columns` with stiffness kp [N m/rad] about the posture q, pressing
        there as they do now: each reference moves so that kp (ref - q) keeps its value."""
        for c in np.asarray(columns, dtype=int):
            self.hold_ref[c] = same_press_ref(self.hold_ref[c], q[c], self._hold_kp[c], kp)
            self._hold_kp[c] = kp

    def reset_integrators(self) -> None:
        self._state[:] = 0.0
        self._last_time = None

    def joint_torques(self, reading: Reading, command: FingerCommand, *, robot_updated: bool = False) -> np.ndarray:
        """Hand joint torques (all hand joints, followers included) for one tick."""
        # One call of `pinch_tick` (compiled, knifegrip.jit): the fingertips' points and
        # Jacobians (MuJoCo's mj_jac, by address), then the law, products in a fixed order.
        if not robot_updated:
            self._robot.update(reading)
        tau = np.empty(self._n_hand)
        c = command
        self._tick(*self.tick_arguments(reading, (c.thumb_point, c.index_point, c.thumb_velocity, c.index_velocity,
                                                  c.thumb_feedforward, c.index_feedforward, c.thumb_normal),
                                        c.thumb_force, tau))
        return tau

    def tick_arguments(self, reading: Reading, vectors: tuple, thumb_force: float | None, tau: np.ndarray) -> tuple:
        """The arguments of `pinch_tick` for this tick (robot model updated), the hand's torques
        into `tau`; `vectors`: the command's thumb and index points, their velocities, their
        feed-forwards and the thumb's normal, in that order. The tick's time and the thumb's
        felt force are kept. For a caller that runs `pinch_tick` inside its own kernel."""
        dt = 0.0 if self._last_time is None else reading.time - self._last_time
        self._last_time = reading.time
        measured = float(reading.tactile_normal_force[self.thumb.tactile_slot])
        self.last_thumb_force = measured
        force = thumb_force
        return (*self._private, self._tips, self._local, self._points, self._jacs, self._hand_dof, self._hold_kp,
                self._hold_kd, self.hold_ref, reading.hand_q, reading.hand_qd, *vectors, force is not None,
                0.0 if force is None else float(force), measured, self._gain_array(), self._state, dt,
                *self._columns, *self._dofs, self._work, tau)

    @property
    def last_points(self) -> tuple[np.ndarray, np.ndarray]:
        """The fingertips' controlled points of the last tick (copies)."""
        return self._points[0].copy(), self._points[1].copy()

    def _gain_array(self) -> np.ndarray:
        """The gains as `_pinch_law` reads them, packed again only when `gains` is replaced."""
        g = self.gains
        if self._packed[0] is not g:
            self._packed = (g, np.array((g.kp, g.ki, g.kd, g.integral_limit, g.force_kp, g.force_ki, g.force_kd,
                                         g.force_integral_limit), dtype=float))
        return self._packed[1]


_STATE = 7
_GAINS = 8


def pinch_tick(m, d, xpos, xmat, qvel, bias, tips, local, points, jacs, hand_dof, hold_kp, hold_kd, hold_ref,
               hand_q, hand_qd, p1_d, p2_d, v1_d, v2_d, f1_d, f2_d, n, force_control, force_d, measured, gains,
               state, dt, th_cols, ff_cols, th_dofs, ff_dofs, work, tau) -> None:
    """One tick of `PinchController.joint_torques` on the robot model's addresses (m, d) and
    views: the fingertips' points, their translational Jacobians (mj_jac), then `_pinch_law`."""
    _tip_points(xpos, xmat, tips, local, points)
    for k in range(2):  # only the finger's own joints push on its tip (the law reads its columns)
        mj_jac(m, d, jacs[k], None, points[k], tips[k])
    _pinch_law(jacs, qvel, bias, hand_dof, hold_kp, hold_kd, hold_ref, hand_q, hand_qd, points, p1_d, p2_d, v1_d,
               v2_d, f1_d, f2_d, n, force_control, force_d, measured, gains, state, dt, th_cols, ff_cols, th_dofs,
               ff_dofs, work, tau)


def _tip_points(xpos, xmat, bodies, local, points) -> None:
    """points[k] = x_b + R_b local[k]: the controlled point of each fingertip, world frame."""
    for k in range(bodies.shape[0]):
        b = bodies[k]
        mat3_vec(xmat[b], local[k], points[k])
        for i in range(3):
            points[k, i] += xpos[b, i]


def _pinch_law(jacs, qvel, bias, hand_dof, hold_kp, hold_kd, hold_ref, hand_q, hand_qd, points, p1_d, p2_d,
               v1_d, v2_d, f1_d, f2_d, n, force_control, force_d, measured, gains, state, dt, th_cols, ff_cols,
               th_dofs, ff_dofs, work, tau) -> None:
    """tau = N_h + hold PD + J_1^T F_1 + J_2^T F_2 (the module docstring's law) into `tau`; the
    integrals in `state` updated (gains: kp, ki, kd, integral_limit, force_kp, force_ki,
    force_kd, force_integral_limit)."""
    kp, ki, kd, limit = gains[0], gains[1], gains[2], gains[3]
    vel, f_th, f_ff, tmp = work[0], work[1], work[2], work[3]
    for i in range(hand_dof.shape[0]):
        tau[i] = bias[hand_dof[i]] + (hold_kp[i] * (hold_ref[i] - hand_q[i]) - hold_kd[i] * hand_qd[i])

    matvec(jacs[0], qvel, vel)  # thumb: position law + f_1,d
    for i in range(3):
        e = p1_d[i] - points[0, i]
        state[i] = _clipped(state[i] + e * dt, limit)
        f_th[i] = kp * e + ki * state[i] - kd * (vel[i] - v1_d[i]) + f1_d[i]
    if force_control:  # else closing: position control in every direction
        error = force_d - measured
        state[6] = min(max(state[6] + error * dt, -gains[7]), gains[7])
        normal_force = force_d + gains[4] * error + gains[5] * state[6]
        for i in range(3):  # S⊥ f = (I - n n^T) f
            tmp[i] = f_th[i] - n[i] * (n[0] * f_th[0] + n[1] * f_th[1] + n[2] * f_th[2])
        along = max(normal_force, 0.0) - gains[6] * (n[0] * (vel[0] - v1_d[0]) + n[1] * (vel[1] - v1_d[1])
                                                    + n[2] * (vel[2] - v1_d[2]))
        for i in range(3):
            f_th[i] = tmp[i] + n[i] * along

    matvec(jacs[1], qvel, vel)  # index: position law + f_2,d
    for i in range(3):
        e = p2_d[i] - points[1, i]
        state[3 + i] = _clipped(state[3 + i] + e * dt, limit)
        f_ff[i] = f2_d[i] + kp * e + ki * state[3 + i] - kd * (vel[i] - v2_d[i])

    _add_jt(jacs[0], th_cols, th_dofs, f_th, tau)
    _add_jt(jacs[1], ff_cols, ff_dofs, f_ff, tau)


def _clipped(v: float, limit: float) -> float:
    """v clipped to ±limit, NaN kept (np.clip's result)."""
    return limit if v > limit else -limit if v < -limit else v


def _add_jt(jac, cols, dofs, f, tau) -> None:
    """tau[cols[k]] += J[:, dofs[k]] · f: a fingertip force through its finger's own joints."""
    for k in range(cols.shape[0]):
        d = dofs[k]
        tau[cols[k]] += jac[0, d] * f[0] + jac[1, d] * f[1] + jac[2, d] * f[2]


__all__ = ["FingerCommand", "FingerGains", "PinchController", "pinch_tick", "same_press_ref"]
