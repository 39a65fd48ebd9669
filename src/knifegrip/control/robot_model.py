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

from knifegrip.control.sensing import Reading, SensorLayout


class RobotModel:
    """Mass matrix, bias forces and Jacobians of the robot at a sensed state."""

    def __init__(self, model: mujoco.MjModel, layout: SensorLayout) -> None:
        self.model = _controller_copy(model)
        self.data = mujoco.MjData(self.model)
        self._layout = layout
        self.nv = self.model.nv
        self._mass = np.zeros((self.nv, self.nv))
        self._inertia_stale = True

    @property
    def layout(self) -> SensorLayout:
        return self._layout

    def update(self, reading: Reading) -> None:
        """Load the sensed joint state and evaluate kinematics and bias forces (M on demand)."""
        # the composite inertia (mj_crb) only when `mass_matrix` asks: the pinch and phase 2
        # read bias and Jacobians only, and nothing else depends on it
        load_sensed_state(self.model, self.data, self._layout, reading, inertia=False)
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
    ix = layout.index
    qpos, qvel = data.qpos, data.qvel
    qpos[ix.arm_qpos] = reading.arm_q
    qpos[ix.hand_qpos] = reading.hand_q
    qvel[ix.arm_dof] = reading.arm_qd
    qvel[ix.hand_dof] = reading.hand_qd
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    if inertia:
        mujoco.mj_crb(model, data)
    mujoco.mj_comVel(model, data)
    mujoco.mj_passive(model, data)
    mujoco.mj_rne(model, data, 0, data.qfrc_bias)


def _controller_copy(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of the model for control: no contacts, no constraints, same inertias."""
    m = copy.copy(model)  # MjModel copies are deep
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(
        mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    )
    return m
