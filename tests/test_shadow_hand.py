"""Tests of the Shadow Hand model built from the gymnasium-robotics files."""

from __future__ import annotations

import importlib.resources
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest

from knifegrip.world import shadow_hand as sh
from knifegrip.world.collision import HAND_CONAFFINITY, HAND_CONTYPE

FLEX_SECONDS = 2.0


def _scene(*, gravity: bool = True, mount_pos=(0.0, 0.0, 1.0), mount_quat=(1.0, 0.0, 0.0, 0.0),
           frame: bool = False, **kwargs) -> tuple[mujoco.MjSpec, sh.ShadowHandSpec]:
    spec = mujoco.MjSpec()
    if not gravity:
        spec.option.gravity = [0.0, 0.0, 0.0]
    if frame:
        mount = spec.worldbody.add_frame(pos=list(mount_pos), quat=list(mount_quat))
    else:
        mount = spec.worldbody.add_site(name="mount", pos=list(mount_pos), quat=list(mount_quat))
    return spec, sh.add_shadow_hand(spec, mount, **kwargs)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return _scene()[0].compile()


@pytest.fixture(scope="module")
def gym_model() -> mujoco.MjModel:
    path = importlib.resources.files("gymnasium_robotics") / "envs/assets/hand/reach.xml"
    return mujoco.MjSpec.from_file(str(path)).compile()


def _names(m: mujoco.MjModel, obj: mujoco.mjtObj, n: int) -> list[str]:
    return [mujoco.mj_id2name(m, obj, i) for i in range(n)]


# --- names and ranges --------------------------------------------------------------------


def test_constants_are_consistent() -> None:
    assert len(sh.HAND_JOINTS) == 24 and len(set(sh.HAND_JOINTS)) == 24
    assert len(sh.ACTUATED_JOINTS) == 20
    assert set(sh.HAND_TORQUE_LIMITS) == set(sh.ACTUATED_JOINTS)
    assert tuple(sh.FINGER_JOINTS) == sh.FINGERS == ("th", "ff", "mf", "rf", "lf")
    assert sorted(sh.GYM_TO_SHADOW.values()) == sorted(sh.HAND_JOINTS)
    assert sh.GYM_TO_SHADOW["robot0:FFJ0"] == "rh_FFJ1"
    assert sh.GYM_TO_SHADOW["robot0:THJ4"] == "rh_THJ5"
    assert sh.GYM_TO_SHADOW["robot0:WRJ1"] == "rh_WRJ2"


def test_joints_have_shadow_names_and_gym_ranges(model: mujoco.MjModel) -> None:
    assert model.njnt == 24
    assert tuple(_names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt)) == sh.HAND_JOINTS
    expected = {  # gym ranges; THJ1/THJ2 differ from the real hand (−15°…90°, ±40°)
        "rh_THJ1": (-1.571, 0.0),
        "rh_THJ2": (-0.524, 0.524),
        "rh_THJ5": (-1.047, 1.047),
        "rh_WRJ2": (-0.489, 0.14),
        "rh_WRJ1": (-0.698, 0.489),
        "rh_FFJ3": (0.0, 1.571),
        "rh_FFJ1": (0.0, 1.571),
        "rh_LFJ5": (0.0, 0.785),
        "rh_RFJ4": (-0.349, 0.349),
    }
    for name, rng in expected.items():
        np.testing.assert_allclose(model.joint(name).range, rng, atol=1e-12, err_msg=name)


def test_shift_matches_gym_model(model: mujoco.MjModel, gym_model: mujoco.MjModel) -> None:
    """Each gym joint maps to the Shadow joint on the same body with the same axis and range."""
    for gym_name, name in sh.GYM_TO_SHADOW.items():
        g, j = gym_model.joint(gym_name), model.joint(name)
        gym_body = gym_model.body(int(g.bodyid[0])).name.removeprefix("robot0:")
        assert model.body(int(j.bodyid[0])).name == "rh_" + gym_body
        np.testing.assert_allclose(j.range, g.range)
        np.testing.assert_allclose(model.jnt_axis[j.id], gym_model.jnt_axis[g.id])
        np.testing.assert_allclose(model.dof_damping[j.dofadr], gym_model.dof_damping[g.dofadr])
        np.testing.assert_allclose(model.dof_armature[j.dofadr], gym_model.dof_armature[g.dofadr])


def test_bodies_have_shadow_names(model: mujoco.MjModel) -> None:
    bodies = set(_names(model, mujoco.mjtObj.mjOBJ_BODY, model.nbody))
    for name in ("rh_forearm", "rh_wrist", "rh_palm", "rh_ffproximal", "rh_lfmetacarpal",
                 "rh_thbase", "rh_thhub", *sh.DISTAL_BODIES.values()):
        assert name in bodies
    geoms = set(_names(model, mujoco.mjtObj.mjOBJ_GEOM, model.ngeom))
    assert not any("robot0" in n for n in bodies | geoms)


# --- actuation and coupling ----------------------------------------------------------------


def test_twenty_torque_motors_with_gym_force_limits(model: mujoco.MjModel) -> None:
    assert model.nu == 20
    assert tuple(_names(model, mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu)) == sh.ACTUATED_JOINTS
    for i, joint in enumerate(sh.ACTUATED_JOINTS):
        tau = sh.HAND_TORQUE_LIMITS[joint]
        assert model.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT
        assert model.joint(int(model.actuator_trnid[i, 0])).name == joint
        np.testing.assert_array_equal(model.actuator_gear[i], [1, 0, 0, 0, 0, 0])
        np.testing.assert_array_equal(model.actuator_forcerange[i], [-tau, tau])
        np.testing.assert_array_equal(model.actuator_ctrlrange[i], [-tau, tau])
        assert model.actuator_ctrllimited[i] and model.actuator_forcelimited[i]
        assert model.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_FIXED
        assert model.actuator_gainprm[i, 0] == 1.0
        assert model.actuator_biastype[i] == mujoco.mjtBias.mjBIAS_NONE
        assert not model.actuator_biasprm[i].any()
        assert model.actuator_dyntype[i] == mujoco.mjtDyn.mjDYN_NONE
    limits = {"rh_WRJ2": 4.785, "rh_WRJ1": 2.175, "rh_FFJ4": 0.9, "rh_MFJ3": 0.9,
              "rh_RFJ2": 0.7245, "rh_LFJ5": 0.9, "rh_THJ5": 2.3722, "rh_THJ4": 1.45,
              "rh_THJ3": 0.99, "rh_THJ2": 0.99, "rh_THJ1": 0.81}
    for name, tau in limits.items():
        assert model.actuator(name).forcerange[1] == tau


def test_motor_limits_are_the_gym_force_ranges(gym_model: mujoco.MjModel) -> None:
    for i in range(gym_model.nu):
        gym_joint = gym_model.joint(int(gym_model.actuator_trnid[i, 0])).name
        tau = sh.HAND_TORQUE_LIMITS[sh.GYM_TO_SHADOW[gym_joint]]
        np.testing.assert_array_equal(gym_model.actuator_forcerange[i], [-tau, tau])


def test_four_joint_equalities_and_no_tendons(model: mujoco.MjModel) -> None:
    assert model.ntendon == 0
    assert model.neq == 4
    for i, (distal, middle) in enumerate(sh.COUPLED_JOINTS.items()):
        assert model.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT
        assert model.joint(int(model.eq_obj1id[i])).name == distal
        assert model.joint(int(model.eq_obj2id[i])).name == middle
        np.testing.assert_array_equal(model.eq_data[i, :5], [0, 1, 0, 0, 0])
        np.testing.assert_array_equal(model.eq_solref[i], sh.COUPLING_SOLREF)
        np.testing.assert_array_equal(model.eq_solimp[i], sh.COUPLING_SOLIMP)


def test_removed_gym_tendons_never_bind(gym_model: mujoco.MjModel) -> None:
    """Apart from the four T_?FJ1c couplings, no gym tendon can reach its length limit."""
    m = gym_model
    for t in range(m.ntendon):
        name = m.tendon(t).name
        lo = hi = 0.0
        for w in range(m.tendon_adr[t], m.tendon_adr[t] + m.tendon_num[t]):
            coef, rng = m.wrap_prm[w], m.jnt_range[m.wrap_objid[w]]
            lo += min(coef * rng[0], coef * rng[1])
            hi += max(coef * rng[0], coef * rng[1])
        assert m.tendon_limited[t]
        binds = lo < m.tendon_range[t, 0] or hi > m.tendon_range[t, 1]
        assert binds == name.endswith("J1c"), name
        assert m.tendon_stiffness[t] == 0 and m.tendon_damping[t] == 0


def _settle_ff(m: mujoco.MjModel, ctrl: float, steps: int, q0: float = 0.0,
               distal_load: float = 0.0) -> tuple[float, float, float]:
    """Drive rh_FFJ2 with `ctrl` [N·m] from q1 = q2 = `q0` [rad], `distal_load` [N·m] on J1.

    Returns max |q1 − q2| over the run [rad], final q2 [rad] and final |q̇2| [rad/s].
    """
    d = mujoco.MjData(m)
    q1, q2 = (int(m.joint(j).qposadr[0]) for j in ("rh_FFJ1", "rh_FFJ2"))
    v1, v2 = (int(m.joint(j).dofadr[0]) for j in ("rh_FFJ1", "rh_FFJ2"))
    d.qpos[q1] = d.qpos[q2] = q0
    d.qfrc_applied[v1] = distal_load
    d.actuator("rh_FFJ2").ctrl = ctrl
    lag = 0.0
    for _ in range(steps):
        mujoco.mj_step(m, d)
        lag = max(lag, abs(d.qpos[q1] - d.qpos[q2]))
    assert not any(w.number for w in d.warning)
    return lag, float(d.qpos[q2]), abs(float(d.qvel[v2]))


def test_torque_on_ffj2_flexes_j2_and_j1_together_to_the_limit() -> None:
    m = _scene(gravity=False)[0].compile()
    steps = int(FLEX_SECONDS / m.opt.timestep)
    lag, q2, v2 = _settle_ff(m, sh.HAND_TORQUE_LIMITS["rh_FFJ2"], steps)
    assert lag < 0.01
    upper = m.joint("rh_FFJ2").range[1]
    assert upper - 0.01 < q2 <= upper  # the gym's joint margin 0.01 engages the limit early
    assert v2 < 1e-3


def test_coupling_lag_under_load_is_small() -> None:
    """0.3 N·m opposing the distal link, balanced by the J2 motor: J1 stays with J2."""
    stiff = _scene(gravity=False)[0].compile()
    lag, q2, _ = _settle_ff(stiff, 0.3, 500, q0=0.8, distal_load=-0.3)
    assert lag < 1e-3
    assert abs(q2 - 0.8) < 0.01
    soft = _scene(gravity=False, coupling_solref=(0.02, 1.0),
                  coupling_solimp=(0.9, 0.95, 0.001, 0.5, 2.0))[0].compile()
    soft_lag, _, _ = _settle_ff(soft, 0.3, 500, q0=0.8, distal_load=-0.3)
    assert soft_lag > 10 * lag  # MuJoCo's default softness would lag by ~0.01 rad


# --- fingertips, collision, mass ---------------------------------------------------------


def test_fingertip_sites_and_surfaces_match_the_model(model: mujoco.MjModel) -> None:
    for finger in sh.FINGERS:
        tip = sh.FINGERTIPS[finger]
        assert tip.site == sh.FINGERTIP_SITES[finger] and tip.body == sh.DISTAL_BODIES[finger]
        site, geom = model.site(tip.site), model.geom(tip.geom)
        body = model.body(tip.body).id
        assert site.bodyid[0] == body and geom.bodyid[0] == body
        np.testing.assert_allclose(site.pos, tip.tip_center, atol=1e-12)
        assert geom.type[0] == tip.geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE
        np.testing.assert_allclose(geom.size, tip.size, atol=1e-12)
        np.testing.assert_allclose(geom.pos, tip.pos, atol=1e-12)
        np.testing.assert_allclose(geom.quat, tip.quat, atol=1e-12)
        assert geom.condim[0] == 4


def test_pad_normal_is_the_flexion_direction(model: mujoco.MjModel) -> None:
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    for finger in sh.FINGERS:
        tip = sh.FINGERTIPS[finger]
        joint = model.joint(sh.FINGER_JOINTS[finger][-1])
        flex = np.sign(joint.range.mean())  # fingers flex to q > 0, the gym thumb THJ1 to q < 0
        jacp = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, d, jacp, None, model.site(tip.site).id)
        rot = d.xmat[model.body(tip.body).id].reshape(3, 3)
        velocity = rot.T @ (flex * jacp[:, joint.dofadr[0]])
        np.testing.assert_allclose(velocity / np.linalg.norm(velocity), tip.pad_normal, atol=1e-9)


def test_surface_point_has_the_requested_normal() -> None:
    rng = np.random.default_rng(0)
    for tip in sh.FINGERTIPS.values():
        for _ in range(20):
            m = rng.normal(size=3)
            m[2] = abs(m[2])  # on the tip cap
            m /= np.linalg.norm(m)
            p = tip.surface_point(m)
            np.testing.assert_allclose(p, np.asarray(tip.tip_center) + tip.radius * m, atol=1e-15)
        side = tip.surface_point(tip.pad_normal)
        pad = np.asarray(tip.pos) + tip.radius * np.asarray(tip.pad_normal)
        np.testing.assert_allclose(side, pad)
    with pytest.raises(ValueError):
        sh.FINGERTIPS["ff"].surface_point([0.0, 0.0, 0.0])


def test_collision_bits_pairs_and_visual_meshes(model: mujoco.MjModel) -> None:
    collision = [g for g in range(model.ngeom) if model.geom(g).name.startswith("rh_C_")]
    visual = [g for g in range(model.ngeom) if g not in collision]
    assert len(collision) == 20  # forearm, wrist, 2 palm boxes, LF metacarpal, 15 finger links
    for g in collision:
        assert model.geom_contype[g] == HAND_CONTYPE
        assert model.geom_conaffinity[g] == HAND_CONAFFINITY
        assert model.geom_group[g] == 4
    for g in visual:
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and model.geom_group[g] == 1
        assert model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
    assert model.npair == 18  # the gym's 19 minus its duplicate lfdistal–rfdistal
    pairs = {frozenset((int(a), int(b))) for a, b in zip(model.pair_geom1, model.pair_geom2)}
    assert len(pairs) == 18
    assert (model.pair_dim == 1).all()


def test_hand_mass_without_forearm(model: mujoco.MjModel) -> None:
    assert model.body_subtreemass[model.body("rh_wrist").id] == pytest.approx(0.911, rel=0.01)
    assert model.body("rh_forearm").mass[0] == pytest.approx(4.0)


def test_forearm_base_at_mount_fingers_along_mount_z() -> None:
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, np.array([1.0, 1.0, 0.0]) / np.sqrt(2), 2.0)
    pos = np.array([0.3, -0.2, 0.9])
    for frame in (False, True):
        m = _scene(mount_pos=pos, mount_quat=quat, frame=frame)[0].compile()
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat)
        to_mount = lambda p: rot.reshape(3, 3).T @ (p - pos)  # noqa: E731
        wrist = to_mount(d.xanchor[m.joint("rh_WRJ2").id])
        np.testing.assert_allclose(wrist, [0.0, -0.01, 0.216], atol=1e-9)
        mf = to_mount(d.site_xpos[m.site("rh_mftip").id])
        assert mf[2] > 0.4 and np.hypot(mf[0], mf[1] + 0.01) < 0.02
        assert to_mount(d.site_xpos[m.site("rh_thtip").id])[0] > 0.05  # thumb on the +x side
        base = m.geom("rh_C_forearm")
        mesh = int(base.dataid[0])
        verts = m.mesh_vert[m.mesh_vertadr[mesh]: m.mesh_vertadr[mesh] + m.mesh_vertnum[mesh]]
        world = verts @ d.geom_xmat[base.id].reshape(3, 3).T + d.geom_xpos[base.id]
        local = np.array([to_mount(v) for v in world])
        assert abs(local[:, 2].min()) < 1e-4  # forearm base plate on the mount plane


# --- building --------------------------------------------------------------------------


def test_builds_quietly_from_any_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                          caplog: pytest.LogCaptureFixture) -> None:
    from knifegrip.mujoco_warnings import LOGGER  # noqa: PLC0415 (conftest routes MuJoCo's warnings there)

    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings(), caplog.at_level("WARNING", logger=LOGGER.name):
        warnings.simplefilter("error")  # MuJoCo reports attach conflicts as UserWarning
        spec, _ = _scene()
        m = spec.compile()
        xml = spec.to_xml()
    assert not [r for r in caplog.records if r.name == LOGGER.name]  # no MuJoCo warning
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert mujoco.MjModel.from_xml_string(xml).nu == m.nu == 20
    assert m.opt.iterations == mujoco.MjSpec().option.iterations  # the scene's, not the gym's 20


def test_steps_with_gravity_without_warnings(model: mujoco.MjModel) -> None:
    d = mujoco.MjData(model)
    rng = np.random.default_rng(1)
    lo, hi = model.actuator_ctrlrange.T
    for _ in range(20):
        d.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, d, nstep=25)
    assert np.isfinite(d.qpos).all()
    assert not any(w.number for w in d.warning)


def test_rejects_bad_arguments() -> None:
    spec, _ = _scene()
    with pytest.raises(ValueError, match="only once"):
        sh.add_shadow_hand(spec, spec.site("mount"))
    with pytest.raises(TypeError):
        sh.add_shadow_hand(mujoco.MjSpec(), mujoco.MjSpec().worldbody)  # type: ignore[arg-type]
    fresh = mujoco.MjSpec()
    with pytest.raises(ValueError, match="solref"):
        sh.add_shadow_hand(fresh, fresh.worldbody.add_site(), coupling_solref=(0.0, 1.0))
