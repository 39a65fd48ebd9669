"""Mass properties: closed forms, independent quadrature, and MuJoCo's compiled knife body."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.integrate import quad

from knifegrip.geometry import (
    BUILTIN_KNIVES,
    KnifeSpec,
    knife_solids,
    load_knife_file,
    mass_properties,
    part_mass_properties,
)
from knifegrip.geometry.profile import knife_profile, tip_bezier

DATA = Path(__file__).parent / "data" / "knives"
KNIVES = {**BUILTIN_KNIVES, "my-chef": load_knife_file(DATA / "my-chef.toml")}


def _box_inertia(mass: float, full: np.ndarray) -> np.ndarray:
    a, b, c = full
    return mass / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


def test_box_knife_matches_the_parallel_axis_theorem() -> None:
    spec = load_knife_file(DATA / "box-cleaver.toml")  # square tip + box handle: two boxes
    lb, hb, tb = spec.blade.length, spec.blade.height, spec.blade.thickness
    lh, hh, th = spec.handle.length, spec.handle.height, spec.handle.thickness
    mb, mh = 8000 * lb * hb * tb, 600 * lh * hh * th
    cb, ch = np.array([lb / 2, hh / 2 - hb / 2, 0]), np.array([-lh / 2, 0, 0])
    com = (mb * cb + mh * ch) / (mb + mh)
    inertia = np.zeros((3, 3))
    for m, c, full in ((mb, cb, np.array([lb, hb, tb])), (mh, ch, np.array([lh, hh, th]))):
        r = c - com
        inertia += _box_inertia(m, full) + m * (r @ r * np.eye(3) - np.outer(r, r))
    mp = mass_properties(spec)
    assert mp.mass == pytest.approx(mb + mh, rel=1e-14)
    np.testing.assert_allclose(mp.com, com, atol=1e-15)
    np.testing.assert_allclose(mp.inertia, inertia, rtol=1e-12, atol=1e-18)
    assert mp.inertia[0, 1] != 0.0  # blade below the handle axis couples x and y


def _polygon_moments(poly: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """Area, ∫x, ∫y, ∫x², ∫y², ∫xy of a counter-clockwise polygon (Green's theorem)."""
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    c = x * yn - xn * y
    return (
        c.sum() / 2,
        ((x + xn) * c).sum() / 6,
        ((y + yn) * c).sum() / 6,
        ((x * x + x * xn + xn * xn) * c).sum() / 12,
        ((y * y + y * yn + yn * yn) * c).sum() / 12,
        ((x * yn + 2 * x * y + 2 * xn * yn + xn * y) * c).sum() / 24,
    )


@pytest.mark.parametrize("name", ["chef", "paring", "my-chef"])
def test_pointed_blade_matches_a_fine_polygon(name: str) -> None:
    spec = KNIVES[name]
    p, ctrl = knife_profile(spec), tip_bezier(spec)
    t = np.linspace(0, 1, 20001)[:, None]
    spine = (1 - t) ** 2 * ctrl[0] + 2 * t * (1 - t) * ctrl[1] + t**2 * ctrl[2]  # heel side to p0
    # counter-clockwise: heel's edge corner, straight edge to p0, the spine curve back, heel
    poly = np.vstack([[[0, p.y_edge]], spine[::-1], [[0, p.y_spine]]])
    area, sx, sy, sxx, syy, sxy = _polygon_moments(poly)
    rho_t, tb = spec.blade.density * spec.blade.thickness, spec.blade.thickness
    mass, com = rho_t * area, np.array([sx, sy, 0]) / area
    second = rho_t * np.array([[sxx, sxy, 0], [sxy, syy, 0], [0, 0, area * tb**2 / 12]])
    s_com = second - mass * np.outer(com, com)
    blade = part_mass_properties(spec)["blade"]
    assert blade.mass == pytest.approx(mass, rel=1e-8)
    np.testing.assert_allclose(blade.com, com, atol=1e-9)
    np.testing.assert_allclose(blade.inertia, np.trace(s_com) * np.eye(3) - s_com, rtol=1e-7, atol=1e-14)


@pytest.mark.parametrize("name", ["chef", "nakiri", "paring"])
def test_oval_handle_matches_slice_quadrature(name: str) -> None:
    spec = KNIVES[name]
    h, p = spec.handle, knife_profile(spec)
    r, c, xs = h.height / 2, h.thickness / 2, p.x_straight_handle

    def scale(x: float) -> float:  # section size relative to the elliptic cylinder's
        return 1.0 if x >= xs else np.sqrt(max(0.0, 1 - ((x - xs) / r) ** 2))

    def integral(f) -> float:  # ∫ over the handle in two smooth pieces
        return quad(f, p.x_butt, xs, epsabs=1e-16, epsrel=1e-12)[0] + quad(f, xs, 0, epsabs=1e-16, epsrel=1e-12)[0]

    area = lambda x: np.pi * r * c * scale(x) ** 2  # noqa: E731
    yy = lambda x: np.pi * r**3 * c * scale(x) ** 4 / 4  # noqa: E731  ∫y² over the section
    zz = lambda x: np.pi * r * c**3 * scale(x) ** 4 / 4  # noqa: E731
    rho = h.density
    mass = rho * integral(area)
    cx = rho * integral(lambda x: x * area(x)) / mass
    ixx = rho * integral(lambda x: yy(x) + zz(x))
    iyy = rho * integral(lambda x: x * x * area(x) + zz(x)) - mass * cx * cx
    izz = rho * integral(lambda x: x * x * area(x) + yy(x)) - mass * cx * cx
    handle = part_mass_properties(spec)["handle"]
    assert handle.mass == pytest.approx(mass, rel=1e-9)
    np.testing.assert_allclose(handle.com, [cx, 0, 0], atol=1e-10)
    np.testing.assert_allclose(handle.inertia, np.diag([ixx, iyy, izz]), rtol=1e-8, atol=1e-15)


def test_parts_add_up_to_the_knife() -> None:
    spec = KNIVES["chef"]
    parts = part_mass_properties(spec)
    whole = mass_properties(spec)
    assert whole.mass == pytest.approx(parts["blade"].mass + parts["handle"].mass, rel=1e-14)
    com = (parts["blade"].mass * parts["blade"].com + parts["handle"].mass * parts["handle"].com) / whole.mass
    np.testing.assert_allclose(whole.com, com, atol=1e-15)


def test_principal_axes_diagonalise_the_inertia() -> None:
    mp = mass_properties(KNIVES["chef"])
    moments, axes = mp.principal()
    assert np.all(np.diff(moments) >= 0) and np.linalg.det(axes) == pytest.approx(1.0)
    np.testing.assert_allclose(axes.T @ mp.inertia @ axes, np.diag(moments), atol=1e-12)


def _compiled_body(spec: KnifeSpec) -> mujoco.MjModel:
    """One free body with one geom per solid, compiled by MuJoCo."""
    s = mujoco.MjSpec()
    body = s.worldbody.add_body(name="knife")
    body.add_freejoint()
    for solid in knife_solids(spec):
        if solid.kind == "box":
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, pos=solid.pos, size=solid.size, density=solid.density)
        else:
            s.add_mesh(name=solid.name, uservert=solid.vertices.ravel().tolist())
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=solid.name, pos=solid.pos, density=solid.density)
    return s.compile()


@pytest.mark.parametrize("name", sorted(KNIVES))
def test_mujoco_body_matches_the_ideal_solids(name: str) -> None:
    spec = KNIVES[name]
    model = _compiled_body(spec)
    ideal = mass_properties(spec)
    # the brief asks for 0.5 %, 1 mm, 2 %; the meshes are ten times better than that
    assert model.body_mass[1] == pytest.approx(ideal.mass, rel=1e-3)
    assert np.linalg.norm(model.body_ipos[1] - ideal.com) < 1e-4
    np.testing.assert_allclose(np.sort(model.body_inertia[1]), ideal.principal()[0], rtol=2e-3)


def test_builtin_masses_are_realistic() -> None:
    grams = {name: 1000 * mass_properties(spec).mass for name, spec in BUILTIN_KNIVES.items()}
    assert 170 <= grams["chef"] <= 255  # knives.md: 170-255 g for 8 in chef's knives
    assert 150 <= grams["santoku"] <= 230  # 198 g example
    assert 283 <= grams["cleaver"] <= 900  # 300-900 g, lightest class ~283 g
    assert grams["paring"] < grams["utility"] < grams["chef"]
    for spec in BUILTIN_KNIVES.values():  # balance near the heel, in front of the butt's half
        assert -0.5 * spec.handle.length < mass_properties(spec).com[0] < 0.5 * spec.blade.length
