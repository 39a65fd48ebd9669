"""The contour γ: orientation, tags, analytic normals against finite differences, solids."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from knifegrip.geometry import BUILTIN_KNIVES, handle_end, knife_contour, knife_outline, knife_solids, point_p0
from knifegrip.geometry.knife_spec import KnifeSpec
from knifegrip.geometry.mass import part_mass_properties
from knifegrip.geometry.profile import TIP_DROP_FRACTION, knife_profile

NAMES = sorted(BUILTIN_KNIVES)


def _signed_area(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) / 2)


def _area_of_profile(spec: KnifeSpec) -> float:
    """Blade + handle area in Π from the ideal mass properties (mass / (density · thickness))."""
    parts = part_mass_properties(spec)
    blade = parts["blade"].mass / (spec.blade.density * spec.blade.thickness)
    h = spec.handle
    if h.shape == "box":
        return blade + h.length * h.height
    r = h.height / 2
    return blade + (h.length - r) * h.height + np.pi * r * r / 2


@pytest.mark.parametrize("name", NAMES)
def test_contour_is_counter_clockwise_and_encloses_the_profile(name: str) -> None:
    spec = BUILTIN_KNIVES[name]
    contour = knife_contour(spec, samples_per_mm=20)
    assert _signed_area(contour.points) == pytest.approx(_area_of_profile(spec), rel=2e-4)
    assert np.all(np.diff(contour.arclength) > 0)
    assert contour.arclength[-1] < contour.curve.length


@pytest.mark.parametrize("name", NAMES)
def test_normals_are_unit_outward_and_match_finite_differences(name: str) -> None:
    spec = BUILTIN_KNIVES[name]
    curve = knife_outline(spec)
    t = np.linspace(0.02, 0.98, 25)
    eps = 1e-6
    for piece in curve.pieces:
        tangent = (piece.point(t + eps) - piece.point(t - eps)) / (2 * eps)
        tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
        fd_normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])  # turned by -90°: outward
        normal = piece.normal(t)
        np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-15)
        np.testing.assert_allclose(normal, fd_normal, atol=1e-8)
    # outward: a small step along the normal leaves the region (winding number 0)
    # (not within 2 mm of a corner: at the sharp point a 0.2 mm step crosses the whole blade)
    contour = knife_contour(spec, samples_per_mm=2)
    poly = knife_contour(spec, samples_per_mm=20).points
    far = np.min(np.linalg.norm(contour.points[:, None, :] - contour.corners[None, :, :], axis=2), axis=1) > 2e-3
    for p, n in zip(contour.points[far][::7], contour.normals[far][::7]):
        assert _winding(poly, p + 2e-4 * n) == 0 and _winding(poly, p - 2e-4 * n) == 1


def _winding(poly: np.ndarray, q: np.ndarray) -> int:
    d = poly - q
    ang = np.arctan2(d[:, 1], d[:, 0])
    return int(round(np.sum(np.angle(np.exp(1j * (np.roll(ang, -1) - ang)))) / (2 * np.pi)))


@pytest.mark.parametrize("name", NAMES)
def test_parts_are_tagged_by_side_of_the_heel(name: str) -> None:
    spec = BUILTIN_KNIVES[name]
    contour = knife_contour(spec)
    x = contour.points[:, 0]
    assert np.all(x[contour.part("handle")] <= 1e-12) and np.all(x[contour.part("blade")] >= -1e-12)
    assert contour.part("handle").any() and contour.part("blade").any()
    assert set(np.unique(contour.parts)) == {"blade", "handle"}


def test_corners_of_a_pointed_oval_knife() -> None:
    spec = BUILTIN_KNIVES["chef"]
    p = knife_profile(spec)
    # heel (handle bottom meets the blade's step), foot of the step, and the point p0
    expected = np.array([[0, -p.y_spine], [0, p.y_edge], [p.x_point, p.y_point]])
    np.testing.assert_allclose(knife_contour(spec).corners, expected, atol=1e-15)
    # p0 drops τ = 0.6 of the blade height below the spine: 14 mm below the handle's axis
    np.testing.assert_allclose(point_p0(spec), [0.200, 0.013 - 0.6 * 0.045, 0], atol=1e-15)
    assert p.y_point == pytest.approx(p.y_spine - TIP_DROP_FRACTION * spec.blade.height)
    np.testing.assert_allclose(handle_end(spec), [-spec.handle.length, 0, 0])


def test_square_tip_point_is_the_front_edge_midpoint() -> None:
    spec = BUILTIN_KNIVES["cleaver"]
    p = knife_profile(spec)
    np.testing.assert_allclose(point_p0(spec), [spec.blade.length, p.y_spine - spec.blade.height / 2, 0])
    assert len(knife_contour(spec).corners) == 6  # rectangle blade + box handle, step below


def test_tip_spine_is_tangent_to_the_spine_and_meets_the_straight_edge_at_an_angle() -> None:
    spec = BUILTIN_KNIVES["chef"]
    pieces = knife_outline(spec).pieces
    edge, tip, spine = pieces[2], pieces[3], pieces[4]  # handle bottom, heel step, then these
    p = knife_profile(spec)
    np.testing.assert_allclose(edge.point(np.array([0.0, 1.0])), [[0, p.y_edge], [p.x_point, p.y_point]], atol=1e-15)
    lc = p.curve_length
    assert lc == pytest.approx(min(0.6 * 0.200, 2.5 * 0.045))
    n_point, n_heel_side = tip.normal(np.array([0.0, 1.0]))  # the tip runs from p0 back
    np.testing.assert_allclose(n_heel_side, [0, 1], atol=1e-15)  # tangent-continuous with the spine
    np.testing.assert_allclose(spine.normal(np.array([0.5]))[0], [0, 1], atol=1e-15)
    drop = 0.6 * 0.045
    np.testing.assert_allclose(n_point, np.array([2 * drop, lc]) / np.hypot(2 * drop, lc), atol=1e-15)
    # the point's angle: atan(2τH_b/L_c) + atan((1 − τ)H_b/L_b) = 25.6° + 5.1° for the chef
    n_edge = edge.normal(np.array([0.5]))[0]
    angle = np.degrees(np.pi - np.arccos(np.clip(n_point @ n_edge, -1, 1)))
    assert angle == pytest.approx(np.degrees(np.arctan(2 * drop / lc) + np.arctan(0.4 * 0.045 / 0.2)), abs=1e-9)
    assert angle == pytest.approx(30.79, abs=0.01)
    # the blade stays convex: the edge → tip → spine turns are counter-clockwise
    for a, b in ((edge, tip), (tip, spine)):
        ta, tb = a.derivative(np.array([1.0]))[0], b.derivative(np.array([0.0]))[0]
        assert ta[0] * tb[1] - ta[1] * tb[0] >= -1e-15


@pytest.mark.parametrize("name", NAMES)
def test_solids_are_inscribed_in_the_ideal_shape(name: str) -> None:
    spec = BUILTIN_KNIVES[name]
    blade, handle = knife_solids(spec)
    p = knife_profile(spec)
    v = blade.hull_points()
    assert np.all(np.abs(v[:, 2]) <= spec.blade.thickness / 2 + 1e-15)
    assert np.all((v[:, 0] >= -1e-15) & (v[:, 0] <= p.x_point + 1e-15))
    assert np.all((v[:, 1] <= p.y_spine + 1e-15) & (v[:, 1] >= p.y_edge - 1e-15))
    w = handle.hull_points()
    r, c = spec.handle.height / 2, spec.handle.thickness / 2
    if spec.handle.shape == "oval":
        cap = np.clip((p.x_straight_handle - w[:, 0]) / r, 0, None)
        assert np.all((w[:, 1] / r) ** 2 + (w[:, 2] / c) ** 2 + cap**2 <= 1 + 1e-12)
    assert np.all((w[:, 0] >= p.x_butt - 1e-15) & (w[:, 0] <= 1e-15))
    np.testing.assert_allclose(w[:, 0].min(), -spec.handle.length, atol=1e-15)  # reaches the butt


def test_cleaver_is_exactly_two_boxes() -> None:
    solids = knife_solids(BUILTIN_KNIVES["cleaver"])
    assert [(s.name, s.kind) for s in solids] == [("blade", "box"), ("handle", "box")]
    assert all(s.vertices is None and s.size is not None for s in solids)
    nakiri = knife_solids(BUILTIN_KNIVES["nakiri"])
    assert [(s.name, s.kind) for s in nakiri] == [("blade", "box"), ("handle", "mesh")]


def test_geometry_layer_imports_only_errors_and_no_mujoco() -> None:
    package = Path(__file__).parents[1] / "src" / "knifegrip" / "geometry"
    for path in package.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for name in names:
                assert not name.startswith("mujoco"), f"{path.name} imports {name}"
                if name.startswith("knifegrip"):
                    assert name == "knifegrip.errors" or name.startswith("knifegrip.geometry"), (
                        f"{path.name} imports {name}"
                    )
