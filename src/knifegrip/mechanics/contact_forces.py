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

Solution (II-D)
---------------
A (6x7) has generically a 1-D null space, so ``x = f* + lambda f_hat`` with f* the minimum-norm
solution and f_hat the unit null vector, signed so that ``f_hat[0] > 0``; when
``|f_hat[0]| <= FLAT_TOL`` (paper model with n1 = -n2, or no spin) it is set to 0 and signed so
that the squeeze ``f_hat_1 . n1 + f_hat_2 . n2`` is positive. It is computed in closed form:
eliminating ``f2 = F - f0 z - f1`` leaves a 3x4 system ``[d | C] (f0, f1) = e``, whose null
vector is ``(det C, -adj(C) d)`` (because ``C adj C = det C I``); a particular solution comes from
Cramer's rule on the 3x3 minor with the largest cofactor, and is projected onto the orthogonal
complement of f_hat, which gives f* exactly.

Every constraint restricted to the line is an interval in lambda:

* board: ``f0 >= f0_min`` (``f0_min = 0`` is the paper's ``f0 > 0``) is a half-line;
* finger i: ``f_i . n_i > 0`` and ``|f_i - (f_i . n_i) n_i| < mu_eff (f_i . n_i)`` with
  ``mu_eff = kappa mu``. Squaring the cone inequality gives ``q(lambda) = a lambda^2 + 2 b lambda
  + c < 0`` with ``a = |v|^2 - mu_eff^2 beta^2``, ``b = u.v - mu_eff^2 alpha beta``,
  ``c = |u|^2 - mu_eff^2 alpha^2``, where ``alpha + lambda beta`` is the normal force and
  ``u + lambda v`` the tangential force. {q < 0} is the inside of the double cone; intersecting
  it with the half-line ``alpha + lambda beta > 0`` keeps the upper nappe. If ``a > 0`` the set is
  the segment between the two roots (or empty), if ``a < 0`` the line is steeper than the cone
  and the set is the ray beyond the root on the ``beta`` side, if ``a = 0`` it is a ray. The roots
  use the cancellation-free form ``s = -(b + sign(b) sqrt(b^2 - a c))``, roots ``s / a``, ``c / s``.

The intersection is ``[lo, hi]``; the pinch is feasible when ``lo < hi`` (so the strict
inequalities hold inside). lambda is the projection onto ``[lo, hi]`` of the value giving
``f0 = m |g| / 2`` (the paper's rule); when ``f_hat[0] = 0`` every lambda gives the same f0 and the
projection of 0 (the minimum-norm solution) is taken. The chosen lambda can sit on the boundary
of a friction cone: ``kappa < 1`` keeps a friction margin. On a line, constraints with an empty
intersection always have a witness of one or two of them; ``limiting`` names it with
``"f0"``, ``"cone1"``, ``"cone2"`` (or ``"rank"`` for a degenerate A).

Like the paper, the cones treat sliding and torsion as independent limits. MuJoCo's elliptic
soft-finger cone couples them (a contact slipping in torsion also creeps under tangential load;
shared/reference/pivot_findings.md), so feasibility here is necessary, not sufficient, for the
simulated pivot; ``kappa < 1`` is a crude margin for that.

The solver is scalar Python on floats (`_solve`, on packed inputs; no numpy calls but the output
array): about 15 us per solve, validated inputs included.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from knifegrip import jit as _jit
from knifegrip.errors import ParameterError

Array = NDArray[np.float64]
TorsionModel = Literal["paper", "corrected"]

GRAVITY: float = 9.81
"""|g| [m/s^2]; g = (0, 0, -GRAVITY) in the world frame."""

RANK_TOL: float = 1e-10
"""A is taken as rank-deficient when the 3x4 reduced system's volume (|null vector| over the
product of its row norms, 1 for orthogonal rows) is below this [1]."""

FLAT_TOL: float = 1e-12
"""|f_hat[0]| below this is taken as 0: f0 does not change along the solution line [1]."""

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


Vec = tuple[float, float, float]

def _cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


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
_N_IN = 37
"""Packed inputs: r0, r1, r2, n1, n2, omega, omega_dot (3 each), Q (9, row-major), relative
spin, mass, eta, gravity, mu_eff, f0_min, 1.0 for the paper's torsion model (else 0.0)."""
_N_OUT = 33
"""Packed outputs: x (7), f_star (7), f_hat (7), lo, hi, lam, f1.n1, f2.n2, residual, and the
three intervals (f0, cone1, cone2: lo, hi each)."""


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


def _cone_interval(a: Vec, b: Vec, n: Vec, mu: float) -> tuple[float, float]:
    """The closed lambda interval where a + lambda b is in the cone about n (lo >= hi: none)."""
    alpha = _dot(n, a)
    beta = _dot(n, b)
    u = (a[0] - alpha * n[0], a[1] - alpha * n[1], a[2] - alpha * n[2])
    v = (b[0] - beta * n[0], b[1] - beta * n[1], b[2] - beta * n[2])
    mu2 = mu * mu
    qa = _dot(v, v) - mu2 * beta * beta
    qb = _dot(u, v) - mu2 * alpha * beta
    qc = _dot(u, u) - mu2 * alpha * alpha
    inf = math.inf
    # Half-line of positive normal force.
    if beta > 0.0:
        lo, hi = -alpha / beta, inf
    elif beta < 0.0:
        lo, hi = -inf, -alpha / beta
    elif alpha > 0.0:
        lo, hi = -inf, inf
    else:
        return inf, -inf
    disc = qb * qb - qa * qc
    if disc < 0.0:
        # q keeps the sign of qa: everywhere inside the double cone, or nowhere.
        return (lo, hi) if qa < 0.0 else (inf, -inf)
    s = -(qb + math.copysign(math.sqrt(disc), qb))
    if s == 0.0:  # qb = 0 and qa qc = 0: q = qa lambda^2 + qc has one sign but at one point
        return (lo, hi) if (qa < 0.0 or qc < 0.0) else (inf, -inf)
    root_c = qc / s
    if qa == 0.0:  # q is linear: 2 qb lambda + qc < 0
        if qb < 0.0:
            lo = max(lo, root_c)
        else:
            hi = min(hi, root_c)
        return lo, hi
    root_a = s / qa
    r_lo, r_hi = (root_a, root_c) if root_a < root_c else (root_c, root_a)
    if qa > 0.0:
        return max(lo, r_lo), min(hi, r_hi)
    # qa < 0 (so beta != 0): the ray beyond the roots on the side of positive normal force.
    if beta > 0.0:
        return max(lo, r_hi), hi
    return lo, min(hi, r_lo)


_pow = math.pow
"""``x ** y`` as a call (the same libm ``pow``), so that the compiled `_solve` calls libm too."""


def _solve(inp: list[float], out: list[float]) -> bool:  # noqa: C901 - one closed-form solve
    """The closed-form solve on packed, validated inputs (see `_N_IN`), filling `out` (see
    `_N_OUT`); False when A is rank-deficient (`out` untouched). Python floats only."""
    rr0 = (inp[0], inp[1], inp[2])
    rr1 = (inp[3], inp[4], inp[5])
    rr2 = (inp[6], inp[7], inp[8])
    nn1 = (inp[9], inp[10], inp[11])
    nn2 = (inp[12], inp[13], inp[14])
    w = (inp[15], inp[16], inp[17])
    wd = (inp[18], inp[19], inp[20])
    q0 = (inp[21], inp[22], inp[23])
    q1 = (inp[24], inp[25], inp[26])
    q2 = (inp[27], inp[28], inp[29])
    spin, m, eta, gravity, mu_eff, f0_min = inp[30], inp[31], inp[32], inp[33], inp[34], inp[35]
    # Torsion directions tau_j (T_j = tau_j n_j^T).
    zero = (0.0, 0.0, 0.0)
    if inp[36] != 0.0:
        tau1, tau2 = nn1, nn2
    elif spin > 0.0:
        tau1, tau2 = (-nn1[0], -nn1[1], -nn1[2]), nn2
    elif spin < 0.0:
        tau1, tau2 = nn1, (-nn2[0], -nn2[1], -nn2[2])
    else:
        tau1, tau2 = zero, zero

    # Right-hand side: F (force rows) and M (moment rows).
    a_t = _cross(wd, rr0)
    a_n = _cross(w, _cross(w, rr0))
    F = (-m * (a_t[0] + a_n[0]), -m * (a_t[1] + a_n[1]), m * gravity - m * (a_t[2] + a_n[2]))
    qw = (_dot(q0, w), _dot(q1, w), _dot(q2, w))
    wqw = _cross(w, qw)
    M = (_dot(q0, wd) + wqw[0], _dot(q1, wd) + wqw[1], _dot(q2, wd) + wqw[2])

    # Eliminate f2 = F - f0 z - f1:  [d | C] (f0, f1) = e, with B_j = [r_j]x - eta tau_j n_j^T.
    # d = r0 x z - B2 z,  C = B1 - B2,  e = M - B2 F.
    r12 = (rr1[0] - rr2[0], rr1[1] - rr2[1], rr1[2] - rr2[2])
    k2 = eta * nn2[2]
    d = (
        (rr0[1] - rr2[1]) + k2 * tau2[0],
        -(rr0[0] - rr2[0]) + k2 * tau2[1],
        k2 * tau2[2],
    )
    t1x, t1y, t1z = eta * tau1[0], eta * tau1[1], eta * tau1[2]
    t2x, t2y, t2z = eta * tau2[0], eta * tau2[1], eta * tau2[2]
    a1x, a1y, a1z = nn1
    a2x, a2y, a2z = nn2
    c1 = (
        -(t1x * a1x - t2x * a2x),
        -r12[2] - (t1x * a1y - t2x * a2y),
        r12[1] - (t1x * a1z - t2x * a2z),
    )
    c2 = (
        r12[2] - (t1y * a1x - t2y * a2x),
        -(t1y * a1y - t2y * a2y),
        -r12[0] - (t1y * a1z - t2y * a2z),
    )
    c3 = (
        -r12[1] - (t1z * a1x - t2z * a2x),
        r12[0] - (t1z * a1y - t2z * a2y),
        -(t1z * a1z - t2z * a2z),
    )
    r2F = _cross(rr2, F)
    k2F = eta * _dot(nn2, F)
    e = (
        M[0] - r2F[0] + k2F * tau2[0],
        M[1] - r2F[1] + k2F * tau2[1],
        M[2] - r2F[2] + k2F * tau2[2],
    )

    # Null vector (det C, -adj(C) d); the columns of adj(C) are c2 x c3, c3 x c1, c1 x c2.
    k1 = _cross(c2, c3)
    kk2 = _cross(c3, c1)
    k3 = _cross(c1, c2)
    h0 = _dot(c1, k1)
    h1 = -(d[0] * k1[0] + d[1] * kk2[0] + d[2] * k3[0])
    h2 = -(d[0] * k1[1] + d[1] * kk2[1] + d[2] * k3[1])
    h3 = -(d[0] * k1[2] + d[1] * kk2[2] + d[2] * k3[2])
    h_norm2 = h0 * h0 + h1 * h1 + h2 * h2 + h3 * h3
    scale2 = (
        (d[0] * d[0] + _dot(c1, c1)) * (d[1] * d[1] + _dot(c2, c2)) * (d[2] * d[2] + _dot(c3, c3))
    )
    if not h_norm2 > RANK_TOL * RANK_TOL * scale2:
        return False

    # Particular solution: Cramer's rule on the 3x3 minor without the column of largest |h_k|
    # (its determinant is +-h_k); the dropped unknown is set to 0.
    col0 = d
    col1 = (c1[0], c2[0], c3[0])
    col2 = (c1[1], c2[1], c3[1])
    col3 = (c1[2], c2[2], c3[2])
    ah0, ah1, ah2, ah3 = abs(h0), abs(h1), abs(h2), abs(h3)
    k, best = 0, ah0  # the first largest, as max() and index() pick it
    if ah1 > best:
        k, best = 1, ah1
    if ah2 > best:
        k, best = 2, ah2
    if ah3 > best:
        k, best = 3, ah3
    if k == 0:
        ca, cb, cc = col1, col2, col3
    elif k == 1:
        ca, cb, cc = col0, col2, col3
    elif k == 2:
        ca, cb, cc = col0, col1, col3
    else:
        ca, cb, cc = col0, col1, col2
    bxc = _cross(cb, cc)
    cxa = _cross(cc, ca)
    axb = _cross(ca, cb)
    inv_det = 1.0 / _dot(ca, bxc)
    s1, s2, s3 = _dot(e, bxc) * inv_det, _dot(e, cxa) * inv_det, _dot(e, axb) * inv_det
    if k == 0:
        y0, y1, y2, y3 = 0.0, s1, s2, s3
    elif k == 1:
        y0, y1, y2, y3 = s1, 0.0, s2, s3
    elif k == 2:
        y0, y1, y2, y3 = s1, s2, 0.0, s3
    else:
        y0, y1, y2, y3 = s1, s2, s3, 0.0
    xp = (y0, y1, y2, y3, F[0] - y1, F[1] - y2, F[2] - y0 - y3)
    xh = (h0, h1, h2, h3, -h1, -h2, -h0 - h3)

    # Unit null vector with f_hat[0] > 0 (or positive squeeze when f_hat[0] is 0).
    nrm = math.sqrt(h_norm2 + h1 * h1 + h2 * h2 + _pow(h0 + h3, 2.0))  # libm's pow, as ** 2 calls it
    flat = abs(h0) <= FLAT_TOL * nrm
    if flat:
        sign = h1 * a1x + h2 * a1y + h3 * a1z - h1 * a2x - h2 * a2y - (h0 + h3) * a2z
    else:
        sign = h0
    inv = (1.0 if sign >= 0.0 else -1.0) / nrm
    for i in range(7):
        out[14 + i] = xh[i] * inv
    if flat:
        out[14] = 0.0
    proj = 0.0
    for i in range(7):
        proj += xp[i] * out[14 + i]
    for i in range(7):
        out[7 + i] = xp[i] - proj * out[14 + i]
    fs0, fh0 = out[7], out[14]

    # Intervals in lambda.
    inf = math.inf
    if flat:
        f0_lo, f0_hi = (-inf, inf) if fs0 > f0_min else (inf, -inf)
        lam_target = 0.0
    else:
        f0_lo, f0_hi = (f0_min - fs0) / fh0, inf
        lam_target = (0.5 * m * gravity - fs0) / fh0
    c1_lo, c1_hi = _cone_interval((out[8], out[9], out[10]), (out[15], out[16], out[17]), nn1, mu_eff)
    c2_lo, c2_hi = _cone_interval((out[11], out[12], out[13]), (out[18], out[19], out[20]), nn2, mu_eff)
    lo = max(f0_lo, c1_lo, c2_lo)
    hi = min(f0_hi, c1_hi, c2_hi)
    lam = min(max(lam_target, lo), hi) if lo < hi else lam_target

    # Forces and the residual of (3) with them.
    for i in range(7):
        out[i] = out[7 + i] + lam * out[14 + i]
    f0, x1, x2, x3, x4, x5, x6 = out[0], out[1], out[2], out[3], out[4], out[5], out[6]
    fx1 = (x1, x2, x3)
    fx2 = (x4, x5, x6)
    nf1 = _dot(nn1, fx1)
    nf2 = _dot(nn2, fx2)
    m1 = _cross(rr1, fx1)
    m2 = _cross(rr2, fx2)
    ex, ey, ez = x1 + x4 - F[0], x2 + x5 - F[1], f0 + x3 + x6 - F[2]
    mx = rr0[1] * f0 + m1[0] + m2[0] - eta * (tau1[0] * nf1 + tau2[0] * nf2) - M[0]
    my = -rr0[0] * f0 + m1[1] + m2[1] - eta * (tau1[1] * nf1 + tau2[1] * nf2) - M[1]
    mz = m1[2] + m2[2] - eta * (tau1[2] * nf1 + tau2[2] * nf2) - M[2]
    out[21], out[22], out[23], out[24], out[25] = lo, hi, lam, nf1, nf2
    out[26] = math.sqrt(ex * ex + ey * ey + ez * ez + mx * mx + my * my + mz * mz)
    out[27], out[28], out[29], out[30], out[31], out[32] = f0_lo, f0_hi, c1_lo, c1_hi, c2_lo, c2_hi
    return True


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
        out = np.zeros(_N_OUT)
        if not _jit.compiled(_solve)(np.array(inp), out):
            return _degenerate()
        buf = out.tolist()
    else:
        buf = [0.0] * _N_OUT
        if not _solve(inp, buf):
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
