"""The squeeze window: the per-finger normal force F that lets the pivot succeed (beyond the paper).

On the solution line ``x = f* + lambda f_hat`` of eq. (3) (II-D), fixing the thumb's normal
force ``f1 . n1 = F`` fixes lambda, so at every path sample the forces are affine in F,
``x(F) = a + F b`` with ``b = f_hat / (f_hat_1 . n1)``. The window is the set of F that every
bound admits at every sample (shared/reference/pivot_findings.md, "The squeeze window"):

* **board (upper)**, the paper's own condition: ``f0(F) >= f0_margin`` over K0 -> K2. While the
  handle turns about the antipodal line l (K1 -> K2) both soft contacts resist the turn, so
  quasi-statically ``f0 = (tau_g - 2 eta F) / L0`` falls as F grows (tau_g: gravity torque
  about l, L0: horizontal lever of p0 about l). In K0 -> K1 (no relative spin) f0 does not
  depend on F: the bound holds or fails whatever F is.
* **friction cones (lower)**, the paper's: ``|f_t,i| <= kappa mu (f_i . n_i)`` for both
  fingers at every sample of K0 -> K2, with the cone test of
  :mod:`knifegrip.mechanics.contact_forces`.
* **creep (lower)**, from MuJoCo's elliptic soft-finger cone and absent from the paper: a
  contact turning at its torsional limit under a tangential load ``f_t = s mu f_n`` also
  slides, by ``s / sqrt(1 - s^2) * eta / mu`` per radian of relative rotation
  (docs/contact_model.md, "Coupled limit"; ``~ eta f_t / (mu^2 f_n)`` for small s, the
  findings' formula). Times the creep gain k_c (findings: 1-2) and integrated over the relative
  rotation psi of K1 -> K2, the creep of either pad must stay below ``edge_margin``, the
  distance from the contact to the handle face's edge. f_t itself grows with F (the board
  sheds load onto the fingers), so the bound is solved exactly, as a root of creep(F) = margin;
  when f_t grows fast enough the creep never falls below the margin, and no F works.

F is the thumb's normal force (its force-control target, II-G). The index finger's equals it in
K1 -> K2 (l horizontal, c not accelerating along l) and differs by the weight's component along
l in K0 -> K1. The "paper" window keeps the board and cone bounds only: where it is open and the
coupled one is not, the paper's independent limits predict a pivot that MuJoCo will not do.

Model limits: creep is summed as path length, which is conservative because its direction turns
with the knife. The torsional moment is taken as the full ``eta f_n`` although coupling lowers it
to ``sqrt(1 - s^2) eta f_n``, which is conservative for the board bound. K0 -> K1 static torsion
is zero, as in the corrected model of eq. (3).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from knifegrip.errors import ParameterError
from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.mechanics.contact_solve import cone_interval  # the cone test of (3), shared
from knifegrip.mechanics.creep import Creep, creep_interval
from knifegrip.mechanics.squeeze_lines import (
    PivotMotion,
    SqueezeLines,
    SqueezeWindowError,
    pivot_path_samples,
    relative_angle,
    squeeze_lines,
)

Array = NDArray[np.float64]

DEFAULT_CREEP_GAIN: float = 2.0
"""k_c [1]. pivot_findings.md measured 1-2 times the coupled-limit creep; bisection of the simulated
lower bound fits 1.6-2.2 on four cases and 4-8 on three others (docs/window_validation.md)."""

F0_MARGIN_FRACTION: float = 0.1
"""Default board margin, as a fraction of the smallest quasi-static f0 at zero squeeze [1].

The findings reproduced the commanded squeeze within about 6 %. Near F_max the torsion takes
2 eta F / L0 ~ f0(0) off the board force, so a 6 % squeeze error moves f0 by about 6 % of
f0(0). A margin of 10 % of f0(0) keeps the point pressed down under that error, and it scales
with the knife.
"""

CHOOSE_UNBOUNDED_FACTOR: float = 2.0
"""choose_squeeze returns this times f_min when nothing bounds F from above [1]."""

@dataclass(frozen=True)
class SqueezeWindow:
    """The admissible per-finger normal force F [N] of a pivot, and what bounds it.

    Attributes:
        f_min, f_max: the window [N]; every F in [f_min, f_max] meets every bound at every sample.
        feasible: f_min < f_max.
        reason: "" when feasible, else one sentence that names the bound that closed it.
        lower_limit: binding lower bound, "cone" or "creep" ("f0" if squeezing raised f0).
        upper_limit: binding upper bound, "f0" (the usual), "cone" or "creep".
        f_min_cone, f_max_cone: friction-cone bounds [N] (usually f_max_cone = inf).
        f_min_creep, f_max_creep: creep bounds [N]; both inf when no F keeps the creep small
            (usually f_max_creep = inf).
        f_min_f0, f_max_f0: board bounds f0 >= f0_margin [N]. f_min_f0 = 0 when squeezing only
            unloads the point. f_max_f0 = inf when f0 does not fall with F, and -inf when f0 is
            below the margin whatever F is.
        paper_f_min, paper_f_max: window of the paper's independent limits, board and cones
            without creep [N].
        paper_feasible: paper_f_min < paper_f_max.
        creep_at_fmin_m: predicted creep at f_min [m] (inf unless 0 < f_min < inf).
        least_creep_m: least creep over all F [m].
        f0_margin: the board margin used [N].
        edge_margin: contact-to-edge distance the creep must stay below [m].
        creep_gain: k_c [1].
        psi: relative rotation of the handle about l over K1 -> K2 [rad].
        t_cone: time of the sample that sets f_min_cone [s] (nan if none does).
        t_f0: time of the sample that sets f_max_f0 [s] (nan if none does).
    """

    f_min: float
    f_max: float
    feasible: bool
    reason: str
    lower_limit: str
    upper_limit: str
    f_min_cone: float
    f_max_cone: float
    f_min_creep: float
    f_max_creep: float
    f_min_f0: float
    f_max_f0: float
    paper_f_min: float
    paper_f_max: float
    paper_feasible: bool
    creep_at_fmin_m: float
    least_creep_m: float
    f0_margin: float
    edge_margin: float
    creep_gain: float
    psi: float
    t_cone: float
    t_f0: float

    def contains(self, f: float) -> bool:
        """Whether the normal force ``f`` [N] is admissible (closed window; never when empty)."""
        return self.feasible and self.f_min <= f <= self.f_max


# --------------------------------------------------------------------------- board and cones


@dataclass(frozen=True)
class _Bounds:
    """An F interval [lo, hi] [N] and the times of the samples that set its ends [s]."""

    lo: float = 0.0
    hi: float = math.inf
    t_lo: float = math.nan
    t_hi: float = math.nan

    def meet(self, other: _Bounds) -> _Bounds:
        lo, t_lo = max((self.lo, self.t_lo), (other.lo, other.t_lo), key=lambda e: e[0])
        hi, t_hi = min((self.hi, self.t_hi), (other.hi, other.t_hi), key=lambda e: e[0])
        return _Bounds(lo, hi, t_lo, t_hi)


def _f0_bounds(lines: SqueezeLines, margin: float) -> _Bounds:
    """F with f0(F) = a0 + b0 F >= margin at every sample."""
    out = _Bounds()
    for t, a0, b0 in zip(lines.t.tolist(), lines.a[:, 0].tolist(), lines.b[:, 0].tolist()):
        if b0 < 0.0:
            out = out.meet(_Bounds(hi=(a0 - margin) / -b0, t_hi=t))
        elif b0 > 0.0:
            out = out.meet(_Bounds(lo=(margin - a0) / b0, t_lo=t))
        elif a0 < margin:
            out = out.meet(_Bounds(hi=-math.inf, t_hi=t))  # f0 does not depend on F, too small
    return out


def _cone_bounds(lines: SqueezeLines, mu_eff: float) -> tuple[_Bounds, tuple[float, str] | None]:
    """F inside both friction cones (positive normal force included) at every sample.

    Also the first sample at which one cone alone admits no F: (time [s], "thumb" or "index").
    """
    out = _Bounds()
    empty: tuple[float, str] | None = None
    for i, t in enumerate(lines.t.tolist()):
        pads = (("thumb", slice(1, 4), lines.n1[i]), ("index", slice(4, 7), lines.n2[i]))
        for pad, cols, n in pads:
            # a + F b along the line is in the cone for F in this interval.
            lo, hi = cone_interval(
                tuple(lines.a[i, cols].tolist()),
                tuple(lines.b[i, cols].tolist()),
                tuple(n.tolist()),
                mu_eff,
            )
            out = out.meet(_Bounds(lo, hi, t, t))
            if empty is None and not lo < hi:
                empty = (t, pad)
    return out, empty


# --------------------------------------------------------------------------- the window


def _check(name: str, value: float, ok: bool, rule: str) -> None:
    if not (ok and math.isfinite(value)):
        raise ParameterError(f"{name} = {value!r} must be finite and {rule}.")


def _check_samples(samples: int) -> None:
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 3:
        raise ParameterError(f"samples = {samples!r} must be an integer >= 3.")


def _phase_times(path: PivotMotion, samples: int) -> tuple[Array, Array]:
    """Sample times of K0 -> K1 (t < t1) and of K1 -> K2 (t1 <= t <= duration) [s]."""
    return (
        np.linspace(0.0, path.t1, samples, endpoint=False),
        np.linspace(path.t1, path.duration, samples),
    )


def _paper_bounds(params: ContactForceParams, path: PivotMotion, *, inertia: ArrayLike, f0_margin: float | None,
                  samples: int, normals: tuple[ArrayLike, ArrayLike] | None) -> tuple:
    """The paper's bounds of a pivot's window (II-D: the board force and the friction cones):
    (pivot sample times, the pivot's squeeze lines, the board-force margin, the board bound,
    the cone bound, the first sample where a cone admits no squeeze or None)."""
    t_approach, t_pivot = _phase_times(path, samples)
    pivot_samples = pivot_path_samples(path, t_pivot, inertia=inertia, normals=normals)
    approach = squeeze_lines(params, pivot_path_samples(path, t_approach, inertia=inertia, normals=normals))
    pivot = squeeze_lines(params, pivot_samples)
    if f0_margin is None:
        # Quasi-statically f0(F = 0) = tau_g / L0, whatever eta is.
        still = squeeze_lines(params, pivot_samples.quasi_static())
        f0_margin = F0_MARGIN_FRACTION * max(float(still.a[:, 0].min()), 0.0)
    margin = max(float(f0_margin), params.f0_min)

    f0 = _f0_bounds(approach, margin).meet(_f0_bounds(pivot, margin))
    mu_eff = params.kappa * params.mu
    cone_a, empty_a = _cone_bounds(approach, mu_eff)
    cone_p, empty_p = _cone_bounds(pivot, mu_eff)
    cone = cone_a.meet(cone_p)
    return t_pivot, pivot, margin, f0, cone, empty_a or empty_p


def paper_window(params: ContactForceParams, path: PivotMotion, *, inertia: ArrayLike, f0_margin: float | None = None,
                 samples: int = 200, normals: tuple[ArrayLike, ArrayLike] | None = None) -> tuple[float, float]:
    """(F_lo, F_hi) [N] of the paper's bounds alone (the board force and the friction cones, as
    `squeeze_window` computes them, arguments alike): the window without the creep bound, which
    only narrows it, so `squeeze_window`'s lies inside; F_lo >= F_hi: empty. A fraction of its cost."""
    _, _, _, f0, cone, _ = _paper_bounds(params, path, inertia=inertia, f0_margin=f0_margin, samples=samples,
                                         normals=normals)
    paper = cone.meet(f0)
    return paper.lo, paper.hi


def squeeze_window(
    params: ContactForceParams,
    path: PivotMotion,
    *,
    inertia: ArrayLike,
    edge_margin: float,
    creep_gain: float = DEFAULT_CREEP_GAIN,
    f0_margin: float | None = None,
    samples: int = 200,
    normals: tuple[ArrayLike, ArrayLike] | None = None,
) -> SqueezeWindow:
    """The squeeze window of a pivot: the per-finger normal forces valid at every sample.

    Args:
        params: knife and contact constants (mu, eta, kappa; f0_min is a floor on f0_margin).
        path: the planned pivot K0 -> K1 -> K2.
        inertia: inertia about c in the knife frame [kg m^2], shape (3, 3).
        edge_margin: distance from each contact to the edge of the handle's face [m], > 0.
        creep_gain: k_c, measured creep over the coupled-limit prediction [1], > 0.
        f0_margin: least board force [N], >= 0. None means F0_MARGIN_FRACTION of the smallest
            quasi-static f0 at zero squeeze over K1 -> K2.
        samples: samples per phase, >= 3.
        normals: the handle's inward normals at p1, p2 in the knife frame (see
            `pivot_path_samples`); None: along the pinch line.

    Returns:
        The window. An empty window is a result, not an error.

    Raises:
        ParameterError: an argument out of range.
        SqueezeWindowError: (3) is degenerate along the path.
    """
    _check("edge_margin", edge_margin, edge_margin > 0.0, "> 0 m")
    _check("creep_gain", creep_gain, creep_gain > 0.0, "> 0")
    if f0_margin is not None:
        _check("f0_margin", f0_margin, f0_margin >= 0.0, ">= 0 N")
    _check_samples(samples)

    t_pivot, pivot, margin, f0, cone, cone_empty = _paper_bounds(params, path, inertia=inertia, f0_margin=f0_margin,
                                                                 samples=samples, normals=normals)
    mu_eff = params.kappa * params.mu
    psi = relative_angle(path, t_pivot)
    creep = Creep(pivot, psi, params, creep_gain)
    creep_lo, creep_hi, least = creep_interval(creep, edge_margin)

    lowers = {"cone": cone.lo, "creep": creep_lo, "f0": f0.lo}
    uppers = {"f0": f0.hi, "cone": cone.hi, "creep": creep_hi}
    lower_limit = max(lowers, key=lambda k: lowers[k])  # ties go to the first: cone
    upper_limit = min(uppers, key=lambda k: uppers[k])  # ties go to the first: f0
    f_min, f_max = lowers[lower_limit], uppers[upper_limit]
    paper = cone.meet(f0)
    window = SqueezeWindow(
        f_min=f_min,
        f_max=f_max,
        feasible=f_min < f_max,
        reason="",
        lower_limit=lower_limit,
        upper_limit=upper_limit,
        f_min_cone=cone.lo,
        f_max_cone=cone.hi,
        f_min_creep=creep_lo,
        f_max_creep=creep_hi,
        f_min_f0=f0.lo,
        f_max_f0=f0.hi,
        paper_f_min=paper.lo,
        paper_f_max=paper.hi,
        paper_feasible=paper.lo < paper.hi,
        creep_at_fmin_m=creep.at(f_min) if 0.0 < f_min < math.inf else math.inf,
        least_creep_m=least,
        f0_margin=margin,
        edge_margin=float(edge_margin),
        creep_gain=float(creep_gain),
        psi=float(psi[-1]),
        t_cone=cone.t_lo,
        t_f0=f0.t_hi,
    )
    if window.feasible:
        return window
    reason = _reason(window, cone, f0, creep, cone_empty, mu_eff)
    return dataclasses.replace(window, reason=reason)


def _reason(
    w: SqueezeWindow,
    cone: _Bounds,
    f0: _Bounds,
    creep: Creep,
    cone_empty: tuple[float, str] | None,
    mu_eff: float,
) -> str:
    """One sentence that names the bound that closed the window, with its numbers.

    The paper's bounds are named first when they already close it, then the creep bound.
    """
    if w.f_max_f0 == -math.inf:
        return (
            f"The board force f0 is below its {w.f0_margin:.3g} N margin at t = {f0.t_hi:.3g} s "
            "whatever the squeeze (the hand turns with the knife there)."
        )
    if cone_empty is not None:
        t, pad = cone_empty
        return (
            f"The {pad} friction cone (mu_eff = {mu_eff:.3g}) admits no squeeze at "
            f"t = {t:.3g} s: its tangential load grows with F at least as fast as the cone does."
        )
    board = f"f0 >= {w.f0_margin:.3g} N at t = "
    bounds = {
        ("cone", "lo"): f"the friction-cone bound F >= {w.f_min_cone:.3g} N (t = {cone.t_lo:.3g} s)",
        ("cone", "hi"): f"the friction-cone bound F <= {w.f_max_cone:.3g} N (t = {cone.t_hi:.3g} s)",
        ("f0", "lo"): f"the board bound F >= {w.f_min_f0:.3g} N ({board}{f0.t_lo:.3g} s)",
        ("f0", "hi"): f"the board bound F <= {w.f_max_f0:.3g} N ({board}{f0.t_hi:.3g} s)",
        ("creep", "lo"): (
            f"the creep bound F >= {w.f_min_creep:.3g} N ({w.edge_margin * 1e3:.3g} mm of creep "
            f"over psi = {math.degrees(w.psi):.3g} deg, k_c = {w.creep_gain:g})"
        ),
        ("creep", "hi"): f"the creep bound F <= {w.f_max_creep:.3g} N (creep rises again with f_t)",
    }
    creep_closes = w.least_creep_m > w.edge_margin
    if not w.paper_feasible:
        lower = "cone" if w.f_min_cone >= w.f_min_f0 else "f0"
        upper = "f0" if w.f_max_f0 <= w.f_max_cone else "cone"
        also = ", and no squeeze keeps the creep below the edge margin either"
        also = also if creep_closes else ""
        sentence = f"{bounds[lower, 'lo']} is not below {bounds[upper, 'hi']}{also}."
    elif creep_closes:
        at_board = creep.at(w.f_max_f0) if 0.0 < w.f_max_f0 < math.inf else math.inf
        there = f"{at_board * 1e3:.3g} mm" if math.isfinite(at_board) else "a pad slides outright"
        sentence = (
            f"no squeeze keeps the creep over psi = {math.degrees(w.psi):.3g} deg "
            f"(k_c = {w.creep_gain:g}) below the {w.edge_margin * 1e3:.3g} mm edge margin: it is at "
            f"least {w.least_creep_m * 1e3:.3g} mm, and {there} at {bounds['f0', 'hi']}."
        )
    else:
        sentence = f"{bounds[w.lower_limit, 'lo']} is not below {bounds[w.upper_limit, 'hi']}."
    return sentence[0].upper() + sentence[1:]


def with_upper_bound(window: SqueezeWindow, f_max: float, limit: str, sentence: str) -> SqueezeWindow:
    """The window with one more upper bound F <= `f_max` [N], named `limit` and described by
    `sentence` (a clause, e.g. "the index's motor reaches 80 % of its range at F = 8.4 N") in the
    reason if it closes the window. A bound above f_max changes nothing."""
    if not f_max < window.f_max:
        return window
    feasible = window.f_min < f_max
    reason = window.reason
    if window.feasible and not feasible:
        lower = {"cone": window.f_min_cone, "creep": window.f_min_creep, "f0": window.f_min_f0}[window.lower_limit]
        reason = f"The {window.lower_limit} bound F >= {lower:.3g} N is not below F <= {f_max:.3g} N: {sentence}."
    return dataclasses.replace(window, f_max=float(f_max), upper_limit=limit, feasible=feasible, reason=reason)


def choose_squeeze(window: SqueezeWindow) -> float:
    """A squeeze inside the window [N]: the geometric mean sqrt(f_min f_max).

    The bounds act as ratios (creep ~ 1/F, squeeze errors are a few per cent of F), and the
    geometric mean leaves the same ratio to both ends (findings: 3-12 N worked at eta = 0.005,
    geometric mean 6 N). With no upper bound it is CHOOSE_UNBOUNDED_FACTOR f_min, with
    f_min <= 0 the midpoint.

    Raises:
        SqueezeWindowError: the window is empty (the message gives its reason).
    """
    if not window.feasible:
        raise SqueezeWindowError(f"No squeeze works for this pivot: {window.reason}")
    if math.isinf(window.f_max):
        return CHOOSE_UNBOUNDED_FACTOR * window.f_min
    if window.f_min <= 0.0:
        return 0.5 * (window.f_min + window.f_max)
    return math.sqrt(window.f_min * window.f_max)


def predicted_creep(
    params: ContactForceParams,
    path: PivotMotion,
    squeeze: float,
    *,
    inertia: ArrayLike,
    creep_gain: float = DEFAULT_CREEP_GAIN,
    samples: int = 200,
) -> float:
    """Creep of the handle between the fingers over K1 -> K2 at normal force ``squeeze`` [m].

    The worse of the two pads. inf when a pad lifts off or leaves its friction cone (mu, not
    kappa mu) somewhere.

    Raises:
        ParameterError: an argument out of range.
        SqueezeWindowError: (3) is degenerate along the path.
    """
    _check("squeeze", squeeze, squeeze > 0.0, "> 0 N")
    _check("creep_gain", creep_gain, creep_gain > 0.0, "> 0")
    _check_samples(samples)
    _, t_pivot = _phase_times(path, samples)
    lines = squeeze_lines(params, pivot_path_samples(path, t_pivot, inertia=inertia))
    return Creep(lines, relative_angle(path, t_pivot), params, creep_gain).at(float(squeeze))


__all__ = [
    "CHOOSE_UNBOUNDED_FACTOR",
    "DEFAULT_CREEP_GAIN",
    "F0_MARGIN_FRACTION",
    "SqueezeWindow",
    "SqueezeWindowError",
    "paper_window",
    "choose_squeeze",
    "predicted_creep",
    "squeeze_window",
    "with_upper_bound",
]
