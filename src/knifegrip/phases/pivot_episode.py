"""The live simulation of phase 1, and the cell's side of its ticks.

`PivotEpisode` holds what phase 1's phases share (`knifegrip.phases.pivot_phases`,
`knifegrip.phases.pivot_turn`): a fresh simulation of the scene, the sensors and motors
(`wire`), the plan once made, the controllers once built, this tick's torques and command, and
the log (ground truth, which the controllers never read). At the end of a tick it sends the
torques to the motors, writes the log's row (`pivot_log_row`, one compiled kernel), calls the
observer, steps the physics and reads the sensors for the next tick.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from knifegrip import jit
from knifegrip.control.arm_controller import ArmController, PoseTarget
from knifegrip.control.finger_controller import FingerCommand, PinchController
from knifegrip.control.joint_move import JointMove
from knifegrip.control.wiring import wire
from knifegrip.geometry import handle_end, mass_properties, point_p0
from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.mechanics.pinch_strength import PinchStrength
from knifegrip.mechanics.squeeze_window import SqueezeWindow
from knifegrip.phases.machine import Phase, PhaseRecord, TickObserver
from knifegrip.phases.pivot_settings import SEARCH_DURATION, PivotSettings
from knifegrip.planning.grasp_plan import GraspPlan
from knifegrip.planning.pivot_path import PivotPath
from knifegrip.record.episode_log import EpisodeLog
from knifegrip.record.truth import ContactTruth
from knifegrip.world.fingertip import FingertipPoint
from knifegrip.world.scene import Scene


class PivotEpisode:
    """The live simulation of phase 1 with what its phases share: the scene, the sensors and
    motors (`wire`), the plan once made, the controllers once built, this tick's torques and
    command, and the log (ground truth, which the controllers never read)."""

    def __init__(self, scene: Scene, settings: PivotSettings, observer: TickObserver | None,
                 phase_names: tuple[str, ...]) -> None:
        """A fresh simulation of `scene` at its keyframe; `phase_names`: phase 1's phases, in the
        log's order."""
        self.scene, self.settings, self.observer = scene, settings, observer
        self.model = model = scene.model
        self.data = scene.make_data()
        self.wiring = wiring = wire(scene, settings.sensing, settings.seed)
        self.sensors, self.robot = wiring.sensors, wiring.robot
        self.spec = spec = scene.config.knife
        self.mass = mass_properties(spec)
        self.timing = timing = settings.timing
        self.dt = model.opt.timestep
        self.truth = ContactTruth(model, scene.knife_body_id)
        contact = scene.config.contact
        truth = ContactForceParams(mass=self.mass.mass, mu=contact.mu, eta=contact.eta, kappa=settings.kappa)
        self.params, self.believed_mass = settings.knowledge.believed(truth, self.mass)
        """The knife's constants as the strategy assumes them (`PivotSettings.knowledge`); `mass`
        is the truth, for the log."""
        t_pivot = timing.settle + timing.approach + timing.descend + timing.close + timing.preload
        total = t_pivot + timing.preload_timeout + timing.t01 + timing.t12 + SEARCH_DURATION + timing.hold
        self.n_ticks = int(round(total / self.dt)) + 1
        self.log = EpisodeLog(self.n_ticks, phase_names=tuple(phase_names))
        self.phases: list[PhaseRecord] = []
        self.tick = 0
        """The log's row of the next tick."""
        self.row = -1
        """The row the last tick logged."""
        # the plan (at the end of the settle) and what it fixes
        self.plan: GraspPlan | None = None
        self.path: PivotPath | None = None
        self.window: SqueezeWindow | None = None
        self.strength: PinchStrength | None = None
        self.thumb: FingertipPoint | None = None
        self.index: FingertipPoint | None = None
        self.squeeze = np.nan
        self.psi = self.phi = np.nan
        self.point_k = point_p0(spec)  # once: the loop needs it every tick (the pivot point once planned)
        self.probes = np.array([self.point_k, handle_end(spec)])
        self.p0 = np.full(3, np.nan)
        self.R1, self.x_w = np.eye(3), np.array([1.0, 0.0, 0.0])
        self.n1_k = self.n2_k = None
        # the controllers and this tick's commands
        self.tracker: JointMove | None = None
        self.pinch: PinchController | None = None
        self.arm: ArmController | None = None
        self.turn: Any = None
        """The pivot's and the hold's shared state once the pivot began
        (`knifegrip.phases.pivot_turn.PivotTurn`)."""
        self.arm_tau: np.ndarray | None = None
        self.hand_tau: np.ndarray | None = None
        self.cmd: FingerCommand | None = None
        self.target: PoseTarget | None = None  # the palm's last pivot target (exposed for phase 2)
        self.pinch_ref: tuple | None = None
        """The knife's K0 contacts and normals (world), for close and preload."""
        self.pre_pivot_ref: tuple | None = None
        """The sensed knife pose the pivot started from (None: it never did)."""
        # logged after the loop, in one batch (scipy rotations cost ~70 us each)
        self.pivoted = np.zeros(self.n_ticks, dtype=bool)  # the tick ran the pivot/hold controller
        self.past_k1 = np.zeros(self.n_ticks, dtype=bool)
        self.palm_rot_err = np.zeros((self.n_ticks, 3, 3))
        self.palm_id = model.body("rh_palm").id
        names = [model.geom(int(g)).name for g in self.sensors.layout.tactile_geoms]
        self.other_slots = np.array([k for k, n in enumerate(names) if n not in ("rh_C_thdistal", "rh_C_ffdistal")])
        """Tactile rows of the hand's links but the pinching fingertips'."""
        self._motor_ids = tuple(ids.astype(np.int64) for ids in np.split(wiring.actuators.motor_ids, [6]))
        self._log_row = jit.compiled(pivot_log_row)
        log = self.log
        self._log_rows = (log.t, log.phase, log.R, log.omega, log.f0, log.f1, log.f2, log.tau_arm, log.ctrl_hand,
                          log.saturated, log.thumb_contact, log.index_contact, log.board_contact, log.palm_contact)
        self.start_reading = self.sensors.read(self.data)
        """The sensors at the start, before the first tick (the settle holds this posture)."""
        self.sense()

    @property
    def t(self) -> float:
        """The simulation time of this tick [s] (its reading's)."""
        return self.reading.time

    def sense(self) -> None:
        """The next tick's reading, and the robot model updated to it."""
        self.reading = self.sensors.read(self.data)
        self.true_reading = self.sensors.true_reading
        """The exact reading (the log's; the controllers read `reading`)."""
        self.robot.update(self.reading)

    def palm_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The palm's position [m] and orientation in the robot model (copies)."""
        return self.robot.body_pose(self.palm_id)

    # -- the machine's side -------------------------------------------------------------
    def running(self) -> bool:
        return self.tick < self.n_ticks

    def end_tick(self, phase: Phase, ran: Phase) -> None:
        """This tick's torques to the motors, its log row (truth for the judge; the controllers
        never read it), the observer, the step and the next reading."""
        data, log, reading, tick = self.data, self.log, self.true_reading, self.tick
        ctrl, sat = self.wiring.actuators.ctrl(self.arm_tau, self.hand_tau)
        data.ctrl[:] = ctrl
        forces = self.truth.forces(data)
        R = reading.knife_rot
        log.c[tick] = reading.knife_pos + R @ self.mass.com
        log.tip[tick] = reading.knife_pos + R @ self.point_k
        self._log_row(tick, reading.time, log.phase_names.index(phase.name), R, reading.knife_ang_vel, forces, ctrl,
                      *self._motor_ids, sat, bool(self.truth.hand_geoms), *self._log_rows)
        if self.pinch is not None:
            log.thumb_normal[tick] = self.pinch.last_thumb_force
            if self.cmd is not None and self.cmd.thumb_force is not None:
                log.thumb_normal_des[tick] = self.cmd.thumb_force
        ran.record(self, tick)
        log.commit(tick)
        if self.observer is not None:
            self.observer(data, phase.name, log, tick)
        mujoco.mj_step(self.model, data)
        self.row, self.tick = tick, tick + 1
        self.sense()

    def phase_ended(self, record: PhaseRecord) -> None:
        """Nothing to note: phase 1's log holds it all."""


def pivot_log_row(k, t, phase, R, omega, forces, ctrl, arm_ids, hand_ids, sat, palm_contact, log_t, log_phase, log_R,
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


__all__ = ["PivotEpisode", "pivot_log_row"]
