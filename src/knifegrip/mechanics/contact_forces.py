"""Desired contact forces for pivoting the knife about its point (paper II-C, II-D, eq. (3)).

Unknowns ``x = (f0, f1, f2)`` in R^7: the board's normal force ``f0`` [N] on the point p0 (along
z, no board friction) and the thumb's (finger 1, at p1) and index finger's (finger 2, at p2)
forces on the handle [N], world frame. The rows of (3) are Newton's law with the point pinned,

    f0 z + f1 + f2 = -m g - m (omega_dot x r0 + omega x (omega x r0)),

and Euler's law about the centre of mass c,

    (r0 x z) f0 + ([r1]x - eta T1) f1 + ([r2]x - eta T2) f2 = Q omega_dot + omega x Q omega,

with ``r_i = p_i - c``, ``Q`` the inertia about c in world axes, ``g = (0, 0, -9.81)`` and
``n_i`` the inward unit normals of the handle at p_i (``n1 = -n2`` for an antipodal pinch).

Correction to the paper's torsion term
--------------------------------------
The paper writes the soft-finger torsion as ``-eta sum_j (f_j . n_j) n_j``, i.e. ``T_j = n_j n_j^T``
(``torsion_model="paper"`` reproduces it). With ``n1 = -n2`` the two fingers' torsional moments
then cancel for equal squeeze, which is unphysical: when the handle turns about the antipodal
line l relative to the hand, *both* soft contacts resist that same relative rotation. Each
contact's torsion acts about its own normal against the relative spin about that normal,
``-eta (f_j . n_j) sign(w_rel . n_j) n_j``. With ``u = n2 = -n1`` the unit vector of l (from p2
to p1) and ``sigma = sign(relative_spin)``, the knife's spin about u relative to the hand, that is
``-eta (f_j . n_j) sigma u`` for both fingers:

    T_1 = -sigma n1 n1^T,   T_2 = sigma n2 n2^T   (= sigma u n_j^T when n1 = -n2).

This is the default, ``torsion_model="corrected"``. The two models differ only in the torsion
terms of the f1 and f2 columns of the moment rows. When ``relative_spin`` is exactly 0 (e.g.
K0 -> K1, where the hand turns with the knife) the corrected model omits torsion: the contact
torsion is then static friction, an unknown of magnitude <= eta (f_j . n_j) that (3) cannot fix,
and it is taken as zero; f0 is then set by the moment about l alone and lambda only changes the
squeeze. The paper model applies its term whatever the spin.

How (3) is solved, in closed form, and the constraints' intervals along its solution line are
``knifegrip.mechanics.contact_solve``'s.

Like the paper, the cones treat sliding and torsion as independent limits. MuJoCo's elliptic
soft-finger cone couples them (a contact slipping in torsion also creeps under tangential load;
shared/reference/pivot_findings.md), so feasibility here is necessary, not sufficient, for the
simulated pivot; ``kappa < 1`` is a crude margin for that.

The solve is scalar Python on packed floats (`contact_solve.solve_packed`, compiled by
`knifegrip.jit`): about 15 us per solve, validated inputs included.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from knifegrip import jit as _jit
from knifegrip.errors import ParameterError
from knifegrip.mechanics.contact_solve import N_OUT, Vec, solve_packed

Array = NDArray[np.float64]
TorsionModel = Literal["paper", "corrected"]

GRAVITY: float = 9.81
"""|g| [m/s^2]; g = (0, 0, -GRAVITY) in the world frame."""

UNIT_TOL: float = 1e-6
"""Allowed deviation of |n_i| from 1 [1]."""

REASON_OK = "ok"
CONSTRAINT_NAMES: dict[str, str] = {
    "f0": "board force f0 >= f0_min",
    "cone1": "thumb friction cone (finger 1)",
    "cone2": "index friction cone (finger 2)",
}


@dataclass(frozen=True)
class ContactForceParams:
    """The knife and contact constants of II-D, validated once, outside the 500 Hz loop.

    Attributes:
        mass: knife mass m [kg], > 0.
        mu: knife-finger friction coefficient [1], > 0.
        eta: torsional torque coefficient [m], >= 0 (paper: 0.005 to 0.05).
        kappa: friction-margin factor, mu_eff = kappa mu [1], in (0, 1].
        f0_min: least board force f0 [N], >= 0 (0 is the paper's f0 > 0).
        torsion_model: "corrected" (default, see module docstring) or "paper" (literal eq. (2)).
        gravity: |g| [m/s^2], > 0.

    Raises:
        ParameterError: a value outside its range or an unknown torsion model.
    """

    mass: float
    mu: float
    eta: float
    kappa: float = 1.0
    f0_min: float = 0.0
    torsion_model: TorsionModel = "corrected"
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        checks = (
            ("mass", self.mass, self.mass > 0.0, "> 0 kg"),
            ("mu", self.mu, self.mu > 0.0, "> 0"),
            ("eta", self.eta, self.eta >= 0.0, ">= 0 m"),
            ("kappa", self.kappa, 0.0 < self.kappa <= 1.0, "in (0, 1]"),
            ("f0_min", self.f0_min, self.f0_min >= 0.0, ">= 0 N"),
            ("gravity", self.gravity, self.gravity > 0.0, "> 0 m/s^2"),
        )
        for name, value, ok, rule in checks:
            if not (ok and math.isfinite(value)):
                raise ParameterError(f"{name} = {value!r} must be finite and {rule}.")
        if self.torsion_model not in ("paper", "corrected"):
            raise ParameterError(
                f"torsion_model = {self.torsion_model!r} is unknown; use 'paper' or 'corrected'."
            )


@dataclass(frozen=True)
class ContactForceSolution:
    """Desired contact forces of II-D at one instant (arrays are read-only).

    Attributes:
        f0: board normal force on the point [N].
        f1: thumb force on the handle, world frame [N], shape (3,).
        f2: index-finger force on the handle, world frame [N], shape (3,).
        normal_forces: (f1 . n1, f2 . n2) [N]; the first is the thumb's force-control target.
        lam: chosen lambda, x = f_star + lam f_hat [N].
        lam_interval: (lo, hi) of the feasible lambda [N]; lo >= hi when infeasible.
        feasible: whether every constraint can hold (lo < hi, A of full rank).
        reason: "ok" or one sentence naming what emptied the interval.
        limiting: names of the constraints that emptied it ("f0", "cone1", "cone2", "rank").
        residual: |A x - b| [N and N m mixed, as eq. (3)].
        f_star: minimum-norm solution of (3), shape (7,) [N].
        f_hat: unit null vector of A, shape (7,) [1].
        x: (f0, f1, f2) = f_star + lam f_hat, shape (7,) [N]; f1 and f2 are views of it.

    When infeasible, lam is the unconstrained choice (f0 = m |g| / 2, or 0 when f0 is constant
    on the line); with ``limiting == ("rank",)`` every number is NaN.
    """

    f0: float
    f1: Array
    f2: Array
    normal_forces: tuple[float, float]
    lam: float
    lam_interval: tuple[float, float]
    feasible: bool
    reason: str
    limiting: tuple[str, ...]
    residual: float
    f_star: Array
    f_hat: Array
    x: Array


def _vec3(name: str, value: ArrayLike) -> np.ndarray:
    arr = value if isinstance(value, np.ndarray) else np.asarray(value, dtype=float)
    if arr.shape != (3,):
        raise ParameterError(f"{name} must have shape (3,), got {arr.shape}.")
    return arr


def _torsion_vectors(
    params: ContactForceParams, n1: Vec, n2: Vec, relative_spin: float
) -> tuple[Vec, Vec]:
    """tau_j with T_j = tau_j n_j^T: the direction of finger j's torsional moment per unit eta N."""
    if params.torsion_model == "paper":
        return n1, n2
    if relative_spin > 0.0:
        return (-n1[0], -n1[1], -n1[2]), n2
    if relative_spin < 0.0:
        return n1, (-n2[0], -n2[1], -n2[2])
    return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)


_NAMES = ("r0", "r1", "r2", "n1", "n2", "omega", "omega_dot")
"""The vectors' names, in the packed inputs' order (`contact_solve.N_IN`)."""


def _check_inputs(inp: list[float]) -> None:
    """Raise ParameterError on a non-finite input or a normal that is not of unit length."""
    if not math.isfinite(sum(inp[:31])):  # rare: find the culprit (a finite overflow passes)
        for k, name in enumerate(_NAMES):
            v = tuple(inp[3 * k : 3 * k + 3])
            if not all(math.isfinite(c) for c in v):
                raise ParameterError(f"{name} has a non-finite entry: {v}.")
        if not all(math.isfinite(c) for c in inp[21:30]):
            raise ParameterError(f"Q has a non-finite entry: {np.reshape(inp[21:30], (3, 3)).tolist()}.")
        if not math.isfinite(inp[30]):
            raise ParameterError(f"relative_spin = {inp[30]} is not finite.")
    for name, a in (("n1", 9), ("n2", 12)):
        x, y, z = inp[a : a + 3]
        if abs(math.sqrt(x * x + y * y + z * z) - 1.0) > UNIT_TOL:
            raise ParameterError(f"{name} = {(x, y, z)} must be a unit vector.")


def build_system(
    params: ContactForceParams,
    *,
    r0: ArrayLike,
    r1: ArrayLike,
    r2: ArrayLike,
    n1: ArrayLike,
    n2: ArrayLike,
    Q: ArrayLike,
    omega: ArrayLike,
    omega_dot: ArrayLike,
    relative_spin: float,
) -> tuple[Array, Array]:
    """The literal 6x7 matrix A and right-hand side b of eq. (3) (not for the hot path).

    Args: as :func:`solve_contact_forces`.

    Returns:
        (A, b) with shapes (6, 7) and (6,); rows 0-2 in [N], rows 3-5 in [N m].
    """
    vecs = [np.asarray(v, dtype=float) for v in (r0, r1, r2, n1, n2, omega, omega_dot)]
    r0a, r1a, r2a, n1a, n2a, w, wd = vecs
    Qa = np.asarray(Q, dtype=float)
    tau1, tau2 = _torsion_vectors(params, tuple(n1a), tuple(n2a), float(relative_spin))

    def skew(r: Array) -> Array:
        return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])

    z = np.array([0.0, 0.0, 1.0])
    g = np.array([0.0, 0.0, -params.gravity])
    A = np.zeros((6, 7))
    A[0:3, 0] = z
    A[0:3, 1:4] = np.eye(3)
    A[0:3, 4:7] = np.eye(3)
    A[3:6, 0] = np.cross(r0a, z)
    A[3:6, 1:4] = skew(r1a) - params.eta * np.outer(tau1, n1a)
    A[3:6, 4:7] = skew(r2a) - params.eta * np.outer(tau2, n2a)
    m = params.mass
    b = np.concatenate(
        [
            -m * g - m * (np.cross(wd, r0a) + np.cross(w, np.cross(w, r0a))),
            Qa @ wd + np.cross(w, Qa @ w),
        ]
    )
    return A, b


def solve_contact_forces(
    params: ContactForceParams,
    *,
    r0: ArrayLike,
    r1: ArrayLike,
    r2: ArrayLike,
    n1: ArrayLike,
    n2: ArrayLike,
    Q: ArrayLike,
    omega: ArrayLike,
    omega_dot: ArrayLike,
    relative_spin: float,
) -> ContactForceSolution:
    """Desired board and finger forces for the pivot (II-D), in closed form (~15 us).

    Args:
        params: knife and contact constants.
        r0, r1, r2: vectors from c to p0, p1, p2, world frame [m], shape (3,).
        n1, n2: inward unit handle normals at p1, p2, world frame [1], shape (3,).
        Q: inertia about c in world axes [kg m^2], shape (3, 3).
        omega: knife angular velocity, world frame [rad/s], shape (3,).
        omega_dot: knife angular acceleration, world frame [rad/s^2], shape (3,).
        relative_spin: knife angular velocity about u = (n2 - n1)/|n2 - n1| relative to the
            hand [rad/s]; only its sign is used (0: no torsion, corrected model).

    Returns:
        The solution; infeasibility is reported in it, not raised.

    Raises:
        ParameterError: an input of the wrong shape, non-finite, or a normal not of unit length.
    """
    vectors = (r0, r1, r2, n1, n2, omega, omega_dot)
    if not all(type(v) is np.ndarray and v.shape == (3,) for v in vectors):
        vectors = tuple(_vec3(name, v) for name, v in zip(_NAMES, vectors))
    q = Q if isinstance(Q, np.ndarray) else np.asarray(Q, dtype=float)
    if q.shape != (3, 3):
        raise ParameterError(f"Q must have shape (3, 3), got {q.shape}.")
    inp: list[float] = []
    for v in vectors:
        inp += v.tolist()
    inp += q.reshape(9).tolist()
    # float(): a numpy scalar (a mass from numpy, say) would make every operation below ~10x slower
    inp += (float(relative_spin), float(params.mass), float(params.eta), float(params.gravity),
            float(params.kappa * params.mu), float(params.f0_min), 1.0 if params.torsion_model == "paper" else 0.0)
    _check_inputs(inp)
    if _jit.enabled():  # the same code compiled (knifegrip.jit): the same numbers
        out = np.zeros(N_OUT)
        if not _jit.compiled(solve_packed)(np.array(inp), out):
            return _degenerate()
        buf = out.tolist()
    else:
        buf = [0.0] * N_OUT
        if not solve_packed(inp, buf):
            return _degenerate()
        out = np.array(buf)
    lo, hi, lam, nf1, nf2, residual, *ends = buf[21:]
    feasible = lo < hi
    if feasible:
        reason, limiting = REASON_OK, ()
    else:
        intervals = (("f0", (ends[0], ends[1])), ("cone1", (ends[2], ends[3])), ("cone2", (ends[4], ends[5])))
        limiting = _witness(intervals)
        reason = _reason(limiting)
    out.flags.writeable = False
    x = out[0:7]
    return _solution(
        f0=buf[0],
        f1=x[1:4],
        f2=x[4:7],
        normal_forces=(nf1, nf2),
        lam=lam,
        lam_interval=(lo, hi),
        feasible=feasible,
        reason=reason,
        limiting=limiting,
        residual=residual,
        f_star=out[7:14],
        f_hat=out[14:21],
        x=x,
    )


def _solution(**fields) -> ContactForceSolution:
    """A ContactForceSolution without the frozen dataclass's per-field ``object.__setattr__``
    (~3 us of the 500 Hz loop); every field must be given."""
    sol = object.__new__(ContactForceSolution)
    sol.__dict__.update(fields)
    return sol


def _witness(intervals: tuple[tuple[str, tuple[float, float]], ...]) -> tuple[str, ...]:
    """The first single constraint, else the first pair, whose intervals do not intersect."""
    for name, (lo, hi) in intervals:
        if not lo < hi:
            return (name,)
    for i in range(len(intervals)):
        for j in range(i + 1, len(intervals)):
            (na, (la, ha)), (nb, (lb, hb)) = intervals[i], intervals[j]
            if not max(la, lb) < min(ha, hb):
                return (na, nb)
    return tuple(name for name, _ in intervals)  # only reachable through rounding


def _reason(limiting: tuple[str, ...]) -> str:
    labels = [CONSTRAINT_NAMES[name] for name in limiting]
    if len(labels) == 1:
        return f"The {labels[0]} holds nowhere on the solution line of (3)."
    return "The " + " and the ".join(labels) + " exclude each other on the solution line of (3)."


def _degenerate() -> ContactForceSolution:
    nan = math.nan
    v3 = np.full(3, nan)
    v7 = np.full(7, nan)
    for a in (v3, v7):
        a.flags.writeable = False
    return ContactForceSolution(
        f0=nan,
        f1=v3,
        f2=v3,
        normal_forces=(nan, nan),
        lam=nan,
        lam_interval=(nan, nan),
        feasible=False,
        reason=(
            "A of eq. (3) has rank < 6 (the board force has no moment about the "
            "antipodal line, or p1 = p2), so the forces are not determined up to one squeeze."
        ),
        limiting=("rank",),
        residual=nan,
        f_star=v7,
        f_hat=v7,
        x=v7,
    )


__all__ = [
    "CONSTRAINT_NAMES",
    "GRAVITY",
    "REASON_OK",
    "UNIT_TOL",
    "ContactForceParams",
    "ContactForceSolution",
    "TorsionModel",
    "build_system",
    "solve_contact_forces",
]
