"""The closed-form solve of eq. (3) on packed floats: the kernel of `solve_contact_forces`.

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

Everything here is scalar Python on floats with a fixed order of operations, so that
`knifegrip.jit.compiled` runs `solve_packed` compiled with the same bits (tests/test_jit.py).
"""

from __future__ import annotations

import math

RANK_TOL: float = 1e-10
"""A is taken as rank-deficient when the 3x4 reduced system's volume (|null vector| over the
product of its row norms, 1 for orthogonal rows) is below this [1]."""

FLAT_TOL: float = 1e-12
"""|f_hat[0]| below this is taken as 0: f0 does not change along the solution line [1]."""

N_IN = 37
"""Packed inputs: r0, r1, r2, n1, n2, omega, omega_dot (3 each), Q (9, row-major), relative
spin, mass, eta, gravity, mu_eff, f0_min, 1.0 for the paper's torsion model (else 0.0)."""
N_OUT = 33
"""Packed outputs: x (7), f_star (7), f_hat (7), lo, hi, lam, f1.n1, f2.n2, residual, and the
three intervals (f0, cone1, cone2: lo, hi each)."""


Vec = tuple[float, float, float]


def _cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cone_interval(a: Vec, b: Vec, n: Vec, mu: float) -> tuple[float, float]:
    """The closed lambda interval where a + lambda b is in the friction cone of slope `mu` about
    the unit normal n (lo >= hi: none): the cone test of (3), which the squeeze window shares."""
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
"""``x ** y`` as a call (the same libm ``pow``), so that the compiled `solve_packed` calls libm too."""


def solve_packed(inp: list[float], out: list[float]) -> bool:  # noqa: C901 - one closed-form solve
    """The closed-form solve on packed, validated inputs (see `N_IN`), filling `out` (see
    `N_OUT`); False when A is rank-deficient (`out` untouched). Python floats only, or the same
    code compiled (`knifegrip.jit`)."""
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
    c1_lo, c1_hi = cone_interval((out[8], out[9], out[10]), (out[15], out[16], out[17]), nn1, mu_eff)
    c2_lo, c2_hi = cone_interval((out[11], out[12], out[13]), (out[18], out[19], out[20]), nn2, mu_eff)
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


__all__ = ["FLAT_TOL", "N_IN", "N_OUT", "RANK_TOL", "Vec", "cone_interval", "solve_packed"]
