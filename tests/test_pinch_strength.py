"""The squeeze the pinch's motors allow: exact at the binding motor, and respected by the episode."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from starts import perturbed_starts, start_id

from knifegrip.control.wiring import wire
from knifegrip.geometry import resolve_knife
from knifegrip.mechanics.pinch_strength import STRENGTH_MARGIN, pinch_strength
from knifegrip.phases.pivot_run import PHASES, run_pivot
from knifegrip.phases.pivot_settings import PivotSettings
from knifegrip.planning.grasp_plan import PINCH_FAMILIES, placement_qpos
from knifegrip.planning.pinch_plan import fingertip_points
from knifegrip.report.pivot_report import PivotLimits, judge, pivot_metrics
from knifegrip.world.scene import SceneConfig, compile_scene


@pytest.fixture(scope="module")
def cleaver():
    scene = compile_scene(SceneConfig(knife=resolve_knife("cleaver")))
    return scene, run_pivot(scene, PivotSettings())


def test_at_the_strength_the_binding_motor_is_at_its_margin_and_no_other_beyond(cleaver):
    scene, run = cleaver
    model, wiring, plan = scene.model, wire(scene), run.plan
    qpos = placement_qpos(scene, model.qpos0.copy(), plan.grasp)
    thumb, index = fingertip_points(scene, plan.grasp)
    rot = run.log.R[0]
    tips = (("thumb", thumb, rot @ plan.pinch.n1), ("index", index, rot @ plan.pinch.n2))
    strength = pinch_strength(model, qpos, tips, wiring.sensors.layout.hand_dof, wiring.actuators)
    # the same posture's torques, from MuJoCo: J^T n F plus gravity, mapped onto the motors
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    lay, act = wiring.sensors.layout, wiring.actuators
    worst = 0.0
    for _, tip, normal in tips:
        dofs = lay.hand_dof[tip.hand_columns]
        point = data.xpos[tip.body_id] + data.xmat[tip.body_id].reshape(3, 3) @ tip.local_point
        jacp = np.zeros((3, model.nv))
        mujoco.mj_jac(model, data, jacp, None, point, tip.body_id)
        hand = np.zeros(act.n_hand)
        hand[tip.hand_columns] = jacp[:, dofs].T @ normal * strength.force + data.qfrc_bias[dofs]
        ctrl = act.motor_torques(np.zeros(act.n_arm), hand) * act.scale
        share = np.maximum(ctrl / act.high, ctrl / act.low)  # share of the range on its side
        worst = max(worst, float(share.max()))
    assert worst == pytest.approx(STRENGTH_MARGIN, rel=1e-9)
    assert strength.finger == "index" and strength.motor == "rh_FFJ2"


@pytest.mark.parametrize("start", [(0.0, (0.0, 0.0)), *perturbed_starts(2)], ids=start_id)
def test_the_cleaver_squeezes_no_harder_than_its_index_can_press(start):
    # On the "fingers" pinch the window once put the cleaver's squeeze at 11 N, beyond what the
    # index's FFJ2 motor can press at that posture; the motors' bound keeps it below.
    yaw, offset = start
    scene = compile_scene(SceneConfig(knife=resolve_knife("cleaver"), knife_yaw_deg=yaw, knife_offset_m=offset))
    run = run_pivot(scene, PivotSettings(plan_options=PINCH_FAMILIES["fingers"]))
    m = pivot_metrics(run)
    ok, reason = judge(run, m, PivotLimits())
    assert ok, reason
    assert run.squeeze <= run.extra["strength"].force
    assert m["squeeze_window_N"][1] == run.extra["strength"].force  # the bound that set the window
    # from the preload on no motor reaches its limit (at the window's old 11 N FFJ2 was clipped on
    # 49 % of the ticks); the close's first ticks may, as the fingertips start from rest
    log = run.log
    squeezing = log.phase[: log.n] >= PHASES.index("preload")
    assert not log.saturated[: log.n][squeezing].any()
