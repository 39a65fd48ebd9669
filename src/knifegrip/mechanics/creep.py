"""Creep of the pinch over the pivot: how far the handle slides in MuJoCo's soft-finger contacts.

A contact turning at its torsional limit under a tangential load ``f_t = s mu f_n`` also slides,
by ``s / sqrt(1 - s^2) * eta / mu`` per radian of relative rotation (docs/contact_model.md,
"Coupled limit"). `Creep` integrates that over K1 -> K2 for the worse pad, as a function of the
squeeze, and `creep_interval` finds the squeezes that keep it below a margin (the squeeze
window's creep bound, `knifegrip.mechanics.squeeze_window`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.mechanics.squeeze_lines import SqueezeLines

Array = NDArray[np.float64]

# Creep search in y = 1/F [1/N]: y = 0 (F -> inf), then 1e-6 to 1e6 at 4 points a decade.
_Y_MIN, _Y_MAX, _Y_SCAN = 1e-6, 1e6, 49
_GOLDEN_STEPS = 60  # shrinks a scan bracket by 0.618^60, about 3e-13



class Creep:
    """Creep [m] of the worse pad over K1 -> K2, as a function of y = 1/F [1/N].

    A pad's load ratio s = |f_t| / (mu f_n) does not change when its force is scaled, so it is
    evaluated on the forces per newton of squeeze, ``a y + b``; y = 0 is the limit F -> inf.
    Both pads' normal forces equal F in K1 -> K2, so s is the norm of an affine function of y
    over a constant, hence convex in y. The creep rate s / sqrt(1 - s^2) is convex and
    increasing in s; integrals and maxima keep convexity. So creep is convex in y, and
    {creep <= margin} is one interval of F.
    """

    def __init__(self, lines: SqueezeLines, psi: Array, params: ContactForceParams, gain: float):
        self._a = lines.a
        self._b = lines.b
        self._pads = ((slice(1, 4), lines.n1), (slice(4, 7), lines.n2))
        self._dpsi = np.diff(psi)
        self._mu = params.mu
        self._scale = gain * params.eta / params.mu

    def __call__(self, y: float) -> float:
        x = self._a * y + self._b
        worst = 0.0
        for cols, n in self._pads:
            fi = x[:, cols]
            normal = np.einsum("ij,ij->i", fi, n)
            if not np.all(normal > 0.0):
                return math.inf  # a pad lifts off
            s = np.linalg.norm(fi - normal[:, None] * n, axis=1) / (self._mu * normal)
            if not np.all(s < 1.0):
                return math.inf  # sliding outright: the handle leaves the pinch
            rate = s / np.sqrt(1.0 - s * s)  # creep per radian, in units of eta / mu
            worst = max(worst, float(np.sum(0.5 * (rate[1:] + rate[:-1]) * self._dpsi)))
        return self._scale * worst

    def at(self, f: float) -> float:
        """Creep at squeeze f > 0 [N]."""
        return self(1.0 / f)


def _crossing(creep: Creep, margin: float, inside: float, outside: float) -> float:
    """The y between inside (creep <= margin) and outside (creep > margin) where creep = margin.

    First, bisection moves ``outside`` off infinite creep, which Brent's method cannot use.
    """
    while math.isinf(creep(outside)):
        mid = 0.5 * (inside + outside)
        if mid in (inside, outside):
            return inside
        if creep(mid) <= margin:
            inside = mid
        else:
            outside = mid
    lo, hi = sorted((inside, outside))
    return float(brentq(lambda y: creep(y) - margin, lo, hi, xtol=1e-15, rtol=1e-13))


def creep_interval(creep: Creep, margin: float) -> tuple[float, float, float]:
    """(F_lo, F_hi, least creep): creep(F) <= margin exactly for F in [F_lo, F_hi] [N, N, m].

    Creep is convex in y = 1/F (see Creep), so a coarse log scan and a golden-section search
    find its least value, with one crossing on each side. Empty: (inf, inf, least creep).
    """
    grid = np.concatenate(([0.0], np.logspace(math.log10(_Y_MIN), math.log10(_Y_MAX), _Y_SCAN)))
    values = [creep(float(y)) for y in grid]
    k = int(np.argmin(values))
    if math.isinf(values[k]):
        return math.inf, math.inf, math.inf
    lo, hi = float(grid[max(k - 1, 0)]), float(grid[min(k + 1, len(grid) - 1)])
    y_best, c_best = float(grid[k]), values[k]
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    c1, c2 = creep(x1), creep(x2)
    for _ in range(_GOLDEN_STEPS):  # "<=" sends a tie of two infinities toward small y
        if c1 <= c2:
            hi, x2, c2 = x2, x1, c1
            x1 = hi - ratio * (hi - lo)
            c1 = creep(x1)
        else:
            lo, x1, c1 = x1, x2, c2
            x2 = lo + ratio * (hi - lo)
            c2 = creep(x2)
    for y, c in ((x1, c1), (x2, c2)):
        if c < c_best:
            y_best, c_best = y, c
    if c_best > margin:
        return math.inf, math.inf, c_best
    beyond = [float(y) for y, c in zip(grid, values) if y > y_best and c > margin]
    f_lo = 1.0 / _crossing(creep, margin, y_best, beyond[0]) if beyond else 0.0
    f_hi = math.inf if values[0] <= margin else 1.0 / _crossing(creep, margin, y_best, 0.0)
    return f_lo, f_hi, c_best


__all__ = ["Creep", "creep_interval"]
