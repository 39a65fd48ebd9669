"""The pinch, planned whole before anything moves: posture, pivot path, squeeze window, strength.

Phase 1 plans once, at the end of the settle, from the knife's pose K0 as vision sees it and the
robot's posture. A cheap bound refuses first where no contacts on the handle leave a squeeze
window worth attempting (`window_prospect`). The pinch is then taken from the fixed pinch
families of `grasp_plan`, with their "cradle" fallback (`CRADLE_LOWERING_DEG`), or, where no
pinch of theirs passes the kinematic checks, searched (`pinch_search`: the design that leaves
both phases the most margin; `PinchPlanSettings.pinch_families`), with its postures, the point
it pivots about and its path (`pivot_point`, `pivot_path`), the squeeze window of that path
(II-D) bounded by what the fingers' motors can press (`pinch_window`), and the squeeze inside
it. A refusal (`GraspPlanError`, `SqueezeRefusal`) is a
verdict on the strategy, made before the robot moves.

Everything here reads a model of the world (the compiled scene, the motors' map), never the
live simulation, so it runs, and is tested, without stepping.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation
from scipy.stats import qmc

from knifegrip.geometry import Pinch
from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.mechanics.pinch_strength import PinchStrength
from knifegrip.mechanics.squeeze_window import SqueezeWindow, choose_squeeze
from knifegrip.planning.grasp_plan import (BEHIND_HEEL_CANDIDATES, LINE_IN_PALM, PINCH_FAMILIES, POINT_IN_PALM,
                                           GraspPlan, GraspPlanError, PostureSeeds, palm_rotation_for,
                                           plan_grasp_in_families, with_approach)
from knifegrip.planning.handle_pinch import cradle_pinch, level_pinch
from knifegrip.planning.pinch_design import DESIGN_BOUNDS, PinchDesign, design_pinch
from knifegrip.planning.pinch_margins import MIN_WINDOW_RATIO
from knifegrip.planning.pinch_search import PinchSearch
from knifegrip.planning.pinch_settings import SEARCH, PinchPlanSettings
from knifegrip.planning.pinch_window import (BOUND_SAMPLES, PinchBound, PivotWindow, SqueezeRefusal, attemptable,
                                             edge_margin, fingertip_points, pinch_window, window_bound)
from knifegrip.planning.pivot_path import PivotPath
from knifegrip.world.fingertip import FingertipPoint
from knifegrip.world.motors import ActuatorMap
from knifegrip.world.scene import Scene

CRADLE_LOWERING_DEG: tuple[tuple[float, float], ...] = tuple(
    (spine, edge) for spine in (0.0, 4.0, 8.0) for edge in (4.0, 6.0, 8.0, 10.0))
"""(d_spine, d_edge) [deg]: how far down the handle's section the fixed families' cradle fallback
moves the spine-side and edge-side contacts from the level pinch (`handle_pinch.cradle_pinch`)."""
CRADLE_PALM_ROLLS_DEG: tuple[float, ...] = (0.0, -10.0, 10.0)
"""Rolls of the "palm" family's palm about ℓ [deg] its cradle pinches are also planned at. Lowering
the contacts on the handle's section turns the pinch line's normals; rolling the palm about ℓ is the
other way to turn the hand about the handle, and moves where the pivot meets the palm (ψ) and the
window with it. Steps of the cradle's own order (4-10 deg); the widest window decides among them.
The chef at mu = 0.5: at no roll its palm cradles' windows are at most 1.11 wide (not attempted);
at -10 deg, the spine at 0 and the edge 6 deg lower, 4.28-7.42 N at psi 30.7 deg."""
BOUND_SLACK = 0.98
"""A window bound counts as worth planning from `BOUND_SLACK` × `MIN_WINDOW_RATIO` on: it covers
the bound's sampling (`BOUND_SAMPLES`) and the shortest pivot's other timing, so that no pinch the
full plan would attempt is refused by its bound."""
PROSPECT_SAMPLES = 32
"""Sobol points of the contacts' placement (crossing and section angles) at which `window_prospect`
bounds the window when the pinch is searched, besides the level pinches at the box's ends."""


@dataclass(frozen=True)
class PinchPlan:
    """A planned pinch with its pivot and squeeze window, before anything moves."""

    plan: GraspPlan
    psi: float
    """The pivot's planned turn K1 -> K2, past the first touch by `psi_overshoot_deg` [rad]."""
    pivot: PivotWindow
    """The pivot `pinch_window` (or the search) found for `plan` at `psi`, and its window."""

    @property
    def point_k(self) -> np.ndarray:
        """The point the knife pivots about, knife frame [m]."""
        return self.pivot.point_k

    @property
    def path(self) -> PivotPath:
        return self.pivot.path

    @property
    def phi(self) -> float:
        """The tilt K0 -> K1 of the chosen pivot point [rad]."""
        return self.pivot.phi

    @property
    def window(self) -> SqueezeWindow:
        return self.pivot.window

    @property
    def strength(self) -> PinchStrength:
        return self.pivot.strength

    @property
    def thumb(self) -> FingertipPoint:
        return self.pivot.thumb

    @property
    def index(self) -> FingertipPoint:
        return self.pivot.index


def _planned_psi(plan: GraspPlan, settings: PinchPlanSettings) -> float:
    """The pivot's planned turn: the handle's first touch of the hand, past it by the overshoot [rad]."""
    return plan.geometry.psi + np.radians(settings.psi_overshoot_deg)


def plan_pinch(scene: Scene, motors: ActuatorMap, params: ContactForceParams, settings: PinchPlanSettings,
               k_pos: np.ndarray, k_rot: np.ndarray, home_qpos: np.ndarray, arm_q: np.ndarray) -> PinchPlan:
    """The pinch phase 1 attempts for a knife seen at (k_pos [m], k_rot): the fixed families'
    level pinch, or, where its window is not `attemptable` and `settings.cradle_fallback`, the
    best cradle pinch if one is; where no pinch of the families before `SEARCH` in
    `settings.pinch_families` passes the kinematic checks, the searched pinch (`pinch_search`), and
    where the search refuses, the families after it; with `pinch_families` (`SEARCH`,) the searched
    pinch alone.

    Args:
        motors: the robot's motors (their ranges bound the squeeze).
        params: the knife and contact constants of eq. (3), kappa included.
        home_qpos: the simulation's qpos the robot starts from (the knife's entries unused).
        arm_q: the arm's joint angles there [rad].

    Raises:
        SqueezeRefusal: no pinch the planner could take has a window worth attempting, found
            before any posture is solved (`window_prospect`, with `settings.window_first`), or the
            search's best pinch is held back by its window.
        GraspPlanError: no pinch passes the planner's kinematic checks (the search: the binding
            margin of its best pinch is a kinematic one); after a search, the message gives the
            fixed families' failures, then the search's.
    """
    if settings.window_first:
        why = window_prospect(scene, params, settings, k_pos, k_rot)
        if why:
            raise SqueezeRefusal(why)
    if settings.searched:
        plan, pivot, _ = PinchSearch(scene, motors, params, settings, k_pos, k_rot, home_qpos, arm_q).plan()
        return PinchPlan(plan, _planned_psi(plan, settings), pivot)
    before, after = _around_search(settings.pinch_families)
    try:
        if not before:
            raise GraspPlanError("the search comes first.")
        planned = plan_one_pinch(scene, motors, params, replace(settings, pinch_families=before), k_pos, k_rot,
                                 home_qpos, arm_q)
    except GraspPlanError as exc:
        if not settings.search_fallback:
            raise
        try:
            return plan_pinch(scene, motors, params, replace(settings, pinch_families=(SEARCH,), window_first=False),
                              k_pos, k_rot, home_qpos, arm_q)
        except (GraspPlanError, SqueezeRefusal) as searched:
            if not after:
                raise type(searched)(f"{exc} Nor the search: {searched}") from exc
            try:  # the families after the search
                planned = plan_one_pinch(scene, motors, params, replace(settings, pinch_families=after), k_pos,
                                         k_rot, home_qpos, arm_q)
            except GraspPlanError as last:
                raise GraspPlanError(f"{exc} Nor the search: {str(searched).rstrip('.')}. Nor {last}") from exc
    if settings.cradle_fallback and not attemptable(planned.window):
        # The level pinch leaves no squeeze window: try pinches lower on the section.
        planned = cradle_fallback(scene, motors, params, settings, k_pos, k_rot, home_qpos, arm_q) or planned
    return planned


def plan_one_pinch(scene: Scene, motors: ActuatorMap, params: ContactForceParams, settings: PinchPlanSettings,
                   k_pos: np.ndarray, k_rot: np.ndarray, home_qpos: np.ndarray, arm_q: np.ndarray,
                   cradle: tuple[float, float] | None = None, approach: bool = True,
                   seeds: PostureSeeds | None = None,
                   crossing_worth: Callable[[float], bool] | None = None) -> PinchPlan:
    """The pinch of the fixed families, its pivot path and squeeze window for a knife seen at
    (k_pos, k_rot): the level pinch, or with `cradle` (d_spine, d_edge) [rad] a cradle pinch;
    `approach=False`: without the approach postures; `seeds`: the posture solves' starts;
    `crossing_worth`: which crossings may be planned (`plan_grasp`).

    Raises:
        GraspPlanError: no pinch passes the planner's kinematic checks.
    """
    families = tuple(f for f in settings.pinch_families if f != SEARCH) or ("palm",)
    plan = plan_grasp_in_families(
        scene, k_pos, k_rot, home_qpos, arm_q, families, behind_heel_fraction=settings.behind_heel_fraction,
        options=None if settings.plan_options is None else dict(settings.plan_options), cradle=cradle,
        approach=approach, seeds=seeds, crossing_worth=crossing_worth)
    # Drive the pivot a little past the first touch so the handle seats on the hand.
    psi = _planned_psi(plan, settings)
    pivot = pinch_window(scene, motors, params, settings, k_pos, k_rot, home_qpos, plan.pinch, plan.grasp, psi)
    return PinchPlan(plan, psi, pivot)


def _around_search(families: tuple[str, ...]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The fixed families tried before the search and those tried after it, in `families`' order
    (without the search: all before, none after)."""
    if SEARCH not in families:
        return families, ()
    i = families.index(SEARCH)
    return families[:i], families[i + 1:]


def cradle_fallback(scene: Scene, motors: ActuatorMap, params: ContactForceParams, settings: PinchPlanSettings,
                    k_pos: np.ndarray, k_rot: np.ndarray, home_qpos: np.ndarray,
                    arm_q: np.ndarray) -> PinchPlan | None:
    """The fixed families' cradle pinch with the widest attemptable squeeze window, "palm" family
    first; None when no cradle pinch plans one (or the handle is a box: its pairs are already
    antipodal).

    The width is F_max / F_min: the squeeze, their geometric mean, then has the same ratio to
    spare on both sides. The pairs are planned without their approach postures; those of the best
    pair are solved last, and a pair whose approach does not converge gives way to the next best.
    Each pair's posture solves start from the nearest solved pair's postures (`PostureSeeds`), a few
    degrees away on the handle's section or in the palm's roll. A pair is planned only at the
    crossings where its pinch's window bound is worth planning (`bound_worth_planning`): at the
    others no posture could leave an attemptable window, so the first crossing that passes the
    kinematic checks among the rest is taken."""
    if scene.config.knife.handle.shape == "box":
        return None
    found: list[PinchPlan] = []
    seeds = PostureSeeds()
    worth = _CradleBounds(scene, params, settings, k_pos, k_rot)
    for rolled, family in _cradle_families(settings):
        for spine, edge in CRADLE_LOWERING_DEG:
            lowering = (np.radians(spine), np.radians(edge))
            try:
                candidate = plan_one_pinch(scene, motors, params, rolled, k_pos, k_rot, home_qpos, arm_q,
                                           cradle=lowering, approach=False, seeds=seeds,
                                           crossing_worth=lambda fraction, at=lowering: worth.at(fraction, at))
            except GraspPlanError:
                continue
            if attemptable(candidate.window):
                found.append(candidate if family is None else replace(candidate, plan=replace(candidate.plan,
                                                                                               family=family)))
    # sorted() is stable: among equal widths the first pair, as max() would take
    for candidate in sorted(found, key=lambda c: (c.plan.family == "palm", c.window.f_max / c.window.f_min), reverse=True):
        try:
            return replace(candidate, plan=with_approach(scene, candidate.plan, k_pos, k_rot, home_qpos))
        except GraspPlanError:
            continue
    return None


class _CradleBounds:
    """Whether a cradle pinch's window bound is worth planning, per (crossing, lowering), each
    bounded once: the bound does not depend on the palm's roll."""

    def __init__(self, scene: Scene, params: ContactForceParams, settings: PinchPlanSettings, k_pos: np.ndarray,
                 k_rot: np.ndarray) -> None:
        self._args = (scene, params, settings, k_pos, k_rot)
        self._height = float(k_pos[2] - scene.config.board.top_z)
        self._on_spine = palm_rotation_for(k_rot)[1]
        self._known: dict[tuple[float, float, float], bool] = {}

    def at(self, fraction: float, lowering: tuple[float, float]) -> bool:
        """Whether the cradle pinch `lowering` (d_spine, d_edge) [rad] with ℓ `fraction` of the
        handle behind the heel is worth planning."""
        key = (fraction, *lowering)
        if key not in self._known:
            scene, _, _, _, k_rot = self._args
            spec = scene.config.knife
            pinch = cradle_pinch(spec, k_rot, self._height, fraction * spec.handle.length, self._on_spine, lowering)
            self._known[key] = bound_worth_planning(*self._args, pinch)
        return self._known[key]


def bound_worth_planning(scene: Scene, params: ContactForceParams, settings: PinchPlanSettings, k_pos: np.ndarray,
                         k_rot: np.ndarray, pinch: Pinch) -> bool:
    """Whether `pinch`'s `window_bound` is worth planning (at `BOUND_SLACK` × `MIN_WINDOW_RATIO`),
    its paper bound asked first: the bound contains the window of every posture that holds the pinch."""
    wanted = BOUND_SLACK * MIN_WINDOW_RATIO
    bound = PinchBound(scene, params, settings, k_pos, k_rot, pinch)
    lo, hi = bound.paper()
    return hi >= wanted * lo and _bounded(bound)[0] >= wanted


def _cradle_families(settings: PinchPlanSettings) -> list[tuple[PinchPlanSettings, str | None]]:
    """The settings the cradle fallback plans with, each with the family name its plans carry
    (None: their own): `settings` itself, then the "palm" family at each other roll of
    `CRADLE_PALM_ROLLS_DEG` where the settings plan the fixed families with "palm" among them."""
    out: list[tuple[PinchPlanSettings, str | None]] = [(settings, None)]
    if settings.plan_options is not None or "palm" not in settings.pinch_families:
        return out
    line = LINE_IN_PALM / np.linalg.norm(LINE_IN_PALM)
    for roll in CRADLE_PALM_ROLLS_DEG:
        if roll != 0.0:
            point = Rotation.from_rotvec(line * np.radians(roll)).apply(POINT_IN_PALM)
            out.append((replace(settings, plan_options={"point_in_palm": point}), "palm"))
    return out


def window_prospect(scene: Scene, params: ContactForceParams, settings: PinchPlanSettings, k_pos: np.ndarray,
                    k_rot: np.ndarray) -> str:
    """"" if some pinch the planner could take has a `window_bound` worth attempting (at
    `BOUND_SLACK`); else why not, from the widest bound. The first such pinch ends the search.

    The pinches bounded: those the search may take (the level pinch at both ends of the
    crossing's range and `PROSPECT_SAMPLES` Sobol points of the crossing and the section angles:
    the bound does not depend on the palm's orientation), or every crossing the fixed families
    try, level and, with `cradle_fallback`, cradled. A pinch whose paper bounds alone
    (`paper_bound`, without the creep bound, which only narrows the window) leave too narrow a
    window gets its full bound only when it could still be the widest: the answer and the reason
    are those of every pinch's full bound, at a fraction of the cost."""
    wanted = BOUND_SLACK * MIN_WINDOW_RATIO
    best: tuple[float, int, str] | None = None  # (ratio, order, why) of the widest full bound so far
    narrow = []  # (paper ratio, order, pinch, description) of the pinches not bounded in full yet

    def widest(ratio: float, order: int) -> bool:
        return best is None or ratio > best[0] or (ratio == best[0] and order < best[1])

    for order, (behind, pinch, what) in enumerate(
            prospect_pinches(scene, settings, k_rot, float(k_pos[2] - scene.config.board.top_z))):
        where = f"ℓ {1000 * behind:.0f} mm behind the heel, {what}"
        bound = PinchBound(scene, params, settings, k_pos, k_rot, pinch)
        lo, hi = bound.paper()
        if not hi >= wanted * lo:
            narrow.append((hi / lo if lo < hi else 0.0, order, bound, where))
            continue
        ratio, why = _bounded(bound)
        if ratio >= wanted:
            return ""
        if widest(ratio, order):
            best = (ratio, order, f"{where}: {why}")
    for paper, order, bound, where in sorted(narrow, key=lambda n: (-n[0], n[1])):
        if not widest(paper, order):  # its full bound is no wider than its paper bound
            break
        ratio, why = _bounded(bound)
        if widest(ratio, order):
            best = (ratio, order, f"{where}: {why}")
    return f"no pinch of the handle leaves a squeeze window (the widest even on the shortest pivot: {best[2]})"


def _bounded(bound: PinchBound) -> tuple[float, str]:
    """(F_max / F_min of the pinch's window bound (`PinchBound.window`), 0 if empty; why it is not attemptable)."""
    w = bound.window()
    ratio = w.f_max / w.f_min if w.feasible else 0.0
    why = w.reason if not w.feasible else (f"its window {w.f_min:.3g}-{w.f_max:.3g} N is narrower than "
                                           f"the thumb force's tracking error (a factor {MIN_WINDOW_RATIO:g})")
    return ratio, why


def prospect_pinches(scene: Scene, settings: PinchPlanSettings, k_rot: np.ndarray, height: float):
    """(ℓ's distance behind the heel [m], pinch, its description) of every pinch `window_prospect`
    bounds, in order (see there)."""
    spec = scene.config.knife
    _, on_spine = palm_rotation_for(k_rot)
    if not settings.searched:
        yield from fixed_pinches(settings, spec, k_rot, height, on_spine)
    if settings.searched or settings.search_fallback:
        lo, hi = DESIGN_BOUNDS[3] if settings.behind_heel_fraction is None else (settings.behind_heel_fraction,) * 2
        for fraction in dict.fromkeys((lo, hi)):
            design = PinchDesign(crossing=float(fraction))
            yield design.crossing * spec.handle.length, design_pinch(spec, k_rot, height, design, on_spine), "level"
        box = DESIGN_BOUNDS[[3, 4, 5]].copy()
        box[0] = (lo, hi)
        for u in qmc.Sobol(3, scramble=True, seed=settings.search_seed).random(PROSPECT_SAMPLES):
            x = box[:, 0] + u * (box[:, 1] - box[:, 0])
            design = PinchDesign(crossing=float(x[0]), spine_lowering=float(x[1]), edge_lowering=float(x[2]))
            what = f"cradled {np.degrees(x[1]):.1f}°/{np.degrees(x[2]):.1f}°"
            yield design.crossing * spec.handle.length, design_pinch(spec, k_rot, height, design, on_spine), what


def fixed_pinches(settings: PinchPlanSettings, spec, k_rot: np.ndarray, height: float, on_spine: bool):
    """The pinches of `prospect_pinches` the fixed families may take: every crossing, level and,
    with `cradle_fallback`, cradled."""
    lowerings = [None]
    if settings.cradle_fallback and spec.handle.shape != "box":
        lowerings += [(np.radians(a), np.radians(b)) for a, b in CRADLE_LOWERING_DEG]
    for fraction in planned_crossings(settings):
        behind = fraction * spec.handle.length
        for lower in lowerings:
            if lower is None:
                yield behind, level_pinch(spec, k_rot, height, behind, on_spine), "level"
            else:
                what = f"cradled {np.degrees(lower[0]):g}°/{np.degrees(lower[1]):g}°"
                yield behind, cradle_pinch(spec, k_rot, height, behind, on_spine, lower), what


def planned_crossings(settings: PinchPlanSettings) -> tuple[float, ...]:
    """Every crossing of ℓ (a fraction of the handle behind the heel) the fixed families may try, in order."""
    if settings.behind_heel_fraction is not None:
        return (settings.behind_heel_fraction,)
    tries = [settings.plan_options] if settings.plan_options is not None else [
        PINCH_FAMILIES[name] for name in settings.pinch_families if name != SEARCH]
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


__all__ = [
    "CRADLE_LOWERING_DEG",
    "BOUND_SAMPLES",
    "BOUND_SLACK",
    "MIN_WINDOW_RATIO",
    "PROSPECT_SAMPLES",
    "prospect_pinches",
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
