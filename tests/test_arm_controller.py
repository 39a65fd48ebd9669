"""The task-space arm controller (paper Sec. II-F) and the actuator map, in closed loop.

A UR10 with an F/T sensor and the Shadow Hand on its flange, over a bare floor. The hand's
joints are held by joint PD + gravity compensation; the arm moves the palm. Tracking errors are
measured on the simulation's own palm frame (ground truth), not on the controller's estimate.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

from knifegrip.world.motors import ActuatorMap
from knifegrip.control.arm_controller import (
    DEFAULT_KD,
    ArmController,
    ArmControllerConfig,
    LoadCompensation,
    PoseTarget,
    PoseTrajectory,
    QuinticPoseMove,
    hold_pose,
)
from knifegrip.control.joint_hold import JointHold
from knifegrip.control.robot_model import RobotModel
from knifegrip.control.sensing import Reading, SensorLayout, Sensors
from knifegrip.errors import ParameterError
from knifegrip.world import collision
from knifegrip.world.contact import ContactSettings, apply_physics_options
from knifegrip.world.shadow_hand import (
    ACTUATED_JOINTS,
    COUPLED_JOINTS,
    HAND_JOINTS,
    HAND_TORQUE_LIMITS,
    add_shadow_hand,
)
from knifegrip.world.ur10 import UR10_JOINTS, UR10_TORQUE_LIMITS, add_ur10

HOME = (0.0, -1.9, 1.9, -1.57, -1.57, 0.0)
"""The scene's home pose: palm about 0.35 m above the base, fingers down."""
BASE_HEIGHT = 0.74
SETTLE = 0.3
"""Joint hold before the arm controller takes over [s] (as an episode starts from home)."""
FT_MASS, FT_RADIUS, FT_THICKNESS = 0.1, 0.0325, 0.0157  # as knifegrip.world.scene
PALM = "rh_palm"

MOVE = np.array([0.10, 0.0, 0.0])
"""Palm displacement of the tracking test [m]: 10 cm along world x."""
TURN = np.deg2rad(20.0) * np.array([0.0, 0.0, 1.0])
"""Palm rotation of the tracking test [rad]: 20 deg about world z."""
MOVE_SECONDS = 2.0
FINGER_WAVE = {
    **{f"rh_{f}J{j}": 0.7 for f in ("FF", "MF", "RF", "LF") for j in (3, 2)},  # J1 follows J2
    "rh_THJ4": 0.5,
    "rh_THJ5": 0.4,
}
"""Joint -> amplitude a [rad] of the finger motion: fist and back, within every joint range."""


def _build_model() -> mujoco.MjModel:
    """Floor, UR10 at table height, F/T sensor body on the flange, Shadow Hand on the sensor."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    apply_physics_options(spec, ContactSettings())  # the scene's 2 ms step and integrator
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3.0, 3.0, 0.05],
        contype=collision.WORLD_CONTYPE,
        conaffinity=collision.WORLD_CONAFFINITY,
    )
    arm = add_ur10(spec.worldbody, pos=(0.0, 0.0, BASE_HEIGHT))
    flange = arm.flange
    # as knifegrip.world.scene._add_ft_sensor: the sensor site on the arm-side face
    sensor = flange.parent.add_body(name="ft_sensor", pos=list(flange.pos), quat=list(flange.quat))
    sensor.add_geom(
        name="ft_housing",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        pos=[0, 0, FT_THICKNESS / 2],
        size=[FT_RADIUS, FT_THICKNESS / 2, 0],
        mass=FT_MASS,
        contype=collision.ARM_CONTYPE,
        conaffinity=collision.ARM_CONAFFINITY,
    )
    sensor.add_site(name="ft_site", pos=[0, 0, 0])
    sensors = (("ft_force", mujoco.mjtSensor.mjSENS_FORCE), ("ft_torque", mujoco.mjtSensor.mjSENS_TORQUE))
    for name, kind in sensors:
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname="ft_site")
    add_shadow_hand(spec, sensor.add_site(name="hand_mount", pos=[0, 0, FT_THICKNESS]))
    # A free stand-in for the knife, out of reach on the floor (the sensing layout needs one).
    knife = spec.worldbody.add_body(name="knife", pos=[1.5, 1.5, 0.011])
    knife.add_freejoint()
    knife.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.01, 0.01], density=1000)
    return spec.compile()


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return _build_model()


def _layout(model: mujoco.MjModel) -> SensorLayout:
    return SensorLayout.from_model(
        model,
        arm_joints=UR10_JOINTS,
        hand_joints=HAND_JOINTS,
        force_sensor="ft_force",
        torque_sensor="ft_torque",
        knife_body="knife",
        tactile_geoms=[],
    )


@dataclass(frozen=True)
class Log:
    """One closed-loop run, sampled after every physics step."""

    time: np.ndarray
    position_error: np.ndarray
    """|p_d - p| of the true palm frame [m]."""
    angle_error: np.ndarray
    """Angle of R_d R^T of the true palm frame [rad]."""
    drift: np.ndarray
    """|p - p(start)| of the true palm frame [m]."""
    arm_tau: np.ndarray
    """(n, 6) commanded arm torques before the limits [N m]."""
    saturated: np.ndarray
    """(n,) any motor clipped at that tick."""
    arm_saturated: np.ndarray
    """(n,) any arm motor clipped at that tick."""


def _run(
    model: mujoco.MjModel,
    *,
    load: LoadCompensation,
    seconds: float,
    trajectory: Callable[[float, np.ndarray, np.ndarray], PoseTrajectory] | None = None,
    finger_wave_hz: float = 0.0,
) -> Log:
    """Hold everything for `SETTLE`, then run the arm controller at 500 Hz for `seconds`.

    `trajectory(t0, p0, R0)` returns the palm target as a function of time (None: hold the
    pose of the hand-over). With `finger_wave_hz`, the joints of `FINGER_WAVE` follow
    a (1 - cos 2 pi f t) rad from home (one close-open cycle per period).
    """
    data = mujoco.MjData(model)
    layout = _layout(model)
    data.qpos[layout.arm_qpos] = HOME
    mujoco.mj_forward(model, data)
    sensors = Sensors(model, layout)
    hand_home = data.qpos[layout.hand_qpos].copy()
    hold = JointHold(RobotModel(model, layout), arm_ref=np.array(HOME), hand_ref=hand_home)
    amap = ActuatorMap.from_model(model, arm_joints=UR10_JOINTS, hand_joints=HAND_JOINTS, coupled=COUPLED_JOINTS)
    arm = ArmController(model, layout, ArmControllerConfig(load=load))
    palm = model.body(PALM).id
    truth = mujoco.MjData(model)  # ground truth: kinematics of the simulation's current qpos

    def true_palm() -> tuple[np.ndarray, np.ndarray]:
        # After mj_step, data.xpos still belongs to the state before the step; recompute it on
        # a scratch copy instead of touching the simulation's data.
        truth.qpos[:] = data.qpos
        mujoco.mj_kinematics(model, truth)
        return truth.xpos[palm].copy(), truth.xmat[palm].reshape(3, 3).copy()

    waving = np.array([HAND_JOINTS.index(j) for j in FINGER_WAVE])
    wave_amplitude = np.array(list(FINGER_WAVE.values()))

    steps = int(round(SETTLE / model.opt.timestep))
    for _ in range(steps):  # the home hold: joint PD + gravity compensation on everything
        arm_tau, hand_tau = hold.joint_torques(sensors.read(data))
        data.ctrl[:], _ = amap.ctrl(arm_tau, hand_tau)
        mujoco.mj_step(model, data)

    reading = sensors.read(data)
    t0 = reading.time
    p0, r0 = (x.copy() for x in arm.frame_pose(reading))
    target_of = trajectory(t0, p0, r0) if trajectory is not None else (lambda t: hold_pose(p0, r0))
    start, _ = true_palm()
    n = int(round(seconds / model.opt.timestep))
    log = {k: np.zeros(n) for k in ("time", "position_error", "angle_error", "drift")}
    taus = np.zeros((n, 6))
    saturated, arm_saturated = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    for k in range(n):
        reading = sensors.read(data)
        if finger_wave_hz > 0.0:
            phase = 2.0 * np.pi * finger_wave_hz * (reading.time - t0)
            hold.hand_ref = hand_home.copy()
            hold.hand_ref[waving] = hand_home[waving] + wave_amplitude * (1.0 - np.cos(phase))
        arm_tau = arm.joint_torques(reading, target_of(reading.time))
        _, hand_tau = hold.joint_torques(reading)
        data.ctrl[:], sat = amap.ctrl(arm_tau, hand_tau)
        mujoco.mj_step(model, data)
        # ground truth after the step, against the target at the new time
        target = target_of(data.time)
        pos, rot = true_palm()
        err_rot = target.rotation @ rot.T
        log["time"][k] = data.time - t0
        log["position_error"][k] = np.linalg.norm(target.position - pos)
        log["angle_error"][k] = np.arccos(np.clip((np.trace(err_rot) - 1.0) / 2.0, -1.0, 1.0))
        log["drift"][k] = np.linalg.norm(pos - start)
        taus[k], saturated[k], arm_saturated[k] = arm_tau, sat.any(), sat[: amap.n_arm].any()
    return Log(**log, arm_tau=taus, saturated=saturated, arm_saturated=arm_saturated)


def _quintic_move(t0: float, p0: np.ndarray, r0: np.ndarray) -> QuinticPoseMove:
    return QuinticPoseMove(p0, r0, MOVE, TURN, MOVE_SECONDS, start_time=t0)


# --- the actuator map ------------------------------------------------------------------------


def test_actuator_map_adds_the_follower_torque_to_the_leader_motor(model: mujoco.MjModel) -> None:
    amap = ActuatorMap.from_model(model, arm_joints=UR10_JOINTS, hand_joints=HAND_JOINTS, coupled=COUPLED_JOINTS)
    assert amap.n_motors == 26 and amap.nu == model.nu
    rng = np.random.default_rng(1)
    arm_tau = rng.uniform(-10, 10, 6)
    hand_tau = rng.uniform(-0.1, 0.1, 24)
    ctrl, saturated = amap.ctrl(arm_tau, hand_tau)
    assert not saturated.any()
    for name, tau in zip(UR10_JOINTS, arm_tau):
        assert ctrl[model.actuator(name).id] == tau
    for name in ACTUATED_JOINTS:
        expected = hand_tau[HAND_JOINTS.index(name)]
        followers = [f for f, lead in COUPLED_JOINTS.items() if lead == name]
        expected += sum(hand_tau[HAND_JOINTS.index(f)] for f in followers)
        assert ctrl[model.actuator(name).id] == pytest.approx(expected, abs=1e-15)


def _coupled_drift(model: mujoco.MjModel, *, virtual_work: bool) -> float:
    """Max |q - q(0)| [rad] of the bent FF J2/J1 pair over 0.5 s under gravity compensation.

    The arm is held by joint PD; every hand joint gets only its gravity torque (no PD). With
    `virtual_work` the J1 share reaches the FFJ2 motor through the map; without it is dropped.
    """
    data = mujoco.MjData(model)
    layout = _layout(model)
    data.qpos[layout.arm_qpos] = HOME
    bent = {"rh_FFJ3": 0.8, "rh_FFJ2": 0.8, "rh_FFJ1": 0.8}  # initial state, J1 = J2
    for name, q in bent.items():
        data.qpos[model.joint(name).qposadr[0]] = q
    mujoco.mj_forward(model, data)
    sensors = Sensors(model, layout)
    hold = JointHold(
        RobotModel(model, layout), arm_ref=np.array(HOME), hand_ref=data.qpos[layout.hand_qpos].copy(),
        hand_gains=(0.0, 0.0),
    )
    amap = ActuatorMap.from_model(model, arm_joints=UR10_JOINTS, hand_joints=HAND_JOINTS, coupled=COUPLED_JOINTS)
    j1 = HAND_JOINTS.index("rh_FFJ1")
    dof = model.joint("rh_FFJ2").dofadr[0]
    start = data.qpos[model.joint("rh_FFJ2").qposadr[0]]
    drift = 0.0
    for _ in range(250):
        arm_tau, hand_tau = hold.joint_torques(sensors.read(data))
        if not virtual_work:
            hand_tau[j1] = 0.0
        data.ctrl[:], _ = amap.ctrl(arm_tau, hand_tau)
        mujoco.mj_step(model, data)
        drift = max(drift, abs(data.qpos[model.jnt_qposadr[model.dof_jntid[dof]]] - start))
    return drift


def test_actuator_map_virtual_work_balances_a_coupled_pair(model: mujoco.MjModel) -> None:
    """V^T tau: gravity torques on J2 and J1, both sent to the J2 motor, hold the pair still."""
    held = _coupled_drift(model, virtual_work=True)
    dropped = _coupled_drift(model, virtual_work=False)
    assert held < 1e-5
    assert dropped > 10 * held


def test_actuator_map_clips_to_the_motor_limits_and_reports_it(model: mujoco.MjModel) -> None:
    amap = ActuatorMap.from_model(model, arm_joints=UR10_JOINTS, hand_joints=HAND_JOINTS, coupled=COUPLED_JOINTS)
    arm_tau = np.array([1000.0, -1000.0, 0.0, 0.0, 0.0, 0.0])
    hand_tau = np.zeros(24)
    hand_tau[HAND_JOINTS.index("rh_MFJ2")] = 0.5
    hand_tau[HAND_JOINTS.index("rh_MFJ1")] = 0.5  # 1.0 on the MFJ2 motor, limit 0.7245
    ctrl, saturated = amap.ctrl(arm_tau, hand_tau)
    assert ctrl[model.actuator("shoulder_pan").id] == UR10_TORQUE_LIMITS[0]
    assert ctrl[model.actuator("shoulder_lift").id] == -UR10_TORQUE_LIMITS[1]
    assert ctrl[model.actuator("rh_MFJ2").id] == HAND_TORQUE_LIMITS["rh_MFJ2"]
    names = [model.actuator(i).name for i in amap.motor_ids[saturated]]
    assert sorted(names) == ["rh_MFJ2", "shoulder_lift", "shoulder_pan"]


def test_actuator_map_rejects_a_wrong_shape(model: mujoco.MjModel) -> None:
    amap = ActuatorMap.from_model(model, arm_joints=UR10_JOINTS, hand_joints=HAND_JOINTS, coupled=COUPLED_JOINTS)
    with pytest.raises(ParameterError, match="hand_tau"):
        amap.ctrl(np.zeros(6), np.zeros(20))


# --- the arm controller ----------------------------------------------------------------------


def test_private_model_is_the_arm_alone_up_to_the_sensor(model: mujoco.MjModel) -> None:
    """M_a and N_a of the controller equal those of a UR10 that ends at the F/T sensor."""
    arm_only = mujoco.MjSpec()
    arm_only.compiler.degree = False
    apply_physics_options(arm_only, ContactSettings())
    add_ur10(arm_only.worldbody, pos=(0.0, 0.0, BASE_HEIGHT))
    bare = arm_only.compile()
    rng = np.random.default_rng(2)
    layout = _layout(model)
    controller = ArmController(model, layout)
    q, qd = rng.uniform(-2, 2, 6), rng.uniform(-1, 1, 6)
    bare_data = mujoco.MjData(bare)
    bare_data.qpos[:], bare_data.qvel[:] = q, qd
    mujoco.mj_forward(bare, bare_data)
    mass = np.zeros((6, 6))
    mujoco.mj_fullM(bare, bare_data, mass)
    reading = _reading_at(layout, q, qd, rng.uniform(-0.5, 0.5, 24))
    mass_a, bias_a = controller.arm_dynamics(reading)
    np.testing.assert_allclose(mass_a, mass, atol=1e-12)
    # N_a = gravity + Coriolis + the model's joint damping
    np.testing.assert_allclose(bias_a, bare_data.qfrc_bias - bare_data.qfrc_passive, atol=1e-10)
    # and the hand is really gone: the full-load model differs by the 5 kg
    rigid_hand = ArmController(model, layout, ArmControllerConfig(load="model"))
    full_mass, full_bias = rigid_hand.arm_dynamics(reading)
    assert np.abs(full_bias - bias_a).max() > 10.0
    assert np.abs(full_mass - mass_a).max() > 0.1


def test_sensor_term_at_rest_is_the_hand_weight_seen_by_the_arm(model: mujoco.MjModel) -> None:
    """Sign and frame of J_s^T f_s: at rest it equals the arm torques of the hand's gravity."""
    data = mujoco.MjData(model)
    layout = _layout(model)
    data.qpos[layout.arm_qpos] = (0.3, -1.6, 1.7, -1.2, -1.4, 0.5)  # sensor axes off world
    mujoco.mj_forward(model, data)
    sensors = Sensors(model, layout)
    hold = JointHold(RobotModel(model, layout), arm_ref=data.qpos[layout.arm_qpos].copy(),
                     hand_ref=data.qpos[layout.hand_qpos].copy())
    amap = ActuatorMap.from_model(model, arm_joints=UR10_JOINTS, hand_joints=HAND_JOINTS, coupled=COUPLED_JOINTS)
    for _ in range(500):
        data.ctrl[:], _ = amap.ctrl(*hold.joint_torques(sensors.read(data)))
        mujoco.mj_step(model, data)
    reading = sensors.read(data)
    assert np.abs(reading.arm_qd).max() < 1e-3  # settled
    torques = {}
    for load in ("sensor", "model", "none"):
        controller = ArmController(model, layout, ArmControllerConfig(load=load))
        p, r = controller.frame_pose(reading)
        torques[load] = controller.joint_torques(reading, hold_pose(p, r))
    sensed = torques["sensor"] - torques["none"]  # J_s^T f_s
    modelled = torques["model"] - torques["none"]  # the hand's share of the bias (plus M_a change)
    assert np.abs(sensed).max() > 10.0  # a 5 kg load on the shoulder
    np.testing.assert_allclose(sensed, modelled, atol=0.05)


def _reading_at(layout: SensorLayout, q: np.ndarray, qd: np.ndarray, hand_q: np.ndarray) -> Reading:
    z3 = np.zeros(3)
    return Reading(
        time=0.0, arm_q=q, arm_qd=qd, hand_q=hand_q, hand_qd=np.zeros(24), ft_force=z3, ft_torque=z3,
        knife_pos=z3, knife_rot=np.eye(3), knife_lin_vel=z3, knife_ang_vel=z3,
        tactile_force=np.zeros((0, 3)), tactile_point=np.zeros((0, 3)), tactile_normal_force=np.zeros(0),
    )


def test_quintic_pose_move_is_consistent_with_its_derivatives() -> None:
    rot0 = np.eye(3)
    move = QuinticPoseMove(np.zeros(3), rot0, MOVE, TURN, MOVE_SECONDS, start_time=1.0)
    h = 1e-5
    for t in (1.3, 2.0, 2.7):
        a, b, mid = move(t - h), move(t + h), move(t)
        np.testing.assert_allclose((b.position - a.position) / (2 * h), mid.linear_velocity, atol=1e-7)
        accel = (b.linear_velocity - a.linear_velocity) / (2 * h)
        np.testing.assert_allclose(accel, mid.linear_acceleration, atol=1e-6)
        skew = (b.rotation - a.rotation) / (2 * h) @ mid.rotation.T  # [omega]x
        omega = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
        np.testing.assert_allclose(omega, mid.angular_velocity, atol=1e-7)
    end = move(10.0)
    np.testing.assert_allclose(end.position, MOVE, atol=1e-15)
    assert np.degrees(np.arccos((np.trace(end.rotation) - 1) / 2)) == pytest.approx(20.0)
    assert not end.linear_velocity.any() and not end.angular_acceleration.any()


def test_arm_tracks_a_quintic_palm_move_with_the_sensor_term(model: mujoco.MjModel) -> None:
    """10 cm and 20 deg in 2 s: the palm stays within 2 mm and 0.5 deg of the target throughout."""
    log = _run(model, load="sensor", seconds=MOVE_SECONDS + 0.5, trajectory=_quintic_move)
    assert log.position_error.max() < 2e-3
    assert np.degrees(log.angle_error.max()) < 0.5
    assert log.position_error[-1] < 1e-4  # at rest at the goal
    assert not log.saturated.any()
    assert np.all(np.abs(log.arm_tau) <= np.array(UR10_TORQUE_LIMITS))


def test_without_any_load_compensation_the_same_move_misses_the_bound(model: mujoco.MjModel) -> None:
    """The bound above discriminates: leaving the 5 kg hand to feedback breaks it."""
    log = _run(model, load="none", seconds=MOVE_SECONDS + 0.5, trajectory=_quintic_move)
    assert log.position_error.max() > 2e-3


def test_arm_holds_the_palm_still_while_the_fingers_move(model: mujoco.MjModel) -> None:
    """Fingers open and close once a second; the palm drifts < 1 mm over 1 s."""
    log = _run(model, load="sensor", seconds=1.0, finger_wave_hz=1.0)
    assert log.drift.max() < 1e-3
    assert np.degrees(log.angle_error.max()) < 0.5
    assert not log.arm_saturated.any()  # the fingers' motors may saturate, the arm's may not
    assert np.all(np.abs(log.arm_tau) <= np.array(UR10_TORQUE_LIMITS))


def test_without_the_sensor_term_the_fingers_move_the_palm(model: mujoco.MjModel) -> None:
    """The drift bound discriminates: without J_s^T f_s the 5 kg hand is left to feedback and
    the palm sags by centimetres (mostly its weight; the fingers' reaction is far smaller)."""
    log = _run(model, load="none", seconds=1.0, finger_wave_hz=1.0)
    assert log.drift.max() > 1e-3


def test_config_rejects_bad_gains() -> None:
    with pytest.raises(ParameterError, match="kp"):
        ArmControllerConfig(kp=(1000.0,) * 5)
    with pytest.raises(ParameterError, match="load"):
        ArmControllerConfig(load="magic")  # type: ignore[arg-type]


def test_set_damping_acts_on_the_velocity_error_only_and_rejects_bad_values(model: mujoco.MjModel) -> None:
    layout = _layout(model)
    data = mujoco.MjData(model)
    sensors = Sensors(model, layout)
    rng = np.random.default_rng(5)
    data.qvel[layout.arm_dof] = rng.uniform(-0.5, 0.5, 6)
    mujoco.mj_forward(model, data)
    reading = sensors.read(data)
    a, b = ArmController(model, layout), ArmController(model, layout)
    pos, rot = data.xpos[model.body("rh_palm").id].copy(), data.xmat[model.body("rh_palm").id].reshape(3, 3).copy()
    target = hold_pose(pos, rot)
    still_arm = a.joint_torques(reading, target)
    b.set_damping([2 * DEFAULT_KD] * 6)
    assert not np.allclose(b.joint_torques(reading, target), still_arm)  # the arm moves: more damping
    with pytest.raises(ParameterError, match="kd"):
        a.set_damping([1.0] * 5)
    with pytest.raises(ParameterError, match="kd"):
        a.set_damping([-1.0] * 6)


def test_hold_pose_target_is_at_rest() -> None:
    target: PoseTarget = hold_pose([0.1, 0.2, 0.3], np.eye(3))
    assert not target.linear_velocity.any() and not target.angular_acceleration.any()
