"""The sensing boundary: everything a controller may know about the world.

A real cell has joint encoders on the arm and the hand, a 6-axis force/torque sensor between
flange and hand, tactile sensing of the contact forces on the hand's links, and a vision system
that tracks the knife's pose and twist. This module is the only place in `knifegrip.control`
that reads the simulation's `mjData`; controllers receive a `Reading` and nothing else. Nothing
here writes to the simulation.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import mujoco
import numpy as np

from knifegrip import jit


class JointIndex(NamedTuple):
    """The layout's joint addresses as slices where they are runs (a view instead of a gather)."""

    arm_qpos: slice | np.ndarray
    arm_dof: slice | np.ndarray
    hand_qpos: slice | np.ndarray
    hand_dof: slice | np.ndarray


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

    @cached_property
    def index(self) -> JointIndex:
        """The joint addresses for indexing in the loop (same elements as the arrays)."""
        return JointIndex(*(as_slice(a) for a in (self.arm_qpos, self.arm_dof, self.hand_qpos, self.hand_dof)))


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
    """Reads a `Reading` from the simulation; the one door between physics and control.

    A read costs a few microseconds plus ~1 us per contact: index arrays become slices where
    they are contiguous, and the contact loop runs on Python lists (geom ids, slots, bodies)
    with `mj_contactForce` called only for contacts between the knife and a tactile geom."""

    def __init__(self, model: mujoco.MjModel, layout: SensorLayout) -> None:
        self._model = model
        self._layout = layout
        n = len(layout.tactile_geoms)
        self._n = n
        slot = np.full(model.ngeom, -1, dtype=int)
        slot[layout.tactile_geoms] = np.arange(n)
        self._geom_slot: list[int] = slot.tolist()
        self._knife_geom: list[bool] = (model.geom_bodyid == layout.knife_body).tolist()
        self._wrench = np.zeros(6)
        self._rot9 = np.zeros(9)
        self._arm_q, self._arm_v, self._hand_q, self._hand_v = layout.index
        self._force = slice(layout.force_adr, layout.force_adr + 3)
        self._torque = slice(layout.torque_adr, layout.torque_adr + 3)
        # the compiled contact loop (knifegrip.jit, the same numbers), for elliptic cones only
        # (there mj_contactForce is the contact's efc forces as they are)
        self._kernel = jit.kernel("tactile") if jit.enabled() and model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC else None
        self._slot_table, self._knife_table = slot, np.array(self._knife_geom, dtype=bool)
        self._sums = np.zeros((n, 8))
        kq, kv = layout.knife_qpos, layout.knife_dof
        self._knife_pos, self._knife_quat = slice(kq, kq + 3), slice(kq + 3, kq + 7)
        self._knife_lin, self._knife_ang = slice(kv, kv + 3), slice(kv + 3, kv + 6)

    @property
    def layout(self) -> SensorLayout:
        return self._layout

    def read(self, data: mujoco.MjData) -> Reading:
        """Sample all sensors from `data` (after `mj_step`/`mj_forward`)."""
        # Encoders and vision sample the state at data.time, i.e. after the last step
        # (qpos, qvel); the F/T sensor and the tactile contacts were evaluated inside that
        # step, at its start: they lag by one physics step (2 ms), like a real sensor bus.
        # One copy of each state vector; the reading's fields are views of these private copies.
        qpos, qvel, sensor = data.qpos.copy(), data.qvel.copy(), data.sensordata
        mujoco.mju_quat2Mat(self._rot9, qpos[self._knife_quat])
        knife_rot = self._rot9.reshape(3, 3).copy()
        force, point, normal = self._tactile(data)
        return Reading(
            time=float(data.time),
            arm_q=qpos[self._arm_q],
            arm_qd=qvel[self._arm_v],
            hand_q=qpos[self._hand_q],
            hand_qd=qvel[self._hand_v],
            ft_force=sensor[self._force].copy(),
            ft_torque=sensor[self._torque].copy(),
            knife_pos=qpos[self._knife_pos],
            knife_rot=knife_rot,
            knife_lin_vel=qvel[self._knife_lin],
            knife_ang_vel=knife_rot @ qvel[self._knife_ang],
            tactile_force=force,
            tactile_point=point,
            tactile_normal_force=normal,
        )

    def _tactile(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # Sums run on Python floats per touched slot (the same additions, in contact order, as
        # numpy rows would do) and become arrays once at the end.
        n = self._n
        force = np.zeros((n, 3))
        point = np.full((n, 3), np.nan)
        normal = np.zeros(n)
        if not data.ncon:
            return force, point, normal
        contacts = data.contact
        if self._kernel is not None:
            return self._compiled(contacts, data, force, point, normal)
        slot_of, knife = self._geom_slot, self._knife_geom
        frames = pos = None
        w = self._wrench
        sums: dict[int, list[float]] = {}  # slot -> [fx, fy, fz, normal, mx, my, mz]
        for i, (g1, g2) in enumerate(contacts.geom.tolist()):
            s1, s2 = slot_of[g1], slot_of[g2]
            if s1 >= 0 and knife[g2]:
                slot, sign = s1, -1.0  # contact force acts from geom1 on geom2
            elif s2 >= 0 and knife[g1]:
                slot, sign = s2, 1.0
            else:
                continue
            if frames is None:
                frames, pos = contacts.frame, contacts.pos
            mujoco.mj_contactForce(self._model, data, i, w)
            fx, fy, fz = (frames[i].reshape(3, 3).T @ w[:3]).tolist()
            f_n = float(w[0])
            px, py, pz = pos[i].tolist()
            acc = sums.setdefault(slot, [0.0] * 7)
            acc[0] += sign * fx
            acc[1] += sign * fy
            acc[2] += sign * fz
            acc[3] += f_n
            acc[4] += f_n * px
            acc[5] += f_n * py
            acc[6] += f_n * pz
        for slot, (fx, fy, fz, f_n, mx, my, mz) in sums.items():
            force[slot] = (fx, fy, fz)
            normal[slot] = f_n
            if f_n > 0:
                point[slot] = (mx / f_n, my / f_n, mz / f_n)
        return force, point, normal

    def _compiled(self, contacts, data: mujoco.MjData, force: np.ndarray, point: np.ndarray,
                  normal: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self._kernel(contacts.geom, contacts.frame, contacts.pos, data.efc_force, contacts.efc_address, contacts.dim,
                     self._slot_table, self._knife_table, self._sums, force, normal, point)
        return force, point, normal


def as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """A slice for a run of consecutive indices (a view, no gather), else the index array."""
    idx = np.asarray(idx, dtype=int)
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx
