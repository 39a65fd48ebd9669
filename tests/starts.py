"""Perturbed starting poses of the knife, for tests that assert an episode passes.

A pass that holds only at the exact bits of one start is not a result: every test that asserts an
episode succeeds also runs it from `DRAWS` other starts, each the nominal one moved by at most
`OFFSET_M` on the board and turned by at most `YAW_DEG` about the vertical. The draws are fixed
(a seeded generator, passed in the dm_control way), so a failure names a start that reproduces.
"""

from __future__ import annotations

import numpy as np

OFFSET_M = 0.0005
"""Largest shift of the knife's start along each board axis [m]."""
YAW_DEG = 0.5
"""Largest turn of the knife's start about the vertical [deg]."""
DRAWS = 3
"""Perturbed starts per asserted pass."""


def perturbed_starts(n: int = DRAWS, *, seed: int = 19, offset_m: float = OFFSET_M,
                     yaw_deg: float = YAW_DEG) -> list[tuple[float, tuple[float, float]]]:
    """`n` starts (yaw [deg], (dx, dy) [m]) drawn uniformly within ±yaw_deg and ±offset_m."""
    rng = np.random.default_rng(seed)
    return [(float(rng.uniform(-yaw_deg, yaw_deg)), tuple(float(v) for v in rng.uniform(-offset_m, offset_m, 2)))
            for _ in range(n)]


def start_id(start: tuple[float, tuple[float, float]]) -> str:
    """A readable pytest id of a start: yaw in degrees, offsets in millimetres."""
    yaw, (dx, dy) = start
    return f"yaw{yaw:+.2f}-dx{1000 * dx:+.2f}-dy{1000 * dy:+.2f}"


def shifted(base_yaw_deg: float, base_offset_m: tuple[float, float],
            start: tuple[float, float | tuple[float, float]]) -> tuple[float, tuple[float, float]]:
    """A case's own start (yaw, offset) moved by a perturbation `start`."""
    yaw, (dx, dy) = start
    return base_yaw_deg + yaw, (base_offset_m[0] + dx, base_offset_m[1] + dy)


__all__ = ["DRAWS", "OFFSET_M", "YAW_DEG", "perturbed_starts", "shifted", "start_id"]
