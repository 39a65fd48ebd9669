"""The robot's motors: which joint each drives, its gear and its range, and the drives' command.

Controllers think in joint torques: six for the arm and one for every one of the hand's 24
joints (`HAND_JOINTS`). The simulation has 26 torque motors (6 UR10 + 20 hand, each named after
the joint it drives). Four hand joints have no motor: the distal J1 of FF, MF, RF and LF follows
the middle J2 through a joint equality, and the J2 motor drives the pair. With the coupling
written as theta_h = V q_h (theta_J1 = theta_J2 = q_J2), virtual work gives the independent
coordinates' generalised force V^T tau, so the J2 motor must deliver tau_J2 + tau_J1
(paper Sec. II-E).

`ActuatorMap.ctrl` then divides by the gear and clips to each motor's range, as the real
drives would, and reports which motors saturated so an episode can measure the fraction of
saturated commands. Index arrays are built once; a call is one compiled kernel (`motor_ctrl`).

The map is part of the cell's description (world), not of control: the gear, the ranges and the
drives' clipping are the hardware's, and every layer that reasons about the motors (the pinch's
strength in mechanics, the controllers, the episode) reads the same map.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from knifegrip import jit
from knifegrip.errors import ParameterError


@dataclass(frozen=True)
class ActuatorMap:
    """Maps desired joint torques (arm + hand) to the `ctrl` vector of the model's motors.

    Attributes:
        nu: length of the model's ctrl vector.
        n_arm: number of arm joints (the first entries of the stacked torque vector).
        n_hand: number of hand joints.
        motor_ids: actuator index of each mapped motor.
        source: index into the stacked torque vector ``[tau_arm, tau_hand]`` of the joint
            each motor drives.
        coupled_motor: positions in `motor_ids` of the motors that also carry a follower.
        coupled_source: index into the stacked torque vector of each follower joint (J1).
        scale: 1 / (gear * gain) per motor [ctrl per N m].
        low: lower command limit per motor [ctrl units].
        high: upper command limit per motor [ctrl units].
    """

    nu: int
    n_arm: int
    n_hand: int
    motor_ids: np.ndarray
    source: np.ndarray
    coupled_motor: np.ndarray
    coupled_source: np.ndarray
    scale: np.ndarray
    low: np.ndarray
    high: np.ndarray

    @classmethod
    def from_model(
        cls,
        model: mujoco.MjModel,
        *,
        arm_joints: Sequence[str],
        hand_joints: Sequence[str],
        coupled: Mapping[str, str],
        prefix: str = "",
    ) -> ActuatorMap:
        """Resolve the motors of `arm_joints` and `hand_joints` in `model`.

        Every joint gets a motor of the same name (with `prefix`), except the followers in
        `coupled` (follower -> leader), whose torque is added to the leader's motor.

        Args:
            model: the compiled simulation model.
            arm_joints: arm joint names, in the order of the arm torque vector.
            hand_joints: hand joint names, in the order of the hand torque vector.
            coupled: follower joint -> leader joint it follows 1:1 (both in `hand_joints`).
            prefix: prepended to every joint and motor name.

        Raises:
            ParameterError: a joint or motor is missing, a motor is not a plain torque motor
                on its joint (joint transmission, fixed gain, no bias, no dynamics), or a
                coupling names a joint outside `hand_joints`.
        """
        joints = [prefix + n for n in (*arm_joints, *hand_joints)]
        slot = {name: i for i, name in enumerate(joints)}
        followers = {prefix + f: prefix + lead for f, lead in coupled.items()}
        for follower, leader in followers.items():
            if follower not in slot or leader not in slot:
                raise ParameterError(
                    f"coupling {follower} -> {leader} names a joint that is not among the "
                    f"hand joints {list(hand_joints)}."
                )
        motor_names = [n for n in joints if n not in followers]
        motor_ids = np.array([_motor(model, name) for name in motor_names], dtype=int)
        position = {name: k for k, name in enumerate(motor_names)}
        torque_per_ctrl = model.actuator_gear[motor_ids, 0] * model.actuator_gainprm[motor_ids, 0]
        low = np.full(len(motor_ids), -np.inf)
        high = np.full(len(motor_ids), np.inf)
        ctrl_lim = model.actuator_ctrllimited[motor_ids].astype(bool)
        low[ctrl_lim] = model.actuator_ctrlrange[motor_ids[ctrl_lim], 0]
        high[ctrl_lim] = model.actuator_ctrlrange[motor_ids[ctrl_lim], 1]
        # The actuator force (= gain * ctrl for a motor) is clipped again to forcerange.
        gain = model.actuator_gainprm[motor_ids, 0]
        frc_lim = model.actuator_forcelimited[motor_ids].astype(bool)
        force_range = model.actuator_forcerange[motor_ids[frc_lim]] / gain[frc_lim, None]
        low[frc_lim] = np.maximum(low[frc_lim], force_range[:, 0])
        high[frc_lim] = np.minimum(high[frc_lim], force_range[:, 1])
        return cls(
            nu=int(model.nu),
            n_arm=len(arm_joints),
            n_hand=len(hand_joints),
            motor_ids=motor_ids,
            source=np.array([slot[n] for n in motor_names], dtype=int),
            coupled_motor=np.array([position[lead] for lead in followers.values()], dtype=int),
            coupled_source=np.array([slot[f] for f in followers], dtype=int),
            scale=1.0 / torque_per_ctrl,
            low=low,
            high=high,
        )

    @property
    def n_motors(self) -> int:
        """Number of mapped motors."""
        return len(self.motor_ids)

    def motor_torques(self, arm_tau: np.ndarray, hand_tau: np.ndarray) -> np.ndarray:
        """Joint torques each motor must deliver, V^T tau, before gear and limits [N m].

        Raises:
            ParameterError: `arm_tau` or `hand_tau` has the wrong shape.
        """
        arm_tau, hand_tau = self._checked(arm_tau, hand_tau)
        tau = np.concatenate((arm_tau, hand_tau))
        out = tau[self.source]
        out[self.coupled_motor] += tau[self.coupled_source]
        return out

    def ctrl(self, arm_tau: np.ndarray, hand_tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The full `ctrl` vector (nu,) and the saturation mask of the mapped motors.

        Args:
            arm_tau: desired arm joint torques [N m], in the map's arm-joint order.
            hand_tau: desired torques on all hand joints [N m], followers included.

        Returns:
            ``(ctrl, saturated)``: ctrl has length `nu` (actuators outside the map get 0);
            ``saturated[k]`` is True when motor ``motor_ids[k]`` was clipped to its range.

        Raises:
            ParameterError: `arm_tau` or `hand_tau` has the wrong shape.
        """
        arm_tau, hand_tau = self._checked(arm_tau, hand_tau)
        ctrl, saturated = np.zeros(self.nu), np.empty(self.n_motors, dtype=bool)
        self._kernel(*self.ctrl_arguments(arm_tau, hand_tau, ctrl, saturated))
        return ctrl, saturated

    def ctrl_arguments(self, arm_tau: np.ndarray, hand_tau: np.ndarray, ctrl: np.ndarray,
                       saturated: np.ndarray) -> tuple:
        """The arguments of `motor_ctrl`: `ctrl` as `ctrl` returns it into `ctrl` (nu,: zeros
        outside the map) and the mask into `saturated` (n_motors, bool), the torques not checked.
        For a caller that runs `motor_ctrl` inside its own kernel on buffers of these shapes."""
        return (arm_tau, hand_tau, self.source, self.coupled_motor, self.coupled_source, self.scale, self.low,
                self.high, self.motor_ids, ctrl, saturated)

    def _checked(self, arm_tau, hand_tau) -> tuple[np.ndarray, np.ndarray]:
        """The torques as float arrays of the map's shapes (ParameterError otherwise)."""
        if not (isinstance(arm_tau, np.ndarray) and arm_tau.dtype == np.float64):
            arm_tau = np.asarray(arm_tau, dtype=float)
        if not (isinstance(hand_tau, np.ndarray) and hand_tau.dtype == np.float64):
            hand_tau = np.asarray(hand_tau, dtype=float)
        if arm_tau.shape != (self.n_arm,):
            raise ParameterError(f"arm_tau must have shape ({self.n_arm},), got {arm_tau.shape}.")
        if hand_tau.shape != (self.n_hand,):
            raise ParameterError(f"hand_tau must have shape ({self.n_hand},), got {hand_tau.shape}.")
        return arm_tau, hand_tau

    @property
    def _kernel(self):
        """`motor_ctrl`, compiled when the kernels are used (once per map)."""
        kernel = self.__dict__.get("_compiled")
        if kernel is None:
            kernel = jit.compiled(motor_ctrl)
            object.__setattr__(self, "_compiled", kernel)  # a cache, not a field (frozen dataclass)
        return kernel


def motor_ctrl(arm_tau, hand_tau, source, coupled_motor, coupled_source, scale, low, high, motor_ids, ctrl,
               saturated) -> None:
    """ctrl[motor_ids] = clip(V^T tau * scale, low, high), NaN kept; saturated: clipped motors.

    The kernel of `ActuatorMap.ctrl`, on the arguments of `ActuatorMap.ctrl_arguments` (torques
    [N m], ctrl in the motors' units); public for callers that fuse it into their own kernel."""
    n_arm = arm_tau.shape[0]
    wanted = np.empty(source.shape[0])
    for k in range(source.shape[0]):
        j = source[k]
        wanted[k] = arm_tau[j] if j < n_arm else hand_tau[j - n_arm]
    for k in range(coupled_motor.shape[0]):  # the J2 motor also carries its follower J1
        j = coupled_source[k]
        wanted[coupled_motor[k]] += arm_tau[j] if j < n_arm else hand_tau[j - n_arm]
    for k in range(source.shape[0]):
        w = wanted[k] * scale[k]
        c = low[k] if w < low[k] else w  # np.maximum then np.minimum: NaN propagates
        c = high[k] if c > high[k] else c
        ctrl[motor_ids[k]] = c
        saturated[k] = c != w


def _motor(model: mujoco.MjModel, name: str) -> int:
    """Id of the plain torque motor `name` on the joint `name`."""
    joint_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
    if joint_id < 0:
        raise ParameterError(f"the model has no joint '{name}'.")
    act = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
    if act < 0:
        names = [model.actuator(i).name for i in range(model.nu)]
        raise ParameterError(f"the model has no motor '{name}'; its actuators are {names}.")
    plain = (
        model.actuator_trntype[act] == mujoco.mjtTrn.mjTRN_JOINT
        and model.actuator_trnid[act, 0] == joint_id
        and model.actuator_dyntype[act] == mujoco.mjtDyn.mjDYN_NONE
        and model.actuator_gaintype[act] == mujoco.mjtGain.mjGAIN_FIXED
        and model.actuator_biastype[act] == mujoco.mjtBias.mjBIAS_NONE
        and model.actuator_gear[act, 0] * model.actuator_gainprm[act, 0] != 0.0
    )
    if not plain:
        raise ParameterError(
            f"actuator '{name}' is not a torque motor on joint '{name}' (joint transmission, "
            "fixed non-zero gain, no bias, no activation dynamics)."
        )
    return act


__all__ = ["ActuatorMap", "motor_ctrl"]
