"""The live simulation of phase 2: phase 1's end state, its controllers, and the cell's side of a tick.

`GraspEpisode` continues the simulation phase 1 left (its data, wiring, pinch and arm
controllers) and is what phase 2's phases run on (`knifegrip.phases.machine.PhaseMachine`).
Its controller has two modes: the pinch (the pivot's last thumb and index command, frozen in
the palm frame and carried with the palm's target, fingers 3-5 held at their joint targets:
one compiled kernel per tick, `knifegrip.phases.grasp_kernels`) and the joints (every hand
joint PD to `joint_ref`, the arm task-space). Controllers read `Reading`s only; the log
(`knifegrip.record.grasp_log.GraspLog`) is ground truth. `snapshot` and `restore` rewind the
simulation and the controllers exactly (the paper's release, the disturbance test).
"""

from __future__ import annotations

import operator

import mujoco
import numpy as np

from knifegrip import jit
from knifegrip.control.arm_controller import PoseTarget
from knifegrip.control.finger_controller import FingerCommand, pinch_tick, same_press_ref
from knifegrip.control.sensing import Reading
from knifegrip.control.wrap import WrapJoint
from knifegrip.geometry import handle_end, mass_properties, point_p0
from knifegrip.geometry.motion import drift, in_frame, probe_motion, probe_points, turn_deg
from knifegrip.phases.grasp_kernels import (
    CARRIED,
    board_gap,
    carried_command,
    carried_pinch_tick,
    knife_tip,
    record_tick,
)
from knifegrip.phases.grasp_settings import GraspSettings
from knifegrip.phases.machine import Phase, PhaseRecord, TickObserver
from knifegrip.phases.pivot_run import PivotRun
from knifegrip.phases.poses import still
from knifegrip.planning.pivot_geometry import WRAP_FINGERS
from knifegrip.record.grasp_links import LEFT_HAND_TICKS
from knifegrip.record.grasp_log import GraspLog, GraspNotes
from knifegrip.world.scene import Scene, warning_count
from knifegrip.world.shadow_hand import FINGER_JOINTS, HAND_JOINTS

WRAP_LINKS = ("proximal", "middle", "distal")
"""The links of each of fingers 3-5 the wrap closes around the handle."""
LOG_SECONDS = 30.0
"""The log's first allocation [s of simulation] (it grows when a longer phase 2 needs it)."""
_CARRIED_OF = operator.itemgetter(*CARRIED)
"""The `cmd_palm` entries `carried_command` reads, in its order (one C call)."""
LIFT_OFF_M = 0.03
"""Height of the knife's point above where it rested beyond which it has left the board [m]."""


class GraspEpisode:
    """The running simulation with phase 1's controllers; one `tick` = one 2 ms control step."""

    def __init__(self, scene: Scene, pivot: PivotRun, settings: GraspSettings, observer: TickObserver | None,
                 phase_names: tuple[str, ...]) -> None:
        """Take over `pivot`'s live end state; `phase_names`: phase 2's phases, in the log's order."""
        state = pivot.extra["state"]
        self.scene, self.settings, self.observer = scene, settings, observer
        self.model = scene.model
        self.data: mujoco.MjData = state["data"]
        self.wiring = state["wiring"]
        self.pinch = state["pinch"]
        self.arm = state["arm"]
        self.plan = pivot.plan
        self.p0 = pivot.p0
        """Where the knife's point rested on the board at the start of the pivot [m]."""
        self.sensors, self.robot = self.wiring.sensors, self.wiring.robot
        self.notes = GraspNotes(warnings_at_start=warning_count(self.data))
        """What the phases note for the metrics."""
        spec = scene.config.knife
        self.point_k = pivot.extra.get("point_k", point_p0(spec))  # the point phase 1 pivoted about
        self.probes = np.array([self.point_k, handle_end(spec)])
        """The knife's point and butt (knife frame): where its motion relative to the board is measured."""
        self.com_k = mass_properties(spec).com
        self.mu = state.get("mu", scene.config.contact.mu)
        """The friction coefficient the strategy assumes (phase 1's `knowledge`)."""
        m = self.model
        self.palm_id = m.body("rh_palm").id
        self.names = [m.geom(int(g)).name for g in self.sensors.layout.tactile_geoms]
        slot = {n: k for k, n in enumerate(self.names)}
        self.slot = slot
        self.th_slot, self.ff_slot = slot["rh_C_thdistal"], slot["rh_C_ffdistal"]
        self.board = m.geom("board_surface").id
        self.knife_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == scene.knife_body_id]
        self._board_geoms = (m._address, self.data._address, self.board, np.array(self.knife_geoms, dtype=np.int64))
        self.log = GraspLog(int(LOG_SECONDS / m.opt.timestep), len(self.names), tuple(phase_names))
        self.log.link_names = list(self.names)
        self.phases: list[PhaseRecord] = []
        self._fromto = np.zeros(6)
        col = {j: k for k, j in enumerate(HAND_JOINTS)}
        self.col = col
        # the pinch command, frozen at the end of the pivot, in the palm frame
        cmd: FingerCommand = state["command"]
        target = state["palm_target"]
        self.palm_target = still(target.position, target.rotation)
        """Where the arm holds the palm between the phases' moves."""
        self.palm_ref: tuple[np.ndarray, np.ndarray] | None = None
        """The knife's pose in the palm (`knife_in_palm`) the lift, the present and the hold keep."""
        reading = self.read()
        p, R = self.palm_target.position, self.palm_target.rotation
        self.cmd_palm = {
            "thumb_point": R.T @ (cmd.thumb_point - p), "index_point": R.T @ (cmd.index_point - p),
            "thumb_normal": R.T @ cmd.thumb_normal, "thumb_ff": R.T @ cmd.thumb_feedforward,
            "index_ff": R.T @ cmd.index_feedforward, "force": cmd.thumb_force,
        }
        """The pinch command in the palm frame: points [m], the thumb's normal, feed-forwards [N]
        and its normal force [N]; the phases replace its entries (never modify them in place)."""
        if settings.align_squeeze:
            # squeeze along the line between the two contacts the tactile pads sense, so that a
            # harder squeeze is a pure pair (no couple about the knife)
            tp = reading.tactile_point
            line = tp[self.ff_slot] - tp[self.th_slot]
            if np.all(np.isfinite(line)) and np.linalg.norm(line) > 1e-3:
                self.cmd_palm["thumb_normal"] = R.T @ (line / np.linalg.norm(line))
        self._f_pivot = float(reading.tactile_normal_force[self.th_slot])
        """The squeeze the thumb's pad felt at the end of the pivot [N]."""
        self.phase_now = "wrap"
        self.pushback_fade = 0.0
        """Share of the index's push-back outside `pushback_phases` (faded out over the lift)."""
        if settings.arm_kd is not None:
            self.arm.set_damping([settings.arm_kd] * 6)
        self.hand_mode = "pinch"  # or "joints"
        self.release_from: np.ndarray | None = None
        """Hand posture the release opened thumb and index from (the enclose closes back through it)."""
        self._spec = mujoco.mjtState.mjSTATE_INTEGRATION
        self._pre_step = np.empty(mujoco.mj_stateSize(self.model, self._spec))
        """The simulation state of the last tick, ctrl set, before its mj_step (for `snapshot`)."""
        mujoco.mj_getState(self.model, self.data, self._pre_step, self._spec)
        self.joint_ref = reading.hand_q.copy()
        self.joint_kp, self.joint_kd = np.full(len(self.joint_ref), 2.0), 0.05
        """The joints mode's PD gains, the pinch controller's hold gains (`stiffen` raises both)."""
        self._packed_command: tuple = ((None,) * len(CARRIED), np.zeros((len(CARRIED), 3)))
        """(the `cmd_palm` vectors packed, the packed array): packed again when one is replaced."""
        self._carry, self._drift = jit.compiled(carried_command), jit.compiled(drift)
        self._tip, self._record, self._gap = jit.compiled(knife_tip), jit.compiled(record_tick), jit.compiled(board_gap)
        self._carried_pinch_tick, self._pinch_tick = jit.compiled(carried_pinch_tick), jit.compiled(pinch_tick)
        self._in_frame = jit.compiled(in_frame)
        # the pinch mode's buffers: torques, ctrl, the saturation mask, the carried command
        # (rows as `carried_command` writes them, taken in `pinch_tick`'s order)
        self._arm_tau, self._hand_tau = np.empty(6), np.empty(len(self.robot.layout.hand_dof))
        self._ctrl = np.zeros(self.model.nu)
        self._saturated = np.empty(self.wiring.actuators.n_motors, dtype=bool)
        self._sat = self._saturated
        """This tick's saturation mask (the pinch mode's buffer, or the joints mode's)."""
        self._command = np.empty((len(CARRIED) + 2, 3))
        self._command_vectors = tuple(self._command[k] for k in (0, 1, 5, 6, 3, 4, 2))
        self._motor_arguments = self.wiring.actuators.ctrl_arguments(self._arm_tau, self._hand_tau, self._ctrl,
                                                                     self._saturated)
        d = self.robot.data  # the robot model's private data: its arrays never move
        self._palm_pose = (d.xpos[self.palm_id], d.xmat[self.palm_id])
        """Views of the palm's position and orientation (row-major 9) in the robot model."""

    # -- sensing and kinematics (sensed state, the controllers' view) ----------------------
    def read(self) -> Reading:
        """The sensors now, and the robot model updated to them."""
        reading = self.sensors.read(self.data)
        self.robot.update(reading)
        self.reading = reading
        self.true_reading = self.sensors.true_reading
        """The exact reading (the log's and the judge's; the controllers read `reading`)."""
        return reading

    @property
    def t(self) -> float:
        """The time of the last reading [s] (the controllers' clock)."""
        return self.reading.time

    def palm_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The palm's position [m] and orientation in the robot model (copies)."""
        return self.robot.body_pose(self.palm_id)

    def knife_point(self, reading: Reading) -> np.ndarray:
        """The knife's point (world) as the log's `tip` has it."""
        out = np.empty(3)
        self._tip(reading.knife_pos, reading.knife_rot, self.point_k, out)
        return out

    def xi(self) -> float:
        """Angle of p_h − p0 to the board [rad] (p_h: palm centre of mass)."""
        d = self.robot.data.xipos[self.palm_id] - self.knife_point(self.reading)
        return float(np.arctan2(d[2], np.hypot(d[0], d[1])))

    def knife_in_palm(self) -> tuple[np.ndarray, np.ndarray]:
        """The sensed knife's pose in the palm frame (position [m], rotation), as `drift_in_palm`
        measures it (`knifegrip.geometry.motion.in_frame`)."""
        r = self.reading
        pos, rot = np.empty(3), np.empty((3, 3))
        self._in_frame(*self._palm_pose, r.knife_pos, r.knife_rot, pos, rot)
        return pos, rot

    def drift_in_palm(self, ref_pos: np.ndarray, ref_rot: np.ndarray) -> tuple[float, float]:
        """How far [m] and by how much [deg] the knife moved in the palm frame from the pose
        (`ref_pos`, `ref_rot`) that `knife_in_palm` gave (a check every tick: one kernel)."""
        r = self.reading
        return self._drift(*self._palm_pose, r.knife_pos, r.knife_rot, ref_pos, ref_rot)

    def board_mark(self) -> tuple[np.ndarray, np.ndarray]:
        """The sensed knife's point and butt (world) and orientation now, for `moved_from`."""
        r = self.reading
        return probe_points(r.knife_pos, r.knife_rot, self.probes), r.knife_rot.copy()

    def moved_from(self, mark: tuple[np.ndarray, np.ndarray]) -> tuple[float, float]:
        """How far [m] the sensed point or butt moved since `board_mark` gave `mark`, and by how
        much [deg] the knife turned: its motion relative to the board (issue 4's 5 mm / 5°)."""
        points, rot = mark
        k = self.reading
        return probe_motion(k.knife_pos, k.knife_rot, self.probes, points), turn_deg(k.knife_rot, rot)

    def left_hand(self) -> bool:
        """No hand link touches the knife now nor has in the last `LEFT_HAND_TICKS` ticks."""
        log = self.log
        return (self.reading.tactile_normal_force.sum() <= 0.0 and log.n > LEFT_HAND_TICKS
                and not log.link_force[log.n - LEFT_HAND_TICKS:log.n].any())

    def off_board(self) -> str:
        """Why the knife is no longer on the board in the hand ("" : it is): its point lifted
        more than `LIFT_OFF_M`, or it left the hand."""
        if self.knife_point(self.reading)[2] - self.p0[2] > LIFT_OFF_M:
            return "the knife's point lifted more than 30 mm off the board"
        if self.left_hand():
            return "the knife left the hand"
        return ""

    def slipped_in_palm(self) -> str:
        """Why the knife counts as lost in the palm ("" : it does not): it moved more than
        `drop_m` / `drop_deg` from `palm_ref`."""
        moved, turned = self.drift_in_palm(*self.palm_ref)
        if moved > self.settings.drop_m or turned > self.settings.drop_deg:
            return f"the knife moved {1000 * moved:.0f} mm / {turned:.0f}° relative to the palm"
        return ""

    def pinch_line_knife(self) -> np.ndarray:
        """Unit thumb → index direction ℓ of the pinch command, in the knife frame."""
        c = self.cmd_palm
        _, R = self.knife_in_palm()
        line = R.T @ (c["index_point"] - c["thumb_point"])
        return line / np.linalg.norm(line)

    def columns(self, fingers: tuple[str, ...]) -> np.ndarray:
        """Hand-vector columns of the joints of `fingers` (FFJ1 with the index's)."""
        return np.array([self.col[j] for f in fingers for j in FINGER_JOINTS[f]] +
                        ([self.col["rh_FFJ1"]] if "ff" in fingers and "rh_FFJ1" not in FINGER_JOINTS["ff"] else []))

    def wrap_joints(self) -> dict[str, list[WrapJoint]]:
        """The closing joints of fingers 3-5: J3 then J2 (J1 follows); the little finger's
        metacarpal J5 last."""
        m = self.model
        fingers: dict[str, list[WrapJoint]] = {}
        for f in WRAP_FINGERS:
            F = f.upper()
            links = [self.slot[f"rh_C_{f}{n}"] for n in WRAP_LINKS]
            j3, j2 = m.joint(f"rh_{F}J3"), m.joint(f"rh_{F}J2")
            joints = [WrapJoint(self.col[f"rh_{F}J3"], None, float(j3.range[1]), tuple(links)),
                      WrapJoint(self.col[f"rh_{F}J2"], self.col[f"rh_{F}J1"], float(j2.range[1]), tuple(links[1:]))]
            if f == "lf":
                j5 = m.joint("rh_LFJ5")
                joints.append(WrapJoint(self.col["rh_LFJ5"], None, float(j5.range[1]),
                                        (self.slot["rh_C_lfmetacarpal"], *links)))
            fingers[f] = joints
        return fingers

    # -- control ----------------------------------------------------------------------------
    def pinch_command(self, target: PoseTarget) -> FingerCommand:
        """The frozen pinch command carried rigidly with the palm's target pose (and twist): the
        fingertips follow where the arm is told to put the palm, not its sensed wobble."""
        out = np.empty((7, 3))  # thumb, index points | thumb normal | thumb ff | index ff | velocities
        self._carry(*self._carry_arguments(target, out))
        return FingerCommand(out[0], out[1], out[2], self.cmd_palm["force"], out[3], out[4], out[5], out[6])

    def _carry_arguments(self, target: PoseTarget, out: np.ndarray) -> tuple:
        """The arguments of `carried_command` for the palm's `target`, into `out` (7, 3)."""
        push = 0.0
        gain = 1.0 if self.phase_now in self.settings.pushback_phases else self.pushback_fade
        if self.settings.index_pushback and gain > 0.0:
            # the index (position control) pushes back with the squeeze the thumb's pad feels
            # beyond the pivot's, as in phase 1's preload, instead of yielding on its spring
            felt = float(self.reading.tactile_normal_force[self.th_slot])
            push = gain * (felt - self._f_pivot)
        rot = target.rotation
        if not (rot.dtype == np.float64 and rot.flags.c_contiguous):
            rot = np.ascontiguousarray(rot, dtype=float)
        return target.position, rot, target.linear_velocity, target.angular_velocity, self._palm_command(), push, out

    def _palm_command(self) -> np.ndarray:
        """The palm-frame vectors of `cmd_palm` as `carried_command` reads them, packed again
        only when one of them is replaced."""
        vectors = _CARRIED_OF(self.cmd_palm)
        if not all(map(operator.is_, vectors, self._packed_command[0])):
            self._packed_command = (vectors, np.array(vectors, dtype=float))
        return self._packed_command[1]

    def hand_torques(self, reading: Reading, target: PoseTarget) -> np.ndarray:
        """The hand's joint torques [N m] of the current mode."""
        if self.hand_mode == "pinch":
            return self.pinch.joint_torques(reading, self.pinch_command(target), robot_updated=True)
        lay = self.robot.layout
        tau = (self.robot.bias()[lay.index.hand_dof] + self.joint_kp * (self.joint_ref - reading.hand_q)
               - self.joint_kd * reading.hand_qd)
        w = [self.col["rh_WRJ2"], self.col["rh_WRJ1"]]
        tau[w] += 28.0 * (self.joint_ref[w] - reading.hand_q[w]) - 0.45 * reading.hand_qd[w]
        return tau

    def carried_pinch(self, reading: Reading, target: PoseTarget) -> np.ndarray:
        """The pinch mode's tick, arm and hand to `data.ctrl`, in one kernel call
        (`carried_pinch_tick`): the numbers of `arm.joint_torques`, `hand_torques` and
        `actuators.ctrl` in that order. Returns the saturation mask (a buffer reused every tick)."""
        arm = self.arm.tick_arguments(reading, target, self._arm_tau)
        carry = self._carry_arguments(target, self._command)
        pinch = self.pinch.tick_arguments(reading, self._command_vectors, self.cmd_palm["force"], self._hand_tau)
        if not self._carried_pinch_tick(arm, carry, pinch, self._motor_arguments, self._ctrl, self.data.ctrl):
            # J_a J_a^T singular (pinv_damping = 0): the arm's fallback, then the rest as above
            self.arm.singular_torques(reading, self._arm_tau)
            self._carry(*carry)
            self._pinch_tick(*pinch)
            ctrl, self._saturated[:] = self.wiring.actuators.ctrl(self._arm_tau, self._hand_tau)
            self.data.ctrl[:] = ctrl
        return self._saturated

    def command(self, phase: str, target: PoseTarget) -> None:
        """This tick's controller in `phase`, the palm toward `target`: arm and hand torques to
        the motors (`data.ctrl`)."""
        self.phase_now = phase
        reading = self.reading
        if self.hand_mode == "pinch":
            self._sat = self.carried_pinch(reading, target)
        else:
            arm_tau = self.arm.joint_torques(reading, target)
            hand_tau = self.hand_torques(reading, target)
            ctrl, self._sat = self.wiring.actuators.ctrl(arm_tau, hand_tau)
            self.data.ctrl[:] = ctrl

    def set_refs(self, refs: dict[int, float]) -> None:
        """Joint targets [rad] by hand-vector column, in both modes."""
        for c, v in refs.items():
            self.pinch.hold_ref[c] = v
            self.joint_ref[c] = v

    def stiffen(self, columns, kp: float) -> None:
        """Hold the joints `columns` with stiffness kp [N m/rad] about their sensed posture now,
        pressing there as they do (`PinchController.stiffen_held`; the joints mode alike)."""
        cols = np.array(sorted(columns), dtype=int)
        q = self.reading.hand_q
        self.pinch.stiffen_held(cols, kp, q)
        for c in cols:
            self.joint_ref[c] = same_press_ref(self.joint_ref[c], q[c], self.joint_kp[c], kp)
            self.joint_kp[c] = kp

    # -- one tick --------------------------------------------------------------------------
    def tick(self, phase: str, target: PoseTarget) -> None:
        """One control tick in `phase` outside the phase machine (the disturbance test)."""
        self.command(phase, target)
        self._finish(phase)

    def _finish(self, phase: str) -> None:
        """The tick's log row and saved state, the observer, the step and the next reading."""
        reading, log = self.true_reading, self.log
        k = log.n
        if k >= len(log.t):
            log.grow(len(log.t))
        self._record(k, reading.time, log.phase_names.index(phase), reading.knife_pos, reading.knife_rot, *self._palm_pose,
                     self.point_k, reading.tactile_normal_force, self.th_slot, self._sat, *self._board_geoms,
                     self._fromto, int(self._spec), self._pre_step, log.t, log.phase, log.knife_pos, log.knife_rot,
                     log.palm_pos, log.palm_rot, log.tip, log.link_force, log.thumb_normal, log.saturated,
                     log.board_gap)
        log.n = k + 1
        if self.observer is not None:  # (it only reads: the state saved above is the one it sees)
            self.observer(self.data, phase, log, k)
        mujoco.mj_step(self.model, self.data)
        self.read()

    def board_gap(self) -> float:
        """The knife's least distance to the board [m] (truth, as the log has it)."""
        return self._gap(*self._board_geoms, self._fromto)

    # -- the machine's side -------------------------------------------------------------
    def running(self) -> bool:
        """Always: the log grows."""
        return True

    def end_tick(self, phase: Phase, ran: Phase) -> None:
        """The rest of a tick in `phase` (`_finish`)."""
        self._finish(phase.name)

    def phase_ended(self, record: PhaseRecord) -> None:
        """The knife's sensed pose the phase ended on, and whether MuJoCo had warned by then."""
        self.log.phase_end_knife[record.name] = (self.true_reading.knife_pos.copy(),
                                                 self.true_reading.knife_rot.copy())
        notes = self.notes
        if notes.first_warned_phase is None and warning_count(self.data) != notes.warnings_at_start:
            notes.first_warned_phase = record.name

    # -- state save / restore (simulation and controllers) ------------------------------------
    def snapshot(self) -> tuple:
        """The episode now: the state before the last mj_step (restored by stepping it again, so
        the sensors and contacts are the ones that step left, not those of a fresh mj_forward),
        the sensor model's state before the last reading (so that reading repeats), and the
        controllers' and the episode's own state."""
        state = (self._pre_step.copy(), self.sensors.model_state_before)
        ctrl_state = [_attrs(o) for o in (self.pinch, self.arm)]
        mine = (self.palm_target, self.hand_mode, self.joint_ref.copy(), self.pinch.hold_ref.copy(),
                self.joint_kp.copy())
        return state, ctrl_state, mine

    def restore(self, snap: tuple) -> None:
        """Back to the episode of `snapshot` (`snap`), bit for bit."""
        (state, sensing), ctrl_state, mine = snap
        mujoco.mj_setState(self.model, self.data, state, self._spec)
        self.sensors.restore_model(sensing)
        mujoco.mj_step(self.model, self.data)
        self._pre_step[:] = state
        for o, saved in zip((self.pinch, self.arm), ctrl_state):
            _set_attrs(o, saved)
        self.palm_target, self.hand_mode, ref, hold, kp = mine
        self.joint_ref[:] = ref
        self.joint_kp[:] = kp
        self.pinch.hold_ref[:] = hold
        self.read()


def _attrs(obj) -> dict:
    """The controller's mutable numeric state (arrays copied, scalars kept)."""
    return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in vars(obj).items()
            if isinstance(v, (np.ndarray, float, int, type(None))) or k == "gains"}


def _set_attrs(obj, saved: dict) -> None:
    for k, v in saved.items():
        cur = getattr(obj, k)
        if isinstance(cur, np.ndarray) and isinstance(v, np.ndarray) and cur.shape == v.shape:
            cur[...] = v
        else:
            setattr(obj, k, v.copy() if isinstance(v, np.ndarray) else v)


__all__ = ["LIFT_OFF_M", "LOG_SECONDS", "WRAP_LINKS", "GraspEpisode"]
