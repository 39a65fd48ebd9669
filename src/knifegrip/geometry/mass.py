"""Mass, centre of mass c and inertia of the ideal knife solids (not of their meshes).

Closed forms for boxes, the elliptic cylinder and the half-ellipsoid butt cap; the blade
prism's area moments are integrated with Gauss-Legendre quadrature, which is exact here
because the outline is polynomial (straight or parabolic) in x on each of the two strips
[0, x_c] and [x_c, L_b] (integrands of degree ≤ 7; the 8-point rule is exact to 15). Each part is summarised by
its mass, first moment and second-moment matrix S = ∫ r rᵀ dm about the knife origin, so
parts add and the parallel-axis theorem is one line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from knifegrip.geometry.knife_spec import KnifeSpec
from knifegrip.geometry.profile import knife_profile

__all__ = ["MassProperties", "mass_properties", "part_mass_properties"]

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(8)  # exact to degree 15


@dataclass(frozen=True, eq=False)
class MassProperties:
    """Mass [kg], centre of mass c (3,) [m] and inertia (3, 3) [kg·m²] about c, knife frame."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def principal(self) -> tuple[np.ndarray, np.ndarray]:
        """Principal moments (3,) [kg·m²], ascending, and axes (3, 3) as right-handed columns."""
        moments, axes = np.linalg.eigh(self.inertia)
        if np.linalg.det(axes) < 0:
            axes[:, 2] *= -1
        return moments, axes


@dataclass(frozen=True, eq=False)
class _Moments:
    """Zeroth, first and second moments of a mass distribution about the knife origin."""

    mass: float
    first: np.ndarray  # ∫ r dm (3,)
    second: np.ndarray  # ∫ r rᵀ dm (3, 3)

    def __add__(self, other: _Moments) -> _Moments:
        return _Moments(self.mass + other.mass, self.first + other.first, self.second + other.second)

    def properties(self) -> MassProperties:
        com = self.first / self.mass
        s_com = self.second - self.mass * np.outer(com, com)
        inertia = np.trace(s_com) * np.eye(3) - s_com
        return MassProperties(mass=self.mass, com=com, inertia=(inertia + inertia.T) / 2)


def _centred(mass: float, centre: np.ndarray, second_about_centre: np.ndarray) -> _Moments:
    """Moments of a body with com `centre` and ∫ u uᵀ dm = `second_about_centre` about it."""
    return _Moments(mass, mass * centre, second_about_centre + mass * np.outer(centre, centre))


def _box(density: float, centre: np.ndarray, half: np.ndarray) -> _Moments:
    mass = density * 8 * float(np.prod(half))
    return _centred(mass, centre, mass * np.diag(half**2) / 3)


def _blade_prism(spec: KnifeSpec) -> _Moments:
    """A uniform prism over the blade region of Π, integrated in vertical strips."""
    b, p = spec.blade, knife_profile(spec)
    if b.tip == "square":
        half = np.array([b.length / 2, b.height / 2, b.thickness / 2])
        return _box(b.density, np.array([b.length / 2, p.y_spine - b.height / 2, 0.0]), half)
    # straight spine x ∈ [0, x_curve], then its parabola x = x_curve + u·L_c, u ∈ [0, 1],
    # dropping (y_s − y_p)·u² to the point; the edge rises linearly from the heel to p0
    u = (_GL_NODES + 1) / 2
    w = _GL_WEIGHTS / 2
    xs = np.concatenate([u * p.x_curve, p.x_curve + u * p.curve_length])
    dx = np.concatenate([w * p.x_curve, w * p.curve_length])
    lo = p.y_edge + (p.y_point - p.y_edge) * xs / p.x_point
    hi = p.y_spine - (p.y_spine - p.y_point) * np.concatenate([np.zeros_like(u), u**2])
    m0 = hi - lo  # ∫ dy
    m1 = (hi**2 - lo**2) / 2  # ∫ y dy
    m2 = (hi**3 - lo**3) / 3  # ∫ y² dy
    area = np.sum(dx * m0)
    sx, sy = np.sum(dx * xs * m0), np.sum(dx * m1)
    sxx, syy, sxy = np.sum(dx * xs**2 * m0), np.sum(dx * m2), np.sum(dx * xs * m1)
    rho_t, t = b.density * b.thickness, b.thickness
    second = rho_t * np.array([[sxx, sxy, 0.0], [sxy, syy, 0.0], [0.0, 0.0, area * t**2 / 12]])
    return _Moments(rho_t * area, rho_t * np.array([sx, sy, 0.0]), second)


def _handle(spec: KnifeSpec) -> _Moments:
    h, p = spec.handle, knife_profile(spec)
    if h.shape == "box":
        half = np.array([h.length / 2, h.height / 2, h.thickness / 2])
        return _box(h.density, np.array([-h.length / 2, 0.0, 0.0]), half)
    r, c = h.height / 2, h.thickness / 2
    length = -p.x_straight_handle
    m_cyl = h.density * np.pi * r * c * length
    cylinder = _centred(
        m_cyl,
        np.array([-length / 2, 0.0, 0.0]),
        m_cyl * np.diag([length**2 / 12, r**2 / 4, c**2 / 4]),
    )
    # half-ellipsoid (semi-axes r, r, c) behind its flat face at x = x_straight_handle
    m_cap = h.density * 2 / 3 * np.pi * r * r * c
    face = np.array([p.x_straight_handle, 0.0, 0.0])
    first_u = np.array([-3 * r / 8 * m_cap, 0.0, 0.0])
    second_u = m_cap * np.diag([r**2, r**2, c**2]) / 5
    cap = _Moments(
        m_cap,
        m_cap * face + first_u,
        second_u + m_cap * np.outer(face, face) + np.outer(face, first_u) + np.outer(first_u, face),
    )
    return cylinder + cap


def part_mass_properties(spec: KnifeSpec) -> dict[str, MassProperties]:
    """Mass properties of the ideal 'blade' and 'handle' solids separately."""
    return {"blade": _blade_prism(spec).properties(), "handle": _handle(spec).properties()}


def mass_properties(spec: KnifeSpec) -> MassProperties:
    """Mass properties of the whole ideal knife (blade + handle), in the knife frame."""
    return (_blade_prism(spec) + _handle(spec)).properties()
