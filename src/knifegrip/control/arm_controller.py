"""Task-space control of the arm with the hand as a sensed load (paper Sec. II-F, eq. 6).

    tau_a = M_a J_a^+ (alpha - Jdot_a qdot_a) + N_a + J_s^T f_s,
    alpha = xdd_d + K_d e_dot + K_p e + K_i int(e) dt,

with the paper's gains K_p = 1000, K_d = 20, K_i = 20 (fn. 6) on every axis by default.

Conventions:

* **Pose x_a** of a frame fixed to the hand or the flange (default: the ``rh_palm`` body frame),
  world coordinates. Rows 0-2 position, rows 3-5 orientation; the Jacobian rows follow MuJoCo
  (linear, then angular, both in world axes).
* **Orientation error** e_o = log(R_d R^T)^vee, the rotation vector (axis * angle, world axes,
  |e_o| <= pi) that turns the current orientation R into R_d. The paper parametrises x_a with
  Euler angles (fn. 3), which are singular (gimbal lock) and whose rates are not the angular
  velocity; the rotation vector is singularity-free for every error below pi, is zero exactly
  when R = R_d and, to first order, is the integral of omega_d - omega, so the velocity error
  is taken as e_dot = (v_d - v, omega_d - omega) and the feed-forward as (a_d, omegadot_d).
* **J_a** is the 6x6 block of the frame's Jacobian on the arm joints; the hand's joints are
  the hand controller's business. The frame's velocity and Jdot qdot are evaluated with the
  full sensed velocity (arm and hand), i.e. the arm also corrects what the wrist does to the
  palm. Jdot qdot comes from `mujoco.mj_jacDot` at the sensed state (the exact bias
  acceleration of the frame, no finite difference). J_a^+ is a damped least-squares inverse
  J^T (J J^T + lambda^2 I)^-1, equal to J^-1 as lambda -> 0 away from singularities.
* **Hand load** (`load`):
  - ``"sensor"`` (the paper): M_a and N_a are the dynamics of the arm *alone up to the F/T
    sensor*, and J_s^T f_s supplies everything beyond it. The private model is a copy of the
    simulation model whose bodies in the subtree of the sensor's body (sensor housing, hand
    adapter, forearm, hand) have zero mass and inertia: its arm block of M and arm rows of
    the bias are exactly those of an arm that ends at the sensor, while its kinematics
    (Jacobians of the palm and the sensor) are unchanged. The sensor reads the wrench the arm
    exerts on that subtree, in the sensor frame (`Reading.ft_force`, `ft_torque`); the arm
    feels its opposite, so the torque that balances it is +J_s^T (R_s f, R_s tau) with R_s the
    sensor's orientation at the sensed state and J_s the arm block of the sensor site's
    Jacobian.
  - ``"model"``: no sensor; the hand is a rigid part of the model at its sensed shape (full
    masses, arm block of the full M and arm rows of the full bias). A baseline.
  - ``"none"``: arm-only model and no load term (the hand's weight is left to feedback).
* **N_a** includes the joint damping of the model (``-qfrc_passive``), the controller's
  identified friction; armature is in M_a.

Only a `Reading` and the controller's private model are read; nothing writes the simulation.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import mujoco
import numpy as np

from knifegrip import jit
from knifegrip.control.robot_model import evaluate_sensed_state, load_sensed_state
from knifegrip.control.sensing import Reading, SensorLayout
from knifegrip.errors import ParameterError
from knifegrip.geometry.fixed_order import cholesky_solve, gram_cols, mat3_vec, matvec, matvec_t_cols
from knifegrip.mujoco_c import mj_fullM, mj_jac, mj_jacDot, mj_jacSite, mju_mat2Quat, mju_subQuat
from knifegrip.planning.timing import quintic_profile

LoadCompensation = Literal["sensor", "model", "none"]

PAPER_KP = 1000.0
"""K_a,p diagonal entry [1/s^2] (fn. 6)."""
PAPER_KD = 20.0
"""K_a,d diagonal entry [1/s] (fn. 6)."""
PAPER_KI = 20.0
"""K_a,i diagonal entry [1/s^3] (fn. 6)."""
DEFAULT_KD = 60.0
"""K_a,d diagonal entry used by default [1/s]: ζ ≈ 0.95 at K_p = 1000, where the paper's 20 is
ζ = 0.32. In this simulation the palm then sways in roll with the knife at 5-11 Hz. On a square tip
the sway rocked the point from corner to corner and walked it 12-31 mm across a grippy board (sweep
runs 64, 76, 135, 153); at 60 the same runs slide 0.6-1.0 mm (docs/decisions.md). The paper's
value stays a scenario setting (``arm.kd``)."""


@dataclass(frozen=True)
class PoseTarget:
    """Desired pose of the controlled frame and its derivatives at one instant (world axes).

    Attributes:
        position: p_d [m], (3,).
        rotation: R_d, 3x3 frame-to-world.
        linear_velocity: dp_d/dt [m/s].
        angular_velocity: omega_d [rad/s].
        linear_acceleration: d2p_d/dt2 [m/s^2].
        angular_acceleration: domega_d/dt [rad/s^2].
    """

    position: np.ndarray
    rotation: np.ndarray
    linear_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    linear_acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_acceleration: np.ndarray = field(default_factory=lambda: np.zeros(3))


PoseTrajectory = Callable[[float], PoseTarget]
"""A desired trajectory: time [s] -> `PoseTarget`."""


@dataclass(frozen=True)
class QuinticPoseMove:
    """Rest-to-rest move: translate by `displacement` and turn by `rotation_vector`, quintic.

    p_d(t) = p0 + s(t) dp and R_d(t) = exp(s(t) [r]x) R0 with s the quintic profile over
    `duration` starting at `start_time`; the rotation is about a fixed world axis, so
    omega_d = s' r and omegadot_d = s'' r exactly. Before the start and after the end the
    target is at rest.

    Attributes:
        start_position: p0 [m].
        start_rotation: R0, 3x3.
        displacement: dp [m], world axes.
        rotation_vector: r = axis * angle [rad], world axes.
        duration: T [s], > 0.
        start_time: t0 [s].
    """

    start_position: np.ndarray
    start_rotation: np.ndarray
    displacement: np.ndarray
    rotation_vector: np.ndarray
    duration: float
    start_time: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ParameterError(
                f"duration must be a positive number of seconds, got {self.duration!r}."
            )

    def __call__(self, t: float) -> PoseTarget:
        s, sd, sdd = quintic_profile(min(max(t - self.start_time, 0.0), self.duration), self.duration)
        dp = np.asarray(self.displacement, dtype=float)
        r = np.asarray(self.rotation_vector, dtype=float)
        turn = np.empty(9)
        quat = np.empty(4)
        angle = float(np.linalg.norm(r))
        if angle > 0.0:
            mujoco.mju_axisAngle2Quat(quat, r / angle, s * angle)
        else:
            quat[:] = (1.0, 0.0, 0.0, 0.0)
        mujoco.mju_quat2Mat(turn, quat)
        return PoseTarget(
            position=np.asarray(self.start_position, dtype=float) + s * dp,
            rotation=turn.reshape(3, 3) @ np.asarray(self.start_rotation, dtype=float),
            linear_velocity=sd * dp,
            angular_velocity=sd * r,
            linear_acceleration=sdd * dp,
            angular_acceleration=sdd * r,
        )


@dataclass(frozen=True)
class ArmControllerConfig:
    """Everything the arm controller depends on besides the model.

    Attributes:
        frame: name of the controlled frame (a body's frame or a site).
        frame_kind: ``"body"`` or ``"site"``.
        kp: K_a,p diagonal, 6 entries (3 position, 3 orientation) [1/s^2].
        kd: K_a,d diagonal [1/s].
        ki: K_a,i diagonal [1/s^3].
        load: how the hand's load is handled (see the module docstring).
        pinv_damping: lambda of the damped least-squares J_a^+ [m or rad]; 0 = plain inverse.
        integral_limit: bound on each entry of int(e) dt [m s or rad s] (anti-windup).
    """

    frame: str = "rh_palm"
    frame_kind: Literal["body", "site"] = "body"
    kp: tuple[float, ...] = (PAPER_KP,) * 6
    kd: tuple[float, ...] = (DEFAULT_KD,) * 6
    ki: tuple[float, ...] = (PAPER_KI,) * 6
    load: LoadCompensation = "sensor"
    pinv_damping: float = 1e-4
    integral_limit: float = 0.05

    def __post_init__(self) -> None:
        for name in ("kp", "kd", "ki"):
            gains = np.asarray(getattr(self, name), dtype=float)
            if gains.shape != (6,) or not np.all(np.isfinite(gains)) or np.any(gains < 0):
                raise ParameterError(
                    f"{name} must be 6 finite non-negative gains, got {getattr(self, name)!r}."
                )
        if self.frame_kind not in ("body", "site"):
            raise ParameterError(f"frame_kind must be 'body' or 'site', got {self.frame_kind!r}.")
        if self.load not in ("sensor", "model", "none"):
            raise ParameterError(f"load must be 'sensor', 'model' or 'none', got {self.load!r}.")
        if not (math.isfinite(self.pinv_damping) and self.pinv_damping >= 0):
            raise ParameterError(f"pinv_damping must be finite and >= 0, got {self.pinv_damping!r}.")
        if not self.integral_limit > 0:
            raise ParameterError(f"integral_limit must be > 0, got {self.integral_limit!r}.")


class ArmController:
    """The paper's task-space arm controller on a private model fed with sensor readings."""

    def __init__(
        self,
        model: mujoco.MjModel,
        layout: SensorLayout,
        config: ArmControllerConfig = ArmControllerConfig(),
    ) -> None:
        """Build the private model (see the module docstring for what it contains).

        Raises:
            ParameterError: the frame does not exist, or the layout's force/torque sensors are
                not a force and a torque sensor on one site.
        """
        self.config = config
        self._layout = layout
        self._ft_site = _ft_site(model, layout)
        self._model = _private_copy(model, model.site_bodyid[self._ft_site], config.load)
        self._data = mujoco.MjData(self._model)
        m, nv = self._model, self._model.nv
        if config.frame_kind == "body":
            self._frame = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, config.frame)
        else:
            self._frame = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, config.frame)
        if self._frame < 0:
            raise ParameterError(f"the model has no {config.frame_kind} named '{config.frame}'.")
        is_body = config.frame_kind == "body"
        self._is_body = is_body
        self._frame_body = self._frame if is_body else int(m.site_bodyid[self._frame])
        self._arm = np.asarray(layout.arm_dof, dtype=int)
        if len(self._arm) != 6:
            raise ParameterError(
                f"the arm controller needs 6 arm joints, the layout has {len(self._arm)}."
            )
        self._arm_block = np.ix_(self._arm, self._arm)
        self._kp = np.asarray(config.kp, dtype=float)
        self._kd = np.asarray(config.kd, dtype=float)
        self._ki = np.asarray(config.ki, dtype=float)
        # work arrays, allocated once
        self._mass = np.zeros((nv, nv))
        self._jacs = np.zeros((3, 6, nv))  # the frame's J, its Jdot, the F/T site's J
        self._jac, self._jac_dot, self._jac_s = self._jacs
        self._quats = np.zeros((3, 4))  # the frame's, the target's, and (3 entries) the rotation vector
        self._error = np.zeros(6)
        self._error_dot = np.zeros(6)
        self._integral = np.zeros(6)
        self._reg = float(config.pinv_damping**2)
        self._gram = np.zeros((6, 6))
        self._work = np.zeros((_WORK_ROWS, 6))
        self._gains = np.array((self._kp, self._kd, self._ki))  # rows K_p, K_d, K_i
        self._limit = float(config.integral_limit)
        self._last_time: float | None = None
        self._tick, self._torque = jit.compiled(arm_tick), jit.compiled(_arm_torque)
        d = self._data
        ints = np.array((self._frame, self._frame_body, self._ft_site, is_body, config.load == "sensor"), dtype=np.int64)
        self._private = (m._address, d._address, ints, d.qpos, d.qvel, d.xpos, d.xmat, d.site_xpos, d.site_xmat,
                         d.qfrc_bias, d.qfrc_passive, layout.addresses)

    @property
    def pose_error(self) -> np.ndarray:
        """e = x_d - x of the last call: position [m] and rotation vector [rad] (view)."""
        return self._error

    @property
    def velocity_error(self) -> np.ndarray:
        """e_dot of the last call: [m/s] and [rad/s] (view)."""
        return self._error_dot

    def reset(self) -> None:
        """Forget the integral and the time of the last call (start of a new motion)."""
        self._integral[:] = 0.0
        self._last_time = None

    def frame_pose(self, reading: Reading) -> tuple[np.ndarray, np.ndarray]:
        """Position [m] and orientation (3x3) of the controlled frame at the sensed state."""
        self._load(reading)
        return self._frame_pose()

    def arm_dynamics(self, reading: Reading) -> tuple[np.ndarray, np.ndarray]:
        """M_a (6x6) [kg m^2] and N_a (6,) [N m] of the private model at the sensed state."""
        self._load(reading)
        mujoco.mj_fullM(self._model, self._data, self._mass)
        arm, d = self._arm, self._data
        return self._mass[self._arm_block].copy(), d.qfrc_bias[arm] - d.qfrc_passive[arm]

    def set_damping(self, kd: Sequence[float]) -> None:
        """Replace K_a,d (6 diagonal entries [1/s]) from now on."""
        kd = np.asarray(kd, dtype=float)
        if kd.shape != (6,) or not np.all(np.isfinite(kd)) or np.any(kd < 0):
            raise ParameterError(f"kd must be 6 finite non-negative numbers, got {kd!r}")
        self._kd = kd.copy()
        self._gains[1] = self._kd

    def joint_torques(self, reading: Reading, target: PoseTarget) -> np.ndarray:
        """tau_a for the six arm joints [N m] (before actuator limits), eq. (6) inverted."""
        # One call of `arm_tick` (compiled, knifegrip.jit): the sensed state into the private
        # model, MuJoCo's pipeline, quaternions, Jacobians and M (its C functions, by address),
        # then the law, its products in a fixed order.
        tau = np.empty(6)
        if not self._tick(*self.tick_arguments(reading, target, tau)):
            self.singular_torques(reading, tau)
        return tau

    def tick_arguments(self, reading: Reading, target: PoseTarget, tau: np.ndarray) -> tuple:
        """The arguments of `arm_tick` for this tick, tau_a into `tau` (6,); the tick's time is
        kept for the next one's integral step. For a caller that runs `arm_tick` inside its
        own kernel; `singular_torques` when it returns False."""
        rot_d = target.rotation
        if not (rot_d.dtype == np.float64 and rot_d.flags.c_contiguous):
            rot_d = np.ascontiguousarray(rot_d, dtype=float)
        integrate = self._last_time is not None
        dt = reading.time - self._last_time if integrate else 0.0
        self._last_time = reading.time
        return (*self._private, reading.arm_q, reading.arm_qd, reading.hand_q, reading.hand_qd, reading.ft_force,
                reading.ft_torque, rot_d.reshape(9), target.position, target.linear_velocity, target.angular_velocity,
                target.linear_acceleration, target.angular_acceleration, self._jacs, self._mass, self._quats,
                self._gains, self._integral, integrate, dt, self._limit, self._reg, self._work, self._gram,
                self._error, self._error_dot, tau)

    def singular_torques(self, reading: Reading, tau: np.ndarray) -> None:
        """tau_a into `tau` after `arm_tick` found J_a J_a^T singular (pinv_damping = 0): the
        Moore-Penrose solution, then the same torques."""
        d = self._data
        qacc = np.linalg.lstsq(self._jac[:, self._arm], self._work[0], rcond=None)[0]
        self._torque(qacc, self._arm, self._mass, d.qfrc_bias, d.qfrc_passive, self.config.load == "sensor",
                     d.site_xmat[self._ft_site], reading.ft_force, reading.ft_torque, self._jac_s, self._work, tau)

    def _load(self, reading: Reading) -> None:
        load_sensed_state(self._model, self._data, self._layout, reading)

    def _frame_pose(self) -> tuple[np.ndarray, np.ndarray]:
        d = self._data
        if self.config.frame_kind == "body":
            return d.xpos[self._frame], d.xmat[self._frame].reshape(3, 3)
        return d.site_xpos[self._frame], d.site_xmat[self._frame].reshape(3, 3)


_WORK_ROWS = 6
"""Rows of `_arm_law`'s scratch: alpha, task, qacc, wrench, twist, Jdot qdot."""


def arm_tick(m, d, ints, qpos, qvel, xpos, xmat, site_xpos, site_xmat, bias, passive, addresses, arm_q, arm_qd,
             hand_q, hand_qd, ft_force, ft_torque, rot_d9, p_d, v_d, w_d, a_d, wd_d, jacs, mass, quats, gains,
             integral, integrate, dt, limit, reg, work, gram, error, error_dot, tau) -> bool:
    """One tick of `ArmController.joint_torques` on the private model's and data's addresses (m,
    d) and views: the sensed state loaded and evaluated, the frame's pose (ints: frame, its
    body, the F/T site, frame is a body, load is "sensor"), the rotation vector of R_d R^T in
    the frame's axes (MuJoCo's quaternion helpers), J, Jdot, M, J_s, then `_arm_law`."""
    evaluate_sensed_state(m, d, qpos, qvel, addresses, arm_q, arm_qd, hand_q, hand_qd, True, bias)
    f, body, site, sensor = ints[0], ints[1], ints[2], ints[4] != 0
    if ints[3] != 0:
        pos, rot9 = xpos[f], xmat[f]
    else:
        pos, rot9 = site_xpos[f], site_xmat[f]
    mju_mat2Quat(quats[0], rot9)
    mju_mat2Quat(quats[1], rot_d9)
    rotvec = quats[2, 0:3]
    mju_subQuat(rotvec, quats[1], quats[0])  # frame axes: R_d = R exp(r)
    mj_jac(m, d, jacs[0, 0:3], jacs[0, 3:6], pos, body)
    mj_jacDot(m, d, jacs[1, 0:3], jacs[1, 3:6], pos, body)
    mj_fullM(m, d, mass)
    if sensor:
        mj_jacSite(m, d, jacs[2, 0:3], jacs[2, 3:6], site)
    na = arm_q.shape[0]
    return _arm_law(pos, rot9, rotvec, p_d, v_d, w_d, a_d, wd_d, jacs[0], jacs[1], qvel, gains, integral, integrate,
                    dt, limit, reg, addresses[na:2 * na], mass, bias, passive, sensor, site_xmat[site], ft_force,
                    ft_torque, jacs[2], work, gram, error, error_dot, tau)


def _arm_law(pos, rot9, rotvec, p_d, v_d, w_d, a_d, wd_d, jac, jac_dot, qvel, gains, integral, integrate, dt,
             limit, reg, arm, mass, bias, passive, sensor, site_rot9, ft_force, ft_torque, jac_s, work, gram,
             error, error_dot, tau) -> bool:
    """Eq. (6) from the private model's evaluations: the pose and velocity errors into `error`,
    `error_dot`, the integral updated (clipped to ±limit, NaN kept), alpha into work[0] and
    tau_a into `tau`; False (tau unset) when J_a J_a^T + reg I is singular."""
    alpha, task, qacc, twist, bias_acc = work[0], work[1], work[2], work[4], work[5]
    tmp = work[3]
    for i in range(3):
        error[i] = p_d[i] - pos[i]
    mat3_vec(rot9, rotvec, tmp)  # the rotation vector in world axes
    for i in range(3):
        error[3 + i] = tmp[i]
    matvec(jac, qvel, twist)
    matvec(jac_dot, qvel, bias_acc)
    for i in range(3):
        error_dot[i] = v_d[i] - twist[i]
        error_dot[3 + i] = w_d[i] - twist[3 + i]
    if integrate:
        lo, hi = -limit, limit
        for i in range(6):
            v = integral[i] + dt * error[i]
            integral[i] = lo if v < lo else hi if v > hi else v  # np.clip, NaN kept
    for i in range(6):
        acc = a_d[i] if i < 3 else wd_d[i - 3]
        alpha[i] = gains[0, i] * error[i] + gains[1, i] * error_dot[i] + gains[2, i] * integral[i] + acc - bias_acc[i]
    gram_cols(jac, arm, reg, gram)  # J_a J_a^T + lambda^2 I, J_a the arm columns
    if not cholesky_solve(gram, alpha, task):
        return False
    matvec_t_cols(jac, arm, task, qacc)  # J_a^+ alpha = J_a^T (J_a J_a^T + lambda^2 I)^-1 alpha
    _arm_torque(qacc, arm, mass, bias, passive, sensor, site_rot9, ft_force, ft_torque, jac_s, work, tau)
    return True


def _arm_torque(qacc, arm, mass, bias, passive, sensor, site_rot9, ft_force, ft_torque, jac_s, work, tau) -> None:
    """tau = M_a qacc + N_a (+ J_s^T f_s with the sensed wrench in world axes, load "sensor")."""
    n = arm.shape[0]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += mass[arm[i], arm[j]] * qacc[j]
        tau[i] = s + bias[arm[i]] - passive[arm[i]]
    if sensor:
        w, balance = work[3], work[4]
        mat3_vec(site_rot9, ft_force, w[0:3])  # the wrench the arm exerts on the hand, world axes
        mat3_vec(site_rot9, ft_torque, w[3:6])
        matvec_t_cols(jac_s, arm, w, balance)
        for i in range(n):
            tau[i] += balance[i]


def _ft_site(model: mujoco.MjModel, layout: SensorLayout) -> int:
    """The site of the layout's force and torque sensors (they must share it)."""
    found: dict[int, tuple[int, int, int]] = {}
    for i in range(model.nsensor):
        adr = int(model.sensor_adr[i])
        if adr in (layout.force_adr, layout.torque_adr):
            kind, obj = int(model.sensor_type[i]), int(model.sensor_objtype[i])
            found[adr] = (kind, obj, int(model.sensor_objid[i]))
    force, torque = found.get(layout.force_adr), found.get(layout.torque_adr)
    site = int(mujoco.mjtObj.mjOBJ_SITE)
    if (
        force is None
        or torque is None
        or force[0] != mujoco.mjtSensor.mjSENS_FORCE
        or torque[0] != mujoco.mjtSensor.mjSENS_TORQUE
        or force[1] != site
        or torque[1] != site
        or force[2] != torque[2]
    ):
        raise ParameterError(
            "the layout's force and torque sensors must be a force and a torque sensor on one site."
        )
    return force[2]


def _subtree(model: mujoco.MjModel, root: int) -> np.ndarray:
    """Ids of `root` and all its descendants."""
    inside = np.zeros(model.nbody, dtype=bool)
    inside[root] = True
    for b in range(root + 1, model.nbody):  # parents precede children in MuJoCo's body order
        inside[b] = inside[model.body_parentid[b]]
    return np.flatnonzero(inside)


def _private_copy(model: mujoco.MjModel, sensor_body: int, load: LoadCompensation) -> mujoco.MjModel:
    """Controller copy: no contacts or constraints; for ``load != "model"`` the sensor's
    subtree is massless, which leaves the arm's dynamics up to the sensor."""
    m = copy.copy(model)  # MjModel copies are deep
    off = mujoco.mjtDisableBit
    m.opt.disableflags |= int(off.mjDSBL_CONTACT) | int(off.mjDSBL_CONSTRAINT)
    if load != "model":
        below = _subtree(m, sensor_body)
        m.body_mass[below] = 0.0
        m.body_inertia[below] = 0.0
    return m


def hold_pose(position: Sequence[float] | np.ndarray, rotation: np.ndarray) -> PoseTarget:
    """A target at rest at `position` [m] with orientation `rotation` (3x3)."""
    return PoseTarget(position=np.array(position, dtype=float), rotation=np.array(rotation, dtype=float))


__all__ = [
    "DEFAULT_KD",
    "PAPER_KD",
    "PAPER_KI",
    "PAPER_KP",
    "ArmController",
    "ArmControllerConfig",
    "LoadCompensation",
    "PoseTarget",
    "PoseTrajectory",
    "QuinticPoseMove",
    "arm_tick",
    "hold_pose",
]
