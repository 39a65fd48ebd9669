"""Choosing the pinch (paper II-B, and grasp_findings.md): where, in which hand posture, and why.

The pinch decides both phases. The rule, in order:

1. **Knife orientation in the hand** (a pinch *family*). The palm faces the board, the
   antipodal line ℓ runs roughly along the fingers and the knife lies across the palm with its
   point toward the thumb side. By default ("palm", docs/palm_pinch_search.md) ℓ is the finger
   axis turned 15° toward the little finger and tilted 10° toward the back of the hand, the
   knife 15° toward the fingertips, and ℓ crosses the handle near the bolster: the pivot then
   ends with the butt on the palm or its little-finger edge and the handle across fingers 3-5,
   where phase 2 wraps them and the palm around it. The earlier family ("fingers", ℓ ≈ (0.37,
   0.06, 0.93), knife ≈ (0.93, 0.04, −0.37), grasp_findings.md) ends with the handle under the
   proximal phalanges, 21-35 mm from the palm. The thumb takes whichever side of the handle
   keeps the palm facing down for the resting face.
2. **Section angle.** Pointed knives rest rolled onto their edge, which lowers the handle's
   edge side; an antipodal pair across the height would put the lower fingertip into the
   board. The contacts are the two opposite points of the handle's section (central symmetry
   keeps n1 = −n2) at the section angle that maximises the smaller fingertip-board clearance.
   That leaves the low fingertip's contact above the section's widest line: the squeeze leans
   ℓ off the normals, and its couple and the knife's weight load that fingertip tangentially.
   Where that pinch has no squeeze window (phase 1 asks for it, `cradle_pinch`), both
   contacts are moved down the section ("cradle"), each by its own angle, the board clearance
   the same `MIN_BOARD_CLEARANCE`.
3. **Where ℓ crosses the handle.** Candidates behind the heel are tried in order; the first
   whose posture converges, clears the knife and board, pivots freely to a stop on the hand
   at a ψ in `PSI_RANGE`, and lets every finger 3-5 reach the handle there, is taken.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from knifegrip.errors import KnifegripError
from knifegrip.geometry import Pinch, handle_end
from knifegrip.planning.handle_pinch import cradle_pinch, fingertip_clearance, level_pinch
from knifegrip.planning.pivot_geometry import PSI_TOLERANCE, PivotGeometry, PivotGeometryChecker
from knifegrip.planning.placement import (NOMINAL_FINGERS, PLACEMENT_JOINTS, POSITION_TOLERANCE, Placement,
                                         PlacementSolver)
from knifegrip.world.scene import Scene

LINE_IN_PALM = np.array([-0.2549, 0.1736, 0.9513])
"""Thumb-to-index direction of ℓ in the palm frame ("palm" family, docs/palm_pinch_search.md:
its B20, the one of 40 variants whose phase 1 passed on all seven built-in knives)."""
POINT_IN_PALM = np.array([0.9659, 0.0, 0.2588])
"""The knife's axis (butt to point) in the palm frame."""
BEHIND_HEEL_CANDIDATES = (0.20, 0.15, 0.25, 0.35)
"""Where ℓ may cross the handle, as fractions of the handle's length behind the heel: near the
bolster, so that enough handle lies behind the pinch to reach the palm."""

FINGERS_LINE_IN_PALM = np.array([0.37, 0.06, 0.93])
"""ℓ of the "fingers" family (grasp_findings.md's best kinematic candidate; the first default)."""
FINGERS_POINT_IN_PALM = np.array([0.93, 0.04, -0.37])
FINGERS_CANDIDATES = (0.35, 0.30, 0.40, 0.25, 0.45, 0.20, 0.50)
PSI_RANGE = (np.radians(25.0), np.radians(75.0))
MIN_KNIFE_CLEARANCE = 0.005
"""Non-pinching hand links to the knife at the pinch [m] (findings: 1.9 mm touched under torsion)."""
MIN_BOARD_CLEARANCE = 0.0005
"""Hand to board at the pinch [m], for every pinch: above the arm's tracking error at the pinch
(0.2 mm, pivot_findings.md). The hand collides with the board, so a closer pinch is not
unphysical, only a touch the close could turn into a push. A cradle pinch passed both phases at
0.64 mm (chef, μ = 0.5), and 2 mm refused slim handles (15-16 mm thick, 22 mm for box ones)
whose fingertips clear the board by 0.5-2 mm (docs/decisions.md)."""
PATH_CLEARANCE = 0.0
"""Least gap [m] between the hand and the knife along the joint moves to the pre-grasp, in the
planner's model (`_path_problem`): a move that touches it there would shove the knife. No margin
is added, because none is known to be right: a utility descent the model passed 2.2 mm from the
handle still touched it (the cause is not found; the hand followed its joint move to about
0.5 mm at the fingertips), while 5 mm, the pinch's own knife clearance, rejected descents that
ran clean (2.7-3.9 mm, random knives) and lost three whole episodes."""
MAX_PSI_SPREAD = np.radians(4.5)
"""Largest pivot angle over which the handle may close the last PSI_TOLERANCE (2 mm) before its
first touch, i.e. the approach must close at least 0.44 mm per degree: with the knife's pose
known to ~1.3 mm during the pivot (creep, sway), a slower, grazing approach puts the real touch
more than the allowed 3° from ψ (cleaver on the ring finger: 0.3 mm/°, touched 6.4° early)."""
MIN_REACH = 0.003
"""Each of fingers 3-5 must be able to press this deep into the handle at ψ [m]."""
BACKOFF = 0.012
"""Pre-grasp: fingertips this far outside the handle along the contact normals [m]."""
LIFT = 0.06
"""Above-grasp: hand this far above the pre-grasp [m]."""


PINCH_FAMILIES: dict[str, dict] = {
    "palm": {},
    "fingers": {"line_in_palm": FINGERS_LINE_IN_PALM, "point_in_palm": FINGERS_POINT_IN_PALM,
                "candidates": FINGERS_CANDIDATES},
}
"""`plan_grasp` keywords of each named pinch family (module docstring, rule 1); "palm" is the
planner's default."""


class GraspPlanError(KnifegripError):
    """No pinch passes the checks; the message says which check failed for the best one."""


@dataclass(frozen=True)
class GraspPlan:
    """The chosen pinch and the postures that reach it."""

    pinch: Pinch
    """Contacts in the knife frame: p1 the thumb's, p2 the index finger's."""
    thumb_on_spine: bool
    behind_heel: float
    """Where ℓ crosses the handle, behind the heel [m]."""
    grasp: Placement
    pregrasp: Placement | None
    """The approach postures (None from `plan_grasp(approach=False)` until `with_approach`)."""
    above: Placement | None
    geometry: PivotGeometry
    palm_rotation: np.ndarray
    """Requested palm orientation at the pinch (world)."""
    family: str = "palm"
    """The pinch family it was planned in (`PINCH_FAMILIES`), "custom" for explicit keywords,
    "search" for the continuous search (`knifegrip.planning.pinch_search`)."""
    design: dict | None = None
    """The searched pinch's design variables (`PinchDesign.summary`), None for a family's."""
    margins: dict | None = None
    """The searched pinch's normalised margins (`PinchMargins.values`), None for a family's."""

    def summary(self) -> dict:
        out = {
            "behind_heel_m": self.behind_heel,
            "section_angle_deg": float(np.degrees(self.pinch.section_angle)),
            "lean_deg": float(np.degrees(self.pinch.lean)),
            "thumb_on_spine": self.thumb_on_spine,
            "position_residual_m": self.grasp.position_error_m.tolist(),
            "normal_residual_deg": np.degrees(self.grasp.normal_error_rad).tolist(),
            "palm_orientation_error_deg": float(np.degrees(self.grasp.palm_orientation_error_rad)),
            "psi_deg": float(np.degrees(self.geometry.psi)),
            "psi_stop_geom": self.geometry.stop_geom,
            "clearance_m": self.geometry.start_clearance,
            "reach_margin_m": self.geometry.reach_margin,
            "family": self.family,
        }
        if self.pinch.edge_angle is not None:  # a cradle pinch (only then: the default report is pinned)
            out["edge_section_angle_deg"] = float(np.degrees(self.pinch.edge_angle))
        if self.design is not None:
            out["design"] = self.design
        if self.margins is not None:
            out["margins"] = self.margins
        return out


def palm_rotation_for(knife_rot: np.ndarray, line_in_palm: np.ndarray = LINE_IN_PALM,
                      point_in_palm: np.ndarray = POINT_IN_PALM,
                      line_in_knife: np.ndarray | None = None) -> tuple[np.ndarray, bool]:
    """Requested palm orientation for a knife pose, and whether the thumb is on the spine.

    `line_in_palm` (thumb to index) and `point_in_palm` (butt to point) are the pinch family's
    directions in the palm frame; the line is made perpendicular to the knife's axis. By default
    ℓ is taken as the knife's ∓y (the section angle ignored); `line_in_knife`, the pinch's own
    thumb-to-index direction in the knife frame, aligns that instead (the knife's roll in the
    hand then no longer follows its section angle).
    """
    x = np.asarray(point_in_palm, dtype=float) / np.linalg.norm(point_in_palm)
    line = np.asarray(line_in_palm, dtype=float) - x * (x @ line_in_palm)
    line /= np.linalg.norm(line)
    thumb_on_spine = knife_rot[2, 2] >= 0.0  # knife z up: thumb on +y (spine) keeps palm down
    if line_in_knife is None:
        y = -line if thumb_on_spine else line  # knife +y in palm coordinates
        in_palm = np.column_stack([x, y, np.cross(x, y)])  # knife axes in palm coordinates
    else:
        lk = np.asarray(line_in_knife, dtype=float) - np.array([1.0, 0.0, 0.0]) * line_in_knife[0]
        lk /= np.linalg.norm(lk)
        knife_side = np.column_stack([[1.0, 0.0, 0.0], lk, np.cross([1.0, 0.0, 0.0], lk)])
        in_palm = np.column_stack([x, line, np.cross(x, line)]) @ knife_side.T
    return knife_rot @ in_palm.T, thumb_on_spine


def plan_grasp(scene: Scene, knife_pos: np.ndarray, knife_rot: np.ndarray, home_qpos: np.ndarray,
               arm_start: np.ndarray, *, behind_heel_fraction: float | None = None,
               line_in_palm: np.ndarray = LINE_IN_PALM, point_in_palm: np.ndarray = POINT_IN_PALM,
               posture: np.ndarray = NOMINAL_FINGERS, candidates: tuple[float, ...] = BEHIND_HEEL_CANDIDATES,
               max_palm_gap: float | None = None, align_line: bool = False,
               cradle: tuple[float, float] | None = None, approach: bool = True,
               seeds: PostureSeeds | None = None,
               crossing_worth: Callable[[float], bool] | None = None) -> GraspPlan:
    """Search the pinch for a knife lying at (knife_pos, knife_rot); see the module docstring.

    The keywords choose the pinch family (defaults: the current one): ℓ's and the knife's
    directions in the palm frame (`palm_rotation_for`), the nominal wrist/thumb/index posture,
    the ℓ positions tried (fractions of the handle behind the heel) and, if given, the largest
    handle-palm gap at ψ [m] a candidate may leave (`PivotGeometry.palm_gap`; None: not checked).
    `align_line` requests the palm orientation from each candidate's own ℓ (`palm_rotation_for`'s
    `line_in_knife`) rather than from the knife's y axis. `cradle` = (d_spine, d_edge) [rad] plans
    `cradle_pinch`es instead of `level_pinch`es. `approach=False` leaves the pre-grasp and above-grasp postures
    out (two of a plan's three posture solves; `with_approach` adds them): a candidate is then
    taken without knowing whether its approach converges. `seeds`: each ℓ position's posture solve
    starts from the nearest converged posture kept there (`PostureSeeds`) and leaves its own,
    instead of from `arm_start` and the nominal posture. `crossing_worth`: a crossing (its
    fraction) it answers False for is not planned (the caller knows its squeeze window cannot be
    attempted).

    Raises:
        GraspPlanError: no candidate passes, with the best candidate's failure.
    """
    spec = scene.config.knife
    solver = PlacementSolver(scene.model, home_qpos)
    checker = PivotGeometryChecker(scene.model)
    palm_rot, on_spine = palm_rotation_for(knife_rot, line_in_palm, point_in_palm)
    height = float(knife_pos[2] - scene.config.board.top_z)
    fractions = tuple(candidates) if behind_heel_fraction is None else (behind_heel_fraction,)
    failures: list[str] = []
    for fraction in fractions:
        behind = fraction * spec.handle.length
        if cradle is None:
            pinch = level_pinch(spec, knife_rot, height, behind, on_spine)
        else:
            pinch = cradle_pinch(spec, knife_rot, height, behind, on_spine, cradle)
        if align_line:
            palm_rot, _ = palm_rotation_for(knife_rot, line_in_palm, point_in_palm, pinch.p2 - pinch.p1)
        where = f"ℓ {1000 * behind:.0f} mm behind the heel"
        if crossing_worth is not None and not crossing_worth(fraction):
            failures.append(f"{where}: its squeeze window's bound is too narrow to attempt")
            continue
        tips = fingertip_clearance(pinch, knife_rot, height)
        if tips + POSITION_TOLERANCE < MIN_BOARD_CLEARANCE:  # no posture can pass the board check: none solved
            failures.append(f"{where}: the fingertips on the contacts come within {1000 * tips:.2f} mm of the board "
                            f"({1000 * MIN_BOARD_CLEARANCE:g} mm needed)")
            continue
        targets = world_targets(pinch, knife_pos, knife_rot)
        start = arm_start
        if seeds is not None:
            key = (fraction, *(np.asarray(a, dtype=float).tobytes() for a in (line_in_palm, posture)))
            at = np.r_[point_in_palm, (0.0, 0.0) if cradle is None else cradle]
            start = seeds.start(key, at, arm_start)
        grasp = solver.solve(targets, palm_rot, start, posture=posture)
        if seeds is not None and grasp.converged:
            seeds.keep(key, at, grasp)
        if not grasp.converged:
            failures.append(f"{where}: the posture does not reach the contacts "
                            f"({1000 * grasp.position_error_m.max():.2f} mm, {np.degrees(grasp.normal_error_rad.max()):.2f}°)")
            continue
        qpos = placement_qpos(scene, home_qpos, grasp)
        clearance = checker.start_clearance(qpos, knife_pos, knife_rot)
        problem = _clearance_problem(clearance)  # most failures: the pivot is not swept for them
        if problem:
            failures.append(f"{where}: {problem}")
            continue
        geometry = checker.check(qpos, knife_pos, knife_rot, targets[0][0], targets[1][0], handle_end(spec),
                                 clearance=clearance)
        problem = _problem(geometry, max_palm_gap)
        if problem:
            failures.append(f"{where}: {problem}")
            continue
        plan = GraspPlan(pinch=pinch, thumb_on_spine=on_spine, behind_heel=behind, grasp=grasp,
                         pregrasp=None, above=None, geometry=geometry, palm_rotation=palm_rot)
        if not approach:
            return plan
        postures = _approach(solver, targets, palm_rot, grasp)
        if postures is None:
            failures.append(f"{where}: the approach postures do not converge")
            continue
        problem = _path_problem(scene, checker, home_qpos, *postures, knife_pos, knife_rot)
        if problem:
            failures.append(f"{where}: {problem}")
            continue
        return replace(plan, pregrasp=postures[0], above=postures[1])
    raise GraspPlanError("no pinch passes the kinematic checks: " + "; ".join(failures) + ".")


class PostureSeeds:
    """Solved pinch postures to start the next solve of a neighbouring pinch from (`plan_grasp`'s
    `seeds`): the cradle fallback plans a dozen pinches that differ by a few degrees on the handle's
    section or in the palm's roll, and a cold posture solve crawls along the shallow valley the arm's
    redundancy leaves (800-1700 evaluations where a neighbour's posture converges in 20-400, to the
    same optimum within about 1e-6 rad; where the arm has a second branch of equal cost, a warm start
    can end on the other, a posture as valid as the cold one). A pinch is found by its family's key (ℓ position, ℓ in the palm, nominal
    posture) and placed by its coordinates (the palm's point direction and the cradle's lowering,
    both in radians); its start is the nearest kept posture of its key."""

    def __init__(self) -> None:
        self._kept: dict[tuple, list[tuple[np.ndarray, np.ndarray]]] = {}

    def start(self, key: tuple, at: np.ndarray, cold: np.ndarray) -> np.ndarray:
        """The solve's start for the pinch `key` at coordinates `at`: the nearest kept posture
        (20 values), else `cold`."""
        kept = self._kept.get(key)
        if not kept:
            return cold
        return min(kept, key=lambda item: float(np.linalg.norm(item[0] - at)))[1]

    def keep(self, key: tuple, at: np.ndarray, grasp: Placement) -> None:
        """`grasp`, the posture of the pinch `key` at coordinates `at`, as a start of later solves."""
        self._kept.setdefault(key, []).append((at, grasp.variables()))


def with_approach(scene: Scene, plan: GraspPlan, knife_pos: np.ndarray, knife_rot: np.ndarray,
                  home_qpos: np.ndarray, *, at_palm: bool = False,
                  checker: PivotGeometryChecker | None = None) -> GraspPlan:
    """`plan` (from `plan_grasp(approach=False)` for the knife at (knife_pos, knife_rot)) with its
    pre-grasp and above-grasp postures, the ones `plan_grasp` would have solved. `checker`: the
    caller's `PivotGeometryChecker` of `scene`, if it has one (else one is built).

    Raises:
        GraspPlanError: they do not converge, or the moves to them would touch the knife.
    """
    targets = world_targets(plan.pinch, knife_pos, knife_rot)
    postures = _approach(PlacementSolver(scene.model, home_qpos), targets, plan.palm_rotation, plan.grasp, at_palm)
    where = f"ℓ {1000 * plan.behind_heel:.0f} mm behind the heel"
    if postures is None:
        raise GraspPlanError(f"{where}: the approach postures do not converge")
    checker = checker if checker is not None else PivotGeometryChecker(scene.model)
    problem = _path_problem(scene, checker, home_qpos, *postures, knife_pos, knife_rot)
    if problem:
        raise GraspPlanError(f"{where}: {problem}")
    return replace(plan, pregrasp=postures[0], above=postures[1])


def _path_problem(scene: Scene, checker: PivotGeometryChecker, home_qpos: np.ndarray, pregrasp: Placement,
                  above: Placement, knife_pos: np.ndarray, knife_rot: np.ndarray) -> str:
    """Why the joint moves to the pre-grasp would touch the knife (the approach from `home_qpos`
    to above the knife, the descent to the pre-grasp), or "". The close is not checked here: its
    fingertips move along the contact normals under task-space control, not along a joint move,
    and the pinch posture it ends in keeps `MIN_KNIFE_CLEARANCE` (`_problem`)."""
    q_above, q_pre = (placement_qpos(scene, home_qpos, p) for p in (above, pregrasp))
    for what, start, end in (("approach", home_qpos, q_above), ("descent", q_above, q_pre)):
        gap, geom = checker.path_clearance(start, end, knife_pos, knife_rot)
        if gap < PATH_CLEARANCE:
            return (f"on the {what} to the pinch the hand comes within {1000 * gap:.1f} mm of the knife ({geom}; "
                    f"{1000 * PATH_CLEARANCE:g} mm needed)")
    return ""


def world_targets(pinch: Pinch, knife_pos: np.ndarray, knife_rot: np.ndarray) -> tuple:
    """((p1, n1), (p2, n2)) of `pinch` in the world, for the knife at (knife_pos, knife_rot)."""
    return tuple((knife_pos + knife_rot @ p, knife_rot @ n) for p, n in ((pinch.p1, pinch.n1), (pinch.p2, pinch.n2)))


def _approach(solver: PlacementSolver, targets, palm_rot: np.ndarray, grasp: Placement,
              at_palm: bool = False) -> tuple[Placement, Placement] | None:
    """The pre-grasp (fingertips `BACKOFF` out along the normals) and above-grasp (`LIFT` higher)
    postures from the pinch posture `grasp`; None if either does not converge."""
    pregrasp = _solve_offset(solver, targets, lambda p, n, s: p - s * BACKOFF * n, palm_rot, grasp, at_palm=at_palm)
    back = tuple((p - BACKOFF * n, n) for p, n in targets)
    above = _solve_offset(solver, back, lambda p, n, s: p + np.array([0.0, 0.0, s * LIFT]), palm_rot, pregrasp,
                          at_palm=at_palm)
    return (pregrasp, above) if pregrasp.converged and above.converged else None


def plan_grasp_in_families(scene: Scene, knife_pos: np.ndarray, knife_rot: np.ndarray, home_qpos: np.ndarray,
                           arm_start: np.ndarray, families: tuple[str, ...] = ("palm", "fingers"), *,
                           behind_heel_fraction: float | None = None, options: dict | None = None,
                           cradle: tuple[float, float] | None = None, approach: bool = True,
                           seeds: PostureSeeds | None = None,
                           crossing_worth: Callable[[float], bool] | None = None) -> GraspPlan:
    """`plan_grasp` in each family of `families` in turn (`PINCH_FAMILIES`); the first that
    plans is taken. "palm" first: its pivot ends where phase 2 wraps a power grasp; "fingers"
    fits handles that "palm" cannot (random knives: 11 of 24 had no "palm" pinch). Explicit
    `plan_grasp` keywords (`options`) are one family of their own, "custom", tried alone.
    `cradle`, `approach`, `seeds` and `crossing_worth` are passed to every family's `plan_grasp`.

    Raises:
        GraspPlanError: no family plans, with each family's failures.
    """
    tries = {"custom": options} if options is not None else {name: PINCH_FAMILIES[name] for name in families}
    extra = ({"approach": approach, "seeds": seeds, "crossing_worth": crossing_worth}
             | ({} if cradle is None else {"cradle": cradle}))
    failures = []
    for name, keywords in tries.items():
        try:
            plan = plan_grasp(scene, knife_pos, knife_rot, home_qpos, arm_start,
                              behind_heel_fraction=behind_heel_fraction, **{**keywords, **extra})
        except GraspPlanError as exc:
            failures.append(f"{name} family: {str(exc).removeprefix('no pinch passes the kinematic checks: ').rstrip('.')}")
            continue
        return replace(plan, family=name)
    raise GraspPlanError("no pinch passes the kinematic checks: " + "; ".join(failures) + ".")


def _solve_offset(solver: PlacementSolver, targets, moved, palm_rot: np.ndarray, start: Placement,
                  steps: int = 4, at_palm: bool = False) -> Placement:
    """The posture for the contacts `targets` moved by `moved(p, n, 1)`, started from `start`.

    Solved in one jump first; if that does not converge, by continuation in `steps` equal steps
    (each started from the last): from the pinch posture a 12 mm back-off can land the trust
    region on a joint bound, and whether it does changed with micrometre differences in where
    the knife settled (nakiri, yaw 20°: two of three ℓ candidates refused for it).
    """
    def solve(s: float, x0: Placement) -> Placement:
        moved_targets = tuple((moved(p, n, s), n) for p, n in targets)
        x = x0.variables()
        if at_palm:  # as the searched grasp was solved (`PlacementSolver.solve_at_palm`)
            return solver.solve_at_palm(moved_targets, palm_rot, x, palm_position=x0.palm_position)
        return solver.solve(moved_targets, palm_rot, x)

    result = solve(1.0, start)
    if result.converged:
        return result
    x = start
    for k in range(1, steps + 1):
        x = solve(k / steps, x)
        if not x.converged:
            return result
    return x


def _clearance_problem(clearance: dict[str, float]) -> str:
    """Why the pinch posture's start clearance (`PivotGeometryChecker.start_clearance`) fails, or ""."""
    if clearance["hand-knife"] < MIN_KNIFE_CLEARANCE:
        return (f"a hand link comes within {1000 * clearance['hand-knife']:.2f} mm of the knife "
                f"({1000 * MIN_KNIFE_CLEARANCE:g} mm needed)")
    if clearance["hand-board"] < MIN_BOARD_CLEARANCE:
        return (f"the hand comes within {1000 * clearance['hand-board']:.2f} mm of the board "
                f"({1000 * MIN_BOARD_CLEARANCE:g} mm needed)")
    return ""


def _problem(g: PivotGeometry, max_palm_gap: float | None = None) -> str:
    problem = _clearance_problem(g.start_clearance)
    if problem:
        return problem
    if not np.isfinite(g.psi):
        return "the handle never meets the hand while pivoting"
    if not PSI_RANGE[0] <= g.psi <= PSI_RANGE[1]:
        return f"the pivot stops at ψ = {np.degrees(g.psi):.1f}° on {g.stop_geom}, outside 25-75°"
    if g.psi - g.psi_near > MAX_PSI_SPREAD:
        return (f"the handle grazes {g.stop_geom} (within {1000 * PSI_TOLERANCE:.0f} mm from "
                f"{np.degrees(g.psi_near):.1f}° to {np.degrees(g.psi):.1f}°): where it meets the hand is ill-defined")
    short = {f: m for f, m in g.reach_margin.items() if m < MIN_REACH}
    if short:
        return ("fingers " + ", ".join(f"{f} ({1000 * m:.1f} mm)" for f, m in short.items())
                + f" cannot reach the handle at ψ ({1000 * MIN_REACH:g} mm into it needed)")
    if max_palm_gap is not None and not g.palm_gap <= max_palm_gap:
        return f"the handle ends {1000 * g.palm_gap:.1f} mm from the palm at ψ (at most {1000 * max_palm_gap:.1f} mm)"
    return ""


def placement_qpos(scene: Scene, home_qpos: np.ndarray, placement: Placement) -> np.ndarray:
    """The scene's qpos `home_qpos` with the robot in the posture `placement` (J1 = J2 coupled)."""
    model = scene.model
    qpos = home_qpos.copy()
    for name, value in zip(PLACEMENT_JOINTS, placement.q):
        qpos[model.jnt_qposadr[model.joint(name).id]] = value
    qpos[model.jnt_qposadr[model.joint("rh_FFJ1").id]] = placement.q[15]
    return qpos


__all__ = ["PINCH_FAMILIES", "GraspPlan", "GraspPlanError", "PostureSeeds", "palm_rotation_for", "placement_qpos", "plan_grasp", "plan_grasp_in_families",
           "with_approach", "world_targets"]
