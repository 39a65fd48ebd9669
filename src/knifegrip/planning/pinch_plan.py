"""The pinch, planned whole before anything moves: posture, pivot path, squeeze window, strength.

Phase 1 plans once, at the end of the settle, from the knife's pose K0 as vision sees it and the
robot's posture: the pinch and its postures (`grasp_plan`), the point it pivots about and its
path (`pivot_point`, `pivot_path`), the squeeze window of that path (II-D,
`knifegrip.mechanics.squeeze_window`) bounded by what the fingers' motors can press
(`knifegrip.mechanics.pinch_strength`), and the squeeze inside it. Where the level pinch leaves
no window wide enough to attempt, pinches lower on the handle's section are tried ("cradle",
`CRADLE_LOWERING_DEG`). A refusal (`GraspPlanError`, `SqueezeRefusal`) is a verdict on the
strategy, made before the robot moves.

Everything here reads a model of the world (the compiled scene, the motors' map), never the
live simulation, so it runs, and is tested, without stepping.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from knifegrip.errors import KnifegripError
from knifegrip.geometry import KnifeSpec, Pinch, mass_properties, pivot_point_candidates
from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.mechanics.pinch_strength import PinchStrength, pinch_strength
from knifegrip.mechanics.squeeze_window import SqueezeWindow, choose_squeeze, squeeze_window, with_upper_bound
from knifegrip.planning.grasp_plan import (BEHIND_HEEL_CANDIDATES, PINCH_FAMILIES, PSI_RANGE, GraspPlan, GraspPlanError,
                                           cradle_pinch, level_pinch, palm_rotation_for, placement_qpos,
                                           plan_grasp_in_families, with_approach)
from knifegrip.planning.pivot_path import PivotPath
from knifegrip.planning.pivot_point import choose_pivot_point
from knifegrip.planning.placement import Placement, cap_point
from knifegrip.world.fingertip import FingertipPoint
from knifegrip.world.motors import ActuatorMap
from knifegrip.world.scene import Scene
from knifegrip.world.shadow_hand import FINGER_JOINTS, HAND_JOINTS, hand_collision_geoms, hand_dofs

MIN_WINDOW_RATIO = 1.25
"""Least F_max / F_min of a squeeze window the episode attempts: the thumb's normal force tracks
its target with 5-11 % rms error (chef, bread, utility), so the chosen squeeze (the geometric
mean) must have ~12 % to spare on both sides (chef, mu = 0.5: 7.31-8.38 N, dropped)."""
CRADLE_LOWERING_DEG: tuple[tuple[float, float], ...] = tuple(
    (spine, edge) for spine in (0.0, 4.0, 8.0) for edge in (4.0, 6.0, 8.0, 10.0))
"""(d_spine, d_edge) [deg]: how far down the handle's section the cradle fallback moves the
spine-side and edge-side contacts from the level pinch (`grasp_plan.cradle_pinch`). Chef,
μ = 0.5: the level pinch's window is empty (creep 9.32 N > board 7.2 N); (4°, 6°) gives
5.18-6.75 N, and phase 1 and phase 2 pass at its geometric mean, 5.92 N (docs/decisions.md)."""


BOUND_SAMPLES = 20
"""Samples per phase of a window bound (`window_bound`): against the 200 of the planned window,
the bound's F_min is at most 0.55 % higher and its F_max 0.01 % (four knives, three crossings, five
cradle pairs, five (μ, η); a bound costs 8 ms instead of 20)."""
BOUND_SLACK = 0.98
"""A window bound counts as worth planning from `BOUND_SLACK` × `MIN_WINDOW_RATIO` on: it covers
the bound's sampling (above) and the shortest pivot's other timing, so that no pinch the full plan
would attempt is refused by its bound."""


class SqueezeRefusal(KnifegripError):
    """The planned pinch leaves no squeeze to attempt (its window is empty or too narrow)."""


@dataclass(frozen=True)
class PinchPlanSettings:
    """What the pinch plan depends on besides the scene and the knife's pose (phase 1's
    `PivotSettings.pinch_plan()` gives them)."""

    phi_deg: float = 3.0
    """Tilt φ of K0 -> K1 [deg] (paper II-A)."""
    corner_phi_deg: float = 8.0
    """φ of a pivot onto one corner of a square tip [deg]."""
    psi_overshoot_deg: float = 0.5
    """How far past the handle's first touch of the hand the path goes [deg]."""
    behind_heel_fraction: float | None = None
    """Where ℓ crosses the handle, as a fraction of its length behind the heel; None: searched."""
    pinch_families: tuple[str, ...] = ("palm", "fingers")
    """The pinch families tried, in order (`grasp_plan.PINCH_FAMILIES`)."""
    plan_options: Mapping[str, Any] | None = None
    """Keywords for `plan_grasp` (one family) in place of `pinch_families`; None: those."""
    t01: float = 1.0
    """Duration of K0 -> K1 [s]."""
    t12: float = 3.0
    """Duration of K1 -> K2 [s]."""
    cradle_fallback: bool = True
    """Where the level pinch's window is not `attemptable`, plan the cradle pinches
    (`CRADLE_LOWERING_DEG`) and take the widest attemptable window among them."""
    window_first: bool = True
    """Before any posture is solved, bound the squeeze window of every pinch the planner could
    take (`window_prospect`) and refuse at once if none can be attempted; off when the squeeze
    is forced (the window is then not asked)."""


@dataclass(frozen=True)
class PinchPlan:
    """A planned pinch with its pivot and squeeze window, before anything moves."""

    plan: GraspPlan
    psi: float
    """The pivot's planned turn K1 -> K2, past the first touch by `psi_overshoot_deg` [rad]."""
    point_k: np.ndarray
    """The point the knife pivots about, knife frame [m]."""
    path: PivotPath
    phi: float
    """The tilt K0 -> K1 of the chosen pivot point [rad]."""
    window: SqueezeWindow
    strength: PinchStrength
    thumb: FingertipPoint
    index: FingertipPoint


def attemptable(window: SqueezeWindow) -> bool:
    """Whether the episode attempts a pivot in `window` (open and at least MIN_WINDOW_RATIO wide)."""
    return window.feasible and window.f_max >= MIN_WINDOW_RATIO * window.f_min


def plan_pinch(scene: Scene, motors: ActuatorMap, params: ContactForceParams, settings: PinchPlanSettings,
               k_pos: np.ndarray, k_rot: np.ndarray, home_qpos: np.ndarray, arm_q: np.ndarray) -> PinchPlan:
    """The pinch phase 1 attempts for a knife seen at (k_pos [m], k_rot): the level pinch, or,
    where its window is not `attemptable` and `settings.cradle_fallback`, the best cradle pinch
    (`cradle_fallback`) if one is; the level pinch otherwise.

    Args:
        motors: the robot's motors (their ranges bound the squeeze).
        params: the knife and contact constants of eq. (3), kappa included.
        home_qpos: the simulation's qpos the robot starts from (the knife's entries unused).
        arm_q: the arm's joint angles there [rad].

    Raises:
        SqueezeRefusal: no pinch the planner could take has a window worth attempting, found
            before any posture is solved (`window_prospect`, with `settings.window_first`).
        GraspPlanError: no pinch passes the planner's kinematic checks.
    """
    if settings.window_first:
        why = window_prospect(scene, params, settings, k_pos, k_rot)
        if why:
            raise SqueezeRefusal(why)
    planned = plan_one_pinch(scene, motors, params, settings, k_pos, k_rot, home_qpos, arm_q)
    if settings.cradle_fallback and not attemptable(planned.window):
        # The level pinch leaves no squeeze window: try pinches lower on the section.
        planned = cradle_fallback(scene, motors, params, settings, k_pos, k_rot, home_qpos, arm_q) or planned
    return planned


def plan_one_pinch(scene: Scene, motors: ActuatorMap, params: ContactForceParams, settings: PinchPlanSettings,
                   k_pos: np.ndarray, k_rot: np.ndarray, home_qpos: np.ndarray, arm_q: np.ndarray,
                   cradle: tuple[float, float] | None = None, approach: bool = True) -> PinchPlan:
    """The pinch, its pivot path and squeeze window for a knife seen at (k_pos, k_rot): the level
    pinch, or with `cradle` (d_spine, d_edge) [rad] a cradle pinch; `approach=False`: without
    the approach postures (`plan_grasp`).

    Raises:
        GraspPlanError: no pinch passes the planner's kinematic checks.
    """
    spec = scene.config.knife
    mp = mass_properties(spec)
    plan = plan_grasp_in_families(
        scene, k_pos, k_rot, home_qpos, arm_q, settings.pinch_families,
        behind_heel_fraction=settings.behind_heel_fraction,
        options=None if settings.plan_options is None else dict(settings.plan_options), cradle=cradle,
        approach=approach)
    # Drive the pivot a little past the first touch so the handle seats on the hand.
    psi = plan.geometry.psi + np.radians(settings.psi_overshoot_deg)
    n1_k, n2_k = plan.pinch.n1, plan.pinch.n2
    # The point it pivots about: a square tip's front edge tilts onto one corner.
    point_k, path, pivot_phi = choose_pivot_point(
        pivot_point_candidates(spec), k_rot, k_pos, mp.com, plan.pinch.p1, plan.pinch.p2,
        phi=np.radians(settings.phi_deg), psi=psi, t01=settings.t01, t12=settings.t12,
        corner_phi=np.radians(settings.corner_phi_deg))
    sw = squeeze_window(params, path, inertia=mp.inertia, edge_margin=edge_margin(spec, plan.pinch),
                        normals=(n1_k, n2_k))
    # ... and the hand: a squeeze its motors cannot press is no squeeze at all.
    thumb, index = fingertip_points(scene, plan.grasp)
    strength = pinch_strength(scene.model, placement_qpos(scene, home_qpos, plan.grasp),
                              (("thumb", thumb, k_rot @ n1_k), ("index", index, k_rot @ n2_k)),
                              hand_dofs(scene.model), motors)
    sw = with_upper_bound(sw, strength.force, "strength", strength.reason())
    return PinchPlan(plan, psi, point_k, path, pivot_phi, sw, strength, thumb, index)


def cradle_fallback(scene: Scene, motors: ActuatorMap, params: ContactForceParams, settings: PinchPlanSettings,
                    k_pos: np.ndarray, k_rot: np.ndarray, home_qpos: np.ndarray,
                    arm_q: np.ndarray) -> PinchPlan | None:
    """The cradle pinch with the widest attemptable squeeze window, "palm" family first; None
    when no cradle pinch plans one (or the handle is a box: its pairs are already antipodal).

    The width is F_max / F_min: the squeeze, their geometric mean, then has the same ratio to
    spare on both sides. The pairs are planned without their approach postures (a refused run
    spent 2/3 of its 28 s solving them); those of the best pair are solved last, and a pair whose
    approach does not converge gives way to the next best."""
    if scene.config.knife.handle.shape == "box":
        return None
    found: list[PinchPlan] = []
    for spine, edge in CRADLE_LOWERING_DEG:
        try:
            candidate = plan_one_pinch(scene, motors, params, settings, k_pos, k_rot, home_qpos, arm_q,
                                       cradle=(np.radians(spine), np.radians(edge)), approach=False)
        except GraspPlanError:
            continue
        if attemptable(candidate.window):
            found.append(candidate)
    # sorted() is stable: among equal widths the first pair, as max() would take
    for candidate in sorted(found, key=lambda c: (c.plan.family == "palm", c.window.f_max / c.window.f_min), reverse=True):
        try:
            return replace(candidate, plan=with_approach(scene, candidate.plan, k_pos, k_rot, home_qpos))
        except GraspPlanError:
            continue
    return None


def window_bound(scene: Scene, params: ContactForceParams, settings: PinchPlanSettings, k_pos: np.ndarray,
                 k_rot: np.ndarray, pinch: Pinch) -> SqueezeWindow:
    """A bound on the squeeze window of `pinch` whatever posture holds it: the window of the shortest
    pivot any plan may have (ψ at the least of `PSI_RANGE`, plus the overshoot), which meets fewer
    poses than a longer one, without the motors' bound, on `BOUND_SAMPLES` samples a phase."""
    spec = scene.config.knife
    mp = mass_properties(spec)
    psi = PSI_RANGE[0] + np.radians(settings.psi_overshoot_deg)
    _, path, _ = choose_pivot_point(
        pivot_point_candidates(spec), k_rot, k_pos, mp.com, pinch.p1, pinch.p2, phi=np.radians(settings.phi_deg),
        psi=psi, t01=settings.t01, t12=settings.t12, corner_phi=np.radians(settings.corner_phi_deg))
    return squeeze_window(params, path, inertia=mp.inertia, edge_margin=edge_margin(spec, pinch),
                          normals=(pinch.n1, pinch.n2), samples=BOUND_SAMPLES)


def window_prospect(scene: Scene, params: ContactForceParams, settings: PinchPlanSettings, k_pos: np.ndarray,
                    k_rot: np.ndarray) -> str:
    """"" if some pinch the planner could take (every crossing its families try, the level pinch
    and, with `cradle_fallback`, the cradle pinches) has a `window_bound` worth attempting (at
    `BOUND_SLACK`); else why not, from the widest bound. The first such pinch ends the search."""
    spec = scene.config.knife
    height = float(k_pos[2] - scene.config.board.top_z)
    _, on_spine = palm_rotation_for(k_rot)
    lowerings = [None]
    if settings.cradle_fallback and spec.handle.shape != "box":
        lowerings += [(np.radians(a), np.radians(b)) for a, b in CRADLE_LOWERING_DEG]
    best: tuple[float, str] | None = None
    for fraction in planned_crossings(settings):
        behind = fraction * spec.handle.length
        for lower in lowerings:
            pinch = (level_pinch(spec, k_rot, height, behind, on_spine) if lower is None
                     else cradle_pinch(spec, k_rot, height, behind, on_spine, lower))
            w = window_bound(scene, params, settings, k_pos, k_rot, pinch)
            ratio = w.f_max / w.f_min if w.feasible else 0.0
            if ratio >= BOUND_SLACK * MIN_WINDOW_RATIO:
                return ""
            if best is None or ratio > best[0]:
                what = "level" if lower is None else f"cradled {np.degrees(lower[0]):g}°/{np.degrees(lower[1]):g}°"
                why = w.reason if not w.feasible else (f"its window {w.f_min:.3g}-{w.f_max:.3g} N is narrower than "
                                                         f"the thumb force's tracking error (a factor {MIN_WINDOW_RATIO:g})")
                best = (ratio, f"ℓ {1000 * behind:.0f} mm behind the heel, {what}: {why}")
    return f"no pinch of the handle leaves a squeeze window (the widest even on the shortest pivot: {best[1]})"


def planned_crossings(settings: PinchPlanSettings) -> tuple[float, ...]:
    """Every crossing of ℓ (a fraction of the handle behind the heel) the plan may try, in order."""
    if settings.behind_heel_fraction is not None:
        return (settings.behind_heel_fraction,)
    tries = [settings.plan_options] if settings.plan_options is not None else [
        PINCH_FAMILIES[name] for name in settings.pinch_families]
    found: list[float] = []
    for keywords in tries:
        for fraction in keywords.get("candidates", BEHIND_HEEL_CANDIDATES):
            if fraction not in found:
                found.append(fraction)
    return tuple(found)


def squeeze_of(window: SqueezeWindow, requested: float | None = None) -> float:
    """The squeeze to pivot with [N]: `requested` if given (the window is then not asked), else
    the window's choice (`choose_squeeze`) when it is `attemptable`.

    Raises:
        SqueezeRefusal: no squeeze was requested and the window is empty or narrower than
            MIN_WINDOW_RATIO (the message says which bound closed it, or how wide it is).
    """
    if requested is not None:
        return float(requested)
    if attemptable(window):
        return choose_squeeze(window)
    raise SqueezeRefusal(window.reason if not window.feasible else (
        f"the squeeze window {window.f_min:.3g}-{window.f_max:.3g} N is narrower than the thumb "
        f"force's tracking error (it must span a factor {MIN_WINDOW_RATIO:g})"))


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


__all__ = [
    "CRADLE_LOWERING_DEG",
    "BOUND_SAMPLES",
    "BOUND_SLACK",
    "MIN_WINDOW_RATIO",
    "PinchPlan",
    "PinchPlanSettings",
    "SqueezeRefusal",
    "attemptable",
    "cradle_fallback",
    "edge_margin",
    "fingertip_points",
    "plan_one_pinch",
    "plan_pinch",
    "planned_crossings",
    "squeeze_of",
    "window_bound",
    "window_prospect",
]
