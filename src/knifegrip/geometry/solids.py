"""Convex solids of the knife for the simulator: one MuJoCo box or convex mesh per part.

Every part is convex (blade prism, box or oval handle), so each becomes one geom. Meshes
are point clouds in the knife frame (MuJoCo takes their convex hull); they are inscribed
in the ideal solid and fine enough that the compiled mass is within 0.1 % of
`mass_properties` (the ellipse has `ELLIPSE_SEGMENTS` sides, the pointed tip's spine
parabola `TIP_SEGMENTS`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, cast

import numpy as np

from knifegrip.geometry.knife_spec import KnifeSpec
from knifegrip.geometry.profile import knife_profile, tip_bezier

__all__ = ["KnifeSolid", "knife_solids", "ELLIPSE_SEGMENTS", "CAP_RINGS", "TIP_SEGMENTS"]

ELLIPSE_SEGMENTS = 128  # sides of the handle's elliptic section (area deficit 0.04 %)
CAP_RINGS = 16  # latitude rings of the half-ellipsoid butt, apex excluded
TIP_SEGMENTS = 96  # chords along a pointed tip's spine parabola (area deficit < 1e-5)


@dataclass(frozen=True, eq=False)
class KnifeSolid:
    """One convex part of the knife, placed in the knife frame.

    `kind` 'box': a box centred at `pos` (3,) [m] with half-sizes `size` (3,) [m], axes
    along the knife frame, `vertices` None. `kind` 'mesh': `vertices` (k, 3) [m] in the knife
    frame (a convex point cloud), `pos` zero and `size` None.
    """

    name: Literal["blade", "handle"]
    kind: Literal["box", "mesh"]
    pos: np.ndarray
    size: np.ndarray | None
    vertices: np.ndarray | None
    density: float
    """[kg/m³]"""

    def hull_points(self) -> np.ndarray:
        """Points (k, 3) [m] in the knife frame whose convex hull is the solid (box: 8 corners)."""
        if self.vertices is not None:
            return self.vertices
        half = cast(np.ndarray, self.size)
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return self.pos[None, :] + signs * half[None, :]


def _box(name: Literal["blade", "handle"], centre: np.ndarray, half: np.ndarray, density: float) -> KnifeSolid:
    return KnifeSolid(name=name, kind="box", pos=centre, size=half, vertices=None, density=density)


def _mesh(name: Literal["blade", "handle"], vertices: np.ndarray, density: float) -> KnifeSolid:
    return KnifeSolid(name=name, kind="mesh", pos=np.zeros(3), size=None, vertices=vertices, density=density)


def _blade(spec: KnifeSpec) -> KnifeSolid:
    b, p = spec.blade, knife_profile(spec)
    if b.tip == "square":
        centre = np.array([b.length / 2, p.y_spine - b.height / 2, 0.0])
        return _box("blade", centre, np.array([b.length / 2, b.height / 2, b.thickness / 2]), b.density)
    c0, c1, c2 = tip_bezier(spec)
    t = np.linspace(0.0, 1.0, TIP_SEGMENTS + 1)[:, None]
    spine = (1 - t) ** 2 * c0 + 2 * t * (1 - t) * c1 + t**2 * c2  # ends at p0
    # heel corners, then the straight edge to p0 (the last spine point) and the spine back
    outline = np.vstack([[[0.0, p.y_spine], [0.0, p.y_edge]], spine[::-1]])
    half = b.thickness / 2
    vertices = np.vstack([np.column_stack([outline, np.full(len(outline), z)]) for z in (-half, half)])
    return _mesh("blade", vertices, b.density)


def _handle(spec: KnifeSpec) -> KnifeSolid:
    h, p = spec.handle, knife_profile(spec)
    if h.shape == "box":
        centre = np.array([-h.length / 2, 0.0, 0.0])
        return _box("handle", centre, np.array([h.length / 2, h.height / 2, h.thickness / 2]), h.density)
    r, c = h.height / 2, h.thickness / 2
    theta = 2 * np.pi * np.arange(ELLIPSE_SEGMENTS) / ELLIPSE_SEGMENTS  # includes ±y and ±z extremes
    section = np.column_stack([r * np.cos(theta), c * np.sin(theta)])
    rings = [np.column_stack([np.full(len(section), x), section]) for x in (0.0, p.x_straight_handle)]
    for phi in np.pi / 2 * np.arange(1, CAP_RINGS + 1) / (CAP_RINGS + 1):
        x = p.x_straight_handle - r * np.sin(phi)
        rings.append(np.column_stack([np.full(len(section), x), np.cos(phi) * section]))
    rings.append(np.array([[p.x_butt, 0.0, 0.0]]))  # apex of the cap, the handle's end
    return _mesh("handle", np.vstack(rings), h.density)


def knife_solids(spec: KnifeSpec) -> tuple[KnifeSolid, KnifeSolid]:
    """The blade and handle solids of `spec`, in that order."""
    return _blade(spec), _handle(spec)
