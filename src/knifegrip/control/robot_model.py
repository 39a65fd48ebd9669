"""The controller's own dynamic model of the robot.

A real controller evaluates the robot's mass matrix, bias forces and Jacobians from a model
fed with the encoder readings. So does this one: it keeps a private `MjData` (never the
simulation's) of the same `MjModel` with contacts and equality constraints switched off, writes
the sensed joint state into it and runs only the stages of the position/velocity pipeline that
the controllers read (kinematics, centres of mass, composite inertia M, com velocities, passive
forces, RNE bias: the same functions `mj_fwdPosition`/`mj_fwdVelocity` call, so the same
numbers, without the camera, tendon, factorisation, collision and transmission stages).
Writing into this private data moves nothing in the simulation.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from knifegrip import jit
from knifegrip.control.sensing import Reading, SensorLayout
from knifegrip.mujoco_c import mj_comPos, mj_comVel, mj_crb, mj_kinematics, mj_passive, mj_rne


class RobotModel:
    """Mass matrix, bias forces and Jacobians of the robot at a sensed state."""

    def __init__(self, model: mujoco.MjModel, layout: SensorLayout) -> None:
        self.model = _controller_copy(model)
        self.data = mujoco.MjData(self.model)
        self._layout = layout
        self.nv = self.model.nv
        self._mass = np.zeros((self.nv, self.nv))
        self._inertia_stale = True
        d = self.data
        self._private = (self.model._address, d._address, d.qpos, d.qvel, layout.addresses)
        self._bias = d.qfrc_bias
        self._evaluate = jit.compiled(evaluate_sensed_state)

    @property
    def layout(self) -> SensorLayout:
        return self._layout

    def update(self, reading: Reading) -> None:
        """Load the sensed joint state and evaluate kinematics and bias forces (M on demand)."""
        # the composite inertia (mj_crb) only when `mass_matrix` asks: the pinch and phase 2
        # read bias and Jacobians only, and nothing else depends on it
        self._evaluate(*self._private, reading.arm_q, reading.arm_qd, reading.hand_q, reading.hand_qd, False,
                       self._bias)
        self._inertia_stale = True

    def mass_matrix(self) -> np.ndarray:
        """Dense joint-space mass matrix (nv x nv), armature included."""
        if self._inertia_stale:
            mujoco.mj_crb(self.model, self.data)
            self._inertia_stale = False
        mujoco.mj_fullM(self.model, self.data, self._mass)
        return self._mass

    def bias(self) -> np.ndarray:
        """Coriolis, centrifugal and gravity forces c(q, qd) (nv,)."""
        return self.data.qfrc_bias

    def body_pose(self, body_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Position [m] and orientation (3x3) of a body at the sensed state (copies)."""
        d = self.data
        return d.xpos[body_id].copy(), d.xmat[body_id].reshape(3, 3).copy()

    def site_jacobian(self, site_id: int) -> np.ndarray:
        """(6, nv) Jacobian of a site: rows 0-2 linear, 3-5 angular, world frame."""
        jac = np.zeros((6, self.nv))
        mujoco.mj_jacSite(self.model, self.data, jac[:3], jac[3:], site_id)
        return jac

    def point_jacobian_translation(self, point: np.ndarray, body_id: int) -> np.ndarray:
        """(3, nv) translational Jacobian of a world point fixed to a body (rows 0-2 of
        `point_jacobian`, the rotational rows not computed)."""
        jac = np.zeros((3, self.nv))
        mujoco.mj_jac(self.model, self.data, jac, None, point, body_id)
        return jac

    def point_jacobian(self, point: np.ndarray, body_id: int) -> np.ndarray:
        """(6, nv) Jacobian of a world point fixed to a body."""
        jac = np.zeros((6, self.nv))
        mujoco.mj_jac(self.model, self.data, jac[:3], jac[3:], point, body_id)
        return jac


def load_sensed_state(
    model: mujoco.MjModel, data: mujoco.MjData, layout: SensorLayout, reading: Reading, *, inertia: bool = True
) -> None:
    """Write the sensed joint state into a controller's PRIVATE data and run the position and
    velocity stages (kinematics, Jacobians, M unless `inertia` is False, bias). Never pass the
    simulation's data."""
    jit.compiled(evaluate_sensed_state)(model._address, data._address, data.qpos, data.qvel, layout.addresses,
                                        reading.arm_q, reading.arm_qd, reading.hand_q, reading.hand_qd, inertia,
                                        data.qfrc_bias)


def evaluate_sensed_state(m, d, qpos, qvel, addresses, arm_q, arm_qd, hand_q, hand_qd, inertia, bias) -> None:
    """`load_sensed_state` on the private model's and data's addresses (m, d) and its qpos, qvel
    and qfrc_bias (`bias`); `addresses`: arm qpos | arm dofs | hand qpos | hand dofs (the
    layout's `addresses`). MuJoCo's pipeline stages through `knifegrip.mujoco_c`."""
    na, nh = arm_q.shape[0], hand_q.shape[0]
    for k in range(na):
        qpos[addresses[k]] = arm_q[k]
        qvel[addresses[na + k]] = arm_qd[k]
    for k in range(nh):
        qpos[addresses[2 * na + k]] = hand_q[k]
        qvel[addresses[2 * na + nh + k]] = hand_qd[k]
    mj_kinematics(m, d)
    mj_comPos(m, d)
    if inertia:
        mj_crb(m, d)
    mj_comVel(m, d)
    mj_passive(m, d)
    mj_rne(m, d, 0, bias)


def _controller_copy(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of the model for control: no contacts, no constraints, same inertias."""
    m = copy.copy(model)  # MjModel copies are deep
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(
        mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    )
    return m
