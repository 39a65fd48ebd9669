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
from typing import NamedTuple, Protocol

import mujoco
import numpy as np

from knifegrip import jit
from knifegrip.geometry.fixed_order import mat3_vec, quat_to_mat
from knifegrip.world.contact_sums import ON_GEOM, SUM_COLUMNS, contact_frame_forces, contact_sums


class SensorModelLike(Protocol):
    """What `Sensors` asks of a sensor model (`knifegrip.control.sensor_models.SensorModel`)."""

    def apply(self, reading: Reading) -> Reading: ...

    def state(self) -> tuple: ...

    def set_state(self, state: tuple) -> None: ...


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
    def addresses(self) -> np.ndarray:
        """arm_qpos | arm_dof | hand_qpos | hand_dof in one int array (for the kernels)."""
        return np.concatenate([self.arm_qpos, self.arm_dof, self.hand_qpos, self.hand_dof]).astype(np.int64)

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

    A read is one call of `_read` (compiled, knifegrip.jit) into one new buffer, whose views
    are the reading's fields: the state copies, the knife's rotation and angular velocity, and
    the tactile loop over the contacts."""

    def __init__(self, model: mujoco.MjModel, layout: SensorLayout, sensor_model: SensorModelLike | None = None) -> None:
        """`sensor_model`: turns each ideal reading into the sensed one
        (`knifegrip.control.sensor_models`); None: the ideal reading is the sensed one."""
        self._model = model
        self._layout = layout
        self.sensor_model = sensor_model
        self.true_reading: Reading | None = None
        """The ideal reading of the last `read` (the judge's and the log's; the same object as
        the sensed one without a sensor model). Controllers never read it."""
        self.model_state_before: tuple | None = None
        """The sensor model's state before the last `read` (None without a model): restoring it
        and reading the same simulation state again repeats that reading bit for bit."""
        n = len(layout.tactile_geoms)
        self._n = n
        slot = np.full(model.ngeom, -1, dtype=int)
        slot[layout.tactile_geoms] = np.arange(n)
        self._arm_q, self._arm_v, self._hand_q, self._hand_v = layout.index
        self._elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self._slot_table, self._knife_table = slot, model.geom_bodyid == layout.knife_body
        self._sums = np.zeros((n, SUM_COLUMNS))
        self._no_others = np.zeros(0, dtype=np.int64)
        self._adr = np.array((layout.force_adr, layout.torque_adr, layout.knife_qpos, layout.knife_dof))
        nq, nv = model.nq, model.nv
        kq, kv = layout.knife_qpos, layout.knife_dof
        # one buffer per reading: qpos | qvel | F/T | knife rotation | knife angular velocity |
        # tactile force (n, 3) | tactile point (n, 3) | tactile normal force (n)
        self._tactile = nq + nv + 6 + 9 + 3
        self._size = self._tactile + 7 * n
        self._knife_pos = slice(kq, kq + 3)
        self._knife_lin = slice(nq + kv, nq + kv + 3)
        self._ft = nq + nv
        self._rot = self._ft + 6
        self._read, self._nq = jit.compiled(_read), nq
        # the joints' fields as slices of the buffer (views) when all are runs, else None (gathers)
        runs = all(isinstance(i, slice) for i in (self._arm_q, self._arm_v, self._hand_q, self._hand_v))
        self._joint_slices = tuple(slice(i.start + shift, i.stop + shift) for i, shift in zip(
            (self._arm_q, self._arm_v, self._hand_q, self._hand_v), (0, nq, 0, nq))) if runs else None
        self._views: tuple = (None, ())
        """(data, its qpos, qvel and sensordata views): a data's arrays never move."""
        self._no_contacts = (np.zeros((0, 2), dtype=np.int32), np.zeros((0, 9)), np.zeros((0, 3)), np.zeros(0),
                             np.zeros(0, dtype=np.int32), np.zeros(0, dtype=np.int32))

    @property
    def layout(self) -> SensorLayout:
        return self._layout

    def read(self, data: mujoco.MjData) -> Reading:
        """Sample all sensors from `data` (after `mj_step`/`mj_forward`): the sensed reading
        (the ideal one through the sensor model, if any; the ideal one is `true_reading`)."""
        reading = self.read_ideal(data)
        self.true_reading = reading
        if self.sensor_model is None:
            return reading
        self.model_state_before = self.sensor_model.state()
        return self.sensor_model.apply(reading)

    def restore_model(self, state: tuple | None) -> None:
        """The sensor model back to `state` (`model_state_before` of some read); nothing without a model."""
        if self.sensor_model is not None and state is not None:
            self.sensor_model.set_state(state)

    def read_ideal(self, data: mujoco.MjData) -> Reading:
        """The exact reading of `data` (no sensor model)."""
        # Encoders and vision sample the state at data.time, i.e. after the last step
        # (qpos, qvel); the F/T sensor and the tactile contacts were evaluated inside that
        # step, at its start: they lag by one physics step (2 ms), like a real sensor bus.
        # One private buffer per reading, filled by `_read` (compiled, knifegrip.jit); the
        # reading's fields are views of it.
        n, tactile = self._n, self._tactile
        buf = np.empty(self._size)
        if self._views[0] is not data:
            self._views = (data, (data.qpos, data.qvel, data.sensordata))
        self._read(*self._views[1], self._adr, buf, *self._contacts(data), self._slot_table, self._knife_table,
                   self._sums, self._no_others)
        nq, ft, rot = self._nq, self._ft, self._rot
        joints = self._joint_slices
        if joints is None:  # some joints' addresses are no runs: gathered from qpos and qvel
            qpos, qvel = buf[:nq], buf[nq:ft]
            joints = (qpos[self._arm_q], qvel[self._arm_v], qpos[self._hand_q], qvel[self._hand_v])
        else:
            joints = (buf[joints[0]], buf[joints[1]], buf[joints[2]], buf[joints[3]])
        return Reading(
            time=float(data.time),
            arm_q=joints[0],
            arm_qd=joints[1],
            hand_q=joints[2],
            hand_qd=joints[3],
            ft_force=buf[ft:ft + 3],
            ft_torque=buf[ft + 3:rot],
            knife_pos=buf[self._knife_pos],
            knife_rot=buf[rot:rot + 9].reshape(3, 3),
            knife_lin_vel=buf[self._knife_lin],
            knife_ang_vel=buf[rot + 9:tactile],
            tactile_force=buf[tactile:tactile + 3 * n].reshape(n, 3),
            tactile_point=buf[tactile + 3 * n:tactile + 6 * n].reshape(n, 3),
            tactile_normal_force=buf[tactile + 6 * n:],
        )

    def _contacts(self, data: mujoco.MjData) -> tuple:
        """The contact arrays `_read`'s tactile loop reads (empty: no loop)."""
        if not data.ncon:
            return self._no_contacts
        c = data.contact
        return c.geom, c.frame, c.pos, *contact_frame_forces(self._model, data, self._elliptic, c)


def _read(qpos, qvel, sensor, adr, buf, geom, frame, pos, efc_force, efc_adr, dim, slot_of, knife, sums,
          no_others) -> None:
    """A reading into `buf` (qpos | qvel | F/T force, torque | knife rotation, row-major | knife
    angular velocity, world | the tactile force (n, 3), point (n, 3, NaN where none) and normal
    force (n) of `tactile_sums`, n = sums' rows); adr: the F/T sensors' addresses, the knife's
    qpos and dof addresses."""
    nq, nv, n = qpos.shape[0], qvel.shape[0], sums.shape[0]
    tactile = nq + nv + 18
    force = buf[tactile:tactile + 3 * n].reshape((n, 3))
    point = buf[tactile + 3 * n:tactile + 6 * n].reshape((n, 3))
    normal = buf[tactile + 6 * n:tactile + 7 * n]
    for i in range(3 * n):
        buf[tactile + i] = 0.0
        buf[tactile + 3 * n + i] = np.nan
    for i in range(n):
        normal[i] = 0.0
    for i in range(nq):
        buf[i] = qpos[i]
    for i in range(nv):
        buf[nq + i] = qvel[i]
    ft = nq + nv
    for i in range(3):
        buf[ft + i] = sensor[adr[0] + i]
        buf[ft + 3 + i] = sensor[adr[1] + i]
    rot = buf[ft + 6:ft + 15]
    quat_to_mat(qpos[adr[2] + 3:adr[2] + 7], rot)
    mat3_vec(rot, qvel[adr[3] + 3:adr[3] + 6], buf[ft + 15:ft + 18])  # the knife's frame -> world
    tactile_sums(geom, frame, pos, efc_force, efc_adr, dim, slot_of, knife, sums, force, normal, point, no_others)


def tactile_sums(geom, frame, pos, efc_force, efc_adr, dim, slot_of, knife, sums, force, normal, point,
                 no_others) -> None:
    """Per tactile slot, in contact order (`contact_sums`, the force the knife puts on the geom):
    the force, the sum of the normal forces and their force-weighted mean point (NaN where no
    normal force). `sums`: scratch, a row of `SUM_COLUMNS` per slot; `no_others`: an empty int
    array (the tactile pads list no other geoms)."""
    contact_sums(geom, frame, pos, efc_force, efc_adr, dim, slot_of, knife, ON_GEOM, sums, -1, no_others)
    for slot in range(sums.shape[0]):
        if sums[slot, 7] != 0.0:
            force[slot, 0], force[slot, 1], force[slot, 2] = sums[slot, 0], sums[slot, 1], sums[slot, 2]
            f_n = sums[slot, 3]
            normal[slot] = f_n
            if f_n > 0:
                point[slot, 0] = sums[slot, 4] / f_n
                point[slot, 1] = sums[slot, 5] / f_n
                point[slot, 2] = sums[slot, 6] / f_n


def as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """A slice for a run of consecutive indices (a view, no gather), else the index array."""
    idx = np.asarray(idx, dtype=int)
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx
