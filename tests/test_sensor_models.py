"""Sensor models (`knifegrip.control.sensor_models`): facts of each channel, the ideal profile's
identity, determinism by seed, the scenario's validation, and a realistic phase-1 episode."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from knifegrip.cli import main
from knifegrip.control.sensing import Reading
from knifegrip.control.sensor_models import (
    SensorModel,
    SensorModelSettings,
    build_model,
    low_pass_gain,
    mat_to_rotvec,
    quantise,
    rotvec_to_mat,
)
from knifegrip.control.wiring import wire
from knifegrip.errors import InputError, ParameterError
from knifegrip.geometry import resolve_knife
from knifegrip.scenario import Scenario, override
from knifegrip.world.scene import SceneConfig, compile_scene

DT = 0.002
N_TACTILE = 4
OFF = dict(vision=False, ft=False, encoders=False, tactile=False)
"""Every channel exact: a test switches on the one it checks."""


def _reading(t: float, pos=(0.0, 0.0, 0.0), rot=None, ft=(0.0,) * 6, hand_q=None, normal=None) -> Reading:
    normal = np.zeros(N_TACTILE) if normal is None else np.asarray(normal, dtype=float)
    point = np.where(normal[:, None] > 0, np.arange(3 * N_TACTILE, dtype=float).reshape(N_TACTILE, 3) * 0.01, np.nan)
    return Reading(time=t, arm_q=np.linspace(-1, 1, 6), arm_qd=np.zeros(6),
                   hand_q=np.zeros(4) if hand_q is None else np.asarray(hand_q, dtype=float), hand_qd=np.zeros(4),
                   ft_force=np.array(ft[:3], dtype=float), ft_torque=np.array(ft[3:], dtype=float),
                   knife_pos=np.array(pos, dtype=float), knife_rot=np.eye(3) if rot is None else rot,
                   knife_lin_vel=np.full(3, 99.0), knife_ang_vel=np.full(3, 99.0),
                   tactile_force=normal[:, None] * np.array([0.0, 0.0, 1.0]), tactile_point=point,
                   tactile_normal_force=normal.copy())


def _vision(**kw) -> SensorModelSettings:
    base = dict(profile="realistic", **{**OFF, "vision": True}, vision_pos_noise_m=0.0, vision_rot_noise_deg=0.0,
                vision_tracker_alpha=0.0, vision_extrapolate=False)
    return SensorModelSettings(**{**base, **kw})


def test_the_ideal_profile_has_no_model_and_reads_the_exact_reading() -> None:
    assert build_model(SensorModelSettings(), seed=7) is None
    assert Scenario().pivot_settings().sensing.ideal
    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    data = scene.make_data()
    sensors = wire(scene, SensorModelSettings(), seed=3).sensors
    assert sensors.sensor_model is None
    reading = sensors.read(data)
    assert reading is sensors.true_reading
    exact = sensors.read_ideal(data)
    for name in reading.__dataclass_fields__:
        np.testing.assert_array_equal(getattr(reading, name), getattr(exact, name), err_msg=name)


def test_vision_delivers_at_the_camera_rate_the_pose_of_latency_ago() -> None:
    s = _vision()
    model = SensorModel(s, seed=0)
    v = np.array([0.1, -0.05, 0.02])  # m/s
    delivered = []
    for k in range(501):
        t = k * DT
        out = model.apply(_reading(t, pos=v * t))
        delivered.append((t, out.knife_pos.copy()))
    changes = [(t, p) for (t, p), (_, q) in zip(delivered[1:], delivered[:-1]) if not np.array_equal(p, q)]
    # one new pose per frame (1 s at 30 Hz: 30 frames, the first delivered at once)
    assert len(changes) == pytest.approx(30 - 1, abs=1)
    for t, p in changes:
        captured = p[0] / v[0]  # the capture time the pose belongs to (exact: no noise)
        np.testing.assert_allclose(p, v * captured, atol=1e-15)
        assert t - captured == pytest.approx(s.vision_latency_s, abs=1e-9)  # delivered when it arrives
    # in between, the last delivered pose is held, and it is never younger than the latency
    for t, p in delivered[25:]:
        age = t - p[0] / v[0]
        assert s.vision_latency_s - 1e-9 <= age <= s.vision_latency_s + 1.0 / s.vision_rate_hz + DT + 1e-9


def test_the_twist_of_a_constant_velocity_motion_is_its_velocity() -> None:
    model = SensorModel(_vision(), seed=0)
    v, w = np.array([0.03, 0.01, -0.02]), np.array([0.2, -0.4, 0.1])
    for k in range(300):
        t = k * DT
        out = model.apply(_reading(t, pos=v * t, rot=rotvec_to_mat(w * t)))
    np.testing.assert_allclose(out.knife_lin_vel, v, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(out.knife_ang_vel, w, rtol=1e-9, atol=1e-12)


def test_extrapolation_with_the_tracker_removes_the_latency_of_a_constant_velocity() -> None:
    model = SensorModel(_vision(vision_tracker_alpha=0.2, vision_extrapolate=True), seed=0)
    v = np.array([0.05, 0.0, 0.01])
    for k in range(3000):  # 6 s: the tracker's velocity has converged
        t = k * DT
        out = model.apply(_reading(t, pos=v * t))
    np.testing.assert_allclose(out.knife_pos, v * t, atol=1e-7)  # the pose now, not 40 ms ago
    lagged = SensorModel(_vision(), seed=0)
    for k in range(3000):
        t = k * DT
        late = lagged.apply(_reading(t, pos=v * t))
    assert np.linalg.norm(late.knife_pos - v * t) > np.linalg.norm(v) * lagged.settings.vision_latency_s * 0.99


def test_rotation_vectors_round_trip() -> None:
    for w in (np.array([0.3, -0.2, 0.5]), np.array([1e-10, 0.0, 0.0]), np.array([0.0, 3.0, 0.0])):
        np.testing.assert_allclose(mat_to_rotvec(rotvec_to_mat(w)), w, atol=1e-9)


def _ft_model(**kw) -> SensorModel:
    return SensorModel(SensorModelSettings(profile="realistic", **{**OFF, "ft": True}, ft_force_noise_N=0.0,
                                           ft_torque_noise_Nm=0.0, ft_force_bias_N=0.0, ft_torque_bias_Nm=0.0,
                                           **kw), seed=0)


def test_the_ft_filter_has_dc_gain_one_and_reaches_1_minus_1_over_e_at_one_time_constant() -> None:
    wrench = (1.5, -2.0, 30.0, 0.1, 0.02, -0.3)
    model = _ft_model()
    for k in range(50):
        out = model.apply(_reading(k * DT, ft=wrench))
    np.testing.assert_array_equal(np.r_[out.ft_force, out.ft_torque], wrench)
    tau_steps = 10
    cutoff = 1.0 / (2.0 * math.pi * tau_steps * DT)  # time constant = 10 ticks
    model = _ft_model(ft_cutoff_hz=cutoff)
    model.apply(_reading(0.0))
    for k in range(1, tau_steps + 1):
        out = model.apply(_reading(k * DT, ft=(1.0,) * 6))
    np.testing.assert_allclose(out.ft_force, 1.0 - 1.0 / math.e, rtol=1e-12)
    assert low_pass_gain(cutoff, 0.0) == 0.0


def test_the_ft_bias_is_constant_within_an_episode() -> None:
    model = SensorModel(SensorModelSettings(profile="realistic", **{**OFF, "ft": True}, ft_force_noise_N=0.0,
                                            ft_torque_noise_Nm=0.0), seed=5)
    offsets = [np.r_[model.apply(_reading(k * DT, ft=(0.0, 0.0, 20.0, 0.0, 0.0, 0.0))).ft_force, 0.0]
               - [0.0, 0.0, 20.0, 0.0] for k in range(20)]
    np.testing.assert_allclose(offsets, [offsets[0]] * 20, atol=1e-12)
    assert np.linalg.norm(offsets[0]) > 0.0


def test_quantisation_error_is_at_most_half_a_step() -> None:
    step = math.radians(0.2)
    q = np.random.default_rng(1).uniform(-1.5, 1.5, 1000)
    out = quantise(q, step)
    assert np.max(np.abs(out - q)) <= step / 2 + 1e-15
    np.testing.assert_allclose(out / step, np.round(out / step), atol=1e-9)
    model = SensorModel(SensorModelSettings(profile="realistic", **{**OFF, "encoders": True}), seed=0)
    sensed = model.apply(_reading(0.0, hand_q=q[:4]))
    np.testing.assert_array_equal(sensed.hand_q, quantise(q[:4], step))
    np.testing.assert_array_equal(sensed.arm_q, np.linspace(-1, 1, 6))  # the arm's encoders: exact


def test_tactile_feels_nothing_below_its_threshold_and_no_exact_point() -> None:
    s = SensorModelSettings(profile="realistic", **{**OFF, "tactile": True}, tactile_point_cutoff_hz=0.0)
    model = SensorModel(s, seed=0)
    out = model.apply(_reading(0.0, normal=[0.0, 0.01, 2.0, 0.0]))
    assert out.tactile_normal_force[1] == 0.0 and np.all(np.isnan(out.tactile_point[1]))
    assert out.tactile_normal_force[2] > 0.0
    exact = _reading(0.0, normal=[0.0, 0.01, 2.0, 0.0])
    assert not np.array_equal(out.tactile_point[2], exact.tactile_point[2])
    quiet = SensorModel(replace(s, tactile_noise_rel=0.0, tactile_point_noise_m=0.0), seed=0)
    out = quiet.apply(exact)
    np.testing.assert_array_equal(out.tactile_normal_force, [0.0, 0.0, 2.0, 0.0])
    np.testing.assert_array_equal(out.tactile_point[2], exact.tactile_point[2])


def _sequence(seed: int) -> np.ndarray:
    model = SensorModel(SensorModelSettings(profile="realistic"), seed=seed)
    rows = []
    for k in range(200):
        t = k * DT
        r = model.apply(_reading(t, pos=(0.01 * t, 0.0, 0.0), ft=(0.0, 0.0, 9.0, 0.0, 0.0, 0.0),
                                 hand_q=[0.1, 0.2, 0.3, 0.4], normal=[0.0, 1.0, 2.0, 0.5]))
        rows.append(np.r_[r.knife_pos, r.knife_rot.ravel(), r.ft_force, r.ft_torque, r.hand_q,
                          r.tactile_normal_force, np.nan_to_num(r.tactile_point.ravel())])
    return np.array(rows)


def test_same_seed_same_sequence_different_seed_different() -> None:
    np.testing.assert_array_equal(_sequence(3), _sequence(3))
    assert not np.array_equal(_sequence(3), _sequence(4))


def test_a_saved_state_repeats_the_reading() -> None:
    model = SensorModel(SensorModelSettings(profile="realistic"), seed=2)
    for k in range(40):
        model.apply(_reading(k * DT, normal=[0.0, 1.0, 0.0, 0.0]))
    state = model.state()
    first = model.apply(_reading(40 * DT, normal=[0.0, 1.0, 0.0, 0.0]))
    model.apply(_reading(41 * DT))
    model.set_state(state)
    again = model.apply(_reading(40 * DT, normal=[0.0, 1.0, 0.0, 0.0]))
    for name in first.__dataclass_fields__:
        np.testing.assert_array_equal(getattr(first, name), getattr(again, name), err_msg=name)


@pytest.mark.parametrize(("key", "value", "words"), [
    ("vision_rate_hz", 0.0, "vision_rate_hz must be > 0"),
    ("ft_cutoff_hz", -5.0, "ft_cutoff_hz must be > 0"),
    ("tactile_noise_rel", 2.0, "tactile_noise_rel must be >= 0 and <= 1"),
    ("vision_latency_s", math.nan, "vision_latency_s must be a finite number"),
])
def test_bad_settings_are_rejected_with_their_name(key, value, words) -> None:
    with pytest.raises(ParameterError, match=words):
        SensorModelSettings(profile="realistic", **{key: value})
    if math.isfinite(value):
        with pytest.raises(InputError, match=f"^override: sensing.{key} must be"):
            override(Scenario(), {f"sensing.{key}": value})


def test_a_bad_sensing_value_on_the_command_line_is_one_sentence_and_exit_2(capsys) -> None:
    assert main(["run", "--phases", "settle", "--set", "sensing.vision_rate_hz=-1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("knifegrip: error:") and "sensing.vision_rate_hz" in err and "\n" not in err
    with pytest.raises(InputError, match="sensing.profile should be 'ideal' or 'realistic'"):
        override(Scenario(), {"sensing.profile": "noisy"})


def test_the_realistic_chef_runs_phase_1_and_reports_its_sensors() -> None:
    """Runs and reports (whether it passes is a measured result, docs/sensing.md)."""
    from knifegrip.episode import run_scenario  # noqa: PLC0415

    s = override(Scenario(), {"sensing.profile": "realistic", "phases": "pivot", "seed": 1})
    report = run_scenario(s, None)
    assert report["sensing"] == {**SensorModelSettings(profile="realistic").resolved(), "profile": "realistic"}
    assert report["scenario"]["sensing"]["profile"] == "realistic"
    assert report["phases"] and report["phases"][0]["name"] == "settle"
    assert isinstance(report["success"], bool) and report["reason"]
    again = run_scenario(s, None)
    assert {k: v for k, v in again.items() if k != "timing"} == {k: v for k, v in report.items() if k != "timing"}


def test_a_disturbance_trial_with_realistic_sensors_restores_the_sensed_state_bit_for_bit() -> None:
    """The snapshot saves the sensor model's state too: the reading after a restore is the one
    the snapshot was taken on, and a trial repeats exactly (cleaver, every channel but vision
    realistic: its phase 1 passes, docs/sensing.md)."""
    from knifegrip.phases.disturbance import DisturbanceSettings, survives  # noqa: PLC0415
    from knifegrip.phases.grasp_run import run_power_grasp  # noqa: PLC0415
    from knifegrip.phases.pivot_run import run_pivot  # noqa: PLC0415

    s = override(Scenario(), {"knife": "cleaver", "sensing.profile": "realistic", "sensing.vision": False})
    scene = compile_scene(s.scene_config())
    pivot = run_pivot(scene, s.pivot_settings())
    assert pivot.success, pivot.reason
    ep = run_power_grasp(scene, pivot, s.grasp.to_settings(), stop_after="grasp").episode
    assert ep.sensors.sensor_model is not None
    snap, reading = ep.snapshot(), ep.reading
    first = survives(ep, snap, "-z_N", 1.0, DisturbanceSettings())
    for name in reading.__dataclass_fields__:
        np.testing.assert_array_equal(getattr(ep.reading, name), getattr(reading, name), err_msg=name)
    assert survives(ep, snap, "-z_N", 1.0, DisturbanceSettings()) == first
