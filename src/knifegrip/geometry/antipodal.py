"""All antipodal pairs on (a portion of) a closed planar curve (Xue & Jia, Sec. II; ref. [12]).

Two points p1, p2 are antipodal when their inward normals n1, n2 are opposite and collinear
with the line ℓ through them, pointing at each other: n1 = (p2 − p1)/|p2 − p1| = −n2.

Algorithm: from samples p(t) of each smooth piece cast the inward ray; on every piece where
it leaves the region (exact conic/line crossing) compare the exit's outward normal with the
ray, f(t) = n_in(p) × n_out(q). Isolated pairs are the sign changes of f, refined with Brent's
method on the analytic curve; a run of samples with f ≡ 0 is a continuum (two parallel
segments, concentric arcs), reported as an `AntipodalFamily` with exactly refined ends.
Corners are not contact points (their normal is undefined), so no pair sits on one except
at the end of a family.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import brentq

from knifegrip.geometry.curves import ClosedCurve

__all__ = ["AntipodalPair", "AntipodalFamily", "AntipodalSet", "antipodal_pairs"]

_ZERO = 1e-10  # |sin| of the normal mismatch treated as exactly antipodal
_SAME = 1e-9  # [m] two pairs closer than this are the same pair


@dataclass(frozen=True, eq=False)
class AntipodalPair:
    """An antipodal pair on a planar curve, in the curve's coordinates."""

    p1: np.ndarray
    """(2,) [m]"""
    p2: np.ndarray
    """(2,) [m]"""
    n1: np.ndarray
    """(2,) inward unit normal at p1, = (p2 − p1)/width."""
    n2: np.ndarray
    """(2,) inward unit normal at p2, = −n1."""
    width: float
    """|p2 − p1| [m]."""
    part1: str
    part2: str
    interior: bool
    """Whether the segment p1 p2 runs inside the region (the ray's first exit is p2)."""

    def swapped(self) -> AntipodalPair:
        """The same pair with p1 and p2 exchanged."""
        return AntipodalPair(self.p2, self.p1, self.n2, self.n1, self.width, self.part2, self.part1, self.interior)


@dataclass(frozen=True, eq=False)
class AntipodalFamily:
    """A continuum of antipodal pairs: p1 sweeps piece `piece1` over t ∈ [t_start, t_end]."""

    curve: ClosedCurve
    piece1: int
    piece2: int
    t_start: float
    t_end: float
    first: AntipodalPair
    last: AntipodalPair

    def pair_at(self, s: float) -> AntipodalPair:
        """The pair at fraction s ∈ [0, 1] of the family (0: `first`, 1: `last`)."""
        t = self.t_start + float(np.clip(s, 0.0, 1.0)) * (self.t_end - self.t_start)
        pair = _pair(self.curve, self.piece1, self.piece2, t)
        if pair is None:  # pragma: no cover - the family was built where the pair exists
            raise ValueError(f"no antipodal pair at fraction {s} of the family")
        return pair


@dataclass(frozen=True, eq=False)
class AntipodalSet:
    """Every antipodal pair found: isolated pairs and continua."""

    pairs: tuple[AntipodalPair, ...]
    families: tuple[AntipodalFamily, ...]


def _crossing(curve: ClosedCurve, i: int, j: int, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inward rays from piece i at t: exit distance λ, parameter τ on piece j and f = n_in × n_out."""
    src, dst = curve.pieces[i], curve.pieces[j]
    p, d = src.point(t), -src.normal(t)
    lam, tau = dst.exit_crossing(p, d)
    ok = np.isfinite(lam)
    n_out = dst.normal(np.where(ok, tau, 0.5))
    f = np.where(ok, d[:, 0] * n_out[:, 1] - d[:, 1] * n_out[:, 0], np.nan)
    return lam, tau, f


def _pair(curve: ClosedCurve, i: int, j: int, t: float) -> AntipodalPair | None:
    """The pair from piece i at t to its exit on piece j, or None if the ray misses j."""
    src, dst = curve.pieces[i], curve.pieces[j]
    tt = np.array([t])
    lam, tau, _ = _crossing(curve, i, j, tt)
    if not np.isfinite(lam[0]):
        return None
    p1, n1 = src.point(tt)[0], -src.normal(tt)[0]
    p2, n2 = dst.point(tau)[0], -dst.normal(tau)[0]
    exits = [piece.exit_crossing(p1[None, :], n1[None, :])[0][0] for piece in curve.pieces]
    first = min((float(x) for x in exits if np.isfinite(x)), default=float(lam[0]))
    return AntipodalPair(
        p1=p1,
        p2=p2,
        n1=n1,
        n2=n2,
        width=float(lam[0]),
        part1=src.tag,
        part2=dst.tag,
        interior=bool(first >= lam[0] - _SAME),
    )


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Inclusive index ranges of the True runs of `mask`."""
    padded = np.concatenate([[False], mask, [False]]).astype(int)
    starts = np.flatnonzero(np.diff(padded) == 1)
    ends = np.flatnonzero(np.diff(padded) == -1) - 1
    return list(zip(starts.tolist(), ends.tolist()))


def antipodal_pairs(curve: ClosedCurve, *, part: str | None = None, spacing: float = 2e-4) -> AntipodalSet:
    """All antipodal pairs of `curve` with both points on pieces tagged `part` (None: all).

    Args:
        curve: a counter-clockwise closed curve.
        part: restrict both points to pieces with this tag.
        spacing: sample spacing along each piece [m]. The search is complete for pairs
            whose rays exit through the partner piece over a stretch of the source piece
            longer than this; pairs closer than 1e-9 m are merged.

    Raises:
        ValueError: if `spacing` is not positive or no piece has the tag `part`.
    """
    if not spacing > 0:
        raise ValueError(f"spacing must be positive (got {spacing})")
    chosen = [k for k, piece in enumerate(curve.pieces) if part is None or piece.tag == part]
    if not chosen:
        tags = sorted({piece.tag for piece in curve.pieces})
        raise ValueError(f"no piece is tagged {part!r} (tags: {', '.join(tags)})")
    pairs: list[tuple[tuple[int, float], tuple[int, float], AntipodalPair]] = []
    families: list[AntipodalFamily] = []
    for i in chosen:
        n = max(16, int(np.ceil(curve.pieces[i].length / spacing))) + 1
        coarse = np.linspace(0.0, 1.0, n)
        for j in chosen:
            for lo, hi, count in _hit_intervals(curve, i, j, coarse):
                # resample where the rays do exit through piece j: f is smooth there
                grid = np.linspace(lo, hi, max(33, 2 * count + 1)) if hi - lo > 1e-9 else np.array([lo])
                _scan(curve, i, j, grid, pairs, families)
    unique: list[AntipodalPair] = []
    ends = [p for fam in families for p in (fam.first, fam.last)]
    for _, _, pair in sorted(pairs, key=lambda x: (x[0], x[1])):
        if any(_same(pair, other) for other in unique + ends):
            continue
        unique.append(pair)
    return AntipodalSet(pairs=tuple(unique), families=tuple(families))


def _hit_intervals(curve: ClosedCurve, i: int, j: int, grid: np.ndarray) -> list[tuple[float, float, int]]:
    """Sub-intervals [lo, hi] of piece i whose inward rays exit through piece j, refined ends."""

    def hits(t: float) -> bool:
        return bool(np.isfinite(_crossing(curve, i, j, np.array([t]))[0][0]))

    ok = np.isfinite(_crossing(curve, i, j, grid)[0])
    out = []
    for a, b in _runs(ok):
        lo = grid[a] if a == 0 else _bisect(hits, grid[a], grid[a - 1])
        hi = grid[b] if b == len(grid) - 1 else _bisect(hits, grid[b], grid[b + 1])
        out.append((lo, hi, b - a + 1))
    return out


def _bisect(holds: Callable[[float], bool], inside: float, outside: float) -> float:
    """The last t from `inside` toward `outside` where `holds` is still true, to 1e-13."""
    for _ in range(60):
        if abs(inside - outside) < 1e-13:
            break
        mid = (inside + outside) / 2
        if holds(mid):
            inside = mid
        else:
            outside = mid
    return inside


def _scan(
    curve: ClosedCurve,
    i: int,
    j: int,
    grid: np.ndarray,
    pairs: list[tuple[tuple[int, float], tuple[int, float], AntipodalPair]],
    families: list[AntipodalFamily],
) -> None:
    """Append the isolated pairs and families from piece i to piece j found on `grid`."""

    def zero(t: float) -> bool:
        value = _crossing(curve, i, j, np.array([t]))[2][0]
        return bool(np.isfinite(value) and abs(value) <= _ZERO)

    _, tau, f = _crossing(curve, i, j, grid)
    ok = np.isfinite(f)
    is_zero = ok & (np.abs(np.where(ok, f, 1.0)) <= _ZERO)
    for a, b in _runs(is_zero):
        if a == b:
            pairs.append(_oriented(curve, i, j, float(grid[a]), float(tau[a])))
            continue
        t0 = grid[a] if a == 0 else _bisect(zero, grid[a], grid[a - 1])
        t1 = grid[b] if b == len(grid) - 1 else _bisect(zero, grid[b], grid[b + 1])
        if t1 - t0 <= 1e-9:  # a single pair seen at the junction of two pieces
            pairs.append(_oriented(curve, i, j, float(t0), float(tau[a])))
        elif i <= j:  # the reverse sweep j -> i finds the same family
            first, last = _pair(curve, i, j, t0), _pair(curve, i, j, t1)
            if first is not None and last is not None:
                families.append(AntipodalFamily(curve, i, j, float(t0), float(t1), first, last))
    sign = np.sign(np.where(ok & ~is_zero, f, 0.0))
    for k in np.flatnonzero(sign[:-1] * sign[1:] < 0):
        root = _refine(curve, i, j, float(grid[k]), float(grid[k + 1]))
        if root is not None:
            _, tau_r, _ = _crossing(curve, i, j, np.array([root]))
            pairs.append(_oriented(curve, i, j, root, float(tau_r[0])))


def _refine(curve: ClosedCurve, i: int, j: int, lo: float, hi: float) -> float | None:
    """Root of f on [lo, hi] by Brent's method; None if the crossing vanishes in between."""

    def f(t: float) -> float:
        value = _crossing(curve, i, j, np.array([t]))[2][0]
        if not np.isfinite(value):
            raise ArithmeticError
        return float(value)

    try:
        root = float(brentq(f, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))
    except ArithmeticError:
        return None
    return root if abs(f(root)) <= 1e-9 else None


def _oriented(
    curve: ClosedCurve, i: int, j: int, t: float, tau: float
) -> tuple[tuple[int, float], tuple[int, float], AntipodalPair]:
    """The pair with its end of lower (piece, parameter) first, so both sweeps agree."""
    pair = _pair(curve, i, j, t)
    if pair is None:  # pragma: no cover - only called where the crossing exists
        raise ValueError("crossing vanished")
    a, b = (i, t), (j, tau)
    return (a, b, pair) if a <= b else (b, a, pair.swapped())


def _same(p: AntipodalPair, q: AntipodalPair) -> bool:
    direct = np.linalg.norm(p.p1 - q.p1) + np.linalg.norm(p.p2 - q.p2)
    crossed = np.linalg.norm(p.p1 - q.p2) + np.linalg.norm(p.p2 - q.p1)
    return bool(min(direct, crossed) < _SAME)
