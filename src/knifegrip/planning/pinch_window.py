"""The squeeze window of a pinch: its pivot path's window (II-D) bounded by the motors' strength.

`pinch_window` is what phase 1 asks of a pinch and a posture that holds it: the point the knife
pivots about and its path (`pivot_point`, `pivot_path`), the window of that path
(`knifegrip.mechanics.squeeze_window`) and the most the thumb and index can press there
(`knifegrip.mechanics.pinch_strength`). `window_bound` bounds it for any posture, before one is
solved. Both read a model of the world only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from knifegrip.errors import KnifegripError
from knifegrip.geometry import KnifeSpec, Pinch, mass_properties, pivot_point_candidates
from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.mechanics.pinch_strength import PinchStrength, pinch_strength
from knifegrip.mechanics.squeeze_window import SqueezeWindow, paper_window, squeeze_window, with_upper_bound
from knifegrip.planning.grasp_plan import PSI_RANGE, placement_qpos
from knifegrip.planning.pinch_margins import MIN_WINDOW_RATIO
from knifegrip.planning.pinch_settings import PinchPlanSettings
from knifegrip.planning.pivot_path import PivotPath
from knifegrip.planning.pivot_point import choose_pivot_point
from knifegrip.planning.placement import Placement, cap_point
from knifegrip.world.fingertip import FingertipPoint
from knifegrip.world.motors import ActuatorMap
from knifegrip.world.scene import Scene
from knifegrip.world.shadow_hand import FINGER_JOINTS, HAND_JOINTS, hand_collision_geoms, hand_dofs

WINDOW_SAMPLES = 200
"""Samples per phase of a planned window (`squeeze_window`'s default)."""
BOUND_SAMPLES = 20
"""Samples per phase of a window bound (`window_bound`) and of the search's windows: against the
200 of the planned window, the bound's F_min is at most 0.55 % higher and its F_max 0.01 % (four
knives, three crossings, five cradle pairs, five (μ, η); a bound costs 8 ms instead of 20)."""


class SqueezeRefusal(KnifegripError):
    """The planned pinch leaves no squeeze to attempt (its window is empty or too narrow)."""


@dataclass(frozen=True)
class PivotWindow:
    """A pinch's pivot and the squeeze it admits."""

    point_k: np.ndarray
    """The point the knife pivots about, knife frame [m]."""
    path: PivotPath
    phi: float
    """The tilt K0 -> K1 of the chosen pivot point [rad]."""
    window: SqueezeWindow
    """The path's window, bounded above by `strength`."""
    strength: PinchStrength
    thumb: FingertipPoint
    index: FingertipPoint


def attemptable(window: SqueezeWindow) -> bool:
    """Whether the episode attempts a pivot in `window` (open and at least MIN_WINDOW_RATIO wide)."""
    return window.feasible and window.f_max >= MIN_WINDOW_RATIO * window.f_min


def pinch_window(scene: Scene, motors: ActuatorMap, params: ContactForceParams, settings: PinchPlanSettings,
                 k_pos: np.ndarray, k_rot: np.ndarray, home_qpos: np.ndarray, pinch: Pinch, grasp: Placement,
                 psi: float, samples: int = WINDOW_SAMPLES) -> PivotWindow:
    """The pivot of `pinch` (held in the posture `grasp`) through ψ = `psi` [rad] for the knife
    at (k_pos [m], k_rot), its squeeze window on `samples` samples a phase, bounded by what the
    thumb's and index's motors can press in that posture."""
    spec = scene.config.knife
    mp = mass_properties(spec)
    point_k, path, phi = choose_pivot_point(
        pivot_point_candidates(spec), k_rot, k_pos, mp.com, pinch.p1, pinch.p2, phi=np.radians(settings.phi_deg),
        psi=psi, t01=settings.t01, t12=settings.t12, corner_phi=np.radians(settings.corner_phi_deg))
    sw = squeeze_window(params, path, inertia=mp.inertia, edge_margin=edge_margin(spec, pinch),
                        normals=(pinch.n1, pinch.n2), samples=samples)
    # ... and the hand: a squeeze its motors cannot press is no squeeze at all.
    thumb, index = fingertip_points(scene, grasp)
    strength = pinch_strength(scene.model, placement_qpos(scene, home_qpos, grasp),
                              (("thumb", thumb, k_rot @ pinch.n1), ("index", index, k_rot @ pinch.n2)),
                              hand_dofs(scene.model), motors)
    sw = with_upper_bound(sw, strength.force, "strength", strength.reason())
    return PivotWindow(point_k, path, phi, sw, strength, thumb, index)


class PinchBound:
    """The window bound of one pinch whatever posture holds it (`window_bound`) and its paper
    bound (`paper_bound`), on one shortest pivot (the pivot-point choice made once for both)."""

    def __init__(self, scene: Scene, params: ContactForceParams, settings: PinchPlanSettings, k_pos: np.ndarray,
                 k_rot: np.ndarray, pinch: Pinch) -> None:
        spec = scene.config.knife
        self._mp = mass_properties(spec)
        self._params, self._pinch, self._margin = params, pinch, edge_margin(spec, pinch)
        psi = PSI_RANGE[0] + np.radians(settings.psi_overshoot_deg)
        _, self._path, _ = choose_pivot_point(
            pivot_point_candidates(spec), k_rot, k_pos, self._mp.com, pinch.p1, pinch.p2,
            phi=np.radians(settings.phi_deg), psi=psi, t01=settings.t01, t12=settings.t12,
            corner_phi=np.radians(settings.corner_phi_deg))

    def window(self) -> SqueezeWindow:
        """The window of the shortest pivot any plan may have (ψ at the least of `PSI_RANGE`, plus
        the overshoot), which meets fewer poses than a longer one, without the motors' bound, on
        `BOUND_SAMPLES` samples a phase."""
        p = self._pinch
        return squeeze_window(self._params, self._path, inertia=self._mp.inertia, edge_margin=self._margin,
                              normals=(p.n1, p.n2), samples=BOUND_SAMPLES)

    def paper(self) -> tuple[float, float]:
        """(F_lo, F_hi) [N]: `window` without its creep bound (`paper_window`), which contains it."""
        p = self._pinch
        return paper_window(self._params, self._path, inertia=self._mp.inertia, normals=(p.n1, p.n2),
                            samples=BOUND_SAMPLES)


def window_bound(scene: Scene, params: ContactForceParams, settings: PinchPlanSettings, k_pos: np.ndarray,
                 k_rot: np.ndarray, pinch: Pinch) -> SqueezeWindow:
    """A bound on the squeeze window of `pinch` whatever posture holds it (`PinchBound.window`)."""
    return PinchBound(scene, params, settings, k_pos, k_rot, pinch).window()


def paper_bound(scene: Scene, params: ContactForceParams, settings: PinchPlanSettings, k_pos: np.ndarray,
                k_rot: np.ndarray, pinch: Pinch) -> tuple[float, float]:
    """(F_lo, F_hi) [N]: `window_bound` without its creep bound (`PinchBound.paper`), which contains it."""
    return PinchBound(scene, params, settings, k_pos, k_rot, pinch).paper()


def fingertip_points(scene: Scene, placement: Placement) -> tuple[FingertipPoint, FingertipPoint]:
    """The thumb's and the index's controlled points at the cap angles of `placement`, with the
    joints that move them and their tactile pads' rows (`hand_collision_geoms`)."""
    model = scene.model
    hand_index = {name: k for k, name in enumerate(HAND_JOINTS)}
    tactile = {name: k for k, name in enumerate(hand_collision_geoms(model))}
    tips = []
    for k, finger in enumerate(("th", "ff")):
        local, _ = cap_point(finger, *placement.cap_angles[k])
        tips.append(
            FingertipPoint(
                body_id=model.body(f"rh_{finger}distal").id,
                local_point=local,
                hand_columns=np.array([hand_index[j] for j in FINGER_JOINTS[finger]]),
                tactile_slot=tactile[f"rh_C_{finger}distal"],
            )
        )
    return tips[0], tips[1]


def edge_margin(spec: KnifeSpec, pinch: Pinch) -> float:
    """How far a contact can creep across the handle's side before it reaches the edge [m]:
    from the contact to the nearer end of the side's width (the thickness, 2b), for the contact
    nearer its edge (a cradle pinch's two contacts sit at different heights)."""
    b = spec.handle.thickness / 2
    return float(b - max(abs(pinch.p1[2]), abs(pinch.p2[2])))  # the contact nearer its edge


__all__ = ["BOUND_SAMPLES", "WINDOW_SAMPLES", "PinchBound", "PivotWindow", "SqueezeRefusal", "attemptable", "edge_margin",
           "fingertip_points", "paper_bound", "pinch_window", "window_bound"]
