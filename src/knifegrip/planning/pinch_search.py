"""The pinch searched, not chosen from a list: the design that leaves both phases the most margin.

The variables are a `PinchDesign` (the palm's roll about ℓ, ℓ's direction in the palm, where it
crosses the handle, the contacts' section angles) inside `DESIGN_BOUNDS`; a design's value is
the smallest of its normalised margins (`pinch_margins`: posture, board and knife clearance, ψ,
reach of fingers 3-5 and the palm at ψ, the squeeze window within the motors' strength). The
search maximises it:

1. the nominal design (the "palm" pinch) and `SEARCH_SAMPLES` scrambled Sobol points of the box
   (`scipy.stats.qmc`, seeded: the plan is a function of its inputs and the seed);
2. a refinement from the best of them by COBYLA (`scipy.optimize.minimize`): the largest t
   with every margin ≥ t, the smallest margin's epigraph, whose linear models of each margin
   follow the trade between them (a Nelder-Mead on the smallest margin alone stalls on its
   kinks); at most `REFINE_EVALUATIONS` designs;
3. the best designs found, in order, checked in full (the posture solved to convergence, the
   window on `WINDOW_SAMPLES`, the reach on the full grid, the approach postures): the first
   that keeps every margin is the plan.

Each design is cheap enough for that (~30 ms): its posture (`PlacementSolver.solve_at_palm`: the
palm's orientation is the design's, exactly) starts from the nearest design already solved and
stops after `SEARCH_EVALUATIONS`, ψ is found by conservative advancement
(`pivot_geometry`), the reach on `SEARCH_REACH_GRID` (never deeper than the full grid), the
window on `BOUND_SAMPLES`. A refusal names the binding margin of the best design and by how much
it is missed (`PinchMargins.shortfall`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

from knifegrip.geometry import Pinch, handle_end
from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.planning.grasp_plan import GraspPlan, GraspPlanError, placement_qpos, with_approach, world_targets
from knifegrip.planning.pinch_design import (DESIGN_BOUNDS, NOMINAL, PinchDesign, active_variables,
                                             design_palm_rotation, design_pinch)
from knifegrip.planning.pinch_margins import MARGIN_ORDER, PinchMargins, pinch_margins
from knifegrip.planning.pinch_settings import SEARCH, PinchPlanSettings
from knifegrip.planning.pinch_window import (BOUND_SAMPLES, WINDOW_SAMPLES, PivotWindow, SqueezeRefusal,
                                             pinch_window)
from knifegrip.planning.pivot_geometry import REACH_GRID, SEARCH_REACH_GRID, PivotGeometry, PivotGeometryChecker
from knifegrip.planning.placement import MAX_EVALUATIONS, Placement, PlacementSolver
from knifegrip.world.motors import ActuatorMap
from knifegrip.world.scene import Scene

SEARCH_SAMPLES = 8
"""Sobol points of the design box (a power of two, as Sobol sequences balance): with the nominal
design and the refinement, a plan evaluates ~40 designs, ~1.5 s on one core."""
REFINE_EVALUATIONS = 30
"""Designs the COBYLA refinement may evaluate."""
REFINE_STEP = 0.08
"""COBYLA's first step (rhobeg), a fraction of each variable's range: 4° of roll, 1.6° of ℓ's
direction, 3 mm of the crossing on a 120 mm handle, 1° of section angle."""
SEARCH_EVALUATIONS = 300
"""Residual evaluations of a posture solve during the search (a warm start converges in 20-60;
the chosen design is solved to convergence, `placement.MAX_EVALUATIONS`)."""
SEARCH_TOLERANCE = 1e-9
"""Tolerance of the hand's solve during the search (scipy's ftol, xtol, gtol); the chosen design
is solved to 1e-12. At 1e-9 the joints end within 1e-5 rad of the converged posture (8 designs
of the chef), at 1e-7 within 1e-4; a warm start takes 26 evaluations either way."""
FINAL_CANDIDATES = 3
"""Best designs checked in full, in order, before the plan is refused."""


@dataclass(frozen=True)
class Candidate:
    """One evaluated design."""

    design: PinchDesign
    pinch: Pinch
    palm_rotation: np.ndarray
    thumb_on_spine: bool
    grasp: Placement
    geometry: PivotGeometry | None
    """None when the posture does not meet the contacts (nothing further is checked)."""
    pivot: PivotWindow | None
    """None without a ψ."""
    margins: PinchMargins

    @property
    def value(self) -> float:
        return self.margins.smallest()


class PinchSearch:
    """The search of one plan (module docstring): a model of the world, the knife seen at K0."""

    def __init__(self, scene: Scene, motors: ActuatorMap, params: ContactForceParams, settings: PinchPlanSettings,
                 k_pos: np.ndarray, k_rot: np.ndarray, home_qpos: np.ndarray, arm_q: np.ndarray) -> None:
        self.scene, self.motors, self.params, self.settings = scene, motors, params, settings
        self.k_pos, self.k_rot, self.home_qpos, self.arm_q = k_pos, k_rot, home_qpos, np.asarray(arm_q, dtype=float)
        self.spec = scene.config.knife
        self.height = float(k_pos[2] - scene.config.board.top_z)
        self.solver = PlacementSolver(scene.model, home_qpos)
        self.checker = PivotGeometryChecker(scene.model)
        self.active = active_variables(self.spec)
        self.lower, self.upper = DESIGN_BOUNDS[self.active].T
        if settings.behind_heel_fraction is not None:  # the crossing given: not a variable
            self.active = self.active[self.active != 3]
            self.lower, self.upper = DESIGN_BOUNDS[self.active].T
        self.tried: list[tuple[np.ndarray, Candidate]] = []

    # ------------------------------------------------------------------ designs and coordinates

    def design_at(self, u: np.ndarray) -> PinchDesign:
        """The design at unit coordinates `u` of the active variables' box."""
        x = self.nominal().vector()
        x[self.active] = self.lower + np.clip(u, 0.0, 1.0) * (self.upper - self.lower)
        return PinchDesign.from_vector(x)

    def unit(self, design: PinchDesign) -> np.ndarray:
        return (design.vector()[self.active] - self.lower) / (self.upper - self.lower)

    def nominal(self) -> PinchDesign:
        if self.settings.behind_heel_fraction is None:
            return NOMINAL
        return PinchDesign(crossing=self.settings.behind_heel_fraction)

    # ------------------------------------------------------------------ one design

    def evaluate(self, design: PinchDesign, *, full: bool = False, start: Placement | None = None) -> Candidate:
        """The candidate of `design`: its posture (from `start`, else the nearest design solved,
        else the arm's start), geometry and window; `full`: as the plan is checked (module)."""
        palm_rot, on_spine = design_palm_rotation(self.k_rot, design)
        pinch = design_pinch(self.spec, self.k_rot, self.height, design, on_spine)
        targets = world_targets(pinch, self.k_pos, self.k_rot)
        if start is None:
            start = self._nearest_solved(self.unit(design))
        x0 = self.arm_q if start is None else start.variables()
        budget = MAX_EVALUATIONS if full or start is None else SEARCH_EVALUATIONS
        grasp = self.solver.solve_at_palm(targets, palm_rot, x0, max_evaluations=budget,
                                          tolerance=1e-12 if full else SEARCH_TOLERANCE)
        geometry, pivot = None, None
        if grasp.converged:
            qpos = placement_qpos(self.scene, self.home_qpos, grasp)
            geometry = self.checker.check(qpos, self.k_pos, self.k_rot, targets[0][0], targets[1][0],
                                          handle_end(self.spec), reach_grid=REACH_GRID if full else SEARCH_REACH_GRID,
                                          advance=True)
            if np.isfinite(geometry.psi):
                psi = geometry.psi + np.radians(self.settings.psi_overshoot_deg)
                pivot = pinch_window(self.scene, self.motors, self.params, self.settings, self.k_pos, self.k_rot,
                                     self.home_qpos, pinch, grasp, psi, WINDOW_SAMPLES if full else BOUND_SAMPLES)
        margins = pinch_margins(grasp, geometry, None if pivot is None else pivot.window)
        candidate = Candidate(design, pinch, palm_rot, on_spine, grasp, geometry, pivot, margins)
        if not full:
            self.tried.append((self.unit(design), candidate))
        return candidate

    def _nearest_solved(self, u: np.ndarray) -> Placement | None:
        solved = [(float(np.sum((v - u) ** 2)), k) for k, (v, c) in enumerate(self.tried) if c.grasp.converged]
        if not solved:
            return None
        return self.tried[min(solved)[1]][1].grasp

    # ------------------------------------------------------------------ the search

    def explore(self) -> Candidate:
        """Steps 1 and 2 of the module docstring; the best design found."""
        self.evaluate(self.nominal())
        dim = len(self.active)
        sobol = qmc.Sobol(dim, scramble=True, seed=self.settings.search_seed)
        for u in sobol.random(SEARCH_SAMPLES):  # 8 points; scipy warns of nothing at a power of 2
            self.evaluate(self.design_at(u))
        best = self.best()
        cache: dict[bytes, np.ndarray] = {}

        def margins(u: np.ndarray) -> np.ndarray:
            key = np.round(np.clip(u, 0.0, 1.0), 12).tobytes()
            if key not in cache:
                values = self.evaluate(self.design_at(u)).margins.values
                known = min(values.values())
                cache[key] = np.array([values.get(k, known) for k in MARGIN_ORDER])
            return cache[key]

        # max t subject to every margin >= t (the epigraph of the smallest margin), u in the box
        u0 = self.unit(best.design)
        x0 = np.r_[u0, best.value]
        constraints = [{"type": "ineq", "fun": lambda x: margins(x[:-1]) - x[-1]}]
        minimize(lambda x: -x[-1], x0, method="COBYLA", constraints=constraints,
                 bounds=[(0.0, 1.0)] * dim + [(None, None)],
                 options={"maxiter": REFINE_EVALUATIONS, "rhobeg": REFINE_STEP, "tol": 1e-3})
        return self.best()

    def best(self, rank: int = 0) -> Candidate:
        """The tried design with the `rank`-th largest value (ties: the earlier tried)."""
        order = sorted(range(len(self.tried)), key=lambda k: (-self.tried[k][1].value, k))
        return self.tried[order[rank]][1]

    def plan(self) -> tuple[GraspPlan, PivotWindow, Candidate]:
        """The searched pinch: its plan with approach postures, its pivot and window, its candidate.

        Raises:
            SqueezeRefusal: the best design's binding margin is its squeeze window.
            GraspPlanError: it is another (kinematic) margin, or the approach does not converge.
        """
        self.explore()
        checked: list[Candidate] = []
        for rank in range(min(FINAL_CANDIDATES, len(self.tried))):
            found = self.best(rank)
            if found.value < 0.0:
                break
            full = self.evaluate(found.design, full=True, start=found.grasp)
            checked.append(full)
            if full.value < 0.0:
                continue
            plan = GraspPlan(pinch=full.pinch, thumb_on_spine=full.thumb_on_spine,
                             behind_heel=full.design.crossing * self.spec.handle.length, grasp=full.grasp,
                             pregrasp=None, above=None, geometry=full.geometry, palm_rotation=full.palm_rotation,
                             family=SEARCH, design=full.design.summary(), margins=dict(full.margins.values))
            try:
                plan = with_approach(self.scene, plan, self.k_pos, self.k_rot, self.home_qpos, at_palm=True,
                                     checker=self.checker)
            except GraspPlanError:
                continue
            return plan, full.pivot, full
        best = max(checked, key=lambda c: c.value) if checked else self.best()
        binding = best.margins.binding()
        where = describe(best.design, self.spec.handle.length)
        why = (f"no pinch of the {len(self.tried)} searched keeps every margin of both phases; at the best one "
               f"({where}) {best.margins.shortfall(binding)}")
        if binding == "window":
            raise SqueezeRefusal(why)
        raise GraspPlanError(why)


def describe(design: PinchDesign, handle_length: float) -> str:
    """A design in words, for a refusal."""
    d = design.summary()
    return (f"ℓ {1000 * design.crossing * handle_length:.0f} mm behind the heel, palm rolled {d['roll_deg']:+.1f}° "
            f"about ℓ, ℓ turned {d['line_turn_deg']:+.1f}° and tilted {d['line_tilt_deg']:+.1f}°, contacts "
            f"{d['spine_lowering_deg']:.1f}°/{d['edge_lowering_deg']:.1f}° down the section")


__all__ = ["FINAL_CANDIDATES", "REFINE_EVALUATIONS", "REFINE_STEP", "SEARCH_EVALUATIONS", "SEARCH_SAMPLES", "Candidate",
           "PinchSearch", "describe"]
