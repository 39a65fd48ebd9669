"""The pinch's two contacts on the handle of a knife lying on the board, before any posture.

`level_pinch`: the antipodal pair at a crossing whose section angle keeps the thumb's and the
index's tip spheres highest above the board; `cradle_pinch`: its contacts moved down the handle's
section, each by its own angle; `fingertip_clearance`: how close to the board those tip spheres
come, a bound no posture holding the pinch can beat. Geometry of the knife and the fingertips'
radii only (`knifegrip.planning.grasp_plan` solves the postures).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.optimize import minimize_scalar

from knifegrip.geometry import KnifeSpec, Pinch, pinch_at, pinch_pair_at
from knifegrip.world.shadow_hand import FINGERTIPS


def level_pinch(spec: KnifeSpec, knife_rot: np.ndarray, knife_origin_height: float, behind_heel: float,
                thumb_on_spine: bool) -> Pinch:
    """The pinch at `behind_heel` whose section angle maximises the fingertips' board clearance.

    `knife_origin_height` is the knife origin's height above the board [m]. The returned pinch
    has p1 = the thumb's contact.
    """
    rot = np.ascontiguousarray(knife_rot, dtype=float)
    angle = _level_section_angle(spec.model_dump_json(), rot.tobytes(), float(knife_origin_height),
                                 float(behind_heel), bool(thumb_on_spine))
    return _oriented(pinch_at(spec, behind_heel=behind_heel, section_angle=angle), thumb_on_spine)


def fingertip_clearance(pinch: Pinch, knife_rot: np.ndarray, knife_origin_height: float) -> float:
    """The height above the board [m] of the lowest point of the thumb's and the index's tip
    spheres touching `pinch` (each centred one radius outside its contact, along the handle's
    outward normal), for the knife turned by `knife_rot` with its origin `knife_origin_height` [m]
    above the board. The tip caps are part of the hand, so no posture holding the pinch keeps the
    hand further from the board."""
    tips = ((pinch.p1, pinch.n1, FINGERTIPS["th"].radius), (pinch.p2, pinch.n2, FINGERTIPS["ff"].radius))
    return min(knife_origin_height + (knife_rot @ q)[2] - r * (knife_rot @ n)[2] - r for q, n, r in tips)


@lru_cache(maxsize=256)
def _level_section_angle(spec_json: str, rot_bytes: bytes, knife_origin_height: float, behind_heel: float,
                         thumb_on_spine: bool) -> float:
    """`level_pinch`'s section angle, by its arguments' values: the cradle search asks for the same
    one for each of its lowering pairs (a tenth of a second each)."""
    spec = KnifeSpec.model_validate_json(spec_json)
    knife_rot = np.frombuffer(rot_bytes).reshape(3, 3)

    def clearance(t: float) -> float:
        pinch = _oriented(pinch_at(spec, behind_heel=behind_heel, section_angle=t), thumb_on_spine)
        return fingertip_clearance(pinch, knife_rot, knife_origin_height)

    best = minimize_scalar(lambda t: -clearance(t), bounds=(-np.radians(45), np.radians(45)), method="bounded",
                           options={"xatol": 1e-6})
    return float(best.x)


def cradle_pinch(spec: KnifeSpec, knife_rot: np.ndarray, knife_origin_height: float, behind_heel: float,
                 thumb_on_spine: bool, lower: tuple[float, float]) -> Pinch:
    """`level_pinch` with its spine-side and edge-side contacts moved `lower` = (d_spine, d_edge)
    [rad] of section angle down the handle's section (toward the board), each on its own.

    Below the section's widest line a squeezed contact pushes the handle up (it cradles it);
    above it, the squeeze pushes the handle down through the fingers and its creep tilts the
    normal further (chef, μ = 0.5: the index crept 2.8 mm up the handle and slid off at ψ = 14°).
    """
    level = level_pinch(spec, knife_rot, knife_origin_height, behind_heel, thumb_on_spine)
    t = level.section_angle
    down = 1.0 if knife_rot[2, 2] >= 0.0 else -1.0  # knife z up: down the section is -z
    pair = pinch_pair_at(spec, behind_heel=behind_heel, spine_angle=t - down * lower[0],
                         edge_angle=t + down * lower[1])
    return _oriented(pair, thumb_on_spine)


def _oriented(p: Pinch, thumb_on_spine: bool) -> Pinch:
    if thumb_on_spine:
        return p
    if p.edge_angle is not None:  # the thumb on the edge side: section_angle names p1's
        return Pinch(p1=p.p2, p2=p.p1, n1=p.n2, n2=p.n1, section_angle=p.edge_angle, edge_angle=p.section_angle)
    return Pinch(p1=p.p2, p2=p.p1, n1=p.n2, n2=p.n1, section_angle=p.section_angle)


__all__ = ["cradle_pinch", "fingertip_clearance", "level_pinch"]
