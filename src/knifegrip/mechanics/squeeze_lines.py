"""The forces of eq. (3) along a planned pivot, affine in the thumb's normal force (II-D).

On the solution line ``x = f* + lambda f_hat`` of (3), fixing the thumb's normal force
``f1 . n1 = F`` fixes lambda, so at every path sample the forces are affine in F,
``x(F) = a + F b`` with ``b = f_hat / (f_hat_1 . n1)`` (`squeeze_lines`). The samples come from
any planned pivot that answers `PivotMotion` (`knifegrip.planning.pivot_path.PivotPath` does):
mechanics reads a path, it does not plan one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from knifegrip.errors import KnifegripError, ParameterError
from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.mechanics.retiming import PathSamples, solve_at

Array = NDArray[np.float64]


class PivotMotionSamples(Protocol):
    """The desired knife state at N instants, world frame (`PivotMotion.sample_many`)."""

    R: Array
    """Knife-frame -> world rotations, shape (N, 3, 3)."""
    c: Array
    """Centre of mass [m], shape (N, 3)."""
    omega: Array
    """Angular velocity [rad/s], shape (N, 3)."""
    omega_dot: Array
    """Angular acceleration [rad/s^2], shape (N, 3)."""
    p0: Array
    """The knife's point on the board [m], shape (N, 3)."""
    p1: Array
    """Thumb contact [m], shape (N, 3)."""
    p2: Array
    """Index-finger contact [m], shape (N, 3)."""


class PivotMotion(Protocol):
    """What the squeeze window reads of a planned pivot K0 -> K1 -> K2 (paper II-A)."""

    R1: Array
    """Knife-frame -> world rotation at K1 [1], 3x3."""
    t12: float
    """Duration of K1 -> K2 [s]."""

    @property
    def t1(self) -> float:
        """Time of K1 [s]."""
        ...

    @property
    def duration(self) -> float:
        """Time of K2 (or the end of a search past it) [s]."""
        ...

    def sample_many(self, t: ArrayLike) -> PivotMotionSamples:
        """The desired state at the times `t` [s], shape (N,)."""
        ...


class SqueezeWindowError(KnifegripError):
    """No squeeze is admissible, or the squeeze does not parameterise the forces of (3)."""


@dataclass(frozen=True)
class SqueezeLines:
    """Forces of eq. (3), affine in the thumb's normal force F, at N samples (read-only arrays).

    Attributes:
        t: sample times [s], shape (N,).
        a: forces (f0, f1, f2) at F = 0 [N], shape (N, 7).
        b: their change per newton of F [1], shape (N, 7); ``b[:, 1:4] . n1 = 1``.
        n1, n2: inward handle normals at p1, p2 [1], shape (N, 3).
    """

    t: Array
    a: Array
    b: Array
    n1: Array
    n2: Array

    def forces(self, squeeze: float) -> Array:
        """(f0, f1, f2) at every sample for the thumb normal force ``squeeze`` [N], shape (N, 7)."""
        return self.a + squeeze * self.b


def pivot_path_samples(path: PivotMotion, t: ArrayLike, *, inertia: ArrayLike,
                       normals: tuple[ArrayLike, ArrayLike] | None = None) -> PathSamples:
    """The pivot path as the samples the solver of (3) takes, at times ``t`` in [0, duration].

    r_i = p_i - c, n_i = R n_i,k with the handle's inward normals ``normals`` (knife frame), or
    n1 = (p2 - p1)/|p2 - p1| = -n2 along the pinch line without them, Q = R I R^T. The relative spin about n2 is 0
    before t1 (the hand turns with the knife, II-F) and omega . n2 from t1 on (the hand only
    translates). At the rest ends of K1 -> K2 it takes the segment's sign, with the smallest
    float as magnitude: the contacts are at their torsional limit as soon as the turn starts.

    Args:
        path: the planned pivot.
        t: sample times [s], shape (N,).
        inertia: inertia about c in the knife frame [kg m^2], shape (3, 3).
        normals: the handle's inward unit normals at p1 and p2 in the knife frame, shape (3,)
            each; on an elliptic handle they lean off the pinch line, which loads one pad more.

    Raises:
        ParameterError: times not 1-D or outside [0, duration], or inertia not a finite 3x3.
    """
    times = np.asarray(t, dtype=float)
    if times.ndim != 1 or times.size == 0:
        raise ParameterError(f"t must have shape (N,) with N >= 1, got {times.shape}.")
    if not (np.all(np.isfinite(times)) and times.min() >= 0.0 and times.max() <= path.duration):
        raise ParameterError(f"t must lie in [0, {path.duration:g}] s.")
    body_inertia = np.asarray(inertia, dtype=float)
    if body_inertia.shape != (3, 3) or not np.all(np.isfinite(body_inertia)):
        raise ParameterError(
            f"inertia must be a finite 3x3 matrix, got shape {body_inertia.shape}."
        )
    s = path.sample_many(times)
    span = s.p1 - s.p2
    u = span / np.linalg.norm(span, axis=1, keepdims=True)  # l from p2 to p1, = n2
    spin = np.einsum("ij,ij->i", s.omega, u)
    mid = path.sample_many([path.t1 + 0.5 * path.t12])
    sign = math.copysign(1.0, float(mid.omega[0] @ (mid.p1 - mid.p2)[0]))
    spin = np.where(spin == 0.0, sign * np.finfo(float).tiny, spin)
    if normals is None:
        n1, n2 = -u, u
    else:
        n1_k, n2_k = (np.asarray(n, dtype=float) for n in normals)
        if n1_k.shape != (3,) or n2_k.shape != (3,) or not (np.all(np.isfinite(n1_k)) and np.all(np.isfinite(n2_k))):
            raise ParameterError("normals must be two finite 3-vectors.")
        n1 = s.R @ (n1_k / np.linalg.norm(n1_k))
        n2 = s.R @ (n2_k / np.linalg.norm(n2_k))
    return PathSamples(
        t=times,
        r0=s.p0 - s.c,
        r1=s.p1 - s.c,
        r2=s.p2 - s.c,
        n1=n1,
        n2=n2,
        Q=s.R @ body_inertia @ np.transpose(s.R, (0, 2, 1)),
        omega=s.omega,
        omega_dot=s.omega_dot,
        relative_spin=np.where(times >= path.t1, spin, 0.0),
    )


def squeeze_lines(params: ContactForceParams, samples: PathSamples) -> SqueezeLines:
    """The solution line of (3) at every sample, parameterised by the thumb's normal force.

    Raises:
        SqueezeWindowError: (3) is rank-deficient at a sample, or its solution line leaves the
            thumb's normal force unchanged (then F cannot select a solution).
    """
    n = len(samples)
    a = np.empty((n, 7))
    b = np.empty((n, 7))
    for i in range(n):
        sol = solve_at(params, samples, i)
        if sol.limiting == ("rank",):
            raise SqueezeWindowError(f"At t = {samples.t[i]:.4g} s: {sol.reason}")
        alpha = float(sol.f_star[1:4] @ samples.n1[i])
        beta = float(sol.f_hat[1:4] @ samples.n1[i])
        if not abs(beta) > 1e-9:  # f_hat is a unit vector, so this is a relative test
            raise SqueezeWindowError(
                f"At t = {samples.t[i]:.4g} s the solution line of (3) keeps the thumb's normal "
                f"force at {alpha:.4g} N, so a squeeze cannot select the forces."
            )
        b[i] = sol.f_hat / beta
        a[i] = sol.f_star - alpha * b[i]
    a.flags.writeable = False
    b.flags.writeable = False
    return SqueezeLines(t=samples.t, a=a, b=b, n1=samples.n1, n2=samples.n2)


def relative_angle(path: PivotMotion, t: Array) -> Array:
    """Angle the knife has turned relative to the hand since K1 [rad] (the hand does not turn)."""
    R = path.sample_many(t).R
    return Rotation.from_matrix(R @ path.R1.T).magnitude()


__all__ = ["PivotMotion", "PivotMotionSamples", "SqueezeLines", "SqueezeWindowError", "pivot_path_samples",
           "relative_angle", "squeeze_lines"]
