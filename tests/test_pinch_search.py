"""The pinch search (planning.pinch_search) on a model of the world alone: its margins, its
refusals, its determinism and the chef at mu = 0.5, none of it stepping the simulation."""

import numpy as np
import pytest

from knifegrip.geometry import handle_end, mass_properties, resolve_knife
from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.mechanics.squeeze_window import SqueezeWindow
from knifegrip.planning import pinch_margins
from knifegrip.planning.grasp_plan import GraspPlanError, placement_qpos, world_targets
from knifegrip.planning.pinch_design import NOMINAL, PinchDesign, design_palm_rotation, design_pinch
from knifegrip.planning.pinch_margins import MIN_WINDOW_RATIO, PinchMargins, window_margin
from knifegrip.planning.pinch_plan import attemptable, plan_pinch
from knifegrip.planning.pinch_search import PinchSearch
from knifegrip.planning.pinch_settings import SEARCH, PinchPlanSettings
from knifegrip.planning.pivot_geometry import (POWER_PALM_GEOMS, PSI_RESOLUTION, SEARCH_REACH_GRID,
                                               PivotGeometryChecker)
from knifegrip.world.contact import ContactSettings
from knifegrip.world.motors import ActuatorMap
from knifegrip.world.scene import SceneConfig, compile_scene
from knifegrip.world.shadow_hand import COUPLED_JOINTS, HAND_JOINTS
from knifegrip.world.ur10 import UR10_JOINTS

pytestmark = pytest.mark.xdist_group("pinch_search")

SEARCH_ONLY = PinchPlanSettings(pinch_families=(SEARCH,))
"""The search alone (the default searches only where no fixed family's pinch fits)."""


def _inputs(knife: str = "chef", mu: float = 1.0):
    scene = compile_scene(SceneConfig(knife=resolve_knife(knife), contact=ContactSettings(mu=mu)))
    data = scene.make_data()  # the keyframe: the robot at home, the knife resting at K0
    k = scene.knife_body_id
    motors = ActuatorMap.from_model(scene.model, arm_joints=UR10_JOINTS, hand_joints=HAND_JOINTS,
                                    coupled=COUPLED_JOINTS)
    params = ContactForceParams(mass=mass_properties(scene.config.knife).mass, mu=mu, eta=scene.config.contact.eta,
                                kappa=0.8)
    return (scene, motors, params, data.xpos[k].copy(), data.xmat[k].reshape(3, 3).copy(), data.qpos.copy(),
            np.array(scene.config.arm_home))


@pytest.fixture(scope="module")
def chef_half():
    inputs = _inputs("chef", 0.5)
    return inputs, plan_pinch(*inputs[:3], SEARCH_ONLY, *inputs[3:])


def _window(f_min: float, f_max: float) -> SqueezeWindow:
    nan = float("nan")
    return SqueezeWindow(f_min, f_max, f_min < f_max, "", "creep", "f0", 0.0, np.inf, f_min, np.inf, 0.0, f_max,
                         0.0, f_max, True, nan, nan, 0.1, 0.001, 2.0, 0.5, nan, nan)


def test_a_margin_is_its_constraints_slack_over_the_uncertainty_it_covers():
    assert window_margin(_window(2.0, 2.0 * MIN_WINDOW_RATIO)) == pytest.approx(0.0, abs=1e-12)
    assert window_margin(_window(2.0, 2.0 * MIN_WINDOW_RATIO**3)) == pytest.approx(2.0, abs=1e-12)
    assert window_margin(_window(5.0, 4.0)) < -1.0  # an empty window is more than its width short
    assert window_margin(_window(0.0, 4.0)) == pinch_margins.CEILING
    margins = PinchMargins({"board": (0.0002 - 0.0005) / 0.002, "window": 1.0},
                           {"board": 0.0002, "window": 1.6, "f_min": 1.0, "f_max": 1.6, "window_reason": ""})
    assert margins.binding() == "board" and margins.smallest() == pytest.approx(-0.15)
    assert margins.shortfall() == "the hand comes within 0.2 mm of the board, 0.3 mm short of the 0.5 mm it needs"


def test_the_chef_at_mu_half_plans_an_attemptable_window_on_a_palm_side_pinch(chef_half):
    (scene, *_), planned = chef_half
    assert planned.plan.family == "search"
    assert attemptable(planned.window)  # wider than the thumb force tracking error (MIN_WINDOW_RATIO)
    assert planned.window.f_max <= planned.strength.force
    geometry = planned.plan.geometry
    assert geometry.stop_geom in POWER_PALM_GEOMS and geometry.power_palm_gap <= pinch_margins.PALM_SEAT_TRAVEL
    assert min(planned.plan.margins.values()) > 0.0  # every margin of both phases kept
    assert planned.plan.grasp.converged and planned.plan.pregrasp.converged and planned.plan.above.converged


def test_the_plan_is_a_function_of_its_inputs_and_its_seed(chef_half):
    inputs, planned = chef_half
    again = plan_pinch(*inputs[:3], SEARCH_ONLY, *inputs[3:])
    assert again.plan.design == planned.plan.design and again.plan.margins == planned.plan.margins
    assert np.array_equal(again.plan.grasp.q, planned.plan.grasp.q)
    assert again.window == planned.window


def test_a_refusal_names_its_binding_constraint_and_how_much_it_is_missed(monkeypatch):
    # no pinch of the chef keeps a hand 50 mm off the board: the search's best pinch is refused on it
    monkeypatch.setattr(pinch_margins, "MIN_BOARD_CLEARANCE", 0.05)
    inputs = _inputs("chef")
    with pytest.raises(GraspPlanError, match=r"the hand comes within \d+\.\d mm of the board, \d+\.\d mm short of "
                                             r"the 50 mm it needs"):
        plan_pinch(*inputs[:3], SEARCH_ONLY, *inputs[3:])


def test_the_posture_at_the_palm_meets_the_contacts_and_a_warm_start_finds_the_same_one():
    scene, _, _, k_pos, k_rot, qpos, arm = _inputs("chef")
    search = PinchSearch(*_inputs("chef")[:3], SEARCH_ONLY, k_pos, k_rot, qpos, arm)
    rot, on_spine = design_palm_rotation(k_rot, NOMINAL)
    targets = world_targets(design_pinch(scene.config.knife, k_rot, search.height, NOMINAL, on_spine), k_pos, k_rot)
    cold = search.solver.solve_at_palm(targets, rot, arm)
    assert cold.converged and cold.position_error_m.max() < 1e-5 and cold.normal_error_rad.max() < 1e-3
    moved = PinchDesign(roll=np.radians(-4.0), crossing=0.22)
    rot2, _ = design_palm_rotation(k_rot, moved)
    targets2 = world_targets(design_pinch(scene.config.knife, k_rot, search.height, moved, on_spine), k_pos, k_rot)
    warm = search.solver.solve_at_palm(targets2, rot2, np.r_[cold.q, cold.cap_angles.reshape(-1)])
    fresh = search.solver.solve_at_palm(targets2, rot2, arm)
    assert np.abs(warm.q - fresh.q).max() < 1e-5


def test_psi_by_conservative_advancement_is_the_first_touch_of_a_fine_sweep():
    scene, _, _, k_pos, k_rot, qpos, arm = _inputs("chef")
    search = PinchSearch(*_inputs("chef")[:3], SEARCH_ONLY, k_pos, k_rot, qpos, arm)
    candidate = search.evaluate(NOMINAL)
    geometry = candidate.geometry
    checker = PivotGeometryChecker(scene.model)
    full_qpos = placement_qpos(scene, qpos, candidate.grasp)
    (p1, _), (p2, _) = world_targets(candidate.pinch, k_pos, k_rot)
    from knifegrip.planning.pivot_geometry import _turned  # noqa: PLC0415 (the test's brute force only)

    handle = scene.model.geom("knife_handle").id
    obstacles = checker._obstacles

    def gap(angle: float) -> float:
        pos, rot = _turned(k_pos, k_rot, p1, geometry.rotation_axis, angle)
        checker._set(full_qpos, pos, rot)
        return min(checker._distance(g, handle) for g in obstacles)

    angles = np.arange(0.0, geometry.psi + 0.01, np.radians(0.05))
    first = next(a for a in angles if gap(a) <= 0.0)
    assert geometry.psi <= first + PSI_RESOLUTION and geometry.psi > first - np.radians(0.05) - PSI_RESOLUTION
    # the search's coarse reach grid is a subset of the full one: never deeper
    coarse = checker.check(full_qpos, k_pos, k_rot, p1, p2, handle_end(scene.config.knife), reach_grid=SEARCH_REACH_GRID)
    full = checker.check(full_qpos, k_pos, k_rot, p1, p2, handle_end(scene.config.knife))
    assert all(coarse.reach_margin[f] <= full.reach_margin[f] for f in full.reach_margin)
    assert coarse.psi == full.psi


def test_auto_searches_before_the_fingers_family_and_takes_it_after_a_refused_search(monkeypatch):
    """The default order ("palm", search, "fingers"): the search comes where no "palm" pinch fits,
    "fingers" (which ends phase 2 on the fallback pinch-wrap) only where the search refuses too."""
    from dataclasses import replace

    from knifegrip.planning import pinch_plan

    assert PinchPlanSettings().pinch_families == ("palm", SEARCH, "fingers")
    tried: list[tuple[str, ...]] = []

    class FingersPlan:
        window = None

    def fixed(scene, motors, params, settings, *args, **kwargs):
        tried.append(settings.pinch_families)
        if settings.pinch_families == ("palm",):
            raise GraspPlanError("no pinch passes the kinematic checks: palm family: too close to the board.")
        return FingersPlan

    def searched(self):
        tried.append((SEARCH,))
        raise GraspPlanError("no pinch of the searched keeps every margin.")

    monkeypatch.setattr(pinch_plan, "plan_one_pinch", fixed)
    monkeypatch.setattr(PinchSearch, "plan", searched)
    inputs = _inputs("chef")
    settings = replace(PinchPlanSettings(), window_first=False, cradle_fallback=False)
    assert pinch_plan.plan_pinch(*inputs[:3], settings, *inputs[3:]) is FingersPlan
    assert tried == [("palm",), (SEARCH,), ("fingers",)]
