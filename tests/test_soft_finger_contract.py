"""Soft-finger contract of the hand-knife contact (knifegrip.world.contact, docs/contact_model.md).

The rig: a handle-sized box (18 x 120 x 25 mm, 0.1 kg) squeezed along x between two capsule
fingertips (r = 8 mm, 20 g) and held only by those contacts. Each pad rides a slide joint along
x driven by a force motor pressing with f_n; in the "anvil" rig one pad is fixed instead (a
position-held finger, like the paper's index). The handle has 3 slides and 3 hinges, none
limited or damped, gravity is off, and one actuator drives the handle's twist (hinge about the
contact normal) or its slide (along y in the tangent plane):

* servo: a position actuator tracking a ramp (a stiff velocity servo with integral action); its
  force at constant slip is the resisting torque/force of the two contacts;
* motor: a constant torque/force of half the two-contact limit; the handle must barely move.

Contract (per contact, both rigs, mu in {0.5, 2}, eta in {0.005, 0.05}, f_n = 5 N): at 0.2 rad/s
twist the moment is eta*f_n within 10 %; under a torque eta*f_n (half of 2*eta*f_n) the handle
turns slower than 0.1 rad/s; at 5 mm/s slide the force is mu*f_n within 10 %; under mu*f_n it
slides slower than SLIDE_CREEP_MAX.

Run as a script to print the measured tables of docs/contact_model.md::

    .venv/bin/python tests/test_soft_finger_contract.py
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np
import pytest

from knifegrip.errors import ParameterError
from knifegrip.world.contact import (
    ContactSettings,
    apply_physics_options,
    configure_board_geom,
    configure_knife_geom,
    contact_inv_weight,
    coupled_slip_speed,
    rest_penetration,
    slip_dilation,
    torsional_slip_damping,
)

F_N = 5.0
"""Squeeze of each pad [N]."""
TWIST_RATE = 0.2
"""Twist slip rate of the torsion-limit test [rad/s]."""
SLIDE_SPEED = 0.005
"""Slide speed of the sliding-limit test [m/s]."""
LIMIT_TOLERANCE = 0.10
"""Allowed relative error of the transmitted moment/force while slipping [-]."""
TWIST_CREEP_MAX = 0.1
"""Allowed twist rate under half the torsional limit [rad/s]."""
SLIDE_CREEP_MAX = 5e-4
"""Allowed slide speed under half the sliding limit [m/s] (2 mm over a 4 s pivot)."""
COUPLED_LOAD = 0.3
"""Tangential load of the coupled test, as a fraction of mu*f_n per contact [-]."""

CASES = [(0.5, 0.005), (0.5, 0.05), (2.0, 0.005), (2.0, 0.05)]
RIGS = ["pinch", "anvil"]

HANDLE_HALF_SIZE = (0.009, 0.06, 0.0125)  # [m]; x is the pinch axis
HANDLE_MASS = 0.1  # [kg]; lighter than a knife (0.17 kg): softer, hence harsher, friction
HANDLE_INERTIA = 1e-3  # [kg m^2]; a 0.17 kg, 0.3 m knife has ~1.3e-3 about the pinch axis
PAD_RADIUS = 0.008  # [m]; Shadow distal capsules are 7.05 and 9.18 mm
PAD_LENGTH = 0.02  # [m]
PAD_MASS = 0.02  # [kg]; body_invweight0 1/(3*0.02) = 16.7 1/kg (Shadow distal: 4-7)

T_RAMP = 0.1  # [s] squeeze and drive ramps
T_SQUEEZE = 0.3  # [s] squeeze before driving
T_DRIVE = 1.0  # [s] driving; readings are averaged over its second half
TWIST_KP, TWIST_KV = 50.0, 0.3  # [N m/rad], [N m s/rad]
SLIDE_KP, SLIDE_KV = 2e4, 20.0  # [N/m], [N s/m]

Drive = Literal["twist_servo", "twist_motor", "slide_servo", "slide_motor", "coupled"]

MUJOCO_DEFAULTS = ContactSettings(
    cone="pyramidal",
    impratio=1.0,
    solref=(0.02, 1.0),
    solimp=(0.9, 0.95, 0.001, 0.5, 2.0),
    iterations=100,
    integrator="euler",
)
"""MuJoCo's own contact and solver defaults, expressed as ContactSettings."""


@dataclass(frozen=True)
class Rig:
    """A compiled rig and the indices the measurements need."""

    model: mujoco.MjModel
    pad_motors: tuple[int, ...]
    pad_geoms: tuple[int, int]
    handle_geom: int
    handle_body: int
    drive: int
    load: int  # slide motor of the coupled test, -1 otherwise
    twist_dof: int
    slide_dof: int


@dataclass(frozen=True)
class Reading:
    """Averages over the second half of the drive phase (per contact: pad order)."""

    drive_force: float  # actuator force on the driven joint [N m or N]
    twist_rate: float  # [rad/s]
    slide_speed: float  # [m/s]
    normal_force: tuple[float, float]  # [N]
    torsion: tuple[float, float]  # |moment about the normal| [N m]
    tangential: tuple[float, float]  # |tangential force| [N]
    contact_slip: tuple[float, float]  # tangential slip speed of the handle surface [m/s]
    penetration: tuple[float, float]  # at the start of the drive [m]
    min_contacts: int  # fewest contacts at any step of the drive
    max_iterations: int  # most Newton iterations at any step


@dataclass(frozen=True)
class Contract:
    """The four contract measurements of one (settings, rig, f_n)."""

    torsion_ratio: float  # drive torque / (eta * sum f_n) at TWIST_RATE
    torsion_ratio_per_contact: tuple[float, float]
    twist_rate: float
    twist_creep: float  # under drive torque eta*f_n [rad/s]
    sliding_ratio: float  # drive force / (mu * sum f_n) at SLIDE_SPEED
    sliding_ratio_per_contact: tuple[float, float]
    slide_speed: float
    slide_creep: float  # under drive force mu*f_n [m/s]
    normal_force: float  # mean measured f_n per contact [N]
    penetration: tuple[float, float]  # [m]
    contacts_kept: bool
    max_iterations: int


def build_rig(settings: ContactSettings, drive: Drive, *, anvil: bool) -> Rig:
    """Compile the pinch rig with ``settings`` and the actuator of ``drive``."""
    spec = mujoco.MjSpec()
    apply_physics_options(spec, settings)
    spec.option.gravity = [0.0, 0.0, 0.0]
    handle = spec.worldbody.add_body(name="handle")
    for axis, name in zip(np.eye(3), ("x", "slide", "z")):
        handle.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
    for axis, name in zip(np.eye(3), ("twist", "pitch", "yaw")):
        handle.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis)
    handle.explicitinertial = True
    handle.mass = HANDLE_MASS
    handle.inertia = [HANDLE_INERTIA] * 3
    geom = handle.add_geom(name="handle", type=mujoco.mjtGeom.mjGEOM_BOX, size=HANDLE_HALF_SIZE)
    configure_knife_geom(geom, settings)
    for side, name in ((-1, "pad_a"), (1, "pad_b")):
        x = side * (HANDLE_HALF_SIZE[0] + PAD_RADIUS)  # capsule tip touching the face
        pad = spec.worldbody.add_body(name=name, pos=[x, 0, 0])
        # Pads keep MuJoCo's default friction and condim 3: the knife's priority must win.
        pad.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[0, 0, 0, side * PAD_LENGTH, 0, 0],
            size=[PAD_RADIUS, 0, 0],
            mass=PAD_MASS,
        )
        if anvil and side == 1:
            continue  # welded to the world: a position-held finger
        pad.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
        motor = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        motor.set_to_motor()
        motor.gear = [-side, 0, 0, 0, 0, 0]  # positive ctrl presses towards the handle
    joint = "slide" if drive.startswith("slide") else "twist"
    actuator = spec.add_actuator(name="drive", target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    if drive.endswith("motor"):
        actuator.set_to_motor()
    elif joint == "twist":
        actuator.set_to_position(kp=TWIST_KP, kv=TWIST_KV)
    else:
        actuator.set_to_position(kp=SLIDE_KP, kv=SLIDE_KV)
    if drive == "coupled":
        load = spec.add_actuator(name="load", target="slide", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        load.set_to_motor()
    model = spec.compile()

    def idx(kind: mujoco.mjtObj, name: str) -> int:
        return mujoco.mj_name2id(model, kind, name)

    motors = (idx(mujoco.mjtObj.mjOBJ_ACTUATOR, name) for name in ("pad_a", "pad_b"))
    pads = tuple(i for i in motors if i >= 0)
    return Rig(
        model=model,
        pad_motors=pads,
        pad_geoms=(idx(mujoco.mjtObj.mjOBJ_GEOM, "pad_a"), idx(mujoco.mjtObj.mjOBJ_GEOM, "pad_b")),
        handle_geom=idx(mujoco.mjtObj.mjOBJ_GEOM, "handle"),
        handle_body=idx(mujoco.mjtObj.mjOBJ_BODY, "handle"),
        drive=idx(mujoco.mjtObj.mjOBJ_ACTUATOR, "drive"),
        load=idx(mujoco.mjtObj.mjOBJ_ACTUATOR, "load"),
        twist_dof=int(model.jnt_dofadr[idx(mujoco.mjtObj.mjOBJ_JOINT, "twist")]),
        slide_dof=int(model.jnt_dofadr[idx(mujoco.mjtObj.mjOBJ_JOINT, "slide")]),
    )


def run_rig(rig: Rig, f_n: float, drive_value: float, load: float = 0.0) -> Reading:
    """Squeeze with ``f_n`` [N], then drive: a slip rate for servos, a force for motors."""
    m = rig.model
    d = mujoco.MjData(m)
    dt = m.opt.timestep
    servo = m.actuator_biastype[rig.drive] != mujoco.mjtBias.mjBIAS_NONE
    n_squeeze, n_drive = round(T_SQUEEZE / dt), round(T_DRIVE / dt)
    force6 = np.zeros(6)
    jacp = np.zeros((3, m.nv))
    sums = np.zeros((5, 2))  # normal, torsion, tangential, slip, samples
    drive_sum = twist_sum = slide_sum = 0.0
    samples = 0
    min_contacts, max_iterations = 99, 0
    penetration = (math.nan, math.nan)
    for step in range(n_squeeze + n_drive):
        d.ctrl[list(rig.pad_motors)] = f_n * min(1.0, step * dt / T_RAMP)
        if step >= n_squeeze:
            t = (step - n_squeeze) * dt
            if servo:  # ramp reference: smooth start, then constant rate
                travel = t * t / (2 * T_RAMP) if t < T_RAMP else t - T_RAMP / 2
                d.ctrl[rig.drive] = drive_value * travel
            else:
                d.ctrl[rig.drive] = drive_value * min(1.0, t / T_RAMP)
            if rig.load >= 0:
                d.ctrl[rig.load] = load * min(1.0, t / T_RAMP)
        if step == n_squeeze:
            depth = [math.nan, math.nan]
            for i in range(d.ncon):
                depth[_side(rig, d, i)] = -d.contact[i].dist
            penetration = _pair(depth)
        mujoco.mj_step(m, d)
        if step < n_squeeze:
            continue
        min_contacts = min(min_contacts, d.ncon)
        max_iterations = max(max_iterations, int(d.solver_niter[0]))
        if step < n_squeeze + n_drive // 2:
            continue
        samples += 1
        drive_sum += d.actuator_force[rig.drive]
        twist_sum += d.qvel[rig.twist_dof]
        slide_sum += d.qvel[rig.slide_dof]
        for i in range(d.ncon):
            contact = d.contact[i]
            side = _side(rig, d, i)
            mujoco.mj_contactForce(m, d, i, force6)
            mujoco.mj_jac(m, d, jacp, None, contact.pos, rig.handle_body)
            velocity = jacp @ d.qvel  # pads move only along the normal
            frame = contact.frame.reshape(3, 3)
            sums[:, side] += (
                force6[0],
                abs(force6[3]),
                math.hypot(force6[1], force6[2]),
                math.hypot(frame[1] @ velocity, frame[2] @ velocity),
                1.0,
            )
    means = sums[:4] / np.maximum(sums[4], 1.0)
    return Reading(
        drive_force=drive_sum / samples,
        twist_rate=twist_sum / samples,
        slide_speed=slide_sum / samples,
        normal_force=_pair(means[0]),
        torsion=_pair(means[1]),
        tangential=_pair(means[2]),
        contact_slip=_pair(means[3]),
        penetration=penetration,
        min_contacts=min_contacts,
        max_iterations=max_iterations,
    )


@functools.lru_cache(maxsize=None)
def measure_contract(settings: ContactSettings, *, anvil: bool, f_n: float = F_N) -> Contract:
    """Run the four contract experiments of ``settings`` on one rig."""
    twist = run_rig(build_rig(settings, "twist_servo", anvil=anvil), f_n, TWIST_RATE)
    twist_hold = run_rig(build_rig(settings, "twist_motor", anvil=anvil), f_n, settings.eta * f_n)
    slide = run_rig(build_rig(settings, "slide_servo", anvil=anvil), f_n, SLIDE_SPEED)
    slide_hold = run_rig(build_rig(settings, "slide_motor", anvil=anvil), f_n, settings.mu * f_n)
    readings = (twist, twist_hold, slide, slide_hold)
    with np.errstate(divide="ignore", invalid="ignore"):  # a lost contact reads 0 N
        return _contract(settings, twist, twist_hold, slide, slide_hold)


def _contract(
    settings: ContactSettings,
    twist: Reading,
    twist_hold: Reading,
    slide: Reading,
    slide_hold: Reading,
) -> Contract:
    readings = (twist, twist_hold, slide, slide_hold)
    return Contract(
        torsion_ratio=abs(twist.drive_force) / (settings.eta * sum(twist.normal_force)),
        torsion_ratio_per_contact=_pair(
            np.divide(twist.torsion, settings.eta * np.array(twist.normal_force))
        ),
        twist_rate=twist.twist_rate,
        twist_creep=abs(twist_hold.twist_rate),
        sliding_ratio=abs(slide.drive_force) / (settings.mu * sum(slide.normal_force)),
        sliding_ratio_per_contact=_pair(
            np.divide(slide.tangential, settings.mu * np.array(slide.normal_force))
        ),
        slide_speed=slide.slide_speed,
        slide_creep=abs(slide_hold.slide_speed),
        normal_force=float(np.mean([r.normal_force for r in readings])),
        penetration=twist.penetration,
        contacts_kept=all(r.min_contacts == 2 for r in readings),
        max_iterations=max(r.max_iterations for r in readings),
    )


def measure_coupled(settings: ContactSettings, *, anvil: bool, f_n: float = F_N) -> Reading:
    """Twist at TWIST_RATE while a motor pulls the handle with COUPLED_LOAD*mu*f_n per contact."""
    rig = build_rig(settings, "coupled", anvil=anvil)
    return run_rig(rig, f_n, TWIST_RATE, load=2 * COUPLED_LOAD * settings.mu * f_n)


def _side(rig: Rig, d: mujoco.MjData, contact: int) -> int:
    """Which pad (0 or 1) touches the handle in contact ``contact``."""
    geoms = d.contact[contact].geom
    other = int(geoms[1] if geoms[0] == rig.handle_geom else geoms[0])
    return rig.pad_geoms.index(other)


def _pair(values) -> tuple[float, float]:
    return float(values[0]), float(values[1])


def _settings(mu: float, eta: float, base: ContactSettings | None = None) -> ContactSettings:
    return dataclasses.replace(base or ContactSettings(), mu=mu, eta=eta)


def _ids(case: tuple[float, float]) -> str:
    return f"mu{case[0]}-eta{case[1]}"


# ----------------------------------------------------------------------------------- the contract


@pytest.mark.parametrize("rig", RIGS)
@pytest.mark.parametrize("case", CASES, ids=_ids)
def test_torsion_saturates_at_eta_fn(case: tuple[float, float], rig: str) -> None:
    result = measure_contract(_settings(*case), anvil=rig == "anvil")
    assert result.twist_rate == pytest.approx(TWIST_RATE, rel=0.05)  # really slipping
    assert result.torsion_ratio == pytest.approx(1.0, abs=LIMIT_TOLERANCE)
    for ratio in result.torsion_ratio_per_contact:
        assert ratio == pytest.approx(1.0, abs=LIMIT_TOLERANCE)


@pytest.mark.parametrize("rig", RIGS)
@pytest.mark.parametrize("case", CASES, ids=_ids)
def test_torsion_holds_below_limit(case: tuple[float, float], rig: str) -> None:
    result = measure_contract(_settings(*case), anvil=rig == "anvil")
    assert result.twist_creep < TWIST_CREEP_MAX


@pytest.mark.parametrize("rig", RIGS)
@pytest.mark.parametrize("case", CASES, ids=_ids)
def test_sliding_saturates_at_mu_fn(case: tuple[float, float], rig: str) -> None:
    result = measure_contract(_settings(*case), anvil=rig == "anvil")
    assert result.slide_speed == pytest.approx(SLIDE_SPEED, rel=0.1)
    assert result.sliding_ratio == pytest.approx(1.0, abs=LIMIT_TOLERANCE)
    for ratio in result.sliding_ratio_per_contact:
        assert ratio == pytest.approx(1.0, abs=LIMIT_TOLERANCE)


@pytest.mark.parametrize("rig", RIGS)
@pytest.mark.parametrize("case", CASES, ids=_ids)
def test_sliding_holds_below_limit(case: tuple[float, float], rig: str) -> None:
    result = measure_contract(_settings(*case), anvil=rig == "anvil")
    assert result.slide_creep < SLIDE_CREEP_MAX


@pytest.mark.parametrize("rig", RIGS)
@pytest.mark.parametrize("case", CASES, ids=_ids)
def test_contacts_kept_and_squeeze_transmitted(case: tuple[float, float], rig: str) -> None:
    result = measure_contract(_settings(*case), anvil=rig == "anvil")
    assert result.contacts_kept
    assert result.normal_force == pytest.approx(F_N, rel=0.02)


def test_mujoco_default_contact_fails_the_contract() -> None:
    """The contract can fail: MuJoCo's defaults (the paper's pyramidal cone) act as viscous drag."""
    result = measure_contract(_settings(2.0, 0.005, MUJOCO_DEFAULTS), anvil=False)
    assert result.torsion_ratio < 0.1
    assert result.twist_creep > 10 * TWIST_CREEP_MAX


# ------------------------------------------------------------------------- the model behind it


def test_knife_priority_sets_hand_contact_parameters() -> None:
    settings = _settings(2.0, 0.05)
    rig = build_rig(settings, "twist_motor", anvil=False)
    d = mujoco.MjData(rig.model)
    d.ctrl[list(rig.pad_motors)] = F_N
    mujoco.mj_step(rig.model, d, nstep=50)
    assert d.ncon == 2
    for i in range(d.ncon):
        contact = d.contact[i]
        assert contact.dim == 4
        np.testing.assert_allclose(contact.friction[:3], [2.0, 2.0, 0.05])
        np.testing.assert_allclose(contact.solref, settings.solref)
        np.testing.assert_allclose(contact.solimp, settings.solimp)


def test_creep_matches_predicted_damping() -> None:
    """Below the limit the contact is viscous with torsional_slip_damping (flat solimp: exact)."""
    settings = _settings(2.0, 0.005)
    rig = build_rig(settings, "twist_motor", anvil=False)
    inv_weight = contact_inv_weight(rig.model, rig.handle_geom, rig.pad_geoms[0])
    predicted = settings.eta * F_N / (2 * torsional_slip_damping(settings, inv_weight))
    measured = measure_contract(settings, anvil=False).twist_creep
    assert measured == pytest.approx(predicted, rel=0.05)


def test_penetration_matches_prediction_and_exceeds_slip_dilation() -> None:
    """Rest penetration as predicted; at the contract's slip it stays above the dilation."""
    settings = _settings(0.5, 0.05)
    for anvil in (False, True):
        rig = build_rig(settings, "twist_motor", anvil=anvil)
        result = measure_contract(settings, anvil=anvil)
        for pad, measured in zip(rig.pad_geoms, result.penetration):
            inv_weight = contact_inv_weight(rig.model, rig.handle_geom, pad)
            assert measured == pytest.approx(rest_penetration(settings, F_N, inv_weight), rel=0.02)
            assert slip_dilation(settings, settings.eta * TWIST_RATE) < 0.5 * measured


@pytest.mark.parametrize("case", CASES, ids=_ids)
def test_coupled_slip_follows_elliptic_limit_surface(case: tuple[float, float]) -> None:
    """Twisting at the limit, a tangential load 0.3*mu*f_n makes the contact slide too."""
    settings = _settings(*case)
    reading = measure_coupled(settings, anvil=True)
    expected = coupled_slip_speed(settings, COUPLED_LOAD, TWIST_RATE)
    assert reading.min_contacts == 2
    for slip in reading.contact_slip:
        assert slip == pytest.approx(expected, rel=0.05)
    for torsion, normal in zip(reading.torsion, reading.normal_force):
        limit_share = math.sqrt(1 - COUPLED_LOAD**2)  # the rest of the elliptic cone
        assert torsion / (settings.eta * normal) == pytest.approx(limit_share, rel=0.02)


# ----------------------------------------------------------------------------------- the stack


def rest_box_on_board(
    settings: ContactSettings, *, push_ratio: float = 0.0, duration: float = 2.0
) -> tuple[float, float]:
    """A 0.17 kg box (200 x 45 x 19 mm) on the board, pushed along x with push_ratio*mu_board*m*g.

    Returns:
        (horizontal drift [m], final penetration [m]).
    """
    mass, half = 0.17, (0.1, 0.0225, 0.0095)
    spec = mujoco.MjSpec()
    apply_physics_options(spec, settings)
    board = spec.worldbody.add_geom(
        name="board", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.2, 0.15, 0.01], pos=[0, 0, 0.01]
    )
    configure_board_geom(board, settings)
    body = spec.worldbody.add_body(name="box", pos=[0, 0, 0.02 + half[2]])
    body.add_freejoint()
    box = body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=half, mass=mass)
    configure_knife_geom(box, settings)
    model = spec.compile()
    d = mujoco.MjData(model)
    d.xfrc_applied[1, 0] = push_ratio * settings.mu_board * mass * -model.opt.gravity[2]
    mujoco.mj_step(model, d, nstep=round(duration / model.opt.timestep))
    return float(math.hypot(d.qpos[0], d.qpos[1])), float(0.02 + half[2] - d.qpos[2])


def test_box_rests_on_board_without_drift() -> None:
    settings = ContactSettings(mu_board=0.05)
    drift, penetration = rest_box_on_board(settings)
    assert drift < 1e-9
    assert 0.0 < penetration < 1e-4
    assert rest_box_on_board(settings, push_ratio=0.5)[0] < 1e-5
    assert rest_box_on_board(settings, push_ratio=1.2, duration=1.0)[0] > 0.01  # a true limit


def test_frictionless_board_has_condim_1() -> None:
    spec = mujoco.MjSpec()
    geom = spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.01])
    configure_board_geom(geom, ContactSettings(mu_board=0.0))
    model = spec.compile()
    assert model.geom_condim[0] == 1
    assert model.geom_priority[0] == 2


# -------------------------------------------------------------------------------- the settings


def test_physics_options_reach_the_model() -> None:
    spec = mujoco.MjSpec()
    settings = ContactSettings()
    apply_physics_options(spec, settings)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 1])
    opt = spec.compile().opt
    assert opt.timestep == settings.timestep
    assert opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert opt.impratio == settings.impratio
    assert opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    assert opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert opt.iterations == settings.iterations
    assert opt.noslip_iterations == settings.noslip_iterations


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("mu", 0.0),
        ("mu", 5.5),
        ("mu", math.nan),
        ("eta", -0.001),
        ("eta", 0.2),
        ("mu_board", 1.5),
        ("cone", "round"),
        ("impratio", 0.5),
        ("solver", "lbfgs"),
        ("integrator", "verlet"),
        ("timestep", 0.0),
        ("noslip_iterations", -1),
        ("iterations", 0),
        ("solref", (0.003, 1.0)),
        ("solref", (0.02, -1.0)),
        ("solimp", (1.0, 0.95, 0.001, 0.5, 2.0)),
        ("solimp", (0.9, 0.95, 0.001)),
    ],
)
def test_out_of_range_settings_name_the_field(field: str, value: object) -> None:
    with pytest.raises(ParameterError, match=field):
        ContactSettings(**{field: value})


def test_paper_ranges_are_accepted() -> None:
    for mu, eta in CASES:
        ContactSettings(mu=mu, eta=eta, mu_board=0.0)
        ContactSettings(mu=mu, eta=eta, mu_board=0.1)


# ------------------------------------------------------------------------ tables for the docs


def _print_tables() -> None:  # pragma: no cover - documentation helper
    chosen = ContactSettings()
    print("## chosen settings, per case (f_n = 5 N)")
    print("| rig | mu | eta | torsion ratio @0.2 rad/s | twist creep @ half limit [rad/s] "
          "| sliding ratio @5 mm/s | slide creep @ half limit [mm/s] | penetration [mm] |")
    for rig in RIGS:
        for mu, eta in CASES:
            r = measure_contract(_settings(mu, eta), anvil=rig == "anvil")
            print(f"| {rig} | {mu} | {eta} | {r.torsion_ratio:.3f} | {r.twist_creep:.4f} | "
                  f"{r.sliding_ratio:.3f} | {r.slide_creep * 1e3:.4f} | "
                  f"{r.penetration[0] * 1e3:.2f} / {r.penetration[1] * 1e3:.2f} |")
    print("\n## squeeze sweep, worst over the four cases")
    for f_n in (2.0, 3.0, 5.0, 12.0):
        for rig in RIGS:
            _print_worst(f"chosen, f_n {f_n:g} N, {rig}", chosen, rig, f_n)
    print("\n## alternatives, worst over the four cases (f_n = 5 N)")
    old = dict(solref=(0.02, 1.0))
    variants = {
        "MuJoCo defaults (pyramidal, impratio 1)": MUJOCO_DEFAULTS,
        "defaults but elliptic": dataclasses.replace(MUJOCO_DEFAULTS, cone="elliptic"),
        "defaults + noslip 10 (pyramidal)": dataclasses.replace(
            MUJOCO_DEFAULTS, noslip_iterations=10
        ),
        "defaults + noslip 10 (elliptic)": dataclasses.replace(
            MUJOCO_DEFAULTS, cone="elliptic", noslip_iterations=10
        ),
        "chosen but pyramidal": dataclasses.replace(chosen, cone="pyramidal"),
        "pyramidal, impratio 100, solimp .99/.999": dataclasses.replace(
            chosen, cone="pyramidal", impratio=100.0, solimp=(0.99, 0.999, 0.001, 0.5, 2.0), **old
        ),
        "prototype: elliptic, impratio 10, solimp .99/.999": dataclasses.replace(
            chosen, impratio=10.0, solimp=(0.99, 0.999, 0.001, 0.5, 2.0), **old
        ),
        "elliptic, impratio 100, solimp .99/.999": dataclasses.replace(
            chosen, impratio=100.0, solimp=(0.99, 0.999, 0.001, 0.5, 2.0), **old
        ),
        "elliptic, impratio 1000, solimp flat .95, solref .02": dataclasses.replace(
            chosen, impratio=1000.0, solimp=(0.95, 0.95, 0.001, 0.5, 2.0), **old
        ),
        "chosen with impratio 1000": dataclasses.replace(chosen, impratio=1000.0),
    }
    for name, base in variants.items():
        for rig in RIGS:
            _print_worst(f"{name}, {rig}", base, rig, F_N)
    print("\n## coupled: twist 0.2 rad/s + tangential 0.3 mu f_n per contact (anvil)")
    for mu, eta in CASES:
        s = _settings(mu, eta)
        reading = measure_coupled(s, anvil=True)
        print(f"| {mu} | {eta} | {np.mean(reading.contact_slip) * 1e3:.3f} mm/s | "
              f"{coupled_slip_speed(s, COUPLED_LOAD, TWIST_RATE) * 1e3:.3f} mm/s | "
              f"{np.mean(np.divide(reading.torsion, eta * np.array(reading.normal_force))):.3f} |")
    print("\n## box on board (mu_board 0.05)")
    for name, base in (("chosen", chosen), ("MuJoCo defaults", MUJOCO_DEFAULTS)):
        s = dataclasses.replace(base, mu_board=0.05)
        drift, pen = rest_box_on_board(s)
        half = rest_box_on_board(s, push_ratio=0.5)[0]
        over = rest_box_on_board(s, push_ratio=1.2, duration=1.0)[0]
        print(f"{name}: drift {drift:.2e} m, penetration {pen * 1e3:.4f} mm, "
              f"push 0.5 limit: {half:.2e} m in 2 s, "
              f"push 1.2 limit: {over * 1e3:.1f} mm in 1 s")


def _print_worst(  # pragma: no cover
    name: str, base: ContactSettings, rig: str, f_n: float
) -> None:
    anvil = rig == "anvil"
    results = [
        measure_contract(_settings(mu, eta, base), anvil=anvil, f_n=f_n) for mu, eta in CASES
    ]
    print(f"| {name} | {min(r.torsion_ratio for r in results):.3f} | "
          f"{max(r.twist_creep for r in results):.4g} | "
          f"{min(r.sliding_ratio for r in results):.3f} | "
          f"{max(r.slide_creep for r in results) * 1e3:.4g} | "
          f"{'yes' if all(r.contacts_kept for r in results) else 'NO'} | "
          f"{max(r.max_iterations for r in results)} | "
          f"{max(max(r.penetration) for r in results) * 1e3:.2f} |")


if __name__ == "__main__":  # pragma: no cover
    _print_tables()
