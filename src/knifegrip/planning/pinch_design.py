"""The pinch's continuous design: where the contacts sit on the handle and how the palm holds it.

A design is six numbers (`PinchDesign`), each a continuous placement of the pinch relative to
the knife, measured from the "palm" pinch (`grasp_plan.LINE_IN_PALM`, `POINT_IN_PALM`):

* ``roll``: the palm's turn about ℓ [rad] (the knife's axis turned about ℓ in the palm frame).
  It sets where the handle meets the hand while pivoting, ψ, almost one for one.
* ``line_turn``, ``line_tilt``: ℓ's direction in the palm frame, turned about the palm normal
  (toward the little finger for > 0) and tilted out of the palm plane [rad].
* ``crossing``: where ℓ crosses the handle, as a fraction of its length behind the heel [1].
* ``spine_lowering``, ``edge_lowering``: how far down the handle's section the spine-side and
  edge-side contacts sit below the level pinch (the section angle that maximises the fingertips'
  board clearance) [rad]; a box handle has flat faces and takes ``spine_lowering`` for both.

`DESIGN_BOUNDS` is the box the search explores (`pinch_search`); every design in it is a
pinch, and the maps from a design to contacts and palm orientation are continuous.
"""

from __future__ import annotations

from dataclasses import astuple, dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from knifegrip.geometry import KnifeSpec, Pinch, pinch_at
from knifegrip.planning.grasp_plan import LINE_IN_PALM, POINT_IN_PALM, palm_rotation_for
from knifegrip.planning.handle_pinch import cradle_pinch, level_pinch

PALM_NORMAL = np.array([0.0, -1.0, 0.0])
"""The palm's normal in the palm frame (x toward the thumb, −y out of the palm, z along the fingers)."""


@dataclass(frozen=True)
class PinchDesign:
    """One pinch of the search (module docstring); angles [rad], `crossing` a fraction [1]."""

    roll: float = 0.0
    line_turn: float = 0.0
    line_tilt: float = 0.0
    crossing: float = 0.20
    spine_lowering: float = 0.0
    edge_lowering: float = 0.0

    def vector(self) -> np.ndarray:
        return np.array(astuple(self), dtype=float)

    @classmethod
    def from_vector(cls, x: np.ndarray) -> PinchDesign:
        return cls(*(float(v) for v in x))

    def summary(self) -> dict:
        out = {k: float(np.degrees(v)) for k, v in zip(("roll_deg", "line_turn_deg", "line_tilt_deg"), astuple(self)[:3])}
        return out | {"crossing_fraction": self.crossing, "spine_lowering_deg": float(np.degrees(self.spine_lowering)),
                      "edge_lowering_deg": float(np.degrees(self.edge_lowering))}


NOMINAL = PinchDesign()
"""The "palm" pinch (docs/palm_pinch_search.md, ℓ 20 % of the handle behind the heel, level): the
search's first sample and the centre of its box."""

DESIGN_BOUNDS = np.array([
    [np.radians(-25.0), np.radians(25.0)],   # roll: ψ about ±10° per 10° (chef: 16-60° over ±20°)
    [np.radians(-10.0), np.radians(10.0)],   # line_turn
    [np.radians(-10.0), np.radians(10.0)],   # line_tilt
    [0.10, 0.40],                            # crossing: the contacts 5 mm from the heel at least
    [0.0, np.radians(12.0)],                 # spine_lowering
    [0.0, np.radians(12.0)],                 # edge_lowering
])
"""Lower and upper end of each design variable (`PinchDesign`'s order). The search's optimum lies
inside on the built-in knives (its constraints fence it in: ψ ≥ 25° and the posture bound the
roll, the board clearance the lowering), so the box's ends only bound the work: halved or
widened by half they change no verdict among the built-ins (docs/decisions.md)."""


def active_variables(spec: KnifeSpec) -> np.ndarray:
    """Indices of the design variables that change the pinch of `spec` (a box handle's faces are
    flat: its two contacts move together, `edge_lowering` is idle)."""
    return np.arange(5) if spec.handle.shape == "box" else np.arange(6)


def design_pinch(spec: KnifeSpec, knife_rot: np.ndarray, knife_origin_height: float, design: PinchDesign,
                 thumb_on_spine: bool) -> Pinch:
    """The contacts of `design` in the knife frame (p1 the thumb's): the level pinch at the
    crossing, its contacts lowered down the section (`handle_pinch.cradle_pinch`)."""
    behind = design.crossing * spec.handle.length
    level = level_pinch(spec, knife_rot, knife_origin_height, behind, thumb_on_spine)
    if spec.handle.shape != "box":
        if design.spine_lowering == 0.0 and design.edge_lowering == 0.0:
            return level
        return cradle_pinch(spec, knife_rot, knife_origin_height, behind, thumb_on_spine,
                            (design.spine_lowering, design.edge_lowering))
    if design.spine_lowering == 0.0:
        return level
    down = 1.0 if knife_rot[2, 2] >= 0.0 else -1.0  # knife z up: down the faces is -z
    moved = pinch_at(spec, behind_heel=behind, section_angle=level.section_angle - down * design.spine_lowering)
    if thumb_on_spine:
        return moved
    return Pinch(p1=moved.p2, p2=moved.p1, n1=moved.n2, n2=moved.n1, section_angle=moved.section_angle)


def design_palm_rotation(knife_rot: np.ndarray, design: PinchDesign) -> tuple[np.ndarray, bool]:
    """The requested palm orientation (world, palm to world) of `design` for the knife at
    `knife_rot`, and whether the thumb takes the spine (`grasp_plan.palm_rotation_for`)."""
    line, point = design_directions(design)
    return palm_rotation_for(knife_rot, line, point)


def design_directions(design: PinchDesign) -> tuple[np.ndarray, np.ndarray]:
    """ℓ (thumb to index) and the knife's axis (butt to point) in the palm frame for `design`."""
    line0 = LINE_IN_PALM / np.linalg.norm(LINE_IN_PALM)
    side = np.cross(line0, PALM_NORMAL)
    side /= np.linalg.norm(side)
    aim = Rotation.from_rotvec(PALM_NORMAL * design.line_turn) * Rotation.from_rotvec(side * design.line_tilt)
    line = aim.apply(line0)
    point = (Rotation.from_rotvec(line * design.roll) * aim).apply(POINT_IN_PALM)
    return line, point


__all__ = ["DESIGN_BOUNDS", "NOMINAL", "PALM_NORMAL", "PinchDesign", "active_variables", "design_directions",
           "design_palm_rotation", "design_pinch"]
