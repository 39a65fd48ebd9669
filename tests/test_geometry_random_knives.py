"""Invariants of the whole geometry layer on seeded random valid knives (any tip, handle, ratio)."""

from __future__ import annotations

import numpy as np
import pytest

from knifegrip.geometry import (
    BladeSpec,
    HandleSpec,
    KnifeSpec,
    antipodal_pairs,
    choose_pinch_pair,
    knife_contour,
    knife_solids,
    rest_height,
    resting_pose,
)


def _random_knife(seed: int) -> KnifeSpec:
    rng = np.random.default_rng(seed)
    hh, th = rng.uniform(0.012, 0.045), rng.uniform(0.008, 0.04)
    return KnifeSpec(
        name=f"random-{seed}",
        blade=BladeSpec(
            length=rng.uniform(0.05, 0.35),
            height=rng.uniform(0.008, 0.12),  # shorter or taller than the handle
            thickness=rng.uniform(0.0008, min(0.006, 0.9 * th)),
            tip=str(rng.choice(["pointed", "square"])),
            density=rng.uniform(2000, 9000),
        ),
        handle=HandleSpec(
            length=rng.uniform(hh / 2 + 0.011, 0.2),
            height=hh,
            thickness=th,
            shape=str(rng.choice(["oval", "box"])),
            density=rng.uniform(300, 3000),
        ),
    )


@pytest.mark.parametrize("seed", range(6))
def test_random_knife_invariants(seed: int) -> None:
    spec = _random_knife(seed)
    contour = knife_contour(spec)
    x, y = contour.points[:, 0], contour.points[:, 1]
    assert np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0  # counter-clockwise
    for pair in antipodal_pairs(contour.curve).pairs:
        line = (pair.p2 - pair.p1) / pair.width
        np.testing.assert_allclose(pair.n1, line, atol=1e-9)
        np.testing.assert_allclose(pair.n2, -line, atol=1e-9)
    pinch = choose_pinch_pair(spec)
    assert pinch.part1 == pinch.part2 == "handle" and pinch.width == pytest.approx(spec.handle.height)
    for on_point in (False, True):
        pose = resting_pose(spec, on_point=on_point)
        z = np.vstack([s.hull_points() for s in knife_solids(spec)]) @ pose.rotation.T + pose.position
        assert z[:, 2].min() == pytest.approx(0.0, abs=1e-12)
        assert pose.point_on_board or not on_point
    free = resting_pose(spec)
    rng = np.random.default_rng(seed)
    for _ in range(12):
        kick = rng.normal(size=3)
        kick -= (kick @ free.up) * free.up
        tilted = free.up + 1e-3 * kick / np.linalg.norm(kick)
        assert rest_height(spec, tilted) > free.com_height
