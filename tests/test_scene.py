"""The assembled scene: F/T sensor, settling knife, contact parameters, stability."""

import mujoco
import numpy as np
import pytest

from knifegrip.control.wiring import wire
from knifegrip.geometry import BUILTIN_KNIVES, mass_properties, resolve_knife
from knifegrip.phases.settle import hold_and_settle
from knifegrip.world.contact import ContactSettings
from knifegrip.world.scene import SceneConfig, compile_scene


@pytest.fixture(scope="module")
def chef_scene():
    return compile_scene(SceneConfig(knife=resolve_knife("chef")))


def test_ft_sensor_reads_the_weight_below_it_in_a_static_pose(chef_scene) -> None:
    data = chef_scene.make_data()
    result = hold_and_settle(chef_scene, data, wire(chef_scene), duration=0.5)
    model = chef_scene.model
    below = model.body_subtreemass[model.body("ft_sensor").id]
    weight = below * np.linalg.norm(model.opt.gravity)
    force = result.ft_force_world
    assert abs(force[2] - weight) < 0.01 * weight
    assert np.linalg.norm(force[:2]) < 0.01 * weight


@pytest.mark.parametrize("name", list(BUILTIN_KNIVES))
def test_knife_rests_at_k0_while_the_robot_is_held_away(name: str) -> None:
    scene = compile_scene(SceneConfig(knife=resolve_knife(name)))
    result = hold_and_settle(scene, scene.make_data(), wire(scene), duration=0.5)
    assert result.knife_motion_m < 1e-3
    assert result.warnings == 0


def test_compiled_knife_body_matches_the_geometry(chef_scene) -> None:
    model = chef_scene.model
    body = chef_scene.knife_body_id
    props = mass_properties(chef_scene.config.knife)
    assert model.body_mass[body] == pytest.approx(props.mass, rel=5e-3)
    assert np.linalg.norm(model.body_ipos[body] - props.com) < 1e-3
    principal = np.sort(props.principal()[0])
    assert np.allclose(np.sort(model.body_inertia[body]), principal, rtol=2e-2)


def test_knife_sets_soft_finger_contacts_and_board_sets_its_own() -> None:
    settings = ContactSettings(mu=1.7, eta=0.02, mu_board=0.08)
    model = compile_scene(SceneConfig(knife=resolve_knife("chef"), contact=settings)).model
    board = model.geom("board").id
    for name in ("knife_blade", "knife_handle"):
        g = model.geom(name).id
        assert model.geom_condim[g] == 4
        assert model.geom_friction[g][:2].tolist() == pytest.approx([1.7, 0.02])
        assert model.geom_priority[g] > 0
        assert model.geom_priority[board] > model.geom_priority[g]
    assert model.geom_friction[board][0] == pytest.approx(0.08)
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC


def test_scene_steps_under_random_bounded_torques_without_warnings(chef_scene) -> None:
    model = chef_scene.model
    data = chef_scene.make_data()
    wiring = wire(chef_scene)
    rng = np.random.default_rng(7)
    amap = wiring.actuators
    low, high = amap.low, amap.high
    for k in range(1000):  # 2 s
        if k % 25 == 0:  # a new random torque every 50 ms
            kick = rng.uniform(-0.1, 0.1, amap.n_motors)
        reading = wiring.sensors.read(data)
        wiring.robot.update(reading)
        bias = wiring.robot.bias()
        lay = wiring.sensors.layout
        ctrl, _ = amap.ctrl(bias[lay.arm_dof], bias[lay.hand_dof])
        ctrl[amap.motor_ids] = np.clip(ctrl[amap.motor_ids] + kick * (high - low) / 2, low, high)
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data)
    assert sum(w.number for w in data.warning) == 0
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert np.abs(data.qvel).max() > 0.1  # the robot really moved


def test_same_configuration_gives_bit_identical_results() -> None:
    runs = []
    for _ in range(2):
        scene = compile_scene(SceneConfig(knife=resolve_knife("santoku"), knife_yaw_deg=12.0))
        data = scene.make_data()
        hold_and_settle(scene, data, wire(scene), duration=0.2)
        runs.append((data.qpos.copy(), data.qvel.copy(), data.sensordata.copy()))
    for a, b in zip(*runs):
        assert np.array_equal(a, b)


def test_the_scene_has_the_documented_cameras(chef_scene) -> None:
    from knifegrip.cli import CAMERAS as CLI_CAMERAS  # noqa: PLC0415
    from knifegrip.world.scene import CAMERAS  # noqa: PLC0415

    model = chef_scene.model
    assert sorted(model.camera(i).name for i in range(model.ncam)) == sorted(CAMERAS)
    assert CLI_CAMERAS == ", ".join(CAMERAS)


def test_a_camera_changes_no_dynamics(monkeypatch) -> None:
    """The `hand` camera (added for the pictures) leaves every step bit for bit as it was."""
    from knifegrip.world import scene as scene_module  # noqa: PLC0415

    def settled():
        scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
        data = scene.make_data()
        hold_and_settle(scene, data, wire(scene), duration=0.2)
        return scene.model.ncam, (data.qpos.copy(), data.qvel.copy(), data.qacc.copy(), data.sensordata.copy())

    ncam, with_hand = settled()
    add = scene_module._look_at_camera
    monkeypatch.setattr(scene_module, "_look_at_camera", lambda body, name, **kw: name == "hand" or add(body, name, **kw))
    fewer, without = settled()
    assert fewer == ncam - 1
    for a, b in zip(with_hand, without):
        assert np.array_equal(a, b)
