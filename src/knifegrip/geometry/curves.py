"""Closed, piecewise-smooth planar curves with analytic points, normals and ray crossings.

A `ClosedCurve` is a counter-clockwise chain of pieces (straight segments, elliptic arcs,
quadratic Bézier arcs = parabolic arcs), each parametrised by t ∈ [0, 1] and tagged with
the part of the body it bounds. Normals are outward and come from the analytic tangent
(rotated by −90°), never from finite differences. Each piece also intersects rays exactly
(its equation is at most quadratic), which is what the antipodal search builds on.
"""

from __future__ import annotations

import abc
import functools
from dataclasses import dataclass

import numpy as np

__all__ = ["CurvePiece", "Segment", "EllipseArc", "QuadraticBezier", "ClosedCurve", "CurveSamples"]

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(8)
_ARC_PANELS = 1024  # Gauss-Legendre panels per piece for arclength (error ≪ 1e-12 m)
_RAY_EPS = 1e-12  # [m] a crossing closer than this to the ray's origin is the origin itself


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _solve_quadratic(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both real roots of a·x² + b·x + c = 0, elementwise (NaN where none; linear if a = 0)."""
    a, b, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, c)))
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.maximum(np.maximum(np.abs(a), np.abs(b)), np.abs(c))
        scale = np.where(scale > 0, scale, 1.0)
        linear = np.abs(a) <= 1e-14 * scale
        disc = b * b - 4 * a * c
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        q = -0.5 * (b + np.where(b >= 0, sq, -sq))
        r1 = np.where(linear, -c / b, q / a)
        r2 = np.where(linear, np.nan, c / q)
    return r1, r2


class CurvePiece(abc.ABC):
    """One smooth piece of a closed curve, parametrised by t ∈ [0, 1]."""

    tag: str

    @abc.abstractmethod
    def point(self, t: np.ndarray) -> np.ndarray:
        """Points (n, 2) [m] at parameters t (n,)."""

    @abc.abstractmethod
    def derivative(self, t: np.ndarray) -> np.ndarray:
        """d point / dt (n, 2) [m]."""

    @abc.abstractmethod
    def _ray_params(self, origin: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, ...]:
        """Up to two candidate crossing parameters t (n,) each (NaN where none)."""

    def normal(self, t: np.ndarray) -> np.ndarray:
        """Outward unit normals (n, 2) of a counter-clockwise curve: the tangent turned by −90°."""
        d = self.derivative(np.atleast_1d(np.asarray(t, dtype=float)))
        n = np.stack([d[:, 1], -d[:, 0]], axis=1)
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    def speed(self, t: np.ndarray) -> np.ndarray:
        """|d point / dt| (n,) [m]."""
        return np.linalg.norm(self.derivative(np.atleast_1d(np.asarray(t, dtype=float))), axis=1)

    @functools.cached_property
    def _arclength_table(self) -> np.ndarray:
        """Cumulative arclength (P+1,) [m] at t = k/P, k = 0..P."""
        grid = np.linspace(0.0, 1.0, _ARC_PANELS + 1)
        return np.concatenate([[0.0], np.cumsum(self._gauss(grid[:-1], grid[1:]))])

    def _gauss(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """∫ speed dt from lo to hi (n,), 8-point Gauss-Legendre."""
        mid, half = (hi + lo) / 2, (hi - lo) / 2
        nodes = (mid[:, None] + half[:, None] * _GL_NODES[None, :]).ravel()
        return self.speed(nodes).reshape(len(mid), -1) @ _GL_WEIGHTS * half

    def arclength(self, t: np.ndarray) -> np.ndarray:
        """Arclength from t = 0 to t (n,) [m], composite Gauss-Legendre quadrature."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip(np.floor(t * _ARC_PANELS).astype(int), 0, _ARC_PANELS - 1)
        return self._arclength_table[k] + self._gauss(k / _ARC_PANELS, t)

    @property
    def length(self) -> float:
        """Length of the piece [m]."""
        return float(self._arclength_table[-1])

    def at_arclength(self, s: np.ndarray) -> np.ndarray:
        """Parameters t (n,) at arclengths s (n,) ∈ [0, length] [m] from the start."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        grid = np.linspace(0.0, 1.0, _ARC_PANELS + 1)
        t = np.interp(s, self._arclength_table, grid)
        for _ in range(4):  # Newton polish of the table lookup
            t = np.clip(t - (self.arclength(t) - s) / self.speed(t), 0.0, 1.0)
        return t

    def exit_crossing(self, origin: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where rays leave the region through this piece.

        Args:
            origin: ray origins (n, 2) [m].
            direction: unit ray directions (n, 2).

        Returns:
            (lam, t), each (n,): distance along the ray [m] and the piece parameter of the
            crossing at which the ray exits (outward normal · direction > 0), NaN where the
            ray does not exit through this piece. A conic piece has at most one exit.
        """
        origin = np.atleast_2d(origin)
        direction = np.atleast_2d(direction)
        best_lam = np.full(len(origin), np.nan)
        best_t = np.full(len(origin), np.nan)
        for t in self._ray_params(origin, direction):
            ok = np.isfinite(t) & (t >= -1e-12) & (t <= 1 + 1e-12)
            tc = np.clip(np.where(ok, t, 0.5), 0.0, 1.0)
            lam = np.einsum("ij,ij->i", self.point(tc) - origin, direction)
            exits = np.einsum("ij,ij->i", self.normal(tc), direction) > 0
            ok &= exits & (lam > _RAY_EPS)
            take = ok & ~(np.isfinite(best_lam) & (best_lam <= lam))
            best_lam = np.where(take, lam, best_lam)
            best_t = np.where(take, tc, best_t)
        return best_lam, best_t


@dataclass(frozen=True, eq=False)
class Segment(CurvePiece):
    """Straight segment from `a` to `b` [m]."""

    a: np.ndarray
    b: np.ndarray
    tag: str = ""

    def point(self, t: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return self.a[None, :] + t[:, None] * (self.b - self.a)[None, :]

    def derivative(self, t: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.broadcast_to(self.b - self.a, (len(t), 2)).copy()

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", np.asarray(self.a, dtype=float).reshape(2))
        object.__setattr__(self, "b", np.asarray(self.b, dtype=float).reshape(2))
        if not np.linalg.norm(self.b - self.a) > 0:
            raise ValueError("a segment needs two distinct end points")

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.b - self.a))

    def arclength(self, t: np.ndarray) -> np.ndarray:
        return np.atleast_1d(np.asarray(t, dtype=float)) * self.length

    def at_arclength(self, s: np.ndarray) -> np.ndarray:
        return np.atleast_1d(np.asarray(s, dtype=float)) / self.length

    def _ray_params(self, origin: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, ...]:
        e = self.b - self.a
        den = _cross(direction, e[None, :])
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(den != 0, _cross(self.a[None, :] - origin, direction) / den, np.nan)
        return (t,)


@dataclass(frozen=True, eq=False)
class EllipseArc(CurvePiece):
    """Arc of the ellipse c + (a·cos θ, b·sin θ) from θ0 to θ1 [rad] (θ1 > θ0: counter-clockwise)."""

    center: np.ndarray
    a: float
    b: float
    theta0: float
    theta1: float
    tag: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", np.asarray(self.center, dtype=float).reshape(2))
        if not (self.a > 0 and self.b > 0 and self.theta1 != self.theta0):
            raise ValueError("an elliptic arc needs positive semi-axes and θ1 ≠ θ0")
        if abs(self.theta1 - self.theta0) > 2 * np.pi + 1e-12:
            raise ValueError("an elliptic arc spans at most 2π")

    def _theta(self, t: np.ndarray) -> np.ndarray:
        return self.theta0 + np.atleast_1d(np.asarray(t, dtype=float)) * (self.theta1 - self.theta0)

    def point(self, t: np.ndarray) -> np.ndarray:
        th = self._theta(t)
        return self.center[None, :] + np.stack([self.a * np.cos(th), self.b * np.sin(th)], axis=1)

    def derivative(self, t: np.ndarray) -> np.ndarray:
        th = self._theta(t)
        span = self.theta1 - self.theta0
        return span * np.stack([-self.a * np.sin(th), self.b * np.cos(th)], axis=1)

    def _ray_params(self, origin: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, ...]:
        # scale to the unit circle: |q + λ·d| = 1 with q, d divided by the semi-axes
        ab = np.array([self.a, self.b])
        q = (origin - self.center[None, :]) / ab
        d = direction / ab
        qa = np.sum(d * d, axis=1)
        qb = 2 * np.sum(q * d, axis=1)
        qc = np.sum(q * q, axis=1) - 1
        span = self.theta1 - self.theta0
        out = []
        for lam in _solve_quadratic(qa, qb, qc):
            p = q + lam[:, None] * d
            th = np.arctan2(p[:, 1], p[:, 0])
            delta = np.mod((th - self.theta0) * np.sign(span), 2 * np.pi)
            # a crossing just before θ0 wraps to ≈ 2π; bring it back to ≈ 0
            delta = np.where(delta > 2 * np.pi - 1e-9, delta - 2 * np.pi, delta)
            out.append(np.where(np.isfinite(lam), delta / abs(span), np.nan))
        return tuple(out)


@dataclass(frozen=True, eq=False)
class QuadraticBezier(CurvePiece):
    """Quadratic Bézier arc (a parabolic arc) with control points p0, p1, p2 [m]."""

    p0: np.ndarray
    p1: np.ndarray
    p2: np.ndarray
    tag: str = ""

    def __post_init__(self) -> None:
        for name in ("p0", "p1", "p2"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float).reshape(2))

    def point(self, t: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))[:, None]
        return (1 - t) ** 2 * self.p0 + 2 * t * (1 - t) * self.p1 + t**2 * self.p2

    def derivative(self, t: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))[:, None]
        return 2 * (1 - t) * (self.p1 - self.p0) + 2 * t * (self.p2 - self.p1)

    def _ray_params(self, origin: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, ...]:
        u1 = 2 * (self.p1 - self.p0)
        u2 = self.p0 - 2 * self.p1 + self.p2
        c0 = _cross(self.p0[None, :] - origin, direction)
        c1 = _cross(np.broadcast_to(u1, direction.shape), direction)
        c2 = _cross(np.broadcast_to(u2, direction.shape), direction)
        return _solve_quadratic(c2, c1, c0)


@dataclass(frozen=True)
class CurveSamples:
    """Samples of a closed curve: never on a corner, where the normal is undefined."""

    points: np.ndarray
    """(N, 2) [m]."""
    normals: np.ndarray
    """(N, 2) outward unit normals."""
    piece: np.ndarray
    """(N,) index of the piece each sample lies on."""
    t: np.ndarray
    """(N,) parameter on that piece."""
    arclength: np.ndarray
    """(N,) [m] from the start of the first piece, increasing."""


@dataclass(frozen=True, eq=False)
class ClosedCurve:
    """A counter-clockwise closed chain of smooth pieces (interior on the left)."""

    pieces: tuple[CurvePiece, ...]

    def __post_init__(self) -> None:
        if not self.pieces:
            raise ValueError("a closed curve needs at least one piece")
        scale = max(float(np.abs(p.point(np.array([0.0, 1.0]))).max()) for p in self.pieces)
        for k, piece in enumerate(self.pieces):
            nxt = self.pieces[(k + 1) % len(self.pieces)]
            gap = np.linalg.norm(piece.point(np.array([1.0]))[0] - nxt.point(np.array([0.0]))[0])
            if gap > 1e-12 * max(scale, 1.0):
                raise ValueError(f"piece {k} ends {gap:.3g} m away from where piece {k + 1} starts")

    @property
    def lengths(self) -> np.ndarray:
        """Length of each piece (P,) [m]."""
        return np.array([p.length for p in self.pieces])

    @property
    def length(self) -> float:
        """Total length [m]."""
        return float(self.lengths.sum())

    def corners(self, *, angle_tol: float = 1e-9) -> np.ndarray:
        """Points (M, 2) [m] where consecutive pieces meet with a jump in the normal."""
        out = []
        for k, piece in enumerate(self.pieces):
            nxt = self.pieces[(k + 1) % len(self.pieces)]
            n_end, n_start = piece.normal(np.array([1.0]))[0], nxt.normal(np.array([0.0]))[0]
            if abs(np.arctan2(_cross(n_end, n_start), np.dot(n_end, n_start))) > angle_tol:
                out.append(nxt.point(np.array([0.0]))[0])
        return np.array(out).reshape(-1, 2)

    def sample(self, spacing: float) -> CurveSamples:
        """Samples about `spacing` [m] apart in arclength, at the middles of equal sub-arcs."""
        if not spacing > 0:
            raise ValueError(f"spacing must be positive (got {spacing})")
        pts, nrm, idx, ts, arc = [], [], [], [], []
        start = 0.0
        for k, piece in enumerate(self.pieces):
            length = piece.length
            n = max(1, int(np.ceil(length / spacing)))
            s = (np.arange(n) + 0.5) * (length / n)
            t = piece.at_arclength(s)
            pts.append(piece.point(t))
            nrm.append(piece.normal(t))
            idx.append(np.full(n, k))
            ts.append(t)
            arc.append(start + s)
            start += length
        return CurveSamples(
            points=np.concatenate(pts),
            normals=np.concatenate(nrm),
            piece=np.concatenate(idx),
            t=np.concatenate(ts),
            arclength=np.concatenate(arc),
        )
