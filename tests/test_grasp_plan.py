"""Pinch choice and initial finger placement (paper II-B)."""

import numpy as np
import pytest

from knifegrip.geometry import BUILTIN_KNIVES, choose_pinch_pair, pinch_at, resolve_knife
from knifegrip.planning.grasp_plan import (MIN_BOARD_CLEARANCE, MIN_KNIFE_CLEARANCE, MIN_REACH, placement_qpos,
                                         plan_grasp)
from knifegrip.planning.pivot_geometry import PINCHING_GEOMS, PivotGeometryChecker
from knifegrip.planning.placement import NORMAL_TOLERANCE, POSITION_TOLERANCE
from knifegrip.world.scene import SceneConfig, compile_scene


@pytest.mark.parametrize("name", BUILTIN_KNIVES)
def test_zero_section_angle_is_the_antipodal_pair(name):
    spec = resolve_knife(name)
    pair, pinch = choose_pinch_pair(spec), pinch_at(spec)
    np.testing.assert_allclose(pinch.p1[:2], pair.p1, atol=1e-15)
    np.testing.assert_allclose(pinch.p2[:2], pair.p2, atol=1e-15)
    assert pinch.lean == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("angle", [-0.5, -0.2, 0.3])
def test_tilted_section_keeps_opposite_normals_and_central_symmetry(angle):
    pinch = pinch_at(resolve_knife("chef"), section_angle=angle)
    np.testing.assert_allclose(pinch.n1, -pinch.n2, atol=1e-15)
    np.testing.assert_allclose(pinch.p1[1:], -pinch.p2[1:], atol=1e-15)
    # the normal is the ellipse's: perpendicular to its tangent at p1
    a, b = 0.013, 0.010
    tangent = np.array([0.0, -a * np.sin(angle), b * np.cos(angle)])
    assert abs(pinch.n1 @ tangent) < 1e-15


@pytest.mark.parametrize("yaw", [0.0, 20.0])
def test_plan_meets_the_contact_equations_and_the_phase_two_checks(yaw):
    scene = compile_scene(SceneConfig(knife=resolve_knife("chef"), knife_yaw_deg=yaw))
    data = scene.make_data()
    plan = plan_grasp(scene, data.xpos[scene.knife_body_id].copy(), data.xmat[scene.knife_body_id].reshape(3, 3).copy(),
                      data.qpos.copy(), np.array(scene.config.arm_home))
    assert np.all(plan.grasp.position_error_m < POSITION_TOLERANCE)
    assert np.all(plan.grasp.normal_error_rad < NORMAL_TOLERANCE)
    assert plan.geometry.start_clearance["hand-knife"] >= MIN_KNIFE_CLEARANCE
    assert plan.geometry.start_clearance["hand-board"] >= MIN_BOARD_CLEARANCE
    assert all(m >= MIN_REACH for m in plan.geometry.reach_margin.values())
    assert set(plan.geometry.reach_margin) == {"mf", "rf", "lf"}


def test_a_deferred_approach_is_the_approach_the_full_plan_solves():
    from knifegrip.planning.grasp_plan import with_approach

    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    data = scene.make_data()
    pose = (data.xpos[scene.knife_body_id].copy(), data.xmat[scene.knife_body_id].reshape(3, 3).copy())
    args = (scene, *pose, data.qpos.copy(), np.array(scene.config.arm_home))
    full, bare = plan_grasp(*args), plan_grasp(*args, approach=False)
    assert bare.pregrasp is None and bare.above is None and bare.behind_heel == full.behind_heel
    later = with_approach(scene, bare, *pose, data.qpos.copy())
    for a, b in ((later.pregrasp, full.pregrasp), (later.above, full.above)):
        assert np.array_equal(a.q, b.q) and np.array_equal(a.cap_angles, b.cap_angles)


def test_approach_postures_are_found_where_one_jump_from_the_pinch_fails():
    # Sweep run 134 (nakiri at yaw 20°): a 12 mm back-off from the pinch posture in one jump
    # lands on a joint bound for two of the three ℓ candidates; continuation reaches it.
    from knifegrip.world.contact import ContactSettings
    from knifegrip.phases.pivot_settings import PivotSettings
    from knifegrip.phases.pivot_run import run_pivot

    scene = compile_scene(SceneConfig(
        knife=resolve_knife("nakiri"),
        contact=ContactSettings(mu=0.8600184693576347, mu_board=0.033216104057875166, eta=0.031070085185607582),
        knife_yaw_deg=19.95518707548652, knife_offset_m=(-0.008012897335520327, -0.0012590798830402136)))
    # its window is empty (eta = 0.031): a forced squeeze makes the episode plan the pinch anyway
    run = run_pivot(scene, PivotSettings(squeeze=1.0))
    assert run.plan is not None, run.reason
    for posture in (run.plan.pregrasp, run.plan.above):
        assert posture.converged
        assert np.all(posture.position_error_m < POSITION_TOLERANCE)


def test_a_pinch_pair_at_equal_angles_is_the_centrally_symmetric_pinch():
    from knifegrip.geometry import pinch_pair_at

    spec = resolve_knife("chef")
    pinch, pair = pinch_at(spec, section_angle=-0.25), pinch_pair_at(spec, spine_angle=-0.25, edge_angle=-0.25)
    for name in ("p1", "p2", "n1", "n2"):
        np.testing.assert_array_equal(getattr(pair, name), getattr(pinch, name))
    assert pair.edge_angle == pytest.approx(-0.25)


def test_a_pinch_pair_puts_each_contact_on_the_ellipse_with_its_own_normal():
    from knifegrip.geometry import pinch_pair_at

    spec = resolve_knife("chef")
    a, b = spec.handle.height / 2, spec.handle.thickness / 2
    pair = pinch_pair_at(spec, spine_angle=-0.31, edge_angle=-0.14)
    for p, n in ((pair.p1, pair.n1), (pair.p2, pair.n2)):
        assert (p[1] / a) ** 2 + (p[2] / b) ** 2 == pytest.approx(1.0, abs=1e-12)
        tangent = np.array([0.0, -p[2] * a / b, p[1] * b / a])  # d/dt of (a cos t, b sin t)
        assert abs(n @ tangent) < 1e-15
        assert n @ (-p) > 0.0  # inward
    np.testing.assert_allclose(pair.p2[1:], -np.array([a * np.cos(-0.14), b * np.sin(-0.14)]), atol=1e-15)
    assert not np.allclose(pair.n1, -pair.n2)


def test_a_box_handle_has_no_pinch_pair():
    from knifegrip.errors import ParameterError
    from knifegrip.geometry import pinch_pair_at

    box = next(resolve_knife(n) for n in BUILTIN_KNIVES if resolve_knife(n).handle.shape == "box")
    with pytest.raises(ParameterError):
        pinch_pair_at(box, spine_angle=0.0, edge_angle=0.1)


def test_a_cradle_pinch_moves_both_contacts_down_the_section_from_the_level_pinch():
    from knifegrip.planning.handle_pinch import cradle_pinch, level_pinch

    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    data = scene.make_data()
    rot = data.xmat[scene.knife_body_id].reshape(3, 3).copy()
    height = float(data.xpos[scene.knife_body_id][2] - scene.config.board.top_z)
    spec = scene.config.knife
    level = level_pinch(spec, rot, height, 0.026, True)
    cradle = cradle_pinch(spec, rot, height, 0.026, True, (np.radians(4.0), np.radians(6.0)))
    assert cradle.section_angle == pytest.approx(level.section_angle - np.radians(4.0))
    assert cradle.edge_angle == pytest.approx(level.section_angle + np.radians(6.0))
    # lower in the world, both of them, by the section's geometry
    assert (rot @ cradle.p1)[2] < (rot @ level.p1)[2] and (rot @ cradle.p2)[2] < (rot @ level.p2)[2]


def test_the_index_never_adducts_into_the_middle_finger():
    # The hand holds the middle finger at MFJ4 = 0, where the two proximal phalanges already
    # touch: an index posture with FFJ4 < 0 would press on it (placement.INDEX_ADDUCTION_LIMIT).
    from knifegrip.planning.placement import INDEX_ADDUCTION_LIMIT, PLACEMENT_JOINTS

    scene = compile_scene(SceneConfig(knife=resolve_knife("paring")))
    data = scene.make_data()
    plan = plan_grasp(scene, data.xpos[scene.knife_body_id].copy(), data.xmat[scene.knife_body_id].reshape(3, 3).copy(),
                      data.qpos.copy(), np.array(scene.config.arm_home))
    ff4 = PLACEMENT_JOINTS.index("rh_FFJ4")
    for posture in (plan.grasp, plan.pregrasp, plan.above):
        assert posture.q[ff4] >= INDEX_ADDUCTION_LIMIT


@pytest.mark.parametrize("edge_deg", [10.0, 20.0, 35.0])
def test_no_posture_holding_a_pinch_keeps_the_hand_further_from_the_board_than_its_fingertips(edge_deg):
    # the planner skips the posture solve of a pinch whose tip spheres already reach below the
    # board clearance (`fingertip_clearance`): solved anyway, the hand is never further from it
    from knifegrip.planning.grasp_plan import palm_rotation_for, world_targets
    from knifegrip.planning.handle_pinch import cradle_pinch, fingertip_clearance
    from knifegrip.planning.pivot_geometry import PivotGeometryChecker
    from knifegrip.planning.placement import PlacementSolver
    from knifegrip.planning.grasp_plan import placement_qpos
    from knifegrip.geometry import handle_end

    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    data = scene.make_data()
    k_pos, k_rot = data.xpos[scene.knife_body_id].copy(), data.xmat[scene.knife_body_id].reshape(3, 3).copy()
    height = float(k_pos[2] - scene.config.board.top_z)
    palm_rot, on_spine = palm_rotation_for(k_rot)
    spec = scene.config.knife
    pinch = cradle_pinch(spec, k_rot, height, 0.2 * spec.handle.length, on_spine, (0.0, np.radians(edge_deg)))
    bound = fingertip_clearance(pinch, k_rot, height)
    targets = world_targets(pinch, k_pos, k_rot)
    grasp = PlacementSolver(scene.model, data.qpos.copy()).solve(targets, palm_rot, np.array(scene.config.arm_home))
    assert grasp.converged
    geometry = PivotGeometryChecker(scene.model).check(placement_qpos(scene, data.qpos.copy(), grasp), k_pos, k_rot,
                                                       targets[0][0], targets[1][0], handle_end(spec))
    assert geometry.start_clearance["hand-board"] <= bound + POSITION_TOLERANCE


def test_a_joint_move_through_the_knife_has_a_negative_clearance_and_names_the_link():
    # The chef's plan: its approach clears the knife; the close continued as far again in joint
    # space drives the fingertips about a centimetre through the handle.
    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    data = scene.make_data()
    pos, rot = data.xpos[scene.knife_body_id].copy(), data.xmat[scene.knife_body_id].reshape(3, 3).copy()
    home = data.qpos.copy()
    plan = plan_grasp(scene, pos, rot, home, np.array(scene.config.arm_home))
    checker = PivotGeometryChecker(scene.model)
    q_above, q_pre, q_grasp = (placement_qpos(scene, home, p) for p in (plan.above, plan.pregrasp, plan.grasp))
    assert checker.path_clearance(home, q_above, pos, rot)[0] > MIN_KNIFE_CLEARANCE
    assert checker.path_clearance(q_above, q_pre, pos, rot)[0] > 0.0
    gap, link = checker.path_clearance(q_pre, q_grasp + (q_grasp - q_pre), pos, rot)
    assert gap < -0.005 and link in PINCHING_GEOMS
