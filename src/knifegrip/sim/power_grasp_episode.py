"""Phase 2 (paper III, and beyond), continuing the live end state of phase 1.

    wrap → cage → release → [reorient → enclose] → tighten → lift → present → hold_present

* wrap (III-A): fingers 3-5 close joint by joint, each joint stopping on a tactile touch of a
  descendant link, its limit or a block (`knifegrip.control.wrap`); thumb and index keep
  the pivot's last command (thumb normal force, index position), carried with the palm.
* cage (III-B): the palm turns about the horizontal axis through the knife's point p0 that
  lowers the palm's centre, until tan ξ < μ with a margin (ξ: angle of p_h − p0 to the board).
* release (III-C; only with `try_release`, a what-if that rewinds the simulation): thumb and
  index open under joint PD while palm and fingers 3-5 hold. If the
  knife slides or turns more than `drop_m` / `drop_deg` relative to the palm, or leaves the
  hand, the paper's route has failed; the episode then restores the state saved at the end of
  the cage (simulation and controllers) and continues on the fallback route (pinch and wrap
  kept, no release), labelled as such.
* reorient, enclose (III-C, t5 → t6; only after a release that held): the palm turns about p5,
  the little finger's distal link, until the handle lies across it (`aligned_palm_rotation`),
  fingers 3-5 holding their tips in place (`TipHold`, the paper's "tip positions maintained");
  thumb and index close again along
  the line from their open posture through the pinch posture until one of their links touches.
  A power grasp needs the palm and four fingers, the thumb among them, on the handle; short of
  that, or if the knife moves or leaves the hand, the attempt is undone like a failed release.
* palm_seat, rewrap (the fallback route, only when the tightened grasp is not a power grasp):
  if no palm link touches the handle, the arm moves the palm toward it (along the line from the
  palm's nearest point to the handle's in the controller's own model, at most `seat_travel`,
  stopping at the palm's first touch), the thumb and index fingertip targets kept in place in
  the world; then the fingers of 3-5 none of whose links touch the handle any more close again
  (the wrap's closer). The grasp is judged at the end of the last of them.
* lift: the palm rises `lift_height`; present: it turns about the knife's centre of mass until
  the blade plane is vertical, edge down, spine horizontal; hold_present: `hold` s still, the
  pressed joints of fingers 3-5 holding their posture stiffly (`hold_stiffness`) from its start.

Every phase has a completion condition and a timeout; one that cannot complete ends the
episode with its reason. Controllers read `Reading`s only; the log is ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from knifegrip import jit
from knifegrip.world.motors import motor_ctrl
from knifegrip.control.arm_controller import _arm_tick
from knifegrip.control.finger_controller import FingerCommand, _pinch_tick, same_press_ref
from knifegrip.mujoco_c import mj_geomDistance, mj_getState
from knifegrip.control.sensing import Reading
from knifegrip.control.wrap import WrapCloser, WrapJoint, WrapSettings
from knifegrip.geometry import handle_end, mass_properties, point_p0
from knifegrip.geometry.fixed_order import cross, mat3_vec, rotation_angle_deg
from knifegrip.sim.grasp_log import GraspLog
from knifegrip.sim.grasp_metrics import HOLDING_TICKS, LEFT_HAND_TICKS, links_holding, power_grasp_shape
from knifegrip.sim.palm_seat import seat
from knifegrip.sim.paper_route import reorient_and_enclose, try_release
from knifegrip.mechanics.pinch_strength import pinch_strength
from knifegrip.sim.pivot_episode import PhaseRecord, PivotRun, TickObserver
from knifegrip.sim.poses import TurnAbout, rotation_deg, still
from knifegrip.world.scene import Scene, warning_count
from knifegrip.world.shadow_hand import FINGER_JOINTS, HAND_JOINTS

PHASES2 = ("wrap", "cage", "release", "reorient", "enclose", "tighten", "palm_seat", "rewrap", "lift", "present",
           "hold_present")
WRAP_FINGERS = ("mf", "rf", "lf")
_LINKS = {"mf": ("proximal", "middle", "distal"), "rf": ("proximal", "middle", "distal"),
          "lf": ("proximal", "middle", "distal")}


@dataclass(frozen=True)
class GraspSettings:
    """What phase 2 depends on besides the end state of phase 1."""

    wrap: WrapSettings = field(default_factory=WrapSettings)
    wrap_timeout: float = 15.0
    """[s] A finger that never touches closes J3 and J2 to their limits at `wrap.speed` (0.3
    rad/s: 10.5 s, the little finger's J5 2.6 s more): at 5 s the paring and utility knives'
    wraps timed out with the little finger still closing."""
    wrap_squeeze: float | None = 10.0
    """Thumb normal force from the start of the wrap on [N], ramped over `wrap_squeeze_ramp`
    (None: the pivot's last squeeze). The pivot chose a squeeze whose torsional friction 2 eta F
    lets gravity turn the knife in the pinch about its line; once the pivot is over that is the
    knife's weak axis, so phase 2 squeezes harder. Chef: the wrap's turn 6.9 -> 4.2 deg (the
    point's slide on the board, 8.1 mm, is unchanged); 6 and 8 N lost the knife in the lift."""
    wrap_squeeze_ramp: float = 1.5
    """[s] Chef: 0.3 s turned the knife 4.7 deg in the wrap, 1.5 s 4.2 deg."""
    cage_margin_deg: float = 5.0
    """ξ is brought this far below atan μ [deg]."""
    cage_duration: float = 1.5
    dwell: float = 0.3
    """Stillness after each arm move before its completion is judged [s]."""
    try_release: bool = False
    """Try the paper's release of thumb and index (III-C) from a saved state. A what-if, off by
    default: unless it ends in a power grasp the attempt is undone by restoring the caged state
    (simulation and controllers), a write of the knife's and the robot's state that no real
    system can make, and with `power_route` off it always is. The grasp the episode then keeps
    is the one it forms without the attempt, bit for bit (the restore replays exactly); only
    `release_*` and `phase2_knife_motion_*` report the attempt."""
    release_duration: float = 0.6
    release_check: float = 0.5
    """Time after the release the knife must stay in the hand [s]."""
    release_still_m: float | None = 0.005
    release_still_deg: float = 5.0
    """The release also fails as soon as the (sensed) knife moves more than this relative to the
    board (issue 4: it stays within 5 mm / 5° in phases 1-5); None: only `drop_m` / `drop_deg`
    relative to the palm (the attempt then turned it ≈ 9.5° on every knife before failing)."""
    power_route: bool = False
    """After a release that holds, go on with the paper's reorient and enclose (III-C, t5 → t6).
    Off by default: the reorient drags the knife past 5° or 5 mm relative to the board within
    0.3-1.2 s on every knife whose release holds (utility, santoku, bread), with fingers 3-5
    holding their tips (`reorient_hold_tips`) or following the palm, and an undone attempt
    still counts in the phase-2 motion (docs/decisions.md)."""
    reorient_duration: float = 3.0
    """[s] The palm's turn about p5 onto the knife frame."""
    reorient_hold_tips: bool = True
    """During the reorient, fingers 3-5 hold their tips in place (`TipHold`, the paper's "tip
    positions maintained"); False: their joint targets stay, and they follow the palm."""
    enclose_speed: float = 0.3
    """[rad/s] Thumb and index close along their path at this speed on the joint that moves most."""
    enclose_overshoot: float = 2.0
    """Thumb and index close along the line from their open posture through their pinch posture,
    at most this many times its length (they stop at the first touch of one of their links)."""
    enclose_timeout: float = 8.0
    lift_height: float = 0.13
    """[m]"""
    lift_duration: float = 4.0
    present_duration: float = 10.0
    """[s] Chef: at 3 and 6 s the knife turned past 10 deg in the hand (the ring finger's
    proximal link lets go two thirds into the turn and the blade swings 4-5 deg about knife z);
    at 10 s it arrives with 6.7 deg."""
    hold: float = 2.0
    hold_stiffness: float = 15.0
    """[N m/rad] From the hold on, the pressed joints of fingers 3-5 hold their posture with this
    stiffness, pressing there as before (`GraspEpisode.stiffen`; 2 is the wrap's own)."""
    drop_m: float = 0.01
    drop_deg: float = 10.0
    """Knife motion relative to the palm that counts as lost (release, lift, present, hold)."""
    min_clearance: float = 0.10
    """Lowest knife point above the board at the end of the lift [m]."""
    lift_squeeze: float = 14.0
    """Thumb normal force for the lift and after [N] (raised after the pivot, whose upper bound
    2 eta F < tau_g no longer applies; grasp_findings.md). Chef: 6-10 N let the knife turn 10 deg
    in the hand within 1 s of the lift, 12 N lifted it with 8.3 deg, 14 N with 6.0 deg."""
    lift_friction_ref: float | None = 1.0
    """Knife-finger μ below which the lift squeeze is raised by lift_friction_ref / μ, so that the
    thumb holds with the friction μ F of `lift_squeeze` at this μ, up to what its motors can press
    at the posture the tighten starts in (`pinch_strength`, 80 % of a motor's range; `_lift_squeeze`).
    Chef, μ = 0.5 (cradle pinch): at 14 N the power grasp held every disturbance but +rx (0.074 <
    0.096 N m). None: `lift_squeeze` at every μ."""
    lift_wrap_torque: float = 0.4
    """Torque the wrapped joints of fingers 3-5 press with from the tighten on [N m] (unless
    opened). Chef (squeeze 10 N in the wrap): 0.1 N m held every disturbance but +rx at the
    issue's targets (0.094 < 0.096 N m), 0.2 N m all twelve. With the damped arm
    (`arm_kd`): 0.3 and 0.4 raise most limits on every knife (bread −rx 0.09 → 0.145, −rz 0.078
    → 0.098 N m at 0.4) and the cleaver completes at 0.4 only (lost in the present at 0.2, 0.3
    and 0.5)."""
    wrap_open: float = 0.0
    """The wrapped joints of fingers 3-5 open by this before the lift [rad]; 0 keeps the wrap
    ("fallback pinch-wrap"), > 0 gives the "fallback pinch". With the pivot's squeeze in the
    wrap the wrapped fingertips rolled the knife about its long axis in the pinch (10 deg
    within 1 s of the lift at 0.03-0.3 N m) and only the opened pinch carried it; with
    `wrap_squeeze` the wrap is kept."""
    arm_kd: float | None = 60.0
    """Task-space damping K_a,d of the arm from the start of phase 2 on [1/s] (None: phase 1's,
    the paper's 20, damping ratio 0.32 at K_p = 1000; 60 is 0.95). At 20 the palm wobbles
    0.2-2 mm / 0.1-1.2 deg holding still and the knife's point rocks and slides with it (bread,
    pivot's squeeze, 3 s still: point 8.0 mm; at 40: 0.6 mm)."""
    align_squeeze: bool = True
    """The thumb pushes along the contact line its and the index's tactile pads sense at the
    start of phase 2 instead of the pivot's normal n1 (chef: 6.9 deg apart), so a harder
    squeeze is a pure pair and puts no couple on the knife."""
    index_pushback: bool = True
    """In `pushback_phases` the index (position control) adds to its feed-forward the thumb's
    felt force beyond the pivot's, along the squeeze line, as phase 1's preload does, instead of
    yielding on its spring: ramping to `wrap_squeeze` without it lifts the point off the board
    (chef, 2 s still: airborne 74-80 % of the ticks, up to 1-1.5 mm); in the tighten it halves
    the chef's slide (11.2 → 4.4 mm). It fades out over the lift (`pushback_fade_lift`): kept at
    full strength through lift and hold it weakened the bread's limits."""
    tighten_wrap_torque: float | None = 0.2
    """Wrap press in the tighten, on the board [N m], ramped to `lift_wrap_torque` over the lift
    (None: `lift_wrap_torque` from the tighten on). The harder press slides the point on the
    board while it is still on it: tighten at 0.4 N m, chef 18.0 mm / 4.5°, bread 11.6, nakiri
    11.6 mm; at 0.2 N m 11.2, 8.5, 6.9 mm, disturbance limits within a step of 0.4's."""
    pushback_phases: tuple[str, ...] = ("wrap", "cage", "release", "tighten", "palm_seat", "rewrap")
    """The phases `index_pushback` acts in."""
    pushback_fade_lift: bool = True
    """The push-back of the phase before the lift fades out linearly over the lift."""
    tighten: float = 1.0
    """Ramp time of the squeeze and of the wrap torque (or opening) before the lift [s]."""
    seat: bool = True
    """When the tightened grasp is not a power grasp: seat the palm on the handle (if it does not
    touch it) and close again the fingers of 3-5 that lost it (`palm_seat`, `rewrap`). Paring:
    the tighten's press rolls the handle toward the palm but ends with the palm 0.3 mm off it
    and the ring and little fingers off the handle; seated and rewrapped it is held by the palm
    and all five digits. A power grasp after the tighten skips both (the other built-ins)."""
    seat_travel: float = 0.003
    """[m] Farthest the palm moves toward the handle in `palm_seat` (paring at μ = 1.5: 2.2 mm)."""
    seat_speed: float = 0.002
    """[m/s]"""
    seat_dwell: float = 0.2
    """[s] Stillness after the palm's first touch (or its full travel), and after the rewrap's
    fingers have stopped, before the grasp is judged (at least `HOLDING_TICKS` ticks). The
    rewrapped joints keep the closer's touch press (`wrap.squeeze`) until the lift ramps them
    to `lift_wrap_torque` with the others: pressing them with the tighten's 0.2 N m pushed the
    paring's handle off the palm again (knife motion from the start of the tighten to the end of
    the rewrap 6.5 mm / 4.7°; 0.1 N m 4.9 mm / 3.8°; the touch press 4.4 mm / 3.3°)."""


@dataclass
class GraspRun:
    success: bool
    reason: str
    grasp_type: str
    """"power" (palm and four fingers, thumb opposing, after the paper's route), "fallback
    pinch-wrap", "fallback pinch" (fingers 3-5 opened for the lift) or "none"."""
    phases: list[PhaseRecord]
    log: GraspLog
    metrics: dict
    release_attempt: dict | None
    episode: GraspEpisode | None = None
    """The live episode after the hold (for the disturbance test), None if it failed before."""


_CARRIED = ("thumb_point", "index_point", "thumb_normal", "thumb_ff", "index_ff")
"""The palm-frame vectors of the frozen pinch command, in `_carried`'s order."""


def _carried(p, rot, v, omega, palm, push, out) -> None:
    """The palm-frame pinch command carried with the palm's pose (p, rot) and twist (v, omega):
    out rows = points, thumb normal, thumb and index feed-forwards (the index's less push times
    the normal), the points' velocities v + omega x (x - p)."""
    rot9, arm, turn = rot.reshape(9), np.empty(3), np.empty(3)
    for k in range(5):
        mat3_vec(rot9, palm[k], out[k])
    for k in range(2):
        for i in range(3):
            out[k, i] += p[i]
    for i in range(3):
        out[4, i] = out[4, i] - push * out[2, i]
    for k in range(2):
        for i in range(3):
            arm[i] = out[k, i] - p[i]
        cross(omega, arm, turn)
        for i in range(3):
            out[5 + k, i] = v[i] + turn[i]


def _carried_pinch_tick(arm, carry, pinch, motors, ctrl, sim_ctrl) -> bool:
    """One tick of the arm and the carried pinch down to the motors, in one call: `_arm_tick`,
    `_carried`, `_pinch_tick` and `motor_ctrl` on their argument tuples (the classes'
    `tick_arguments`, `ctrl_arguments`; the pinch's command vectors are rows of `_carried`'s
    output), in the order of the separate calls, then `ctrl` into the simulation's (sim_ctrl).
    False, with only the arm's tick done, when its J_a J_a^T is singular."""
    if not _arm_tick(*arm):
        return False
    _carried(*carry)
    _pinch_tick(*pinch)
    motor_ctrl(*motors)
    for i in range(ctrl.shape[0]):
        sim_ctrl[i] = ctrl[i]
    return True


def _drift(palm_pos, palm_rot9, knife_pos, knife_rot, ref_pos, ref_rot) -> tuple[float, float]:
    """|R^T (x - p) - ref_pos| [m] and the angle of (R^T K) ref_rot^T [deg]: the knife's pose
    (x, K) in the palm's (p, R) against a reference pose in the palm frame."""
    d, pos, rel, turn = np.empty(3), np.empty(3), np.empty((3, 3)), np.empty((3, 3))
    for i in range(3):
        d[i] = knife_pos[i] - palm_pos[i]
    for i in range(3):  # R^T d and R^T K (R row-major in 9)
        pos[i] = (0.0 + palm_rot9[i] * d[0]) + palm_rot9[3 + i] * d[1] + palm_rot9[6 + i] * d[2]
        for j in range(3):
            rel[i, j] = (0.0 + palm_rot9[i] * knife_rot[0, j]) + palm_rot9[3 + i] * knife_rot[1, j] \
                + palm_rot9[6 + i] * knife_rot[2, j]
    moved = 0.0
    for i in range(3):
        moved += (pos[i] - ref_pos[i]) * (pos[i] - ref_pos[i])
        for j in range(3):
            turn[i, j] = (0.0 + rel[i, 0] * ref_rot[j, 0]) + rel[i, 1] * ref_rot[j, 1] + rel[i, 2] * ref_rot[j, 2]
    return math.sqrt(moved), rotation_angle_deg(turn)


def _tip(knife_pos, knife_rot, point_k, out) -> None:
    """out = x + K point_k: the knife's point in the world (K row by row, a fixed order)."""
    for i in range(3):
        out[i] = knife_pos[i] + ((0.0 + knife_rot[i, 0] * point_k[0]) + knife_rot[i, 1] * point_k[1]
                                 + knife_rot[i, 2] * point_k[2])


def _board_gap(m, d, board, knife_geoms, fromto) -> float:
    """The least distance of the knife's geoms to the board [m] (MuJoCo's mj_geomDistance up to
    0.5 m on the simulation's addresses m, d), the first least one as Python's `min` takes it."""
    gap = 0.0
    for i in range(knife_geoms.shape[0]):
        dist = mj_geomDistance(m, d, board, knife_geoms[i], 0.5, fromto)
        if i == 0 or dist < gap:
            gap = dist
    return gap


def _end_tick(k, time, phase, knife_pos, knife_rot, palm_pos, palm_rot9, point_k, tactile, th_slot, sat, m, d, board,
              knife_geoms, fromto, spec, pre_step, log_t, log_phase, log_knife_pos, log_knife_rot, log_palm_pos,
              log_palm_rot, log_tip, log_link_force, log_thumb_normal, log_saturated, log_board_gap):
    """The end of a tick before its step: the simulation's state (`spec`) into `pre_step`
    (mj_getState, for `snapshot`), and row k of the log (`_log_row`)."""
    mj_getState(m, d, pre_step, spec)
    _log_row(k, time, phase, knife_pos, knife_rot, palm_pos, palm_rot9, point_k, tactile, th_slot, sat, m, d, board,
             knife_geoms, fromto, log_t, log_phase, log_knife_pos, log_knife_rot, log_palm_pos, log_palm_rot, log_tip,
             log_link_force, log_thumb_normal, log_saturated, log_board_gap)


def _log_row(k, time, phase, knife_pos, knife_rot, palm_pos, palm_rot9, point_k, tactile, th_slot, sat, m, d, board,
             knife_geoms, fromto, log_t, log_phase, log_knife_pos, log_knife_rot, log_palm_pos, log_palm_rot, log_tip,
             log_link_force, log_thumb_normal, log_saturated, log_board_gap):
    """Row k of the phase-2 log: the time and phase, the sensed knife pose and point, the palm's
    pose (the robot model's), the links' tactile normal forces, the thumb's, whether a motor
    saturated, the knife's distance to the board (truth: `_board_gap`)."""
    log_t[k] = time
    log_phase[k] = phase
    for i in range(3):
        log_knife_pos[k, i] = knife_pos[i]
        log_palm_pos[k, i] = palm_pos[i]
        for j in range(3):
            log_knife_rot[k, i, j] = knife_rot[i, j]
            log_palm_rot[k, i, j] = palm_rot9[3 * i + j]
    _tip(knife_pos, knife_rot, point_k, log_tip[k])
    for i in range(tactile.shape[0]):
        log_link_force[k, i] = tactile[i]
    log_thumb_normal[k] = tactile[th_slot]
    saturated = False
    for i in range(sat.shape[0]):
        saturated = saturated or sat[i]
    log_saturated[k] = saturated
    log_board_gap[k] = _board_gap(m, d, board, knife_geoms, fromto)


class GraspEpisode:
    """The running simulation with phase-1's controllers; one `tick` = one 2 ms control step."""

    def __init__(self, scene: Scene, pivot: PivotRun, settings: GraspSettings, observer: TickObserver | None) -> None:
        state = pivot.extra["state"]
        self.scene, self.settings, self.observer = scene, settings, observer
        self.model = scene.model
        self.data: mujoco.MjData = state["data"]
        self.wiring = state["wiring"]
        self.pinch = state["pinch"]
        self.arm = state["arm"]
        self.plan = pivot.plan
        self.sensors, self.robot = self.wiring.sensors, self.wiring.robot
        self.tick_offset = pivot.log.n
        self.warnings_at_start = warning_count(self.data)
        """MuJoCo's warnings when phase 2 took over the simulation (phase 1's)."""
        self.first_warned_phase: str | None = None
        """The first phase of phase 2 at whose end MuJoCo had warned (None: none has)."""
        spec = scene.config.knife
        self.point_k = pivot.extra.get("point_k", point_p0(spec))  # the point phase 1 pivoted about
        self.probes = np.array([self.point_k, handle_end(spec)])
        """The knife's point and butt (knife frame): where its motion relative to the board is measured."""
        self.com_k = mass_properties(spec).com
        self.mu = scene.config.contact.mu
        m = self.model
        self.palm_id = m.body("rh_palm").id
        self.names = [m.geom(int(g)).name for g in self.sensors.layout.tactile_geoms]
        slot = {n: k for k, n in enumerate(self.names)}
        self.slot = slot
        self.th_slot, self.ff_slot = slot["rh_C_thdistal"], slot["rh_C_ffdistal"]
        self.board = m.geom("board_surface").id
        self.knife_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == scene.knife_body_id]
        self._board_geoms = (m._address, self.data._address, self.board, np.array(self.knife_geoms, dtype=np.int64))
        self.log = GraspLog(int(30.0 / m.opt.timestep), len(self.names), PHASES2)
        self.log.link_names = list(self.names)
        self.phases: list[PhaseRecord] = []
        self.phase_end_knife: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        """The sensed knife pose each phase ended on (its last run), which its log rows do not hold."""
        self._fromto = np.zeros(6)
        col = {j: k for k, j in enumerate(HAND_JOINTS)}
        self.col = col
        # the pinch command, frozen at the end of the pivot, in the palm frame
        cmd: FingerCommand = state["command"]
        target = state["palm_target"]
        self.palm_target = still(target.position, target.rotation)
        reading = self.read()
        p, R = self.palm_target.position, self.palm_target.rotation
        self._cmd_palm = {
            "thumb_point": R.T @ (cmd.thumb_point - p), "index_point": R.T @ (cmd.index_point - p),
            "thumb_normal": R.T @ cmd.thumb_normal, "thumb_ff": R.T @ cmd.thumb_feedforward,
            "index_ff": R.T @ cmd.index_feedforward, "force": cmd.thumb_force,
        }
        if settings.align_squeeze:
            # squeeze along the line between the two contacts the tactile pads sense, so that a
            # harder squeeze is a pure pair (no couple about the knife)
            tp = reading.tactile_point
            line = tp[self.ff_slot] - tp[self.th_slot]
            if np.all(np.isfinite(line)) and np.linalg.norm(line) > 1e-3:
                self._cmd_palm["thumb_normal"] = R.T @ (line / np.linalg.norm(line))
        self._f_pivot = float(reading.tactile_normal_force[self.th_slot])
        """The squeeze the thumb's pad felt at the end of the pivot [N]."""
        self.phase_now = "wrap"
        self.pushback_fade = 0.0
        """Share of the index's push-back outside `pushback_phases` (faded out over the lift)."""
        if settings.arm_kd is not None:
            self.arm.set_damping([settings.arm_kd] * 6)
        self.hand_mode = "pinch"  # or "joints"
        self.grasp_route = ""
        """How a power grasp was reached (empty: none was)."""
        self.grasp_shape: tuple[bool, str] | None = None
        """`power_grasp_shape` of the links holding the knife at the end of phase 5."""
        self.release_from: np.ndarray | None = None
        """Hand posture the release opened thumb and index from (the enclose closes back through it)."""
        self._spec = mujoco.mjtState.mjSTATE_INTEGRATION
        self._pre_step = np.empty(mujoco.mj_stateSize(self.model, self._spec))
        """The simulation state of the last tick, ctrl set, before its mj_step (for `snapshot`)."""
        mujoco.mj_getState(self.model, self.data, self._pre_step, self._spec)
        self.joint_ref = reading.hand_q.copy()
        self.joint_kp, self.joint_kd = np.full(len(self.joint_ref), 2.0), 0.05
        """The joints mode's PD gains, the pinch controller's hold gains (`stiffen` raises both)."""
        self._packed_command: tuple = ((), np.zeros((len(_CARRIED), 3)))
        self._carry, self._drift = jit.compiled(_carried), jit.compiled(_drift)
        self._tip, self._end_tick, self._gap = jit.compiled(_tip), jit.compiled(_end_tick), jit.compiled(_board_gap)
        self._carried_pinch_tick = jit.compiled(_carried_pinch_tick)
        # the pinch mode's buffers: torques, ctrl, the saturation mask, the carried command
        # (rows as `_carried` writes them, taken in `_pinch_tick`'s order)
        self._arm_tau, self._hand_tau = np.empty(6), np.empty(len(self.robot.layout.hand_dof))
        self._ctrl = np.zeros(self.model.nu)
        self._saturated = np.empty(self.wiring.actuators.n_motors, dtype=bool)
        self._command = np.empty((len(_CARRIED) + 2, 3))
        self._command_vectors = tuple(self._command[k] for k in (0, 1, 5, 6, 3, 4, 2))
        self._motor_arguments = self.wiring.actuators.ctrl_arguments(self._arm_tau, self._hand_tau, self._ctrl,
                                                                     self._saturated)
        d = self.robot.data  # the robot model's private data: its arrays never move
        self._palm_pose = (d.xpos[self.palm_id], d.xmat[self.palm_id])
        """Views of the palm's position and orientation (row-major 9) in the robot model."""

    # -- sensing and kinematics (sensed state, the controllers' view) ----------------------
    def read(self) -> Reading:
        reading = self.sensors.read(self.data)
        self.robot.update(reading)
        self.reading = reading
        return reading

    def palm_pose(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.robot.data
        return d.xpos[self.palm_id].copy(), d.xmat[self.palm_id].reshape(3, 3).copy()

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
        p, R = self.palm_pose()
        r = self.reading
        return R.T @ (r.knife_pos - p), R.T @ r.knife_rot

    def columns(self, fingers: tuple[str, ...]) -> np.ndarray:
        """Hand-vector columns of the joints of `fingers` (`_columns`)."""
        return _columns(self, fingers)

    def wrap_joints(self) -> dict[str, list[WrapJoint]]:
        """The closing joints of fingers 3-5 (`wrap_joints`)."""
        return wrap_joints(self)

    def board_mark(self) -> tuple[np.ndarray, np.ndarray]:
        """The sensed knife's point and butt (world) and orientation now, for `moved_from`."""
        r = self.reading
        return r.knife_pos + self.probes @ r.knife_rot.T, r.knife_rot.copy()

    def moved_from(self, mark: tuple[np.ndarray, np.ndarray]) -> tuple[float, float]:
        """How far [m] the sensed point or butt moved since `board_mark` gave `mark`, and by how
        much [deg] the knife turned: its motion relative to the board (issue 4's 5 mm / 5°)."""
        points, rot = mark
        k = self.reading
        moved = float(np.max(np.linalg.norm(k.knife_pos + self.probes @ k.knife_rot.T - points, axis=1)))
        return moved, rotation_deg(k.knife_rot @ rot.T)

    def left_hand(self) -> bool:
        """No hand link touches the knife now nor has in the last `LEFT_HAND_TICKS` ticks."""
        log = self.log
        return (self.reading.tactile_normal_force.sum() <= 0.0 and log.n > LEFT_HAND_TICKS
                and not log.link_force[log.n - LEFT_HAND_TICKS:log.n].any())

    def drift_in_palm(self, ref_pos: np.ndarray, ref_rot: np.ndarray) -> tuple[float, float]:
        """How far [m] and by how much [deg] the knife moved in the palm frame from the pose
        (`ref_pos`, `ref_rot`) that `knife_in_palm` gave (a check every tick: one kernel)."""
        r = self.reading
        return self._drift(*self._palm_pose, r.knife_pos, r.knife_rot, ref_pos, ref_rot)

    def pinch_line_knife(self) -> np.ndarray:
        """Unit thumb → index direction ℓ of the pinch command, in the knife frame."""
        c = self._cmd_palm
        _, R = self.knife_in_palm()
        line = R.T @ (c["index_point"] - c["thumb_point"])
        return line / np.linalg.norm(line)

    # -- control ----------------------------------------------------------------------------
    def pinch_command(self, target) -> FingerCommand:
        """The frozen pinch command carried rigidly with the palm's target pose (and twist): the
        fingertips follow where the arm is told to put the palm, not its sensed wobble."""
        out = np.empty((7, 3))  # thumb, index points | thumb normal | thumb ff | index ff | velocities
        self._carry(*self._carry_arguments(target, out))
        return FingerCommand(out[0], out[1], out[2], self._cmd_palm["force"], out[3], out[4], out[5], out[6])

    def _carry_arguments(self, target, out: np.ndarray) -> tuple:
        """The arguments of `_carried` for the palm's `target`, into `out` (7, 3)."""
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
        """The palm-frame vectors of `_cmd_palm` as `_carried` reads them, packed again only
        when one of them is replaced."""
        c = self._cmd_palm
        key = tuple(id(c[k]) for k in _CARRIED)
        if self._packed_command[0] != key:
            self._packed_command = (key, np.array([c[k] for k in _CARRIED], dtype=float))
        return self._packed_command[1]

    def hand_torques(self, reading: Reading, target) -> np.ndarray:
        if self.hand_mode == "pinch":
            return self.pinch.joint_torques(reading, self.pinch_command(target), robot_updated=True)
        lay = self.robot.layout
        tau = (self.robot.bias()[lay.index.hand_dof] + self.joint_kp * (self.joint_ref - reading.hand_q)
               - self.joint_kd * reading.hand_qd)
        w = [self.col["rh_WRJ2"], self.col["rh_WRJ1"]]
        tau[w] += 28.0 * (self.joint_ref[w] - reading.hand_q[w]) - 0.45 * reading.hand_qd[w]
        return tau

    def carried_pinch(self, reading: Reading, target) -> np.ndarray:
        """The pinch mode's tick, arm and hand to `data.ctrl`, in one kernel call
        (`_carried_pinch_tick`): the numbers of `arm.joint_torques`, `hand_torques` and
        `actuators.ctrl` in that order. Returns the saturation mask (a buffer reused every tick)."""
        arm = self.arm.tick_arguments(reading, target, self._arm_tau)
        carry = self._carry_arguments(target, self._command)
        pinch = self.pinch.tick_arguments(reading, self._command_vectors, self._cmd_palm["force"], self._hand_tau)
        if not self._carried_pinch_tick(arm, carry, pinch, self._motor_arguments, self._ctrl, self.data.ctrl):
            # J_a J_a^T singular (pinv_damping = 0): the arm's fallback, then the rest as above
            self.arm.singular_torques(reading, self._arm_tau)
            self._carry(*carry)
            self.pinch._tick(*pinch)
            ctrl, self._saturated[:] = self.wiring.actuators.ctrl(self._arm_tau, self._hand_tau)
            self.data.ctrl[:] = ctrl
        return self._saturated

    def set_refs(self, refs: dict[int, float]) -> None:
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
    def tick(self, phase: str, arm_target) -> None:
        self.phase_now = phase
        reading = self.reading
        if self.hand_mode == "pinch":
            sat = self.carried_pinch(reading, arm_target)
        else:
            arm_tau = self.arm.joint_torques(reading, arm_target)
            hand_tau = self.hand_torques(reading, arm_target)
            ctrl, sat = self.wiring.actuators.ctrl(arm_tau, hand_tau)
            self.data.ctrl[:] = ctrl
        log, k = self.log, self.log.n
        if k >= len(log.t):
            log.grow(len(log.t))
        self._end_tick(k, reading.time, PHASES2.index(phase), reading.knife_pos, reading.knife_rot, *self._palm_pose,
                       self.point_k, reading.tactile_normal_force, self.th_slot, sat, *self._board_geoms, self._fromto,
                       int(self._spec), self._pre_step, log.t, log.phase, log.knife_pos, log.knife_rot, log.palm_pos,
                       log.palm_rot, log.tip, log.link_force, log.thumb_normal, log.saturated, log.board_gap)
        log.n = k + 1
        if self.observer is not None:  # (it only reads: the state saved above is the one it sees)
            self.observer(self.data, phase, log, k)
        mujoco.mj_step(self.model, self.data)
        self.read()

    def board_gap(self) -> float:
        """The knife's least distance to the board [m] (truth, as the log has it)."""
        return self._gap(*self._board_geoms, self._fromto)

    # -- phases --------------------------------------------------------------------------------
    def run_phase(self, name: str, target: Callable[[float], object], done: Callable[[], str | None],
                  timeout: float, check: Callable[[], str] = lambda: "") -> bool:
        """Tick until `done()` returns a note (success) or `check()` a failure or `timeout` [s]."""
        t0 = float(self.data.time)
        rec = PhaseRecord(name=name, t_start=t0, t_end=t0)
        self.phases.append(rec)
        while True:
            note = done()
            problem = "" if note is not None else check()
            if note is None and not problem and self.data.time - t0 > timeout:
                problem = f"{name} did not complete within {timeout:.1f} s"
            if note is not None or problem:
                rec.t_end = float(self.data.time)
                rec.success, rec.reason = not problem, note if note is not None else problem
                self.phase_end_knife[name] = (self.reading.knife_pos.copy(), self.reading.knife_rot.copy())
                if self.first_warned_phase is None and warning_count(self.data) != self.warnings_at_start:
                    self.first_warned_phase = name
                return rec.success
            self.tick(name, target(float(self.data.time)))

    # -- state save / restore (simulation and controllers) ------------------------------------
    def snapshot(self) -> tuple:
        """The episode now: the state before the last mj_step (restored by stepping it again, so
        the sensors and contacts are the ones that step left, not those of a fresh mj_forward)
        and the controllers' and the episode's own state."""
        state = self._pre_step.copy()
        ctrl_state = [_attrs(o) for o in (self.pinch, self.arm)]
        mine = (self.palm_target, self.hand_mode, self.joint_ref.copy(), self.pinch.hold_ref.copy(),
                self.joint_kp.copy())
        return state, ctrl_state, mine

    def restore(self, snap: tuple) -> None:
        state, ctrl_state, mine = snap
        mujoco.mj_setState(self.model, self.data, state, self._spec)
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


def wrap_joints(ep: GraspEpisode) -> dict[str, list[WrapJoint]]:
    """Fingers 3-5: J3 then J2 (J1 follows); the little finger's metacarpal J5 last."""
    m = ep.model
    fingers: dict[str, list[WrapJoint]] = {}
    for f in WRAP_FINGERS:
        F = f.upper()
        links = [ep.slot[f"rh_C_{f}{n}"] for n in _LINKS[f]]
        j3, j2 = m.joint(f"rh_{F}J3"), m.joint(f"rh_{F}J2")
        joints = [WrapJoint(ep.col[f"rh_{F}J3"], None, float(j3.range[1]), tuple(links)),
                  WrapJoint(ep.col[f"rh_{F}J2"], ep.col[f"rh_{F}J1"], float(j2.range[1]), tuple(links[1:]))]
        if f == "lf":
            j5 = m.joint("rh_LFJ5")
            joints.append(WrapJoint(ep.col["rh_LFJ5"], None, float(j5.range[1]),
                                    (ep.slot["rh_C_lfmetacarpal"], *links)))
        fingers[f] = joints
    return fingers


def _lift_squeeze(ep: GraspEpisode, s: GraspSettings) -> float:
    """The thumb's normal force from the tighten on [N] (see `GraspSettings.lift_friction_ref`).

    The thumb's strength is that of the sensed posture (the controller's robot model, fed by the
    encoders), pushing along its commanded normal."""
    if s.lift_friction_ref is None or ep.mu >= s.lift_friction_ref:
        return s.lift_squeeze
    wanted = s.lift_squeeze * s.lift_friction_ref / ep.mu
    normal = ep.palm_target.rotation @ ep._cmd_palm["thumb_normal"]
    strength = pinch_strength(ep.robot.model, ep.robot.data.qpos.copy(), (("thumb", ep.pinch.thumb, normal),),
                              ep.robot.layout.hand_dof, ep.wiring.actuators)
    return max(s.lift_squeeze, min(wanted, strength.force))


def run_power_grasp(scene: Scene, pivot: PivotRun, settings: GraspSettings = GraspSettings(),
                    observer: TickObserver | None = None, stop_after: str = "hold") -> GraspRun:
    """Continue a successful phase-1 run (its live state in `pivot.extra["state"]`).

    stop_after: "hold" (default) runs every phase through the hold; "grasp" stops once the grasp
    is formed (after the tighten, the end of phase 5 of issue 4), a success if it formed.
    """
    if stop_after not in ("grasp", "hold"):
        raise ValueError(f"stop_after must be 'grasp' or 'hold', not {stop_after!r}")
    ep = GraspEpisode(scene, pivot, settings, observer)
    s = settings
    hold_target = lambda t: ep.palm_target  # noqa: E731
    board_ref = (ep.reading.knife_pos.copy(), ep.reading.knife_rot.copy())

    def fail(reason: str) -> GraspRun:
        return GraspRun(False, reason, "none", ep.phases, ep.log, _metrics(ep, board_ref), None)

    def on_board() -> str:
        r = ep.reading
        if ep.knife_point(r)[2] - pivot.p0[2] > 0.03:
            return "the knife's point lifted more than 30 mm off the board"
        if ep.left_hand():
            return "the knife left the hand"
        return ""

    # wrap (III-A)
    closer = WrapCloser(wrap_joints(ep), ep.reading.hand_q, s.wrap)
    settle_until = [None]
    f_pivot, t_wrap = ep._cmd_palm["force"], float(ep.data.time)

    def wrapped() -> str | None:
        if s.wrap_squeeze is not None:
            a = min((ep.data.time - t_wrap) / s.wrap_squeeze_ramp, 1.0)
            ep._cmd_palm["force"] = f_pivot + a * (s.wrap_squeeze - f_pivot)
        ep.set_refs(closer.update(ep.reading))
        if closer.done and settle_until[0] is None:
            settle_until[0] = ep.data.time + s.dwell
        if settle_until[0] is not None and ep.data.time >= settle_until[0] - 1e-9:
            return "; ".join(f"{f}: {'/'.join(r)}" for f, r in closer.stop_reason.items())
        return None

    if not ep.run_phase("wrap", hold_target, wrapped, s.wrap_timeout, on_board):
        return fail(ep.phases[-1].reason)

    # cage (III-B)
    xi0 = ep.xi()
    goal = np.arctan(ep.mu) - np.radians(s.cage_margin_deg)
    p0 = ep.knife_point(ep.reading)
    d = ep.robot.data.xipos[ep.palm_id] - p0
    axis = np.cross([0.0, 0.0, 1.0], d)
    axis /= np.linalg.norm(axis)
    turn = max(xi0 - goal, 0.0)
    start = ep.palm_target
    move = TurnAbout(p0, start.position, start.rotation, axis * turn, np.zeros(3), s.cage_duration, float(ep.data.time))
    ep.cage = {"xi_start_deg": float(np.degrees(xi0)), "turn_deg": float(np.degrees(turn)),
               "axis": axis.tolist(), "atan_mu_deg": float(np.degrees(np.arctan(ep.mu)))}

    def caged() -> str | None:
        if ep.data.time < move.end_time + s.dwell - 1e-9:
            return None
        xi = ep.xi()
        ep.cage["xi_end_deg"] = float(np.degrees(xi))
        return f"tan ξ = {np.tan(xi):.2f} < μ = {ep.mu:g} (ξ {np.degrees(xi0):.1f}° → {np.degrees(xi):.1f}°)" if np.tan(xi) < ep.mu else None

    if not ep.run_phase("cage", move, caged, s.cage_duration + s.dwell + 1.0, on_board):
        return fail(ep.phases[-1].reason)
    ep.palm_target = move(move.end_time)
    ep.palm_target = still(ep.palm_target.position, ep.palm_target.rotation)

    # release (III-C), tried from a saved state; if it holds, reorient and enclose
    attempt = None
    grasp_type = "fallback pinch-wrap"
    if s.try_release:
        snap = ep.snapshot()
        attempt = try_release(ep, hold_target)
        if attempt["held"] and s.power_route:
            attempt["power"] = reorient_and_enclose(ep)
            if attempt["power"]["formed"]:
                grasp_type = "power"
                ep.grasp_route = "paper: release, reorient about p5, enclose"
        if grasp_type != "power":
            ep.restore(snap)
            ep.phases[-1].reason += f"; restored the caged state at t = {ep.data.time:.3f} s, fallback: pinch and wrap kept"

    # tighten: more squeeze and wrap torque now that the pivot's bound is behind
    f_start, t_start = ep._cmd_palm["force"], float(ep.data.time)
    lift_squeeze = _lift_squeeze(ep, s)
    ref0 = {c: float(ep.pinch.hold_ref[c]) for joints in wrap_joints(ep).values() for c in
            [j.column for j in joints] + [j.follower for j in joints if j.follower is not None]}
    touched = {c for c in ref0 if ep.reading.hand_q[c] > 0.05}
    on_board_torque = s.lift_wrap_torque if s.tighten_wrap_torque is None else s.tighten_wrap_torque
    extra = -s.wrap_open if s.wrap_open > 0.0 else (on_board_torque - s.wrap.squeeze) / s.wrap.kp
    extra_lift = -s.wrap_open if s.wrap_open > 0.0 else (s.lift_wrap_torque - s.wrap.squeeze) / s.wrap.kp
    if s.wrap_open > 0.0:
        grasp_type = "fallback pinch"

    def tightened() -> str | None:
        a = min((ep.data.time - t_start) / s.tighten, 1.0)
        ep._cmd_palm["force"] = f_start + a * (lift_squeeze - f_start)
        ep.set_refs({c: ref0[c] + a * extra for c in touched})
        wrap = f"fingers 3-5 opened {s.wrap_open:g} rad" if s.wrap_open > 0.0 else f"wrap {on_board_torque:g} N m"
        grip = "thumb and index enclosing" if grasp_type == "power" else f"thumb {lift_squeeze:.3g} N"
        return f"{grip}, {wrap}" if a >= 1.0 else None

    if not ep.run_phase("tighten", hold_target, tightened, s.tighten + 0.5, on_board):
        return fail(ep.phases[-1].reason)
    if grasp_type != "power":
        # the pinch kept, fingers 3-5 wrapped: a power grasp if the palm and four digits hold it
        last = "tighten"
        ep.grasp_shape = power_grasp_shape(links_holding(ep, ep.log.rows(last)[-HOLDING_TICKS:]))
        if s.seat and not ep.grasp_shape[0] and grasp_type == "fallback pinch-wrap":
            last, stops = seat(ep, on_board)
            if not ep.phases[-1].success:
                return fail(ep.phases[-1].reason)
            # the lift ramps the rewrapped joints on from where the rewrap left them
            ref0.update({c: v - extra for c, v in stops.items()})
            touched |= set(stops)
            ep.grasp_shape = power_grasp_shape(links_holding(ep, ep.log.rows(last)[-HOLDING_TICKS:]))
        if ep.grasp_shape[0]:
            grasp_type = "power"
            ep.grasp_route = "pinch kept, fingers 3-5 and palm wrapped"
        ep.phases[-1].reason += f"; {ep.grasp_shape[1]} on the handle"
    if stop_after == "grasp":
        return GraspRun(True, "", grasp_type, ep.phases, ep.log, _metrics(ep, board_ref), attempt, ep)

    # lift
    palm_ref = ep.knife_in_palm()

    def held() -> str:
        moved, turned = ep.drift_in_palm(*palm_ref)
        if moved > s.drop_m or turned > s.drop_deg:
            return f"the knife moved {1000 * moved:.0f} mm / {turned:.0f}° relative to the palm"
        return ""

    start = ep.palm_target
    lift = TurnAbout(start.position, start.position, start.rotation, np.zeros(3), np.array([0.0, 0.0, s.lift_height]),
                     s.lift_duration, float(ep.data.time))

    t_lift = float(ep.data.time)

    def lifted() -> str | None:
        if s.pushback_fade_lift:
            ep.pushback_fade = max(1.0 - (ep.data.time - t_lift) / s.lift_duration, 0.0)
        if extra_lift != extra:  # the wrap presses harder once the knife leaves the board
            a = min((ep.data.time - t_lift) / s.lift_duration, 1.0)
            ep.set_refs({c: ref0[c] + extra + a * (extra_lift - extra) for c in touched})
        if ep.data.time < lift.end_time + s.dwell - 1e-9:
            return None
        gap = ep.board_gap()
        return f"lowest knife point {1000 * gap:.0f} mm above the board" if gap >= s.min_clearance else None

    if not ep.run_phase("lift", lift, lifted, s.lift_duration + s.dwell + 0.5, held):
        return fail(ep.phases[-1].reason)

    # present: blade plane vertical, edge down, spine horizontal
    r = ep.reading
    rotvec = present_turn(r.knife_rot, ep.pinch_line_knife())
    ep.present_turn = {"angle_deg": float(np.degrees(np.linalg.norm(rotvec))),
                       "about_pinch_line_deg": float(np.degrees((r.knife_rot.T @ rotvec) @ ep.pinch_line_knife()))}
    com = r.knife_pos + r.knife_rot @ ep.com_k
    start = lift(lift.end_time)
    present = TurnAbout(com, start.position, start.rotation, rotvec, np.zeros(3), s.present_duration, float(ep.data.time))

    def presented() -> str | None:
        if ep.data.time < present.end_time + s.dwell - 1e-9:
            return None
        err = pose_error_deg(ep.reading.knife_rot)
        ep.present_error = err
        return f"pose error {max(err.values()):.1f}° (limit 10°)" if max(err.values()) <= 10.0 else None

    if not ep.run_phase("present", present, presented, s.present_duration + s.dwell + 0.5, held):
        return fail(ep.phases[-1].reason)
    end = present(present.end_time)
    ep.palm_target = still(end.position, end.rotation)

    # hold
    t_hold = float(ep.data.time)
    ep.stiffen(touched, s.hold_stiffness)
    ep.hold_start = ep.knife_in_palm()
    ok = ep.run_phase("hold_present", hold_target, lambda: "held" if ep.data.time >= t_hold + s.hold - 1e-9 else None,
                      s.hold + 0.5, held)
    if not ok:
        return fail(ep.phases[-1].reason)
    return GraspRun(True, "", grasp_type, ep.phases, ep.log, _metrics(ep, board_ref), attempt, ep)


def present_turn(R: np.ndarray, line_k: np.ndarray, step_deg: float = 1.0) -> np.ndarray:
    """Rotation vector [rad, world] from the knife's orientation R to a cutting-ready pose (knife
    y up, z horizontal): of the headings within ±90° of the spine's present one (steps of
    `step_deg`), the one whose turn has the least component about the pinch line `line_k`
    (knife frame; the pinch's weak, torsional axis), the smaller turn breaking ties."""
    x = R[:, 0].copy()
    x[2] = 0.0
    x /= np.linalg.norm(x)
    best, best_cost = np.zeros(3), (np.inf, np.inf)
    for psi in np.radians(np.arange(-90.0, 90.0 + 1e-9, step_deg)):
        c, s = np.cos(psi), np.sin(psi)
        h = np.array([c * x[0] - s * x[1], s * x[0] + c * x[1], 0.0])
        goal = np.column_stack([h, [0.0, 0.0, 1.0], np.cross(h, [0.0, 0.0, 1.0])])
        rv = Rotation.from_matrix(goal @ R.T).as_rotvec()
        cost = (round(abs(float((R.T @ rv) @ line_k)), 6), float(np.linalg.norm(rv)))
        if cost < best_cost:
            best, best_cost = rv, cost
    return best


def pose_error_deg(R: np.ndarray) -> dict[str, float]:
    """Cutting-ready pose errors [deg]: blade plane vertical (knife z horizontal), edge down
    (knife y up), spine horizontal (knife x horizontal)."""
    z = np.array([0.0, 0.0, 1.0])
    return {"blade_plane_tilt": float(np.degrees(np.arcsin(min(1.0, abs(R[:, 2] @ z))))),
            "edge_down": float(np.degrees(np.arccos(np.clip(R[:, 1] @ z, -1.0, 1.0)))),
            "spine_slope": float(np.degrees(np.arcsin(min(1.0, abs(R[:, 0] @ z)))))}


def _columns(ep: GraspEpisode, fingers: tuple[str, ...]) -> np.ndarray:

    return np.array([ep.col[j] for f in fingers for j in FINGER_JOINTS[f]] +
                    ([ep.col["rh_FFJ1"]] if "ff" in fingers and "rh_FFJ1" not in FINGER_JOINTS["ff"] else []))


def _metrics(ep: GraspEpisode, board_ref) -> dict:
    from knifegrip.sim.grasp_metrics import grasp_metrics  # noqa: PLC0415

    return grasp_metrics(ep, board_ref)


__all__ = ["GraspRun", "GraspSettings", "PHASES2", "pose_error_deg", "present_turn", "run_power_grasp"]
