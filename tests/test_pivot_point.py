"""The point a knife pivots about: the candidates of a tip and the choice along the path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from knifegrip.geometry import mass_properties, pivot_point_candidates, point_p0, resolve_knife, resting_pose
from knifegrip.geometry.pinch import pinch_at
from knifegrip.geometry.profile import knife_profile
from knifegrip.planning.pivot_path import plan_pivot
from knifegrip.planning.pivot_point import PENETRATION_TOLERANCE, choose_pivot_point, lean, lowest_clearance

PLAN = dict(phi=math.radians(3.0), psi=math.radians(45.0), t01=1.0, t12=3.0)


def _choose(name: str, section_angle: float = 0.0, **kwargs):
    """Choose for the knife at rest, pinched at `section_angle` [rad]. With the pinch line across
    the handle's height (angle 0) K1 levels the front edge; a tilted section tilts it."""
    spec = resolve_knife(name)
    rest = resting_pose(spec, on_point=True)
    pinch = pinch_at(spec, section_angle=section_angle)
    candidates = pivot_point_candidates(spec)
    args = (candidates, rest.rotation, rest.position, mass_properties(spec).com, pinch.p1, pinch.p2)
    return candidates, args, choose_pivot_point(*args, **PLAN, **kwargs)


@pytest.mark.parametrize("name", ["chef", "santoku", "paring", "utility"])
def test_a_pointed_tip_pivots_about_p0(name: str) -> None:
    spec = resolve_knife(name)
    np.testing.assert_array_equal(pivot_point_candidates(spec), point_p0(spec)[None, :])
    candidates, args, (point, path, phi) = _choose(name)
    expected = plan_pivot(*args[1:3], candidates[0], *args[3:], **PLAN)
    np.testing.assert_array_equal(point, point_p0(spec))
    assert phi == PLAN["phi"]
    np.testing.assert_array_equal(path.sample(2.0).R, expected.sample(2.0).R)


@pytest.mark.parametrize("name", ["bread", "cleaver", "nakiri"])
def test_a_square_tip_offers_its_front_edge_midpoint_then_its_corners(name: str) -> None:
    spec = resolve_knife(name)
    p = knife_profile(spec)
    mid, spine, edge = pivot_point_candidates(spec)
    np.testing.assert_array_equal(mid, point_p0(spec))
    assert spine[1] == p.y_spine and edge[1] == p.y_edge and spine[0] == edge[0] == p.x_point
    assert mid == pytest.approx((spine + edge) / 2, abs=1e-15)


@pytest.mark.parametrize("name", ["bread", "cleaver", "nakiri"])
def test_a_front_edge_that_stays_flat_pivots_about_its_midpoint_without_a_corner_phi(name: str) -> None:
    candidates, _, (point, path, phi) = _choose(name)
    np.testing.assert_array_equal(point, candidates[0])
    assert lowest_clearance(path, point, candidates[1:]) >= -PENETRATION_TOLERANCE
    assert phi == PLAN["phi"]


@pytest.mark.parametrize("name", ["bread", "cleaver", "nakiri"])
def test_a_flat_front_edge_is_tilted_onto_the_corner_gravity_leans_it_on_hardest(name: str) -> None:
    corner_phi = math.radians(8.0)
    candidates, args, (point, path, phi) = _choose(name, corner_phi=corner_phi)
    index = next(i for i, c in enumerate(candidates) if np.array_equal(c, point))
    assert index > 0 and phi == corner_phi
    leans = [abs(lean(c, *args[3:6], args[1])) for c in candidates[1:]]
    assert leans[index - 1] == max(leans)
    others = np.delete(candidates, index, axis=0)
    assert lowest_clearance(path, point, others) >= -PENETRATION_TOLERANCE


def test_lean_is_gravitys_moment_arm_about_the_support_axis() -> None:
    point, p1, p2 = np.zeros(3), np.array([1.0, 0.0, 0.1]), np.array([1.0, 0.0, -0.1])  # axis along x
    assert lean(point, np.array([0.5, 0.2, 0.0]), p1, p2, np.eye(3)) == pytest.approx(-0.2, abs=1e-15)
    assert lean(point, np.array([0.5, -0.2, 0.0]), p1, p2, np.eye(3)) == pytest.approx(0.2, abs=1e-15)
    assert lean(point, np.array([0.7, 0.0, 0.3]), p1, p2, np.eye(3)) == 0.0  # above the axis: balanced


@pytest.mark.parametrize("section_angle", [-0.3, 0.3])
def test_a_tilted_front_edge_pivots_about_the_corner_that_keeps_the_others_off_the_board(section_angle: float) -> None:
    candidates, args, (point, path, _) = _choose("bread", section_angle)
    index = next(i for i, c in enumerate(candidates) if np.array_equal(c, point))
    assert index > 0  # a corner
    assert lowest_clearance(path, point, np.delete(candidates, index, axis=0)) >= -PENETRATION_TOLERANCE
    for i in range(index):  # every candidate listed before it drives another into the board
        earlier = plan_pivot(*args[1:3], candidates[i], *args[3:], **PLAN)
        assert lowest_clearance(earlier, candidates[i], np.delete(candidates, i, axis=0)) < -PENETRATION_TOLERANCE


def test_a_pivot_onto_a_corner_is_planned_with_the_corner_phi() -> None:
    _, args, (point, _, phi) = _choose("bread", 0.3, corner_phi=math.radians(8.0))
    _, _, (flat, _, flat_phi) = _choose("bread", 0.0)
    assert phi == pytest.approx(math.radians(8.0)) and flat_phi == PLAN["phi"]
    np.testing.assert_array_equal(flat, args[0][0])
    assert not np.array_equal(point, args[0][0])
