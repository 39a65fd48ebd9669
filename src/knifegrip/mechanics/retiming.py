"""Slow the pivot down until the desired contact forces exist at every sample (paper II-D, end).

When (3) has no admissible solution the paper re-parameterises the path in time to lower the
angular acceleration. Here the re-timing is a uniform stretch: every duration times ``s >= 1``
keeps the poses (so r_i, n_i, Q) and maps ``omega -> omega / s``, ``omega_dot -> omega_dot / s^2``
and the relative spin ``-> spin / s`` (its sign, hence the torsion direction, is kept). So the path
is sampled once at its base timing and the scaling is applied here.

The smallest feasible scale is searched on a ladder (default 1, 1.25, 1.5, 2, 3, 4, 6, 8), rung by
rung, not by bisection: feasibility need not be monotone in ``s`` (an acceleration can help), so
the first feasible rung is the answer on that ladder. When no rung works the quasi-static limit
``s -> inf`` (``omega = omega_dot = 0``, spin sign kept) tells whether any timing could: if it is
infeasible too, the strategy is reported infeasible at any timing (scales between the last rung
and infinity are not searched; by continuity they fail too once large enough).

Sampler interface: a :class:`PathSampler` is any callable ``t -> PathSamples`` that evaluates the
path at the base timing for an array of N times; :func:`retime_path` calls it once.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from knifegrip.errors import ParameterError
from knifegrip.mechanics.contact_forces import (
    ContactForceParams,
    ContactForceSolution,
    solve_contact_forces,
)

Array = NDArray[np.float64]

DEFAULT_LADDER: tuple[float, ...] = (1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0)
"""Duration scales tried, in order [1]."""


@dataclass(frozen=True)
class PathSamples:
    """The knife's path at its base timing (scale 1), N samples, world frame.

    Attributes:
        t: sample times [s], shape (N,).
        r0, r1, r2: vectors from c to p0, p1, p2 [m], shape (N, 3).
        n1, n2: inward unit handle normals at p1, p2 [1], shape (N, 3).
        Q: inertia about c in world axes [kg m^2], shape (N, 3, 3).
        omega: angular velocity [rad/s], shape (N, 3).
        omega_dot: angular acceleration [rad/s^2], shape (N, 3).
        relative_spin: knife spin about u = n2 relative to the hand [rad/s], shape (N,).

    Raises:
        ParameterError: an array of the wrong shape (the message names it).
    """

    t: Array
    r0: Array
    r1: Array
    r2: Array
    n1: Array
    n2: Array
    Q: Array
    omega: Array
    omega_dot: Array
    relative_spin: Array

    def __post_init__(self) -> None:
        n = np.shape(self.t)[0] if np.ndim(self.t) == 1 else -1
        if n < 1:
            raise ParameterError(f"t must have shape (N,) with N >= 1, got {np.shape(self.t)}.")
        shapes = {
            "t": (n,),
            "r0": (n, 3),
            "r1": (n, 3),
            "r2": (n, 3),
            "n1": (n, 3),
            "n2": (n, 3),
            "Q": (n, 3, 3),
            "omega": (n, 3),
            "omega_dot": (n, 3),
            "relative_spin": (n,),
        }
        for name, shape in shapes.items():
            arr = np.array(getattr(self, name), dtype=float)
            if arr.shape != shape:
                raise ParameterError(f"{name} must have shape {shape}, got {arr.shape}.")
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def scaled(self, scale: float) -> PathSamples:
        """The same poses with every duration times ``scale`` (> 0) [1]."""
        if not (scale > 0.0 and math.isfinite(scale)):
            raise ParameterError(f"scale = {scale!r} must be finite and > 0.")
        return PathSamples(
            t=self.t * scale,
            r0=self.r0,
            r1=self.r1,
            r2=self.r2,
            n1=self.n1,
            n2=self.n2,
            Q=self.Q,
            omega=self.omega / scale,
            omega_dot=self.omega_dot / scale**2,
            relative_spin=self.relative_spin / scale,
        )

    def quasi_static(self) -> PathSamples:
        """The limit of infinite duration: omega = omega_dot = 0, spin reduced to its sign."""
        zeros = np.zeros_like(self.omega)
        return PathSamples(
            t=self.t,
            r0=self.r0,
            r1=self.r1,
            r2=self.r2,
            n1=self.n1,
            n2=self.n2,
            Q=self.Q,
            omega=zeros,
            omega_dot=zeros,
            relative_spin=np.sign(self.relative_spin),
        )


class PathSampler(Protocol):
    """Evaluates the path at its base timing at the times ``t`` [s], shape (N,)."""

    def __call__(self, t: Array) -> PathSamples: ...


@dataclass(frozen=True)
class RetimingResult:
    """Outcome of :func:`retime`.

    Attributes:
        feasible: some rung of the ladder gives admissible forces at every sample.
        scale: the smallest such rung [1]; NaN when none.
        infeasible_at_base: indices of the samples infeasible at scale 1.
        base_limiting: for those samples, the constraint names that emptied the interval.
        tried: (scale, number of infeasible samples found) per rung tried; a rung is abandoned
            at its first infeasible sample, so the count is 1 there except at scale 1.
        quasi_static_feasible: the limit s -> inf is feasible at every sample (None if not
            checked because a rung worked).
        reason: "ok" or the first failure at the largest rung, and whether any timing could help.
        message: one log line summarising the outcome.
    """

    feasible: bool
    scale: float
    infeasible_at_base: tuple[int, ...]
    base_limiting: tuple[tuple[str, ...], ...]
    tried: tuple[tuple[float, int], ...]
    quasi_static_feasible: bool | None
    reason: str
    message: str


def solve_at(params: ContactForceParams, s: PathSamples, i: int) -> ContactForceSolution:
    """`solve_contact_forces` at sample i of `s`."""
    return solve_contact_forces(
        params,
        r0=s.r0[i],
        r1=s.r1[i],
        r2=s.r2[i],
        n1=s.n1[i],
        n2=s.n2[i],
        Q=s.Q[i],
        omega=s.omega[i],
        omega_dot=s.omega_dot[i],
        relative_spin=float(s.relative_spin[i]),
    )


def _first_failure(
    params: ContactForceParams, s: PathSamples, order: list[int]
) -> tuple[int, ContactForceSolution] | None:
    for i in order:
        sol = solve_at(params, s, i)
        if not sol.feasible:
            return i, sol
    return None


def retime(
    params: ContactForceParams,
    samples: PathSamples,
    *,
    ladder: tuple[float, ...] = DEFAULT_LADDER,
) -> RetimingResult:
    """Smallest duration scale on ``ladder`` at which (3) is feasible at every sample.

    Args:
        params: knife and contact constants.
        samples: the path at its base timing.
        ladder: strictly increasing scales, the first >= 1 [1].

    Returns:
        The result; a path infeasible at every rung is a result, not an error.

    Raises:
        ParameterError: an empty, unsorted or sub-unit ladder.
    """
    if not ladder or ladder[0] < 1.0 or any(b <= a for a, b in zip(ladder, ladder[1:])):
        raise ParameterError(f"ladder = {ladder!r} must be strictly increasing and start at >= 1.")
    n = len(samples)
    base = [solve_at(params, samples, i) for i in range(n)]
    bad = tuple(i for i, sol in enumerate(base) if not sol.feasible)
    base_limiting = tuple(base[i].limiting for i in bad)
    # Try the samples that failed at scale 1 first: they are the likeliest to fail again.
    order = list(bad) + [i for i in range(n) if base[i].feasible]
    tried: list[tuple[float, int]] = []
    failure: tuple[int, ContactForceSolution] | None = None
    for scale in ladder:
        if scale == 1.0:
            failure = (bad[0], base[bad[0]]) if bad else None
            tried.append((scale, len(bad)))
        else:
            failure = _first_failure(params, samples.scaled(scale), order)
            tried.append((scale, 0 if failure is None else 1))
        if failure is None:
            message = (
                f"pivot timing x{scale:g}: feasible at all {n} samples"
                + (f" ({len(bad)} infeasible at x1: {_count(base_limiting)})" if bad else "")
            )
            return RetimingResult(
                feasible=True,
                scale=float(scale),
                infeasible_at_base=bad,
                base_limiting=base_limiting,
                tried=tuple(tried),
                quasi_static_feasible=None,
                reason="ok",
                message=message,
            )
    qs_failure = _first_failure(params, samples.quasi_static(), list(range(n)))
    i, sol = failure if failure is not None else (0, base[0])  # the ladder is never empty
    where = f"sample {i} (t = {samples.t[i] * ladder[-1]:.4g} s at x{ladder[-1]:g})"
    if qs_failure is None:
        reason = (
            f"infeasible up to x{ladder[-1]:g}: {where}: {sol.reason} The quasi-static limit is "
            "feasible, so a slower timing may work."
        )
    else:
        j, qs = qs_failure
        reason = (
            f"infeasible at any timing (every rung to x{ladder[-1]:g} and the quasi-static "
            f"limit fail): quasi-statically at sample {j} "
            f"(t = {samples.t[j]:.4g} s): {qs.reason}"
        )
    return RetimingResult(
        feasible=False,
        scale=math.nan,
        infeasible_at_base=bad,
        base_limiting=base_limiting,
        tried=tuple(tried),
        quasi_static_feasible=qs_failure is None,
        reason=reason,
        message=f"pivot timing: {reason}",
    )


def retime_path(
    params: ContactForceParams,
    sampler: PathSampler,
    *,
    duration: float,
    n_samples: int,
    ladder: tuple[float, ...] = DEFAULT_LADDER,
) -> RetimingResult:
    """:func:`retime` on ``n_samples`` evenly spaced samples of ``sampler`` over [0, duration].

    Args:
        params: knife and contact constants.
        sampler: the path at its base timing.
        duration: base duration [s], > 0.
        n_samples: number of samples, >= 2.
        ladder: as :func:`retime`.

    Raises:
        ParameterError: a bad duration, sample count or ladder, or a sampler output of the
            wrong shape.
    """
    if not (duration > 0.0 and math.isfinite(duration)):
        raise ParameterError(f"duration = {duration!r} must be finite and > 0 s.")
    if n_samples < 2:
        raise ParameterError(f"n_samples = {n_samples!r} must be >= 2.")
    samples = sampler(np.linspace(0.0, duration, n_samples))
    return retime(params, samples, ladder=ladder)


def _count(limiting: tuple[tuple[str, ...], ...]) -> str:
    counts = Counter("+".join(names) for names in limiting)
    return ", ".join(f"{name} x{k}" for name, k in sorted(counts.items()))
