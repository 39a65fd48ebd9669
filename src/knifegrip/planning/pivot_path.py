"""The knife's pivoting path K0 -> K1 -> K2 about its point p0 and its timing (paper II-A).

Everything is in the simulation's world frame, whose z axis is the board normal. From the
settled pose K0 we solve for K1 (point fixed at p0, centre of mass c in its K0 vertical plane,
antipodal line l parallel to the board, c - p0 turned by phi with c rising), derive the paper's
frame {W} (origin p0, x_W along l from p2 to p1 in K1, z_W the board normal), and set
K2 = K1 turned by psi about x_W so that the handle rises further.

The screw motion that interpolates K0 -> K1 has zero pitch and an axis through p0, because the
relative motion fixes p0; so both segments are rotations about a fixed axis through p0 by an
angle ``angle * s(t)``, with ``s`` the quintic rest-to-rest profile of
:mod:`knifegrip.planning.timing`. Hence ``omega = axis * dtheta/dt`` and
``omega_dot = axis * d2theta/dt2`` exactly, and the knife is at rest at K0, K1 and K2.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from knifegrip.errors import KnifegripError, ParameterError
from knifegrip.planning.timing import quintic, quintic_array

Array = NDArray[np.float64]

_Z = np.array([0.0, 0.0, 1.0])
_ORTHONORMAL_TOL = 1e-6  # tolerance on |R0^T R0 - I| and |det R0 - 1| [1]
_DEGENERATE_TOL = 1e-9  # relative size below which a direction is taken as undefined [1]


class PathError(KnifegripError):
    """No pivoting path exists for this knife, grasp and angles (paper II-A)."""


class WorldFrame(NamedTuple):
    """The paper's frame {W} expressed in the simulation world (II-A).

    Attributes:
        rotation: 3x3 {W} -> world rotation; its columns are x_W, y_W, z_W [1].
        origin: p0 in world coordinates [m].
    """

    rotation: Array
    origin: Array


class PivotSample(NamedTuple):
    """The desired knife state at one instant, all in world coordinates.

    Attributes:
        R: knife-frame -> world rotation R_d(t) [1], 3x3.
        origin: knife-frame origin [m].
        c: centre of mass c_d(t) [m].
        c_dot: dc/dt = -omega x r0 [m/s].
        c_ddot: d2c/dt2 = -omega_dot x r0 - omega x (omega x r0) [m/s^2].
        omega: angular velocity [rad/s].
        omega_dot: angular acceleration [rad/s^2].
        p0: the knife's point, fixed on the board [m].
        p1: thumb contact [m].
        p2: index-finger contact [m].

    ``r0 = p0 - c`` as in II-D. A NamedTuple rather than a dataclass: it is built every 2 ms tick.
    """

    R: Array
    origin: Array
    c: Array
    c_dot: Array
    c_ddot: Array
    omega: Array
    omega_dot: Array
    p0: Array
    p1: Array
    p2: Array


# Rows of a segment's table: R(t) (three rows), then the points c, p1, p2, knife origin, p0, then omega.
_ROW_R, _ROW_C, _ROW_P1, _ROW_P2, _ROW_ORIGIN, _ROW_P0, _ROW_AXIS = 0, 3, 4, 5, 6, 7, 8


@dataclass(frozen=True, eq=False)
class _Rotation:
    """A rotation by ``angle * s`` about the fixed unit ``axis`` through p0, from ``start``.

    ``table[j]`` (j = 0..3, each 9x3) holds the slots of Rodrigues' formula
    ``X(theta) = X_a + sin(theta) K X + (1 - cos(theta)) K^2 X`` (K = [axis]x) for every tracked
    quantity X, row by row: slot 0 is X at the segment start (points as absolute positions),
    slots 1 and 2 are K X and K^2 X, slot 3 is the axis (so that omega comes out of the same
    product). Since K(Rot X) = cos K X + sin K^2 X and K^2(Rot X) = cos K^2 X - sin K X, one
    3x4 coefficient matrix times the table yields positions, velocities and accelerations.
    """

    axis: Array
    angle: float
    start: Array
    table: Array


def _make_rotation(axis: Array, angle: float, start: Array, p0: Array, body: Array) -> _Rotation:
    """Tabulate a segment; ``body`` rows are c, p1, p2, origin minus p0 in the knife frame [m]."""
    skew = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    offsets = np.vstack((body @ start.T, np.zeros(3)))  # c, p1, p2, origin, p0 relative to p0, world
    table = np.zeros((4, 9, 3))
    table[0, _ROW_R:_ROW_C] = start
    table[1, _ROW_R:_ROW_C] = skew @ start
    table[2, _ROW_R:_ROW_C] = skew @ skew @ start
    table[0, _ROW_C:_ROW_AXIS] = offsets + p0
    table[1, _ROW_C:_ROW_AXIS] = offsets @ skew.T
    table[2, _ROW_C:_ROW_AXIS] = offsets @ skew.T @ skew.T
    table[3, _ROW_AXIS] = axis
    return _Rotation(axis=axis, angle=angle, start=start, table=table.reshape(4, 27))


@dataclass(frozen=True, eq=False)
class PivotPath:
    """The timed pivoting path K0 -(t01)-> K1 -(t12)-> K2 (paper II-A); build with :func:`plan_pivot`.

    Immutable (its arrays are read-only); compared by identity, not by value.

    Attributes:
        world_frame: the paper's {W} in the simulation world.
        R0, R1, R2: knife-frame -> world rotations at K0, K1, K2 [1].
        axis01: unit axis of the K0 -> K1 rotation (through p0), world [1].
        theta01: angle of the K0 -> K1 rotation, > 0 [rad].
        phi: angle turned by c - p0 from K0 to K1 [rad].
        psi: angle of the K1 -> K2 rotation about x_W [rad].
        psi_sign: +1 or -1, the rotation K1 -> K2 is by ``psi_sign * psi`` about +x_W [1].
        t01, t12: durations of the two segments [s].
    """

    world_frame: WorldFrame
    R0: Array
    R1: Array
    R2: Array
    axis01: Array
    theta01: float
    phi: float
    psi: float
    psi_sign: float
    t01: float
    t12: float
    _seg01: _Rotation = field(repr=False)
    _seg12: _Rotation = field(repr=False)
    _body: Array = field(repr=False)
    t23: float = 0.0
    """Duration of the search past K2 (0: none; see :meth:`searching`) [s]."""
    _seg23: _Rotation | None = field(default=None, repr=False)

    @property
    def t1(self) -> float:
        """Time at which the knife reaches K1 (at rest) [s]."""
        return self.t01

    @property
    def duration(self) -> float:
        """Time at which the knife reaches K2 (at rest), or the search's end if it has one [s]."""
        return self.t01 + self.t12 + self.t23  # t23 = 0 without a search

    def searching(self, extra: float, duration: float) -> PivotPath:
        """This path continued past K2 by `extra` [rad] more about its K1 -> K2 axis, at rest to rest
        over `duration` [s]: the slow search for a touch of the hand that the geometry predicted at
        K2 but that the episode has not felt (the knife creeps in the pinch during the pivot).

        Raises:
            ParameterError: `extra` not in (0, pi) or `duration` not finite and positive.
            PathError: the path already has a search.
        """
        _check_angle("extra", extra, math.pi)
        _check_positive("duration", duration)
        if self._seg23 is not None:
            raise PathError("the path already continues past K2")
        seg = self._seg12
        end = self.sample(self.t01 + self.t12).R.copy()  # K2 as the path reaches it (Rodrigues), not R2
        seg23 = _make_rotation(seg.axis, float(extra), end, self.world_frame.origin, self._body)
        for array in (seg23.axis, seg23.start, seg23.table):
            array.setflags(write=False)
        return dataclasses.replace(self, t23=float(duration), _seg23=seg23)

    def time_after_turn(self, t: float, angle: float) -> float:
        """The path time [s] at which the knife has turned `angle` [rad] past its pose at time `t`
        (the angle of the relative rotation), or the path's end if it turns less by then. Bisection
        to the last bit of t: the relative angle grows monotonically along each segment's fixed axis.
        """
        if angle <= 0.0:
            return float(t)
        R_t_T = self.sample(t).R.T

        def turned(u: float) -> float:
            cos = (float(np.trace(self.sample(u).R @ R_t_T)) - 1.0) / 2.0
            return math.acos(min(max(cos, -1.0), 1.0))

        lo, hi = float(t), self.duration
        if turned(hi) <= angle:
            return hi
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            lo, hi = (mid, hi) if turned(mid) < angle else (lo, mid)
        return hi

    def retimed(self, scale: float) -> PivotPath:
        """The same path with both durations multiplied by ``scale`` (omega / scale, omega_dot / scale^2).

        Raises:
            ParameterError: if ``scale`` is not a finite positive number.
        """
        _check_positive("scale", scale)
        return dataclasses.replace(self, t01=self.t01 * scale, t12=self.t12 * scale, t23=self.t23 * scale)

    def sample(self, t: float) -> PivotSample:
        """The desired knife state at time ``t`` [s]; clamped (at rest) outside [0, duration].

        This is the control-loop path: one 3x4 by 4x27 product; the returned arrays are views of
        one fresh buffer, so they may be kept or modified without touching the path.
        """
        if t < self.t01:
            seg, period, local = self._seg01, self.t01, t
        elif self._seg23 is None or t < self.t01 + self.t12:
            seg, period, local = self._seg12, self.t12, t - self.t01
        else:
            seg, period, local = self._seg23, self.t23, t - self.t01 - self.t12
        q, dq, ddq = quintic(local / period)
        theta = seg.angle * q
        w = seg.angle * dq / period  # dtheta/dt [rad/s]
        a = seg.angle * ddq / (period * period)  # d2theta/dt2 [rad/s^2]
        sn = math.sin(theta)
        cs = math.cos(theta)
        coef = np.array(
            [
                [1.0, sn, 1.0 - cs, 0.0],
                [0.0, w * cs, w * sn, w],
                [0.0, a * cs - w * w * sn, a * sn + w * w * cs, a],
            ]
        )
        pos, vel, acc = (coef @ seg.table).reshape(3, 9, 3)
        return PivotSample(
            R=pos[_ROW_R:_ROW_C],
            origin=pos[_ROW_ORIGIN],
            c=pos[_ROW_C],
            c_dot=vel[_ROW_C],
            c_ddot=acc[_ROW_C],
            omega=vel[_ROW_AXIS],
            omega_dot=acc[_ROW_AXIS],
            p0=pos[_ROW_P0],
            p1=pos[_ROW_P1],
            p2=pos[_ROW_P2],
        )

    def sample_many(self, t: ArrayLike) -> PivotSample:
        """Vectorised reference for :meth:`sample`: every field gains a leading axis of len(t).

        Written independently of :meth:`sample` (scipy rotations, the cross products of II-D),
        so it doubles as the slow, obviously correct implementation the fast path is tested against.
        """
        times = np.atleast_1d(np.asarray(t, dtype=float))
        if times.ndim != 1:
            raise ParameterError(f"t must be a scalar or a 1-D array of times, got shape {np.shape(t)}")
        first = times < self.t01
        local = np.where(first, times, times - self.t01)
        period = np.where(first, self.t01, self.t12)
        axis = np.where(first[:, None], self._seg01.axis, self._seg12.axis)
        angle = np.where(first, self._seg01.angle, self._seg12.angle)
        start = np.where(first[:, None, None], self._seg01.start, self._seg12.start)
        if self._seg23 is not None:  # the search past K2
            third = times >= self.t01 + self.t12
            seg = self._seg23
            local = np.where(third, times - self.t01 - self.t12, local)
            period = np.where(third, self.t23, period)
            axis = np.where(third[:, None], seg.axis, axis)
            angle = np.where(third, seg.angle, angle)
            start = np.where(third[:, None, None], seg.start, start)
        q, dq, ddq = quintic_array(local / period)
        R = (Rotation.from_rotvec(axis * (angle * q)[:, None]) * Rotation.from_matrix(start)).as_matrix()
        omega = axis * (angle * dq / period)[:, None]
        omega_dot = axis * (angle * ddq / period**2)[:, None]
        body = self._body
        p0 = np.broadcast_to(self.world_frame.origin, times.shape + (3,)).copy()
        c = p0 + R @ body[0]
        r0 = p0 - c
        return PivotSample(
            R=R,
            origin=p0 + R @ body[3],
            c=c,
            c_dot=-np.cross(omega, r0),
            c_ddot=-np.cross(omega_dot, r0) - np.cross(omega, np.cross(omega, r0)),
            omega=omega,
            omega_dot=omega_dot,
            p0=p0,
            p1=p0 + R @ body[1],
            p2=p0 + R @ body[2],
        )


def plan_pivot(
    R0: ArrayLike,
    o0: ArrayLike,
    p0_k: ArrayLike,
    c_k: ArrayLike,
    p1_k: ArrayLike,
    p2_k: ArrayLike,
    *,
    phi: float = math.radians(3.0),
    psi: float,
    t01: float,
    t12: float,
) -> PivotPath:
    """Plan the pivoting path of paper II-A from the knife's settled pose K0.

    Args:
        R0: 3x3 knife-frame -> world rotation at K0 [1] (projected onto SO(3)).
        o0: knife-frame origin in world at K0 [m].
        p0_k: the knife's point, knife frame [m].
        c_k: centre of mass, knife frame [m].
        p1_k: thumb antipodal contact, knife frame [m].
        p2_k: index-finger antipodal contact, knife frame [m].
        phi: angle c - p0 turns from K0 to K1, in (0, pi/2) [rad].
        psi: angle of K1 -> K2 about x_W, in (0, pi) [rad].
        t01: duration K0 -> K1 [s], > 0.
        t12: duration K1 -> K2 [s], > 0.

    K1 is the rotation Q about p0 with Q(c - p0) = r1, the K0 vector c - p0 raised by phi inside
    its vertical plane (the branch in which c rises), composed with the turn beta about r1 that
    makes l horizontal. Of the two roots beta the one giving the smaller total angle of Q is
    taken (the other flips the knife over). K2 turns about +x_W or -x_W, whichever lifts c.

    Raises:
        ParameterError: malformed arrays (named) or out-of-range angles and durations.
        PathError: c - p0 vertical or zero, p1 = p2, the raised c - p0 passes the vertical,
            no turn about r1 makes l horizontal (l too close to parallel with c - p0),
            or the rotation about x_W does not raise c.
    """
    R0 = _rotation_matrix("R0", R0)
    o0, p0_k, c_k, p1_k, p2_k = (
        _vector(name, value)
        for name, value in (("o0", o0), ("p0_k", p0_k), ("c_k", c_k), ("p1_k", p1_k), ("p2_k", p2_k))
    )
    _check_angle("phi", phi, math.pi / 2.0)
    _check_angle("psi", psi, math.pi)
    _check_positive("t01", t01)
    _check_positive("t12", t12)

    p0 = R0 @ p0_k + o0
    r = R0 @ (c_k - p0_k)
    d = R0 @ (p1_k - p2_k)
    Q = _solve_k1_rotation(r, d, phi)
    R1 = Q @ R0
    rotvec01 = Rotation.from_matrix(Q).as_rotvec()
    theta01 = float(np.linalg.norm(rotvec01))
    axis01 = rotvec01 / theta01

    x_w = Q @ d
    x_w[2] = 0.0  # horizontal by construction; drop the round-off
    x_w = x_w / np.linalg.norm(x_w)
    y_w = np.cross(_Z, x_w)
    frame = WorldFrame(rotation=np.column_stack((x_w, y_w, _Z)), origin=p0)

    r1 = Q @ r
    lift = float(y_w @ r1)  # d(height of c)/d(angle) for a turn about +x_W
    if abs(lift) <= _DEGENERATE_TOL * float(np.linalg.norm(r1)):
        raise PathError(
            "a turn about x_W cannot raise c: in K1, c - p0 lies in the vertical plane of the antipodal line"
        )
    psi_sign = 1.0 if lift > 0.0 else -1.0
    axis12 = psi_sign * x_w
    R2 = Rotation.from_rotvec(axis12 * psi).as_matrix() @ R1
    if float(R2 @ (c_k - p0_k) @ _Z) <= float(r1 @ _Z):
        raise PathError(f"psi = {psi!r} rad turns c past its highest point and back below its K1 height")

    body = np.vstack((c_k - p0_k, p1_k - p0_k, p2_k - p0_k, -p0_k))
    seg01 = _make_rotation(axis01, theta01, R0, p0, body)
    seg12 = _make_rotation(axis12, float(psi), R1, p0, body)
    for array in (p0, frame.rotation, R0, R1, R2, axis01, body, seg01.axis, seg01.start, seg01.table,
                  seg12.axis, seg12.start, seg12.table):
        array.setflags(write=False)
    return PivotPath(
        world_frame=frame,
        R0=R0,
        R1=R1,
        R2=R2,
        axis01=axis01,
        theta01=theta01,
        phi=float(phi),
        psi=float(psi),
        psi_sign=psi_sign,
        t01=float(t01),
        t12=float(t12),
        _seg01=seg01,
        _seg12=seg12,
        _body=body,
    )


def _solve_k1_rotation(r: Array, d: Array, phi: float) -> Array:
    """The world rotation Q (about p0) taking K0 to K1, from r = c - p0 and d = p1 - p2 at K0."""
    r_norm = float(np.linalg.norm(r))
    d_norm = float(np.linalg.norm(d))
    if d_norm == 0.0:
        raise PathError("p1 and p2 coincide, so the antipodal line is undefined")
    lift_axis = np.cross(r, _Z)  # turning r about this axis raises it inside its vertical plane
    lift_norm = float(np.linalg.norm(lift_axis))
    if r_norm == 0.0 or lift_norm <= _DEGENERATE_TOL * r_norm:
        raise PathError("c - p0 is zero or vertical at K0, so its vertical plane is undefined")
    q_lift = Rotation.from_rotvec(lift_axis / lift_norm * phi).as_matrix()
    r1 = q_lift @ r
    if float(r1 @ r - (r1 @ _Z) * (r @ _Z)) <= 0.0:
        raise PathError(f"phi = {phi!r} rad raises c - p0 past the vertical")

    # Turn by beta about u = r1 / |r1| keeping r1; solve z . Rot(u, beta) v = 0 for v = q_lift d:
    # A cos(beta) + B sin(beta) = -C.
    u = r1 / np.linalg.norm(r1)
    v = q_lift @ d
    C = float(u @ v) * float(u[2])
    A = float(v[2]) - C
    B = float(np.cross(u, v)[2])
    rho = math.hypot(A, B)
    if rho <= _DEGENERATE_TOL * d_norm or abs(C) > rho:
        raise PathError(
            "no turn about c - p0 makes the antipodal line parallel to the board: l is too close to "
            f"parallel with c - p0 (it can swing {rho:.3g} m vertically, {abs(C):.3g} m needed)"
        )
    gamma = math.atan2(B, A)
    delta = math.acos(max(-1.0, min(1.0, -C / rho)))
    candidates = [Rotation.from_rotvec(u * (gamma + sign * delta)).as_matrix() @ q_lift
                  for sign in (1.0, -1.0)]
    angles = [float(np.linalg.norm(Rotation.from_matrix(Q).as_rotvec())) for Q in candidates]
    return candidates[int(np.argmin(angles))]


def _vector(name: str, value: ArrayLike) -> Array:
    x = np.asarray(value, dtype=float)
    if x.shape != (3,):
        raise ParameterError(f"{name} must be a 3-vector, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ParameterError(f"{name} must be finite, got {x.tolist()}")
    return x.copy()


def _rotation_matrix(name: str, value: ArrayLike) -> Array:
    R = np.asarray(value, dtype=float)
    if R.shape != (3, 3):
        raise ParameterError(f"{name} must be a 3x3 rotation matrix, got shape {R.shape}")
    if not np.all(np.isfinite(R)):
        raise ParameterError(f"{name} must be finite")
    off = max(float(np.max(np.abs(R.T @ R - np.eye(3)))), abs(float(np.linalg.det(R)) - 1.0))
    if off > _ORTHONORMAL_TOL:
        raise ParameterError(f"{name} must be a proper rotation matrix (orthonormal, det +1)")
    return Rotation.from_matrix(R).as_matrix()


def _check_angle(name: str, value: float, upper: float) -> None:
    if not (math.isfinite(value) and 0.0 < value < upper):
        raise ParameterError(f"{name} must be an angle in (0, {upper:.6g}) rad, got {value!r}")


def _check_positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ParameterError(f"{name} must be a finite positive number, got {value!r}")
