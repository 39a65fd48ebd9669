"""Phase 1 as an episode: settle → approach → descend → close → preload → pivot → hold.

500 Hz control on 2 ms physics steps. Every tick: read the sensors (the only door to the
physics for control), compute arm and hand torques, clip them to the motors, step, log.
The knife is never touched but by contact.

Phases and their controllers:

* settle: joint hold at home while the knife settles; then K0 is read from vision and the
  pinch is planned (`grasp_plan`), the squeeze window computed and the pivot path planned.
* approach, descend: joint-space computed torque of the arm to the above-grasp, then the
  pre-grasp posture; hand joints PD to the same postures.
* close: the arm moves to the grasp posture; both fingertips close on the contacts under
  position control.
* preload: the thumb switches to normal-force control and ramps to the chosen squeeze.
* pivot: the paper's arm trajectory (II-F) under the task-space controller; thumb force and
  index position along the desired contacts of the knife's path; desired forces from II-D.
* hold: the end pose, held.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from knifegrip import jit
from knifegrip.control.arm_controller import ArmController, ArmControllerConfig, PoseTarget
from knifegrip.control.finger_controller import FingerCommand, FingerGains, PinchController
from knifegrip.control.joint_hold import JointHold
from knifegrip.control.sensing import Reading
from knifegrip.geometry import handle_end, mass_properties, point_p0
from knifegrip.geometry.vec3 import cross3
from knifegrip.mechanics.contact_forces import ContactForceParams, solve_contact_forces
from knifegrip.planning.pivot_path import PivotPath, plan_pivot
from knifegrip.planning.timing import quintic_profile
from knifegrip.sim.episode_log import EpisodeLog
from knifegrip.planning.grasp_plan import GraspPlan, GraspPlanError
from knifegrip.planning.pinch_plan import PinchPlanSettings, SqueezeRefusal, plan_pinch, squeeze_of
from knifegrip.world.scene import Scene, warning_count
from knifegrip.sim.truth import ContactTruth
from knifegrip.control.wiring import Wiring, wire

TOUCH_FORCE = 0.05
"""Tactile normal force on a non-pinching hand link that ends the pivot [N]."""
STOP_SETTLE = 0.1
"""Time the frozen pivot target is held before the hold phase starts [s]."""
SEARCH_EXTRA_DEG = 2.5
"""How far past the planned end the pivot goes on, slowly, when the hand has not felt the handle
there [deg]: the knife creeps in the pinch, so the touch the geometry predicted at ψ can be a
degree or two later (bread, nakiri: 4 of 59 sweep runs ended untouched at ψ + 0.5°). Stops at the
touch like the pivot; the judge allows 3° from ψ, which this keeps within."""
SEARCH_DURATION = 1.5
"""Duration of that search, rest to rest [s] (≈ 1.7°/s on average)."""
PINCH_FELT_FRACTION = 0.25
"""The preload is complete when thumb and index each feel at least this share of the squeeze."""


PHASES = ("settle", "approach", "descend", "close", "preload", "pivot", "hold")

TickObserver = Callable[[mujoco.MjData, str, EpisodeLog, int], None]
"""Called once per control tick, after the tick's `ctrl` is set and logged and before the
step, with (data, phase name, log, tick). For video, live progress, viewers and benchmarks:
it must only read `data` (the episode's result must not depend on who watches)."""


@dataclass(frozen=True)
class PivotTiming:
    """Durations of the phases [s]."""

    settle: float = 0.3
    approach: float = 2.0
    descend: float = 1.0
    close: float = 0.6
    preload: float = 0.4
    preload_timeout: float = 1.0
    """Longest the preload waits past `preload` for both fingertips to feel the pinch [s]: the
    thumb pushes along its normal through a lever of only ~10 mm (its smallest singular
    direction), so at a small squeeze (paring, μ ≥ 1.6: 0.25-0.32 N) it closes the last
    0.3-1.3 mm slower than the preload ramps, and the pivot used to start with no contact."""
    t01: float = 1.0
    """K0 → K1."""
    t12: float = 3.0
    """K1 → K2."""
    hold: float = 0.3


@dataclass(frozen=True)
class PivotSettings:
    """What the phase-1 episode depends on besides the scene."""

    squeeze: float | None = None
    """Per-finger squeeze [N]; None: chosen inside the squeeze window."""
    phi_deg: float = 3.0
    corner_phi_deg: float = 8.0
    """phi of a pivot onto one corner of a square tip [deg] (measured at the defaults: nakiri
    point slip 5.0 mm at 3°, 4.6 at 5°, 4.0 at 8°; bread 2.5 mm at 3°, 1.8 at 8°)."""
    psi_overshoot_deg: float = 0.5
    """How far past the handle's first touch of the hand the path goes [deg]."""
    behind_heel_fraction: float | None = None
    pinch_families: tuple[str, ...] = ("palm", "fingers")
    """The pinch families the planner tries, in order (`knifegrip.planning.grasp_plan.PINCH_FAMILIES`)."""
    plan_options: Mapping[str, Any] | None = None
    """Keywords for `plan_grasp` (one pinch family: line_in_palm, point_in_palm, posture,
    candidates, max_palm_gap, align_line) in place of `pinch_families`; None: those."""
    timing: PivotTiming = field(default_factory=PivotTiming)
    finger_gains: FingerGains = field(default_factory=FingerGains)
    arm: ArmControllerConfig = field(default_factory=ArmControllerConfig)
    kappa: float = 0.8
    """Friction margin of the desired forces (μ_eff = κ μ)."""
    steer_kp: float = 0.0
    """Proportional gain of the fingertips' steering of the held points [m/m] (0: pure integral,
    since a finger moved by the error moves the knife by about as much, a gain near 1 rings)."""
    steer_ki_per_newton: float = 1.0
    """Integral gain of the fingertips' steering of the held points, per newton of squeeze
    [1/(N s)]. The knife follows a fingertip through the contact's creep, whose stiffness grows
    with the normal force (creep rate ~ eta f_t / (mu^2 F)): a light pinch (paring, 0.45 N)
    drops the knife at a gain a heavy one needs (cleaver, 8.4 N: 8/s)."""
    steer_ki_min: float = 1.5
    """Least integral gain of the steering [1/s]."""
    cradle_fallback: bool = True
    """Where the level pinch's squeeze window is empty or narrower than `MIN_WINDOW_RATIO`, plan
    cradle pinches (`CRADLE_LOWERING_DEG`) and take the widest window among them, "palm"
    family first; the level pinch (and its refusal) stays when none is wide enough."""
    seat_deg: float = 0.15
    """How much further the pivot turns after the hand first feels the handle, before it freezes
    [deg]. Frozen at the first touch (0.05 N), the handle can rest on the link with no preload
    and come off it as the knife settles in the pinch. Sweep run 138 (cleaver) and 2 of 24
    random knives ended that way. At 0.15° all three pass; the built-ins' slip changes by at most
    0.6 mm, and the sweeps went 52 → 53 of 54 (phase 1) and 16 → 17 of 18 (every phase). At 0.3°
    the bread and the cleaver lost the knife in phase 2's present. Session 5 tried 0.3° and 0.6°
    with the arm's old K_d = 20 and dropped them, because the slip grew past 5 mm
    (docs/decisions.md)."""

    def pinch_plan(self) -> PinchPlanSettings:
        """What the pinch plan reads of these settings (`knifegrip.planning.pinch_plan`)."""
        return PinchPlanSettings(phi_deg=self.phi_deg, corner_phi_deg=self.corner_phi_deg,
                                 psi_overshoot_deg=self.psi_overshoot_deg,
                                 behind_heel_fraction=self.behind_heel_fraction, pinch_families=self.pinch_families,
                                 plan_options=self.plan_options, t01=self.timing.t01, t12=self.timing.t12,
                                 cradle_fallback=self.cradle_fallback)


@dataclass
class PhaseRecord:
    name: str
    t_start: float
    t_end: float
    success: bool = True
    reason: str = ""


@dataclass
class PivotRun:
    """What the runner hands to the report."""

    success: bool
    reason: str
    phases: list[PhaseRecord]
    log: EpisodeLog
    plan: GraspPlan | None
    path: PivotPath | None
    squeeze: float
    squeeze_window: tuple[float, float]
    knife_motion_before_pivot_m: float
    psi: float
    p0: np.ndarray
    wall_s: float
    sim_s: float
    warnings: int
    extra: dict = field(default_factory=dict)


class _JointTracker:
    """Computed torque of the arm along a quintic joint move; hand joints PD to a posture."""

    def __init__(self, wiring: Wiring, q_start, q_end, hand_start, hand_end, t0: float, duration: float) -> None:
        self._w = wiring
        self.q0, self.q1 = np.asarray(q_start, float), np.asarray(q_end, float)
        self.h0, self.h1 = np.asarray(hand_start, float), np.asarray(hand_end, float)
        self.t0, self.T = t0, duration
        self.kp, self.kd = 400.0, 40.0
        self.hkp, self.hkd = 2.0, 0.05
        self._arm_block = np.ix_(wiring.robot.layout.arm_dof, wiring.robot.layout.arm_dof)

    def torques(self, reading, *, hand: bool = True) -> tuple[np.ndarray, np.ndarray]:
        robot = self._w.robot
        lay = robot.layout
        s, sd, sdd = quintic_profile(min(max(reading.time - self.t0, 0.0), self.T), self.T)
        dq = self.q1 - self.q0
        q_d, qd_d, qdd_d = self.q0 + s * dq, sd * dq, sdd * dq
        mass = robot.mass_matrix()[self._arm_block]
        bias = robot.bias()
        acc = qdd_d + self.kp * (q_d - reading.arm_q) + self.kd * (qd_d - reading.arm_qd)
        arm = mass @ acc + bias[lay.index.arm_dof]
        h_d = self.h0 + s * (self.h1 - self.h0)
        hand_tau = bias[lay.index.hand_dof] + self.hkp * (h_d - reading.hand_q) - self.hkd * reading.hand_qd if hand else None
        return arm, hand_tau


def _pinch_forces(reading: Reading, pinch: PinchController) -> tuple[float, float]:
    """The normal forces the thumb's and the index's tactile pads feel [N]."""
    return tuple(float(reading.tactile_normal_force[f.tactile_slot]) for f in (pinch.thumb, pinch.index))


def _rotvecs(matrices: list[np.ndarray]) -> np.ndarray:
    """Rotation vectors of rotation matrices, one scipy call for all (row k = that of matrix k)."""
    return Rotation.from_matrix(np.array(matrices)).as_rotvec() if matrices else np.zeros((0, 3))


def _log_angles(log: EpisodeLog, pivoted: np.ndarray, past_k1: np.ndarray, palm_rot_err: np.ndarray,
                R1: np.ndarray, x_w: np.ndarray) -> None:
    """Fill the logged angles of the committed rows: the pivot angle about x_w since K1 (rows
    logged in the pivot or hold phase), and, on rows that ran the pivot controller, the desired
    one (0 before K1) and the palm's orientation error (rotation vector of R_a,d R_a^T given).
    Row by row the same operations as one scipy call per tick, bit for bit."""
    n = log.n
    rows = np.flatnonzero(np.isin(log.phase[:n], (PHASES.index("pivot"), PHASES.index("hold"))))
    for k, v in zip(rows, _rotvecs([log.R[k] @ R1.T for k in rows])):
        log.pivot_angle[k] = float(v @ x_w)
    ran = np.flatnonzero(pivoted[:n])
    log.pivot_angle_des[ran] = 0.0
    late = ran[past_k1[ran]]
    for k, v in zip(late, _rotvecs([log.R_des[k] @ R1.T for k in late])):
        log.pivot_angle_des[k] = float(v @ x_w)
    for k, v in zip(ran, _rotvecs([palm_rot_err[k] for k in ran])):
        log.palm_rot_err[k] = np.linalg.norm(v)


def run_pivot(scene: Scene, settings: PivotSettings = PivotSettings(),
              observer: TickObserver | None = None) -> PivotRun:
    """Run phase 1 on `scene` and return the log and the outcome (never raises for a failed grasp).

    `observer`, if given, is called every control tick (see `TickObserver`)."""
    wall0 = _time.perf_counter()
    model = scene.model
    data = scene.make_data()
    wiring = wire(scene)
    sensors, robot = wiring.sensors, wiring.robot
    spec = scene.config.knife
    mp = mass_properties(spec)
    timing = settings.timing
    dt = model.opt.timestep
    truth = ContactTruth(model, scene.knife_body_id)

    t_plan_end = timing.settle
    t_pivot_start = timing.settle + timing.approach + timing.descend + timing.close + timing.preload
    total = t_pivot_start + timing.preload_timeout + timing.t01 + timing.t12 + SEARCH_DURATION + timing.hold
    n_ticks = int(round(total / dt)) + 1
    log = EpisodeLog(n_ticks, phase_names=PHASES)
    phases: list[PhaseRecord] = []

    reading = sensors.read(data)
    hold = JointHold(robot, arm_ref=reading.arm_q, hand_ref=reading.hand_q)
    params = ContactForceParams(mass=mp.mass, mu=scene.config.contact.mu, eta=scene.config.contact.eta, kappa=settings.kappa)

    plan: GraspPlan | None = None
    path: PivotPath | None = None
    pinch_ctrl: PinchController | None = None
    arm_ctrl: ArmController | None = None
    tracker: _JointTracker | None = None
    squeeze, window = np.nan, (np.nan, np.nan)
    window_model = None
    stop_at: float | None = None
    strength = None  # the largest squeeze the pinch's motors allow (planned at settle)
    tactile_names = [model.geom(int(g)).name for g in sensors.layout.tactile_geoms]
    other_slots = np.array([k for k, n in enumerate(tactile_names) if n not in ("rh_C_thdistal", "rh_C_ffdistal")])
    failure = ""
    point_k = point_p0(spec)  # once: the loop needs it every tick (the pivot point once planned)
    probes = np.array([point_k, handle_end(spec)])
    pre_pivot_ref = None
    knife_motion = 0.0
    psi = np.nan
    pivot_phi = np.nan
    p0 = np.full(3, np.nan)
    R1 = np.eye(3)
    x_w = np.array([1.0, 0.0, 0.0])
    palm_id = model.body("rh_palm").id
    arm_ids, hand_ids = (ids.astype(np.int64) for ids in np.split(wiring.actuators.motor_ids, [6]))
    log_row = jit.compiled(_pivot_log_row)
    log_rows = (log.t, log.phase, log.R, log.omega, log.f0, log.f1, log.f2, log.tau_arm, log.ctrl_hand, log.saturated,
                log.thumb_contact, log.index_contact, log.board_contact, log.palm_contact)
    palm0_pos = palm0_rot = None
    palm_path: _PalmPath | None = None
    # Logged angles are computed after the loop, in one batch (scipy rotations cost ~70 us each).
    pivoted = np.zeros(n_ticks, dtype=bool)  # the tick ran the pivot/hold controller
    past_k1 = np.zeros(n_ticks, dtype=bool)
    palm_rot_err = np.zeros((n_ticks, 3, 3))
    n1_k = n2_k = None
    k_phase = 0
    phase_start = 0.0
    held_k = np.zeros((2, 3))  # the knife's material points under thumb and index (knife frame)
    err_sum = np.zeros((2, 3))
    steer_ki = settings.steer_ki_min
    target: PoseTarget | None = None  # the palm's last pivot target (exposed for phase 2)
    pinch_ref: tuple | None = None  # the knife's K0 contacts and normals, for close and preload
    held_ref: tuple | None = None  # the pivot's references once frozen (they no longer change)

    def begin(name: str, t: float) -> None:
        nonlocal k_phase, phase_start
        if phases:
            phases[-1].t_end = t
        phases.append(PhaseRecord(name=name, t_start=t, t_end=t))
        k_phase = PHASES.index(name)
        phase_start = t

    begin("settle", 0.0)
    tick = 0
    while tick < n_ticks:
        t = float(data.time)
        reading = sensors.read(data)
        robot.update(reading)
        name = PHASES[k_phase]
        arm_tau = hand_tau = None
        cmd: FingerCommand | None = None
        sample = None

        if name == "settle":
            arm_tau, hand_tau = hold.joint_torques(reading)
            if t >= t_plan_end - 1e-9:
                # K0 from vision; plan the pinch, the squeeze and the path before anything moves.
                k_pos, k_rot = reading.knife_pos.copy(), reading.knife_rot.copy()
                try:
                    planned = plan_pinch(scene, wiring.actuators, params, settings.pinch_plan(), k_pos, k_rot,
                                         data.qpos.copy(), reading.arm_q.copy())
                except GraspPlanError as exc:
                    # No pinch realises the strategy on this knife and hand: like an empty squeeze
                    # window, a verdict on the strategy, made before anything moves.
                    failure = f"refused before lifting: {exc}"
                    phases[-1].success, phases[-1].reason = False, failure
                    break
                plan, psi, point_k, path, pivot_phi = planned.plan, planned.psi, planned.point_k, planned.path, planned.phi
                sw, strength, thumb, index = planned.window, planned.strength, planned.thumb, planned.index
                n1_k, n2_k = plan.pinch.n1, plan.pinch.n2
                probes = np.array([point_k, handle_end(spec)])
                p0 = path.sample(0.0).p0.copy()
                R1 = path.sample(path.t1).R.copy()
                x_w = path.world_frame.rotation[:, 0].copy()
                window_model = sw
                window = (sw.f_min, sw.f_max)
                try:
                    squeeze = squeeze_of(sw, settings.squeeze)
                except SqueezeRefusal as exc:
                    failure = f"refused before lifting: {exc}"
                    phases[-1].success, phases[-1].reason = False, failure
                    break
                tracker = _JointTracker(wiring, reading.arm_q, plan.above.arm_q(), reading.hand_q, plan.above.hand_q(), t, timing.approach)
                begin("approach", t)
        elif name == "approach":
            arm_tau, hand_tau = tracker.torques(reading)
            if t >= phase_start + timing.approach - 1e-9:
                tracker = _JointTracker(wiring, plan.above.arm_q(), plan.pregrasp.arm_q(), plan.above.hand_q(), plan.pregrasp.hand_q(), t, timing.descend)
                begin("descend", t)
        elif name == "descend":
            arm_tau, hand_tau = tracker.torques(reading)
            if t >= phase_start + timing.descend - 1e-9:
                tracker = _JointTracker(wiring, plan.pregrasp.arm_q(), plan.grasp.arm_q(), plan.pregrasp.hand_q(), plan.grasp.hand_q(), t, timing.close)
                # thumb, index: the fingertip points of the grasp posture, found at settle
                pinch_ctrl = PinchController(robot, thumb, index, hold_ref=plan.grasp.hand_q(), gains=settings.finger_gains)
                begin("close", t)
        elif name in ("close", "preload"):
            arm_tau, _ = tracker.torques(reading, hand=False)
            s = quintic_profile(min(t - phase_start, timing.close), timing.close)[0] if name == "close" else 1.0
            # Targets stay where the knife lay at K0: chasing the sensed knife would let any
            # push drag the targets along with it.
            if pinch_ref is None:  # (path stays the first plan until the end of the preload)
                s0 = path.sample(0.0)
                pinch_ref = (s0.p1, s0.p2, s0.R @ n1_k, s0.R @ n2_k)
            p1, p2, n1, n2 = pinch_ref
            back = (1.0 - s) * 0.012
            if name == "close":
                cmd = FingerCommand(p1 - back * n1, p2 - back * n2, n1, None, np.zeros(3), np.zeros(3))
            else:
                ramp = quintic_profile(min(t - phase_start, timing.preload), timing.preload)[0]
                force = ramp * squeeze
                # The index (position control) pushes back with the squeeze the thumb's tactile
                # pad feels, not the one commanded: the thumb's force error (0.5 N over 4.5 N) then
                # no longer shoves the knife along ℓ against the index's spring, which on a
                # near-frictionless board slid it 1.0-1.6 mm before the pivot (now 0.4-0.7 mm).
                felt = float(reading.tactile_normal_force[pinch_ctrl.thumb.tactile_slot])
                cmd = FingerCommand(p1, p2, n1, force, np.zeros(3), felt * n2)
            hand_tau = pinch_ctrl.joint_torques(reading, cmd, robot_updated=True)
            if name == "close" and t >= phase_start + timing.close - 1e-9:
                begin("preload", t)
            elif name == "preload" and t >= phase_start + timing.preload - 1e-9 and (
                    min(_pinch_forces(reading, pinch_ctrl)) < PINCH_FELT_FRACTION * squeeze):
                if t >= phase_start + timing.preload + timing.preload_timeout - 1e-9:
                    felt_th, felt_ff = _pinch_forces(reading, pinch_ctrl)
                    failure = (f"the pinch did not close: {timing.preload_timeout:g} s after the preload the thumb "
                               f"felt {felt_th:.2f} N and the index {felt_ff:.2f} N of the {squeeze:.2f} N squeeze")
                    break
            elif name == "preload" and t >= phase_start + timing.preload - 1e-9:
                palm0_pos, palm0_rot = _palm_pose(robot, palm_id)
                # Re-plan the path about the contact line the fingertips actually make (tactile
                # contact points, in the knife frame seen by vision): turning about a line even
                # a degree off the physical one yaws the knife and sweeps its point sideways.
                measured = reading.tactile_point[[pinch_ctrl.thumb.tactile_slot, pinch_ctrl.index.tactile_slot]]
                if np.all(np.isfinite(measured)):
                    k_rot, k_pos = reading.knife_rot, reading.knife_pos
                    c1, c2 = ((m - k_pos) @ k_rot for m in measured)
                    path = plan_pivot(k_rot, k_pos, point_k, mp.com, c1, c2, phi=pivot_phi,
                                      psi=psi, t01=timing.t01, t12=timing.t12)
                    R1 = path.sample(path.t1).R.copy()
                    x_w = path.world_frame.rotation[:, 0].copy()
                else:
                    c1, c2 = plan.pinch.p1, plan.pinch.p2
                held_k[:] = (c1, c2)
                pinch_ctrl.gains = replace(pinch_ctrl.gains, kd=pinch_ctrl.gains.kd_holding)
                steer_ki = max(settings.steer_ki_min, settings.steer_ki_per_newton * squeeze)
                arm_ctrl = ArmController(model, sensors.layout, settings.arm)
                pre_pivot_ref = (reading.knife_pos.copy(), reading.knife_rot.copy())
                palm_path = _PalmPath(path, palm0_pos, palm0_rot)
                begin("pivot", t)
        elif name in ("pivot", "hold"):
            tau_path = min(t - phases[PHASES.index("pivot")].t_start, path.duration)
            # Stop at the first touch of the hand (tactile), as the findings advise: pressing
            # on past it takes the load off the board.
            if stop_at is None and tau_path > path.t1 and float(reading.tactile_normal_force[other_slots].max()) > TOUCH_FORCE:
                stop_at = path.time_after_turn(tau_path, np.radians(settings.seat_deg))
            if stop_at is None and path.t23 == 0.0 and tau_path >= path.duration - 1e-9 and name == "pivot":
                # The planned end reached and no touch felt: go on slowly until the hand feels it.
                path = path.searching(np.radians(SEARCH_EXTRA_DEG), SEARCH_DURATION)
            frozen = stop_at is not None and tau_path >= stop_at
            if frozen:
                tau_path = stop_at
            if held_ref is None:  # while the pivot is frozen, the references are those of stop_at
                sample = path.sample(tau_path)
                if frozen:
                    zero = np.zeros(3)
                    sample = sample._replace(omega=zero, omega_dot=zero, c_dot=zero, c_ddot=zero)
                target = palm_path.target(sample, tau_path)
                n1, n2 = sample.R @ n1_k, sample.R @ n2_k
                desired = np.array([sample.p1, sample.p2])
                spin = float(sample.omega @ x_w) if tau_path > path.t1 else 0.0
                sol = solve_contact_forces(params, r0=sample.p0 - sample.c, r1=sample.p1 - sample.c,
                                           r2=sample.p2 - sample.c, n1=n1, n2=n2, Q=sample.R @ mp.inertia @ sample.R.T,
                                           omega=sample.omega, omega_dot=sample.omega_dot, relative_spin=spin)
                f1_d, f2_d, f0_d = _at_squeeze(sol, n1, squeeze)
                v1 = cross3(sample.omega, sample.p1 - sample.p0)
                v2 = cross3(sample.omega, sample.p2 - sample.p0)
                if frozen:
                    held_ref = (sample, target, n1, n2, desired, f1_d, f2_d, f0_d, v1, v2)
            else:
                sample, target, n1, n2, desired, f1_d, f2_d, f0_d, v1, v2 = held_ref
            arm_tau = arm_ctrl.joint_torques(reading, target)
            # Steer the knife's pose through the tangential creep: under MuJoCo's coupled
            # torsion-sliding law each contact creeps like a viscous joint under its share of
            # the weight, the one carrying more faster (the share is set by statics), which
            # rolls the knife and sweeps its point across the board. Each fingertip is moved,
            # in its contact's tangent plane only (along the normal the thumb is force
            # controlled and the index sets where the knife sits on ℓ), against the error of
            # the knife's material point it holds (vision), PI: the finger carries the creep
            # while the knife stays on its path.
            held = reading.knife_pos + held_k @ reading.knife_rot.T
            err = held - desired
            err -= (err @ n1)[:, None] * n1  # np.outer(err @ n1, n1), without its Python layer
            err_sum += err * dt
            aim1, aim2 = desired - settings.steer_kp * err - steer_ki * err_sum
            cmd = FingerCommand(aim1, aim2, n1, squeeze, f1_d, f2_d, v1, v2)
            hand_tau = pinch_ctrl.joint_torques(reading, cmd, robot_updated=True)
            log.f0_des[tick] = f0_d
            log.f1_des[tick] = f1_d
            log.f2_des[tick] = f2_d
            log.c_des[tick] = sample.c
            log.R_des[tick] = sample.R
            log.omega_des[tick] = sample.omega
            pivoted[tick], past_k1[tick] = True, tau_path > path.t1
            log.palm_pos_des[tick] = target.position
            palm_pos, palm_rot = _palm_pose(robot, palm_id)
            log.palm_pos[tick] = palm_pos
            palm_rot_err[tick] = target.rotation @ palm_rot.T
            if name == "pivot" and (t >= phase_start + path.duration - 1e-9 or (frozen and t >= phase_start + stop_at + STOP_SETTLE)):
                begin("hold", t)
            elif name == "hold" and t >= phase_start + timing.hold - 1e-9:
                break

        ctrl, sat = wiring.actuators.ctrl(arm_tau, hand_tau)
        data.ctrl[:] = ctrl

        # log (truth for the judge; the controllers never read it)
        forces = truth.forces(data)
        R = reading.knife_rot
        log.c[tick] = reading.knife_pos + R @ mp.com
        log.tip[tick] = reading.knife_pos + R @ point_k
        log_row(tick, t, k_phase, R, reading.knife_ang_vel, forces, ctrl, arm_ids, hand_ids, sat,
                bool(truth.hand_geoms), *log_rows)
        if pinch_ctrl is not None:
            log.thumb_normal[tick] = pinch_ctrl.last_thumb_force
            if cmd is not None and cmd.thumb_force is not None:
                log.thumb_normal_des[tick] = cmd.thumb_force
        log.commit(tick)
        if observer is not None:
            observer(data, PHASES[k_phase], log, tick)
        mujoco.mj_step(model, data)
        tick += 1
        # early stop: the knife is dropped or the point leaves the board for good
        if PHASES[k_phase] in ("pivot", "hold") and np.isfinite(p0[0]):
            tip = log.tip[tick - 1]
            if tip[2] - p0[2] > 0.03:
                failure = f"the knife's point lifted {1000 * (tip[2] - p0[2]):.0f} mm off the board at t = {t:.2f} s"
                break
            recent = slice(max(0, tick - 50), tick)
            if not (np.count_nonzero(log.thumb_contact[recent]) or np.count_nonzero(log.index_contact[recent])):
                failure = f"the knife left the fingers at t = {t:.2f} s"
                break
    if phases:
        phases[-1].t_end = float(data.time)
        if failure:  # the phase the episode stopped in is the one that failed
            phases[-1].success, phases[-1].reason = False, failure
    _log_angles(log, pivoted, past_k1, palm_rot_err, R1, x_w)
    # motion of the knife between the settled pose and the start of the pivot
    if plan is not None and pre_pivot_ref is not None:
        i0, i1 = int(round(timing.settle / dt)), int(round(phases[PHASES.index("pivot")].t_start / dt))
        knife_motion = _max_probe_motion(log, probes, mp.com, i0, i1)
    warnings = warning_count(data)
    return PivotRun(
        success=not failure, reason=failure, phases=phases, log=log, plan=plan, path=path,
        squeeze=float(squeeze), squeeze_window=tuple(float(v) for v in window),
        knife_motion_before_pivot_m=float(knife_motion), psi=float(psi), p0=p0,
        wall_s=_time.perf_counter() - wall0, sim_s=float(data.time), warnings=warnings,
        extra={"window": window_model, "psi_geometry": float(plan.geometry.psi) if plan else np.nan,
               "stopped_at_touch_s": stop_at, "point_k": point_k,
               "phi": pivot_phi, "strength": strength,
               # the live end state, for an episode that continues (phase 2): read, never rerun
               "state": {"data": data, "wiring": wiring, "pinch": pinch_ctrl, "arm": arm_ctrl,
                         "command": cmd, "palm_target": target, "truth": truth}},
    )


def _pivot_log_row(k, t, phase, R, omega, forces, ctrl, arm_ids, hand_ids, sat, palm_contact, log_t, log_phase, log_R,
             log_omega, log_f0, log_f1, log_f2, log_tau_arm, log_ctrl_hand, log_saturated, log_thumb_contact,
             log_index_contact, log_board_contact, log_palm_contact) -> None:
    """Row k of the log's copies and flags: time, phase, the sensed knife rotation and angular
    velocity, the judge's forces (board normal, thumb, index; `forces` rows 0-2) and whether
    each touches (|f|^2 > 0: |f| > 0 to the bit), the arm's and the hand's motors' ctrl,
    whether a motor saturated, whether another hand link touches (`palm_contact`)."""
    log_t[k] = t
    log_phase[k] = phase
    for i in range(3):
        log_omega[k, i] = omega[i]
        log_f1[k, i] = forces[1, i]
        log_f2[k, i] = forces[2, i]
        for j in range(3):
            log_R[k, i, j] = R[i, j]
    log_f0[k] = forces[0, 2]
    for i in range(arm_ids.shape[0]):
        log_tau_arm[k, i] = ctrl[arm_ids[i]]
    for i in range(hand_ids.shape[0]):
        log_ctrl_hand[k, i] = ctrl[hand_ids[i]]
    saturated = False
    for i in range(sat.shape[0]):
        saturated = saturated or sat[i]
    log_saturated[k] = saturated
    f1, f2 = forces[1], forces[2]
    log_thumb_contact[k] = f1[0] * f1[0] + f1[1] * f1[1] + f1[2] * f1[2] > 0.0
    log_index_contact[k] = f2[0] * f2[0] + f2[1] * f2[1] + f2[2] * f2[2] > 0.0
    log_board_contact[k] = forces[0, 2] > 0.0
    log_palm_contact[k] = palm_contact


def _max_probe_motion(log: EpisodeLog, probes: np.ndarray, com: np.ndarray, i0: int, i1: int) -> float:
    """Largest displacement of the point or the butt between ticks i0 and i1 [m]."""
    R0, o0 = log.R[i0], log.c[i0] - log.R[i0] @ com
    start = o0 + probes @ R0.T
    worst = 0.0
    for i in range(i0, min(i1, log.n)):
        o = log.c[i] - log.R[i] @ com
        worst = max(worst, float(np.max(np.linalg.norm(o + probes @ log.R[i].T - start, axis=1))))
    return worst


def _palm_pose(robot, palm_id: int) -> tuple[np.ndarray, np.ndarray]:
    return robot.data.xpos[palm_id].copy(), robot.data.xmat[palm_id].reshape(3, 3).copy()


def _at_squeeze(sol, n1: np.ndarray, squeeze: float) -> tuple[np.ndarray, np.ndarray, float]:
    """The point of the solution line where the thumb's normal force equals the squeeze."""
    f_star, f_hat = np.asarray(sol.f_star), np.asarray(sol.f_hat)
    slope = float(f_hat[1:4] @ n1)
    lam = (squeeze - float(f_star[1:4] @ n1)) / slope if abs(slope) > 1e-12 else sol.lam
    x = f_star + lam * f_hat
    return x[1:4].copy(), x[4:7].copy(), float(x[0])


class _PalmPath:
    """The paper's p_a(t), R_a(t) (II-F) along one pivot path, with exact velocity and
    acceleration; what depends only on the path and the palm's start pose is computed once."""

    def __init__(self, path: PivotPath, palm0_pos: np.ndarray, palm0_rot: np.ndarray) -> None:
        s0, s1 = path.sample(0.0), path.sample(path.t1)
        self._t1 = path.t1
        self._p0, self._R0T = s0.p0, s0.R.T
        self._palm0_rot = palm0_rot
        self._arm = palm0_pos - s0.p0
        turn1 = s1.R @ s0.R.T
        self._pa1 = s0.p0 + turn1 @ self._arm
        self._p1_at_k1 = s1.p1
        self._rot1 = turn1 @ palm0_rot

    def target(self, sample, t: float) -> PoseTarget:
        """The palm's target at path time `t` [s] for the path's `sample` there."""
        w, wd = sample.omega, sample.omega_dot
        if t <= self._t1:
            turn = sample.R @ self._R0T
            r = turn @ self._arm
            return PoseTarget(position=self._p0 + r, rotation=turn @ self._palm0_rot, linear_velocity=cross3(w, r),
                              angular_velocity=w.copy(), linear_acceleration=cross3(wd, r) + cross3(w, cross3(w, r)),
                              angular_acceleration=wd.copy())
        r1 = sample.p1 - self._p0
        return PoseTarget(position=self._pa1 + sample.p1 - self._p1_at_k1, rotation=self._rot1.copy(),
                          linear_velocity=cross3(w, r1), linear_acceleration=cross3(wd, r1) + cross3(w, cross3(w, r1)))


__all__ = ["PHASES", "PivotRun", "PivotSettings", "PivotTiming", "PhaseRecord", "TickObserver", "run_pivot"]
