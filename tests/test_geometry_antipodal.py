"""Antipodal pairs on closed curves (ellipse, rounded rectangle, knives) and the pinch choice."""

from __future__ import annotations

import numpy as np
import pytest

from knifegrip.errors import ParameterError
from knifegrip.geometry import (
    BUILTIN_KNIVES,
    AntipodalPair,
    ClosedCurve,
    EllipseArc,
    Segment,
    antipodal_pairs,
    choose_pinch_pair,
    knife_outline,
)
from knifegrip.geometry.knife_spec import PINCH_EDGE_CLEARANCE
from knifegrip.geometry.profile import knife_profile

NAMES = sorted(BUILTIN_KNIVES)


def _assert_antipodal(pair: AntipodalPair, tol: float = 1e-9) -> None:
    line = (pair.p2 - pair.p1) / np.linalg.norm(pair.p2 - pair.p1)
    np.testing.assert_allclose(pair.n1, line, atol=tol)
    np.testing.assert_allclose(pair.n2, -line, atol=tol)
    assert pair.width == pytest.approx(np.linalg.norm(pair.p2 - pair.p1), abs=tol)


def _as_set(pairs: list[AntipodalPair]) -> list[np.ndarray]:
    return sorted((np.round(np.sort(np.array([p.p1, p.p2]), axis=0), 12) for p in pairs), key=lambda a: tuple(a.ravel()))


@pytest.mark.parametrize("theta0", [0.0, 0.3, -2.0])
def test_ellipse_has_exactly_the_axis_endpoint_pairs(theta0: float) -> None:
    c, a, b = np.array([0.01, -0.02]), 0.05, 0.02
    ellipse = ClosedCurve((EllipseArc(c, a, b, theta0, theta0 + 2 * np.pi, "e"),))
    found = antipodal_pairs(ellipse)
    assert not found.families
    assert len(found.pairs) == 2
    got = {round(p.width, 12) for p in found.pairs}
    assert got == {round(2 * a, 12), round(2 * b, 12)}
    for pair in found.pairs:
        _assert_antipodal(pair, 1e-12)
        ends = np.array([pair.p1, pair.p2]) - c
        assert np.allclose(ends[:, 1], 0, atol=1e-12) or np.allclose(ends[:, 0], 0, atol=1e-12)
        assert pair.interior


def _rounded_rectangle(w: float, h: float, r: float) -> ClosedCurve:
    return ClosedCurve(
        (
            Segment([r, 0], [w - r, 0], "bottom"),
            EllipseArc(np.array([w - r, r]), r, r, -np.pi / 2, 0.0, "corner"),
            Segment([w, r], [w, h - r], "right"),
            EllipseArc(np.array([w - r, h - r]), r, r, 0.0, np.pi / 2, "corner"),
            Segment([w - r, h], [r, h], "top"),
            EllipseArc(np.array([r, h - r]), r, r, np.pi / 2, np.pi, "corner"),
            Segment([0, h - r], [0, r], "left"),
            EllipseArc(np.array([r, r]), r, r, np.pi, 1.5 * np.pi, "corner"),
        )
    )


def test_rounded_rectangle_has_two_straight_families_and_two_diagonal_pairs() -> None:
    w, h, r = 0.08, 0.03, 0.006
    found = antipodal_pairs(_rounded_rectangle(w, h, r))
    assert len(found.families) == 2
    spans = sorted((round(f.first.width, 12), f.piece1, f.piece2) for f in found.families)
    assert spans == [(round(h, 12), 0, 4), (round(w, 12), 2, 6)]
    for family in found.families:
        for s in np.linspace(0, 1, 7):
            _assert_antipodal(family.pair_at(s), 1e-12)
        # each family covers its whole straight edges, up to the tangent-continuous arcs
        ends = np.array([family.first.p1, family.last.p1])
        assert np.ptp(ends, axis=0).max() == pytest.approx((w if family.piece1 == 0 else h) - 2 * r, abs=1e-12)
    # the only isolated pairs join opposite corner arcs through their centres
    assert len(found.pairs) == 2
    diagonal = np.hypot(w - 2 * r, h - 2 * r) + 2 * r
    for pair in found.pairs:
        _assert_antipodal(pair, 1e-10)
        assert pair.width == pytest.approx(diagonal, abs=1e-10)
        assert pair.part1 == pair.part2 == "corner"


def test_portion_restricts_both_points() -> None:
    w, h, r = 0.08, 0.03, 0.006
    found = antipodal_pairs(_rounded_rectangle(w, h, r), part="corner")
    # the two diagonals, plus the four pairs where the arcs end on the straight families
    assert not found.families
    widths = sorted(round(p.width, 9) for p in found.pairs)
    diagonal = round(np.hypot(w - 2 * r, h - 2 * r) + 2 * r, 9)
    assert widths == sorted([round(h, 9)] * 2 + [round(w, 9)] * 2 + [diagonal] * 2)
    with pytest.raises(ValueError, match="no piece is tagged 'blade'"):
        antipodal_pairs(_rounded_rectangle(0.08, 0.03, 0.006), part="blade")


@pytest.mark.parametrize("name", NAMES)
def test_knife_contour_antipodal_structure(name: str) -> None:
    spec = BUILTIN_KNIVES[name]
    found = antipodal_pairs(knife_outline(spec))
    for pair in found.pairs:
        _assert_antipodal(pair)
    for family in found.families:
        for s in (0.0, 0.5, 1.0):
            _assert_antipodal(family.pair_at(s))
    across = {(f.first.part1, f.first.part2) for f in found.families if abs(f.first.n1[1]) == pytest.approx(1.0)}
    if spec.blade.tip == "square":
        # across the handle's height and across the blade's height (edge parallel to spine)
        assert across == {("handle", "handle"), ("blade", "blade")}
    else:
        # the straight edge rises to the point: no normal of the spine (straight, then
        # turning toward +x) opposes the edge's, so only the handle has a continuum
        assert across == {("handle", "handle")} and len(found.families) == 1
        assert not any("blade" in (p.part1, p.part2) for p in found.pairs)
    if spec.blade.tip == "square" and spec.handle.shape == "oval":
        # the point of the square tip's front edge faces the round butt along the axis
        lengthwise = [p for p in found.pairs if abs(p.n1[0]) == pytest.approx(1.0)]
        assert len(lengthwise) == 1
        assert lengthwise[0].width == pytest.approx(spec.blade.length + spec.handle.length, abs=1e-9)
    handle = antipodal_pairs(knife_outline(spec), part="handle")
    assert len(handle.families) == 1 and not handle.pairs


@pytest.mark.parametrize("name", NAMES)
def test_pinch_pair_lies_on_the_handle_and_is_antipodal(name: str) -> None:
    spec = BUILTIN_KNIVES[name]
    pair = choose_pinch_pair(spec)
    _assert_antipodal(pair, 1e-9)
    assert pair.part1 == pair.part2 == "handle" and pair.interior
    ell = pair.p2 - pair.p1
    assert abs(pair.n1[0] * ell[1] - pair.n1[1] * ell[0]) < 1e-12  # n1 collinear with ℓ
    p = knife_profile(spec)
    np.testing.assert_allclose(pair.p1, [-0.35 * spec.handle.length, p.y_spine], atol=1e-12)
    np.testing.assert_allclose(pair.p2, [-0.35 * spec.handle.length, -p.y_spine], atol=1e-12)
    np.testing.assert_allclose(pair.n1, [0, -1], atol=1e-15)
    assert pair.width == pytest.approx(spec.handle.height, abs=1e-12)


@pytest.mark.parametrize("name", ["chef", "cleaver", "paring"])
def test_pinch_is_clamped_away_from_butt_and_heel(name: str) -> None:
    spec = BUILTIN_KNIVES[name]
    p = knife_profile(spec)
    near = choose_pinch_pair(spec, behind_heel=1e-4)
    far = choose_pinch_pair(spec, behind_heel=0.999 * spec.handle.length)
    assert near.p1[0] == pytest.approx(-PINCH_EDGE_CLEARANCE, abs=1e-12)
    assert far.p1[0] == pytest.approx(p.x_straight_handle + PINCH_EDGE_CLEARANCE, abs=1e-12)
    mid = choose_pinch_pair(spec, behind_heel=0.05)
    assert mid.p1[0] == pytest.approx(-0.05, abs=1e-12)


@pytest.mark.parametrize("bad", [0.0, -0.01, 0.2, float("nan"), float("inf")])
def test_pinch_rejects_a_distance_off_the_handle(bad: float) -> None:
    with pytest.raises(ParameterError, match="behind_heel must be between 0 and the handle length"):
        choose_pinch_pair(BUILTIN_KNIVES["chef"], behind_heel=bad)
