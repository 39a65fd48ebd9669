"""Eq. (5) of the hand dynamics against MuJoCo's forward dynamics of the UR10 + Shadow Hand.

The reference is ``mj_forward`` on a test copy of the robot with contacts, joint limits and
friction loss off (they would add constraint forces that (4) does not model), arm and hand
torques in ``qfrc_applied`` and the fingertip wrenches in ``xfrc_applied`` (applied at the
distal bodies' centres of mass, so the moment is shifted from the contact point).

MuJoCo's J1 = J2 equality is soft: its force is that of a spring-damper with impedance
d < 1, so the distal joint is not exactly rigid to the middle one, and eq. (5) with V (an ideal
coupling) is not exactly what a soft-constrained ``mj_forward`` computes. Two comparisons:

* exact: equalities disabled, and the ideal coupling torque ``G^T lambda`` (G = e_J1 - e_J2)
  added to ``qfrc_applied`` with lambda solved from MuJoCo's own factorization (``mj_solveM``)
  so that the accelerations satisfy G qacc = 0. This is d = 1; tolerance 1e-9 relative.
* the scene's stiff equality (`shadow_hand.COUPLING_SOLIMP`, d = 0.99 at zero violation)
  on a state on the constraint manifold (so the constraint's reference acceleration is 0):
  the residual is the constraint's compliance, a fraction (1 - d) = 1 % of the J1 - J2
  acceleration gap MuJoCo would have without it; tolerance 2e-2 relative (seen: <= 0.7 %).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from knifegrip.mechanics.hand_dynamics import (
    HandPartition,
    ReducedHandDynamics,
    coupling_matrix,
    reduced_hand_dynamics,
)
from knifegrip.world.shadow_hand import (
    COUPLED_JOINTS,
    COUPLING_SOLIMP,
    FINGER_JOINTS,
    FINGERTIPS,
    HAND_JOINTS,
    add_shadow_hand,
)
from knifegrip.world.ur10 import UR10_JOINTS, add_ur10

SELECTED = (*FINGER_JOINTS["th"], *FINGER_JOINTS["ff"])
"""th_h: the thumb's and index finger's joints."""
ROBOT_JOINTS = (*UR10_JOINTS, *HAND_JOINTS)
FINGERS = ("th", "ff")
SEEDS = (0, 1, 2, 3, 4)
EXACT_RTOL = 1e-9
SOFT_RTOL = 2e-2

_OFF = (
    mujoco.mjtDisableBit.mjDSBL_CONTACT
    | mujoco.mjtDisableBit.mjDSBL_LIMIT
    | mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
)


def _robot(*, equality: bool) -> mujoco.MjModel:
    """UR10 with the hand on a mount site at the flange pose (as the scene, without sensor)."""
    spec = mujoco.MjSpec()
    arm = add_ur10(spec.worldbody, pos=(0.0, 0.0, 0.8))
    flange = arm.flange
    mount = flange.parent.add_site(name="mount", pos=list(flange.pos), quat=list(flange.quat))
    add_shadow_hand(spec, mount)
    model = spec.compile()
    model.opt.disableflags |= int(_OFF)
    if not equality:
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_EQUALITY)
    return model


@pytest.fixture(scope="module")
def free_model() -> mujoco.MjModel:
    return _robot(equality=False)


@pytest.fixture(scope="module")
def coupled_model() -> mujoco.MjModel:
    return _robot(equality=True)


def _dof(model: mujoco.MjModel, name: str) -> int:
    return int(model.joint(name).dofadr[0])


def _partition(model: mujoco.MjModel, *, coupled: bool) -> HandPartition:
    rows = [j for j in HAND_JOINTS if j in SELECTED]  # coupling_matrix's row order
    hand = [_dof(model, j) for j in rows]
    arm = [_dof(model, j) for j in ROBOT_JOINTS if j not in SELECTED]
    v = coupling_matrix(HAND_JOINTS, COUPLED_JOINTS, SELECTED) if coupled else None
    return HandPartition(model.nv, arm, hand, v)


def _random_state(model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator,
                  *, on_manifold: bool) -> None:
    """Joint angles uniform in their ranges, rates ~ N(0, 1) rad/s; J1 = J2 if on_manifold."""
    lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
    data.qpos[:] = lo + (hi - lo) * rng.random(model.nq)
    data.qvel[:] = rng.normal(size=model.nv)
    if on_manifold:
        for follower, leader in COUPLED_JOINTS.items():
            data.qpos[model.joint(follower).qposadr[0]] = data.qpos[model.joint(leader).qposadr[0]]
            data.qvel[_dof(model, follower)] = data.qvel[_dof(model, leader)]


def _apply_wrenches(model: mujoco.MjModel, data: mujoco.MjData,
                    rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Random fingertip wrenches w (exerted by the fingers) as xfrc_applied; returns (J, w).

    Needs the kinematics of `data` to be current. J is (12, nv): per finger the point
    Jacobian [jacp; jacr] at the contact point, w = (f_th, m_th, f_ff, m_ff) [N, N m].
    """
    jac = np.zeros((12, model.nv))
    w = np.concatenate([np.concatenate((rng.normal(0, 2.0, 3), rng.normal(0, 0.02, 3)))
                        for _ in FINGERS])
    data.xfrc_applied[:] = 0.0
    for i, finger in enumerate(FINGERS):
        tip = FINGERTIPS[finger]
        body = model.body(tip.body).id
        normal = rng.normal(size=3)
        point = data.site(tip.site).xpos + tip.radius * normal / np.linalg.norm(normal)
        force, moment = w[6 * i:6 * i + 3], w[6 * i + 3:6 * i + 6]
        lever = point - data.xipos[body]
        data.xfrc_applied[body, :3] = -force  # the environment's reaction on the finger
        data.xfrc_applied[body, 3:] = -(moment + np.cross(lever, force))
        mujoco.mj_jac(model, data, jac[6 * i:6 * i + 3], jac[6 * i + 3:6 * i + 6], point, body)
    return jac, w


def _setup(model: mujoco.MjModel, seed: int, *, on_manifold: bool) -> dict:
    """A random state with random torques and wrenches; mj_forward run on it."""
    rng = np.random.default_rng(seed)
    data = mujoco.MjData(model)
    _random_state(model, data, rng, on_manifold=on_manifold)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    jac, w = _apply_wrenches(model, data, rng)
    data.qfrc_applied[:] = rng.normal(0.0, 0.3, model.nv)
    data.qfrc_applied[:6] = rng.normal(0.0, 30.0, 6)  # the arm's torques are larger
    mujoco.mj_forward(model, data)
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    return {"data": data, "M": mass, "bias": data.qfrc_bias - data.qfrc_passive, "J": jac, "w": w}


def _predict(s: dict, part: HandPartition, *, tau_sign: float = 1.0) -> np.ndarray:
    """q_h'' from eq. (5), with tau_h = V^T (joint torques on th_h)."""
    tau = s["data"].qfrc_applied
    red = reduced_hand_dynamics(s["M"], s["bias"], s["J"], tau_sign * tau[part.arm_dofs],
                                partition=part)
    return red.acceleration(part.V.T @ tau[part.hand_dofs], s["w"])


# --- (1) against MuJoCo's forward dynamics ----------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_uncoupled_accelerations_equal_mj_forward(free_model: mujoco.MjModel, seed: int) -> None:
    part = _partition(free_model, coupled=False)
    s = _setup(free_model, seed, on_manifold=False)
    reference = s["data"].qacc[part.hand_dofs]
    scale = np.linalg.norm(reference)
    assert scale > 10.0  # a real test: rad/s^2, not a resting robot
    error = np.linalg.norm(_predict(s, part) - reference)
    assert error < EXACT_RTOL * scale
    # The arm torques' coupling term matters: the paper's sign of it is needed.
    assert np.linalg.norm(_predict(s, part, tau_sign=-1.0) - reference) > 1e-3 * scale


@pytest.mark.parametrize("seed", SEEDS)
def test_coupled_accelerations_equal_ideally_constrained_mj_forward(
    free_model: mujoco.MjModel, seed: int
) -> None:
    model = free_model
    part = _partition(model, coupled=True)
    s = _setup(model, seed, on_manifold=True)
    data = s["data"]
    data.qfrc_applied[_dof(model, "rh_FFJ1")] = 0.05  # a torque on the follower: V^T counts it
    mujoco.mj_forward(model, data)
    # The ideal coupling torque G^T lambda that makes qacc(FFJ1) = qacc(FFJ2).
    g = np.zeros(model.nv)
    g[_dof(model, "rh_FFJ1")], g[_dof(model, "rh_FFJ2")] = 1.0, -1.0
    response = np.zeros(model.nv)
    mujoco.mj_solveM(model, data, response.reshape(1, -1), g.reshape(1, -1))
    gap = float(g @ data.qacc)
    assert abs(gap) > 10.0  # unconstrained, the distal joint would not follow
    data.qfrc_applied[:] -= (gap / float(g @ response)) * g
    mujoco.mj_forward(model, data)
    reference = data.qacc[part.hand_dofs]
    scale = np.linalg.norm(reference)
    assert abs(g @ data.qacc) < 1e-9 * scale

    q_dd = _predict(s, part)
    assert q_dd.shape == (8,)
    assert np.linalg.norm(part.V @ q_dd - reference) < EXACT_RTOL * scale


@pytest.mark.parametrize("seed", SEEDS)
def test_coupled_accelerations_match_stiff_mujoco_equality(
    coupled_model: mujoco.MjModel, seed: int
) -> None:
    model = coupled_model
    part = _partition(model, coupled=True)
    rng = np.random.default_rng(seed)
    data = mujoco.MjData(model)
    # Only the index finger's coupling: MF, RF, LF are eliminated as free joints here.
    data.eq_active[:] = [model.equality(i).name.startswith("rh_FFJ1") for i in range(model.neq)]
    assert int(np.sum(data.eq_active)) == 1
    _random_state(model, data, rng, on_manifold=True)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    jac, w = _apply_wrenches(model, data, rng)
    data.qfrc_applied[:] = rng.normal(0.0, 0.3, model.nv)
    data.qfrc_applied[:6] = rng.normal(0.0, 30.0, 6)
    mujoco.mj_forward(model, data)
    assert data.nefc == 1
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    s = {"data": data, "M": mass, "bias": data.qfrc_bias - data.qfrc_passive, "J": jac, "w": w}

    reference = data.qacc[part.hand_dofs]
    scale = np.linalg.norm(reference)
    error = np.linalg.norm(part.V @ _predict(s, part) - reference)
    assert error < SOFT_RTOL * scale
    # The residual is the equality's compliance: a fraction (1 - d) of how far the distal
    # joint would drift without it (eq. (5) with V = I on the same state: no coupling).
    drift = np.linalg.norm(_predict(s, _partition(model, coupled=False)) - reference)
    assert drift > 20.0  # rad/s^2
    assert error < 1.5 * (1.0 - COUPLING_SOLIMP[0]) * drift


# --- (2) M_h is symmetric positive definite ----------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_mass_matrix_is_spd_and_below_the_hand_block(free_model: mujoco.MjModel,
                                                      seed: int) -> None:
    for coupled in (False, True):
        part = _partition(free_model, coupled=coupled)
        s = _setup(free_model, seed, on_manifold=True)
        red = reduced_hand_dynamics(s["M"], s["bias"], s["J"], np.zeros(part.arm_dofs.size),
                                    partition=part)
        m_h = red.M_h
        assert m_h.shape == (part.k_q, part.k_q)
        assert np.array_equal(m_h, m_h.T)
        assert np.linalg.eigvalsh(m_h).min() > 0.0
        # Eliminating the arm only lightens the hand: V^T M22 V - M_h = V^T M21 M11^-1 M12 V
        # is positive semidefinite and nonzero (the palm moves with the arm).
        block = part.V.T @ s["M"][np.ix_(part.hand_dofs, part.hand_dofs)] @ part.V
        gap = np.linalg.eigvalsh(block - m_h)
        assert gap.min() > -1e-12 * np.abs(block).max()
        assert gap.max() > 1e-3 * np.abs(block).max()


# --- (3) identity V: equal to the naive formulas with inv() ------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_identity_coupling_equals_naive_schur_complement(free_model: mujoco.MjModel,
                                                         seed: int) -> None:
    part = _partition(free_model, coupled=False)
    s = _setup(free_model, seed, on_manifold=False)
    tau_a = s["data"].qfrc_applied[part.arm_dofs]
    red = reduced_hand_dynamics(s["M"], s["bias"], s["J"], tau_a, partition=part)

    a, h = part.arm_dofs, part.hand_dofs
    m11, m12 = s["M"][np.ix_(a, a)], s["M"][np.ix_(a, h)]
    m21, m22 = s["M"][np.ix_(h, a)], s["M"][np.ix_(h, h)]
    n1, n2 = s["bias"][a], s["bias"][h]
    j1, j2 = s["J"][:, a], s["J"][:, h]
    inv = np.linalg.inv(m11)
    m_h = m22 - m21 @ inv @ m12
    n_h = n2 - m21 @ inv @ n1 + m21 @ inv @ tau_a
    j_h = j2 - j1 @ inv @ m12  # (J2 - J1 M11^-1 M12) V with V = I

    assert np.abs(red.M_h - m_h).max() <= 1e-9 * np.abs(m_h).max()
    assert np.abs(red.N_h - n_h).max() <= 1e-9 * np.abs(n_h).max()
    assert np.abs(red.J_h - j_h).max() <= 1e-9 * np.abs(j_h).max()
    assert red.J_h.shape == (12, 9)


# --- coupling_matrix ---------------------------------------------------------------------


def test_coupling_matrix_of_thumb_and_index() -> None:
    v = coupling_matrix(HAND_JOINTS, COUPLED_JOINTS, SELECTED)
    # rows: FFJ4 FFJ3 FFJ2 FFJ1 THJ5 THJ4 THJ3 THJ2 THJ1 (dof order); columns: all but FFJ1
    expected = np.zeros((9, 8))
    for row, column in enumerate((0, 1, 2, 2, 3, 4, 5, 6, 7)):
        expected[row, column] = 1.0
    assert np.array_equal(v, expected)
    thumb = coupling_matrix(HAND_JOINTS, COUPLED_JOINTS, FINGER_JOINTS["th"])
    assert np.array_equal(thumb, np.eye(5))


def test_coupling_matrix_rejects_bad_selections() -> None:
    with pytest.raises(ValueError, match="'rh_FFJ2', which is not selected"):
        coupling_matrix(HAND_JOINTS, COUPLED_JOINTS, ("rh_FFJ1", "rh_FFJ3"))
    with pytest.raises(ValueError, match="unknown joint 'rh_XXJ1'; hand joints are .*rh_THJ1"):
        coupling_matrix(HAND_JOINTS, COUPLED_JOINTS, ("rh_XXJ1",))
    with pytest.raises(ValueError, match="repeated"):
        coupling_matrix(HAND_JOINTS, COUPLED_JOINTS, ("rh_THJ1", "rh_THJ1"))
    with pytest.raises(ValueError, match="chains are not supported"):
        coupling_matrix(HAND_JOINTS, {"rh_FFJ1": "rh_FFJ2", "rh_FFJ2": "rh_FFJ3"},
                        ("rh_FFJ1", "rh_FFJ2", "rh_FFJ3"))


# --- validation --------------------------------------------------------------------------


def test_partition_rejects_bad_indices_and_v() -> None:
    with pytest.raises(ValueError, match="share dofs \\[2\\]"):
        HandPartition(5, [0, 1, 2], [2, 3])
    with pytest.raises(ValueError, match="hand_dofs must be distinct indices in \\[0, 5\\)"):
        HandPartition(5, [0, 1], [3, 5])
    with pytest.raises(ValueError, match="arm_dofs must be a non-empty 1-D array of integers"):
        HandPartition(5, [0.0, 1.0], [3])
    with pytest.raises(ValueError, match="V must be \\(2, k_q\\)"):
        HandPartition(5, [0, 1], [3, 4], np.ones((3, 1)))
    with pytest.raises(ValueError, match="full column rank"):
        HandPartition(5, [0, 1], [3, 4], np.ones((2, 2)))


def test_shapes_are_checked_by_name() -> None:
    part = HandPartition(4, [0, 1], [2, 3])
    good = {"M": np.eye(4), "bias": np.zeros(4), "J_contact": np.zeros((6, 4)),
            "tau_arm": np.zeros(2)}
    red = reduced_hand_dynamics(**good, partition=part)
    assert isinstance(red, ReducedHandDynamics)
    assert np.array_equal(red.M_h, np.eye(2)) and red.J_h.shape == (6, 2)
    for name, bad in (("M", np.eye(3)), ("bias", np.zeros(3)), ("J_contact", np.zeros(4)),
                      ("tau_arm", np.zeros(3))):
        with pytest.raises(ValueError, match=f"^{name} must be"):
            reduced_hand_dynamics(**{**good, name: bad}, partition=part)
    with pytest.raises(np.linalg.LinAlgError):
        reduced_hand_dynamics(**{**good, "M": np.diag([1.0, -1.0, 1.0, 1.0])}, partition=part)
