"""The sensing boundary: everything a controller may know about the world.

A real cell has joint encoders on the arm and the hand, a 6-axis force/torque sensor between
flange and hand, tactile sensing of the contact forces on the hand's links, and a vision system
that tracks the knife's pose and twist. This module is the only place in `knifegrip.control`
that reads the simulation's `mjData`; controllers receive a `Reading` and nothing else. Nothing
here writes to the simulation.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class SensorLayout:
    """Indices into the simulation, resolved once from names."""

    arm_qpos: np.ndarray
    arm_dof: np.ndarray
    hand_qpos: np.ndarray
    hand_dof: np.ndarray
    force_adr: int
    torque_adr: int
    knife_body: int
    knife_qpos: int
    """Address of the knife's free joint in qpos (3 position + 4 quaternion)."""
    knife_dof: int
    """Address of the knife's free joint in qvel (3 linear, world + 3 angular, knife frame)."""
    tactile_geoms: np.ndarray
    """Hand collision geoms with tactile sensing, in the order of `Reading.tactile_force`."""

    @classmethod
    def from_model(
        cls,
        model: mujoco.MjModel,
        *,
        arm_joints: list[str] | tuple[str, ...],
        hand_joints: list[str] | tuple[str, ...],
        force_sensor: str,
        torque_sensor: str,
        knife_body: str,
        tactile_geoms: list[str] | tuple[str, ...],
    ) -> SensorLayout:
        arm = [model.joint(n) for n in arm_joints]
        knife_id = model.body(knife_body).id
        knife_joint = int(model.body_jntadr[knife_id])
        if knife_joint < 0 or model.jnt_type[knife_joint] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError(f"body {knife_body!r} must have a free joint (the knife is a free body)")
        hand = [model.joint(n) for n in hand_joints]
        return cls(
            arm_qpos=np.array([int(j.qposadr[0]) for j in arm]),
            arm_dof=np.array([int(j.dofadr[0]) for j in arm]),
            hand_qpos=np.array([int(j.qposadr[0]) for j in hand]),
            hand_dof=np.array([int(j.dofadr[0]) for j in hand]),
            force_adr=int(model.sensor(force_sensor).adr[0]),
            torque_adr=int(model.sensor(torque_sensor).adr[0]),
            knife_body=knife_id,
            knife_qpos=int(model.jnt_qposadr[knife_joint]),
            knife_dof=int(model.jnt_dofadr[knife_joint]),
            tactile_geoms=np.array([model.geom(n).id for n in tactile_geoms], dtype=int),
        )


@dataclass
class Reading:
    """One sample of every sensor, in SI units and world coordinates unless stated."""

    time: float
    arm_q: np.ndarray
    arm_qd: np.ndarray
    hand_q: np.ndarray
    hand_qd: np.ndarray
    ft_force: np.ndarray
    """Force the arm exerts on everything below the sensor, in the sensor frame [N]."""
    ft_torque: np.ndarray
    """Torque of that wrench about the sensor origin, in the sensor frame [N m]."""
    knife_pos: np.ndarray
    """Knife-frame origin [m] (vision)."""
    knife_rot: np.ndarray
    """Knife-frame orientation, 3x3 knife-to-world (vision)."""
    knife_lin_vel: np.ndarray
    """Velocity of the knife-frame origin [m/s] (vision)."""
    knife_ang_vel: np.ndarray
    """Angular velocity of the knife [rad/s] (vision)."""
    tactile_force: np.ndarray
    """(n_geoms, 3) net contact force that the knife exerts on each tactile geom [N]."""
    tactile_point: np.ndarray
    """(n_geoms, 3) force-weighted mean contact point on each tactile geom [m] (NaN if none)."""
    tactile_normal_force: np.ndarray
    """(n_geoms,) sum of contact normal forces on each tactile geom [N]."""


class Sensors:
    """Reads a `Reading` from the simulation; the one door between physics and control."""

    def __init__(self, model: mujoco.MjModel, layout: SensorLayout) -> None:
        self._model = model
        self._layout = layout
        n = len(layout.tactile_geoms)
        self._geom_slot = np.full(model.ngeom, -1, dtype=int)
        self._geom_slot[layout.tactile_geoms] = np.arange(n)
        self._wrench = np.zeros(6)
        self._rot9 = np.zeros(9)

    @property
    def layout(self) -> SensorLayout:
        return self._layout

    def read(self, data: mujoco.MjData) -> Reading:
        """Sample all sensors from `data` (after `mj_step`/`mj_forward`)."""
        lay = self._layout
        # Encoders and vision sample the state at data.time, i.e. after the last step
        # (qpos, qvel); the F/T sensor and the tactile contacts were evaluated inside that
        # step, at its start: they lag by one physics step (2 ms), like a real sensor bus.
        kq, kv = lay.knife_qpos, lay.knife_dof
        mujoco.mju_quat2Mat(self._rot9, np.ascontiguousarray(data.qpos[kq + 3 : kq + 7]))
        knife_rot = self._rot9.reshape(3, 3).copy()
        force, point, normal = self._tactile(data)
        return Reading(
            time=float(data.time),
            arm_q=data.qpos[lay.arm_qpos].copy(),
            arm_qd=data.qvel[lay.arm_dof].copy(),
            hand_q=data.qpos[lay.hand_qpos].copy(),
            hand_qd=data.qvel[lay.hand_dof].copy(),
            ft_force=data.sensordata[lay.force_adr : lay.force_adr + 3].copy(),
            ft_torque=data.sensordata[lay.torque_adr : lay.torque_adr + 3].copy(),
            knife_pos=data.qpos[kq : kq + 3].copy(),
            knife_rot=knife_rot,
            knife_lin_vel=data.qvel[kv : kv + 3].copy(),
            knife_ang_vel=knife_rot @ data.qvel[kv + 3 : kv + 6],
            tactile_force=force,
            tactile_point=point,
            tactile_normal_force=normal,
        )

    def _tactile(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = len(self._layout.tactile_geoms)
        force = np.zeros((n, 3))
        moment_sum = np.zeros((n, 3))
        normal = np.zeros(n)
        kb = self._layout.knife_body
        body_of = self._model.geom_bodyid
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = c.geom[0], c.geom[1]
            s1, s2 = self._geom_slot[g1], self._geom_slot[g2]
            if s1 >= 0 and body_of[g2] == kb:
                slot, sign = s1, -1.0  # contact force acts from geom1 on geom2
            elif s2 >= 0 and body_of[g1] == kb:
                slot, sign = s2, 1.0
            else:
                continue
            mujoco.mj_contactForce(self._model, data, i, self._wrench)
            frame = c.frame.reshape(3, 3)
            f_world = sign * (frame.T @ self._wrench[:3])
            force[slot] += f_world
            normal[slot] += self._wrench[0]
            moment_sum[slot] += self._wrench[0] * c.pos
        with np.errstate(invalid="ignore", divide="ignore"):
            point = moment_sum / normal[:, None]
        point[normal <= 0] = np.nan
        return force, point, normal
