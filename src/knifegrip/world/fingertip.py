"""A point fixed to a fingertip: what the pinch controller steers and the planner presses with."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FingertipPoint:
    """A point fixed to a finger's distal link and the joints that move it."""

    body_id: int
    local_point: np.ndarray
    """Point in the distal body frame [m]."""
    hand_columns: np.ndarray
    """Indices, into the hand's joint vector, of the joints that move this finger."""
    tactile_slot: int
    """Row of `Reading.tactile_*` of this fingertip's geom (the order of the hand's collision
    geoms, `knifegrip.world.shadow_hand.hand_collision_geoms`)."""


__all__ = ["FingertipPoint"]
