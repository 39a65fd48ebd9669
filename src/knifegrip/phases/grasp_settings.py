"""What phase 2 depends on besides the end state of phase 1: every phase's settings, measured."""

from __future__ import annotations

from dataclasses import dataclass, field

from knifegrip.control.wrap import WrapCloser, WrapSettings


@dataclass(frozen=True)
class GraspSettings:
    """What phase 2 depends on besides the end state of phase 1."""

    wrap: WrapSettings = field(default_factory=WrapSettings)
    wrap_timeout: float | None = None
    """[s] How long the wrap (and the seat's rewrap) may take; None: derived, the closer's longest
    closing (`WrapCloser.longest_close`: the slowest finger's joints one after the other through
    their whole travel at `wrap.speed`, each with an allowance for its lag) plus `dwell`. Chef: J3 and J2 of a
    finger that never touches close in 10.5 s at 0.3 rad/s, the little finger's J5 2.6 s more,
    16.4 s with the lags; a fixed 15 s failed every built-in's wrap at half the speed, and 5 s
    timed the paring and utility knives out with the little finger still closing."""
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
    at the posture the tighten starts in (`pinch_strength`, 80 % of a motor's range; `lift_squeeze`).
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
    seat_travel: float | None = None
    """[m] Farthest the palm moves toward the handle in `palm_seat`; None: `seat.PALM_REACH`, as
    far as the seat aims at all. Its stops are physical: the palm's touch, or the knife moving
    with the palm past `release_still_m` (paring at μ = 1.5: 2.2 mm of travel to the touch). A
    fixed 3 mm stopped the palm short of taller handles (25-30 mm high): they move a little with
    the palm before it touches, 3.3-4.4 mm of travel, although the model senses a 0.4-0.7 mm gap
    at the seat's start (docs/decisions.md)."""
    seat_speed: float = 0.002
    """[m/s]"""
    seat_dwell: float = 0.2
    """[s] Stillness after the palm's first touch (or its full travel), and after the rewrap's
    fingers have stopped, before the grasp is judged (at least `HOLDING_TICKS` ticks). The
    rewrapped joints keep the closer's touch press (`wrap.squeeze`) until the lift ramps them
    to `lift_wrap_torque` with the others: pressing them with the tighten's 0.2 N m pushed the
    paring's handle off the palm again (knife motion from the start of the tighten to the end of
    the rewrap 6.5 mm / 4.7°; 0.1 N m 4.9 mm / 3.8°; the touch press 4.4 mm / 3.3°)."""

    def wrap_time(self, closer: WrapCloser) -> float:
        """How long the closing of `closer` may take [s] (`wrap_timeout`, or derived)."""
        return self.wrap_timeout if self.wrap_timeout is not None else closer.longest_close() + self.dwell


__all__ = ["GraspSettings"]
