"""The handle-palm measures at the pivot's end, and the pinch family's planner parameters."""

import numpy as np
import pytest

from knifegrip.geometry import resolve_knife
from knifegrip.planning.grasp_plan import (
    BEHIND_HEEL_CANDIDATES,
    LINE_IN_PALM,
    PINCH_FAMILIES,
    POINT_IN_PALM,
    GraspPlanError,
    palm_rotation_for,
    plan_grasp,
)
from knifegrip.planning.placement import NOMINAL_FINGERS
from knifegrip.world.scene import SceneConfig, compile_scene


@pytest.fixture(scope="module")
def chef():
    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    data = scene.make_data()
    args = (scene, data.xpos[scene.knife_body_id].copy(), data.xmat[scene.knife_body_id].reshape(3, 3).copy(),
            data.qpos.copy(), np.array(scene.config.arm_home))
    return args, plan_grasp(*args)


def test_fingers_pivot_end_leaves_the_handle_off_the_palm(chef):
    # decisions.md: with the "fingers" pinch the handle ends beyond the palm box
    # (z ≈ 125-130 mm), tilted ≈ 32° out of the palm plane, tens of millimetres from the palm.
    args, _ = chef
    g = plan_grasp(*args, **PINCH_FAMILIES["fingers"]).geometry
    assert 0.02 < g.palm_gap < 0.04
    assert np.degrees(g.handle_palm_tilt) == pytest.approx(32.8, abs=1.0)
    heel, butt = g.handle_in_palm
    assert butt[2] > 0.087  # past the palm box's end
    # the butt is one handle length from the heel
    assert np.linalg.norm(heel - butt) == pytest.approx(resolve_knife("chef").handle.length, abs=1e-9)


def test_default_pivot_end_brings_the_handle_to_the_palm(chef):
    # The "palm" pinch (docs/palm_pinch_search.md): the chef's butt stops on the palm's
    # little-finger edge, over the palm box (z < 87 mm), the handle within 7 mm of the box.
    _, plan = chef
    g = plan.geometry
    assert g.stop_geom == "rh_C_lfmetacarpal"
    assert g.palm_gap < 0.007
    _, butt = g.handle_in_palm
    assert butt[2] < 0.087


def test_palm_measures_agree_with_a_direct_distance(chef):
    (scene, kpos, krot, qpos, arm), plan = chef
    import mujoco

    from knifegrip.geometry import handle_end
    from knifegrip.planning.grasp_plan import placement_qpos
    from knifegrip.planning.pivot_geometry import PivotGeometryChecker, _turned

    checker = PivotGeometryChecker(scene.model)
    g = plan.geometry
    p1 = kpos + krot @ plan.pinch.p1
    pos, rot = _turned(kpos, krot, p1, g.rotation_axis, g.psi)
    full = placement_qpos(scene, qpos, plan.grasp)
    gap, tilt, ends = checker.palm_measures(full, pos, rot, handle_end(scene.config.knife))
    assert gap == g.palm_gap and tilt == g.handle_palm_tilt
    d = mujoco.MjData(checker.model)
    d.qpos[:] = checker.data.qpos
    mujoco.mj_kinematics(checker.model, d)
    m = checker.model
    direct = min(mujoco.mj_geomDistance(m, d, m.geom("knife_handle").id, m.geom(n).id, 0.2, None)
                 for n in ("rh_C_palm0", "rh_C_palm1"))
    assert direct == pytest.approx(gap, abs=1e-12)


def test_explicit_default_family_gives_the_same_plan(chef):
    args, plan = chef
    again = plan_grasp(*args, line_in_palm=LINE_IN_PALM, point_in_palm=POINT_IN_PALM, posture=NOMINAL_FINGERS,
                       candidates=BEHIND_HEEL_CANDIDATES)
    np.testing.assert_array_equal(again.grasp.q, plan.grasp.q)
    assert again.behind_heel == plan.behind_heel
    np.testing.assert_array_equal(palm_rotation_for(args[2])[0], palm_rotation_for(args[2], LINE_IN_PALM, POINT_IN_PALM)[0])


def test_max_palm_gap_refuses_the_fingers_pinch(chef):
    args, _ = chef
    with pytest.raises(GraspPlanError, match="from the palm at ψ"):
        plan_grasp(*args, **PINCH_FAMILIES["fingers"], max_palm_gap=0.005)


def test_line_in_knife_along_the_spine_normal_is_the_default_request(chef):
    (scene, kpos, krot, qpos, arm), _ = chef
    default, on_spine = palm_rotation_for(krot)
    assert on_spine
    aligned, _ = palm_rotation_for(krot, line_in_knife=np.array([0.0, -1.0, 0.0]))  # thumb on +y: ℓ = −y
    np.testing.assert_allclose(aligned, default, atol=1e-15)
    # a tilted ℓ turns the request about the knife's axis by the section angle
    t = np.radians(20.0)
    turned, _ = palm_rotation_for(krot, line_in_knife=np.array([0.0, -np.cos(t), -np.sin(t)]))
    rel = default.T @ turned  # palm-frame rotation between the two requests
    axis_in_palm = default.T @ krot[:, 0]
    assert np.degrees(np.arccos((np.trace(rel) - 1) / 2)) == pytest.approx(20.0, abs=1e-9)
    np.testing.assert_allclose(rel @ axis_in_palm, axis_in_palm, atol=1e-12)


def test_pivot_settings_pass_the_family_to_the_planner():
    from knifegrip.phases.pivot_settings import PivotSettings
    from knifegrip.phases.pivot_run import run_pivot

    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    run = run_pivot(scene, PivotSettings(plan_options={**PINCH_FAMILIES["fingers"], "max_palm_gap": 0.005}))
    assert not run.success and "from the palm at ψ" in run.reason


@pytest.mark.parametrize("finger", ["mf", "rf", "lf"])
def test_the_compiled_reach_is_a_direct_loop_over_the_grid_bit_for_bit(chef, finger):
    # `reach_depth` (one compiled loop) against the grid written out with the bindings: the same
    # kinematics and distances, the same deepest penetration to the last bit
    import mujoco

    from knifegrip.planning.grasp_plan import placement_qpos
    from knifegrip.planning.pivot_geometry import REACH_GRID, PivotGeometryChecker, _turned

    (scene, kpos, krot, qpos, _), plan = chef
    checker = PivotGeometryChecker(scene.model)
    g = plan.geometry
    pos, rot = _turned(kpos, krot, kpos + krot @ plan.pinch.p1, g.rotation_axis, g.psi)
    full = placement_qpos(scene, qpos, plan.grasp)
    reach = checker._reach(full, pos, rot, finger)
    assert reach == g.reach_margin[finger]
    m = checker.model
    d = mujoco.MjData(m)
    d.qpos[:] = checker.data.qpos  # the knife turned to psi, the hand in its posture
    prefix = f"rh_{finger.upper()}"
    joints = {k: int(m.joint(f"{prefix}J{k}").qposadr[0]) for k in (4, 3, 2, 1)}
    d.qpos[joints[4]], d.qpos[joints[3]], d.qpos[joints[2]], d.qpos[joints[1]] = (full[joints[k]] for k in (4, 3, 2, 1))
    geoms = [i for i in range(m.ngeom) if m.geom(i).name.startswith(f"rh_C_{finger}")]
    handle = m.geom("knife_handle").id
    best = -np.inf
    for j4 in np.linspace(*m.joint(f"{prefix}J4").range, REACH_GRID[0]):
        for j3 in np.linspace(0.0, m.joint(f"{prefix}J3").range[1], REACH_GRID[1]):
            for j2 in np.linspace(0.0, m.joint(f"{prefix}J2").range[1], REACH_GRID[2]):
                d.qpos[joints[4]], d.qpos[joints[3]], d.qpos[joints[2]], d.qpos[joints[1]] = j4, j3, j2, j2
                mujoco.mj_kinematics(m, d)
                best = max(best, -min(mujoco.mj_geomDistance(m, d, k, handle, 0.2, None) for k in geoms))
    assert reach == best
