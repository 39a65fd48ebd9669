"""The UR10 model against UR's published numbers (ur10.md) and against its own DH kinematics."""

from __future__ import annotations

import math
import warnings

import mujoco
import numpy as np
import pytest

from knifegrip.errors import ParameterError
from knifegrip.world import collision
from knifegrip.world.ur10 import (
    UR10_BASE,
    UR10_BASE_MASS,
    UR10_DH_D,
    UR10_FLANGE,
    UR10_JOINTS,
    UR10_LINK_COMS,
    UR10_LINK_INERTIAS,
    UR10_LINK_MASSES,
    UR10_LINKS,
    UR10_POSITION_LIMITS,
    UR10_TORQUE_LIMITS,
    add_ur10,
    ur10_fk,
    ur10_frames,
)

UPRIGHT = (0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0, 0.0)
STRETCHED = (0.0, 0.0, 0.0, -math.pi / 2, 0.0, 0.0)  # flange 1.3 m out: the largest shoulder load
HOME = (0.0, -1.9, 1.9, -1.57, -1.57, 0.0)
REACH = (0.4, -1.2, 1.6, -2.0, -1.57, 0.3)
SHOULDER_OFFSET = 0.220941  # ROS physical_parameters.yaml (ur10.md §2)
FOREARM_OFFSET = 0.220941 - 0.1719  # shoulder_offset + elbow_offset


def _arm_model(
    *, floor: bool = False, timestep: float = 0.002
) -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec = mujoco.MjSpec()
    spec.option.timestep = timestep
    if floor:
        spec.worldbody.add_geom(
            name="floor",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[3.0, 3.0, 0.05],
            contype=collision.WORLD_CONTYPE,
            conaffinity=collision.WORLD_CONAFFINITY,
        )
    add_ur10(spec.worldbody)
    model = spec.compile()
    return model, mujoco.MjData(model)


def _set_q(model: mujoco.MjModel, data: mujoco.MjData, q) -> None:
    for name, value in zip(UR10_JOINTS, q):
        data.qpos[model.joint(name).qposadr[0]] = value
    mujoco.mj_forward(model, data)


def _random_qs(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = np.array([r[0] for r in UR10_POSITION_LIMITS])
    hi = np.array([r[1] for r in UR10_POSITION_LIMITS])
    return rng.uniform(lo, hi, size=(n, 6))


# --- (1) reference poses of the fact sheet -------------------------------------------------


@pytest.mark.parametrize(
    ("q", "position", "normal"),
    [
        ((0.0,) * 6, (-1.1843, -0.25614, 0.0116), (0.0, -1.0, 0.0)),
        (UPRIGHT, (0.0, -0.25614, 1.4273), (0.0, -1.0, 0.0)),
    ],
)
def test_reference_poses(q, position, normal) -> None:
    fk = ur10_fk(q)
    np.testing.assert_allclose(fk[:3, 3], position, atol=1e-3)
    np.testing.assert_allclose(fk[:3, 2], normal, atol=1e-9)

    model, data = _arm_model()
    _set_q(model, data, q)
    site = model.site(UR10_FLANGE).id
    np.testing.assert_allclose(data.site_xpos[site], position, atol=1e-3)
    np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3)[:, 2], normal, atol=1e-9)


# --- (2) MuJoCo kinematics == DH kinematics ---------------------------------------------------


def test_mujoco_flange_equals_dh_fk_at_random_configurations() -> None:
    model, data = _arm_model()
    site = model.site(UR10_FLANGE).id
    for q in _random_qs(50):
        _set_q(model, data, q)
        fk = ur10_fk(q)
        np.testing.assert_allclose(data.site_xpos[site], fk[:3, 3], rtol=0, atol=1e-9)
        rot = data.site_xmat[site].reshape(3, 3)
        np.testing.assert_allclose(rot, fk[:3, :3], rtol=0, atol=1e-9)


def test_arm_placement_composes_with_the_parent_pose() -> None:
    spec = mujoco.MjSpec()
    mount = spec.worldbody.add_body(name="mount", pos=[0.3, -0.2, 0.74], quat=[0.9, 0.0, 0.0, 0.3])
    add_ur10(mount, pos=(0.1, 0.0, 0.05), quat=(0.0, 0.0, 0.0, 2.0))  # pi about z, not normalised
    model = spec.compile()
    data = mujoco.MjData(model)
    q = _random_qs(1, seed=3)[0]
    _set_q(model, data, q)
    base = model.body(UR10_BASE).id
    t_base = np.eye(4)
    t_base[:3, :3] = data.xmat[base].reshape(3, 3)
    t_base[:3, 3] = data.xpos[base]
    expected = t_base @ ur10_fk(q)
    site = model.site(UR10_FLANGE).id
    np.testing.assert_allclose(data.site_xpos[site], expected[:3, 3], atol=1e-9)
    np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), expected[:3, :3], atol=1e-9)
    # and the base really is where it was asked to be
    mount_rot = data.xmat[model.body("mount").id].reshape(3, 3)
    expected_base = np.array([0.3, -0.2, 0.74]) + mount_rot @ [0.1, 0.0, 0.05]
    np.testing.assert_allclose(data.xpos[base], expected_base, atol=1e-12)


# --- (3) masses, centres of mass and inertia ----------------------------------------------------


def test_masses_are_the_published_table() -> None:
    model, _ = _arm_model()
    links = [model.body(n).id for n in UR10_LINKS]
    np.testing.assert_allclose(model.body_mass[links], UR10_LINK_MASSES, rtol=0, atol=1e-12)
    assert sum(UR10_LINK_MASSES) == pytest.approx(28.435, abs=1e-12)
    assert model.body_mass[model.body(UR10_BASE).id] == UR10_BASE_MASS == 4.0
    assert model.body_mass.sum() == pytest.approx(28.435 + 4.0, abs=1e-12)


def test_link_coms_and_inertia_tensors_are_the_dh_frame_values() -> None:
    model, data = _arm_model()
    for q in _random_qs(10, seed=1):
        _set_q(model, data, q)
        frames = ur10_frames(q)
        for i, name in enumerate(UR10_LINKS):
            body = model.body(name).id
            frame = frames[i + 1]  # link i's values are given in DH frame i
            com = frame[:3, :3] @ UR10_LINK_COMS[i] + frame[:3, 3]
            np.testing.assert_allclose(data.xipos[body], com, rtol=0, atol=1e-9)
            ixx, iyy, izz, ixy, ixz, iyz = UR10_LINK_INERTIAS[i]
            tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
            expected = frame[:3, :3] @ tensor @ frame[:3, :3].T
            principal = data.ximat[body].reshape(3, 3)
            actual = principal @ np.diag(model.body_inertia[body]) @ principal.T
            np.testing.assert_allclose(actual, expected, rtol=0, atol=1e-9)


# --- (4) actuators and joints -------------------------------------------------------------------


def test_actuators_are_pure_torque_motors_at_the_published_limits() -> None:
    model, _ = _arm_model()
    assert model.nu == 6
    for name, tau in zip(UR10_JOINTS, UR10_TORQUE_LIMITS):
        act = model.actuator(name)
        assert act.trntype[0] == mujoco.mjtTrn.mjTRN_JOINT
        assert act.trnid[0] == model.joint(name).id
        np.testing.assert_array_equal(act.gear, [1, 0, 0, 0, 0, 0])
        assert act.gaintype[0] == mujoco.mjtGain.mjGAIN_FIXED
        assert act.gainprm[0] == 1.0 and not np.any(act.gainprm[1:])
        assert act.biastype[0] == mujoco.mjtBias.mjBIAS_NONE and not np.any(act.biasprm)
        assert act.dyntype[0] == mujoco.mjtDyn.mjDYN_NONE
        assert act.forcelimited[0] and act.ctrllimited[0]
        np.testing.assert_array_equal(act.forcerange, [-tau, tau])
        np.testing.assert_array_equal(act.ctrlrange, [-tau, tau])


def test_motor_torque_reaches_the_joint_and_is_clamped_at_the_limit() -> None:
    model, data = _arm_model()
    data.ctrl[:] = 2.0 * np.asarray(UR10_TORQUE_LIMITS)
    mujoco.mj_forward(model, data)
    dofs = [model.joint(n).dofadr[0] for n in UR10_JOINTS]
    np.testing.assert_array_equal(data.qfrc_actuator[dofs], UR10_TORQUE_LIMITS)


def test_joints_are_z_hinges_with_the_published_ranges() -> None:
    model, _ = _arm_model()
    assert tuple(model.joint(i).name for i in range(model.njnt)) == UR10_JOINTS
    for name, (lo, hi) in zip(UR10_JOINTS, UR10_POSITION_LIMITS):
        joint = model.joint(name)
        assert joint.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        assert joint.limited[0]
        np.testing.assert_array_equal(joint.range, [lo, hi])
        np.testing.assert_array_equal(model.jnt_axis[joint.id], [0, 0, 1])
    tau = 2 * math.pi
    np.testing.assert_allclose(model.jnt_range[:, 1], [tau, tau, math.pi, tau, tau, tau])


def test_ranges_are_radians_even_in_a_degree_spec() -> None:
    spec = mujoco.MjSpec()
    spec.compiler.degree = True  # the MjSpec default
    add_ur10(spec.worldbody)
    model = spec.compile()
    assert model.joint("elbow").range[1] == pytest.approx(math.pi)


# --- (5) gravity compensation --------------------------------------------------------------------


@pytest.mark.parametrize("q", [STRETCHED, HOME, REACH])
def test_gravity_compensation_holds_the_pose(q) -> None:
    model, data = _arm_model(floor=True)
    _set_q(model, data, q)
    q0 = data.qpos.copy()
    max_speed = 0.0
    for _ in range(250):  # 0.5 s at 2 ms
        data.ctrl[:] = data.qfrc_bias  # one actuator per dof, gear 1, same order
        assert np.all(np.abs(data.ctrl) < UR10_TORQUE_LIMITS)  # never clipped
        mujoco.mj_step(model, data)
        max_speed = max(max_speed, float(np.abs(data.qvel).max()))
        assert data.ncon == 0
    assert max_speed < 1e-6
    np.testing.assert_allclose(data.qpos, q0, atol=1e-7)


def test_without_compensation_the_arm_falls() -> None:
    model, data = _arm_model(floor=True)
    _set_q(model, data, HOME)
    mujoco.mj_step(model, data, nstep=50)  # 0.1 s
    assert np.abs(data.qvel).max() > 0.1


# --- collision geometry ------------------------------------------------------------------------


def _collision_geoms(model: mujoco.MjModel) -> list[int]:
    return [g for g in range(model.ngeom) if model.geom_contype[g] or model.geom_conaffinity[g]]


def _inside_any(
    model: mujoco.MjModel, data: mujoco.MjData, point: np.ndarray, geoms: list[int]
) -> bool:
    tol = 1e-9  # points on a flat face count as inside
    for g in geoms:
        local = data.geom_xmat[g].reshape(3, 3).T @ (point - data.geom_xpos[g])
        r, half = model.geom_size[g, 0], model.geom_size[g, 1]
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
            z = np.clip(local[2], -half, half)
            if np.linalg.norm(local - [0.0, 0.0, z]) <= r + tol:
                return True
        elif abs(local[2]) <= half + tol and np.hypot(local[0], local[1]) <= r + tol:
            return True
    return False


def test_collision_geoms_carry_the_arm_bits_and_visuals_none() -> None:
    model, _ = _arm_model()
    collide = _collision_geoms(model)
    assert len(collide) == 10
    for g in range(model.ngeom):
        if g in collide:
            assert model.geom_contype[g] == collision.ARM_CONTYPE
            assert model.geom_conaffinity[g] == collision.ARM_CONAFFINITY
            assert model.geom_group[g] == 3
        else:
            assert model.geom_group[g] == 1


def test_capsules_cover_the_physical_link_centrelines() -> None:
    """Points on the offset centrelines (§2 URDF offsets), not the DH plane, are inside geoms."""
    model, data = _arm_model()
    geoms = _collision_geoms(model)
    d1, _, _, d4, d5, d6 = UR10_DH_D
    t = np.linspace(0.0, 1.0, 25)
    # (DH frame index, start, end) of each segment of the centreline polyline
    segments = [
        (0, (0, 0, 0.01), (0, 0, d1)),  # pan axis
        (1, (0, 0, 0), (0, 0, SHOULDER_OFFSET)),  # across to the upper arm
        (2, (0.612, 0, SHOULDER_OFFSET), (0, 0, SHOULDER_OFFSET)),  # upper arm, shoulder to elbow
        (2, (0, 0, SHOULDER_OFFSET), (0, 0, FOREARM_OFFSET)),  # step back at the elbow
        (3, (0.5723, 0, FOREARM_OFFSET), (0, 0, FOREARM_OFFSET)),  # forearm
        (3, (0, 0, FOREARM_OFFSET), (0, 0, d4)),  # wrist 1
        (4, (0, 0, 0), (0, 0, d5)),  # wrist 2
        (5, (0, 0, 0), (0, 0, d6)),  # wrist 3 up to the flange face
    ]
    for q in [np.zeros(6), *_random_qs(5, seed=2)]:
        _set_q(model, data, q)
        frames = ur10_frames(q)
        for index, start, end in segments:
            for s in t:
                local = (1 - s) * np.asarray(start, float) + s * np.asarray(end, float)
                point = frames[index][:3, :3] @ local + frames[index][:3, 3]
                assert _inside_any(model, data, point, geoms), (index, local)


def test_no_geom_passes_the_flange_face_or_the_base_plane() -> None:
    model, data = _arm_model()
    site = model.site(UR10_FLANGE).id
    wrist_3 = model.body("wrist_3_link").id
    low_bodies = {model.body(UR10_BASE).id, model.body("shoulder_link").id}
    for q in _random_qs(5, seed=4):
        _set_q(model, data, q)
        normal = data.site_xmat[site].reshape(3, 3)[:, 2]
        for g in range(model.ngeom):
            axis = data.geom_xmat[g].reshape(3, 3)[:, 2]
            r, half = model.geom_size[g, 0], model.geom_size[g, 1]
            if model.geom_bodyid[g] == wrist_3:
                # axis is along the flange normal: extent = half + (r for a capsule cap)
                reach = half + (r if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE else 0.0)
                tip = (data.geom_xpos[g] - data.site_xpos[site]) @ normal + reach
                assert abs(abs(axis @ normal) - 1.0) < 1e-12
                assert tip <= 1e-12
            if model.geom_bodyid[g] in low_bodies:
                reach = half + (r if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE else 0.0)
                assert data.geom_xpos[g][2] - reach >= -1e-12


# --- API ----------------------------------------------------------------------------------------


def test_names_returned_elements_and_no_warnings() -> None:
    spec = mujoco.MjSpec()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        arm = add_ur10(spec.worldbody)
    assert arm.joint_names == UR10_JOINTS == arm.actuator_names
    assert arm.base.name == UR10_BASE
    assert tuple(b.name for b in arm.links) == UR10_LINKS
    assert arm.flange.name == UR10_FLANGE and arm.flange.parent.name == "wrist_3_link"
    assert spec.site(UR10_FLANGE) is arm.flange  # the references live in the caller's spec
    arm.flange.parent.add_body(name="tool", pos=list(arm.flange.pos)).add_geom(size=[0.01, 0, 0])
    model = spec.compile()
    assert model.body("tool").parentid[0] == model.body("wrist_3_link").id


def test_prefix_allows_two_arms() -> None:
    spec = mujoco.MjSpec()
    left = add_ur10(spec.worldbody, pos=(0.0, 0.5, 0.0), prefix="left_")
    add_ur10(spec.worldbody, pos=(0.0, -0.5, 0.0), prefix="right_")
    model = spec.compile()
    assert model.nu == 12 and model.njnt == 12
    assert left.flange.name == "left_flange"
    assert model.actuator("right_elbow").trnid[0] == model.joint("right_elbow").id


def test_bad_arguments_raise_parameter_errors() -> None:
    spec = mujoco.MjSpec()
    with pytest.raises(ParameterError, match="pos"):
        add_ur10(spec.worldbody, pos=(0.0, 0.0))
    with pytest.raises(ParameterError, match="quat"):
        add_ur10(spec.worldbody, quat=(0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ParameterError, match="damping"):
        add_ur10(spec.worldbody, damping=(1.0,) * 5)
    with pytest.raises(ParameterError, match="q"):
        ur10_fk([0.0] * 5)
    with pytest.raises(ParameterError, match="q"):
        ur10_fk([0.0, 0.0, float("nan"), 0.0, 0.0, 0.0])


def test_spec_with_the_arm_saves_and_reloads() -> None:
    spec = mujoco.MjSpec()
    add_ur10(spec.worldbody, pos=(0.0, 0.0, 0.74))
    model = spec.compile()
    reloaded = mujoco.MjSpec.from_string(spec.to_xml()).compile()
    assert (reloaded.nbody, reloaded.njnt, reloaded.nu, reloaded.ngeom) == (
        model.nbody, model.njnt, model.nu, model.ngeom
    )
    q = _random_qs(1, seed=5)[0]
    poses = []
    for m in (model, reloaded):
        data = mujoco.MjData(m)
        _set_q(m, data, q)
        poses.append(data.site_xpos[m.site(UR10_FLANGE).id].copy())
    np.testing.assert_allclose(poses[0], poses[1], atol=1e-5)  # XML keeps 6 significant digits
