"""The paper's route to the power grasp (III-C), as an opt-in what-if of phase 2.

Release thumb and index (t4 → t5) while the palm and fingers 3-5 hold the knife (`Release`);
then turn the palm about p5, the little finger's distal link, onto the knife frame with the tips
of fingers 3-5 held in place (`control.tip_hold`, `Reorient`), and close thumb and index again
along the line from their open posture through the pinch posture (t5 → t6, `Enclose`).
`run_power_grasp` runs these from a saved state only with `GraspSettings.try_release` (and
`power_route`) and restores that state unless they end in a power grasp: a rewind no real
system can make, hence off by default (docs/decisions.md).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from knifegrip.control.arm_controller import PoseTarget
from knifegrip.control.tip_hold import TipChain, TipHold
from knifegrip.phases.grasp_episode import GraspEpisode
from knifegrip.phases.grasp_phases import GraspPhase
from knifegrip.phases.grasp_settings import GraspSettings
from knifegrip.phases.machine import Phase, PhaseRecord
from knifegrip.phases.poses import TurnAbout, still
from knifegrip.planning.pivot_geometry import WRAP_FINGERS
from knifegrip.planning.power_grasp import aligned_palm_rotation
from knifegrip.record.grasp_links import HOLDING_TICKS, LEFT_HAND_TICKS, links_holding, power_grasp_shape
from knifegrip.world.shadow_hand import FINGER_JOINTS, HAND_JOINTS

FAILED = "the paper's release (III-C) failed"
"""The start of a failed release's reason."""


def try_release(ep: GraspEpisode, run: Callable[[Phase], PhaseRecord]) -> dict:
    """Open thumb and index (`Release`) and watch the knife; the attempt's summary."""
    release = Release(ep.settings)
    held = run(release).success
    links = [ep.names[k] for k in np.flatnonzero(ep.reading.tactile_normal_force > 0)]
    return {"held": held, "moved_m": release.worst[0], "turned_deg": release.worst[1], "links_at_end": links,
            "reason": ep.phases[-1].reason}


def reorient_and_enclose(ep: GraspEpisode, run: Callable[[Phase], PhaseRecord]) -> dict:
    """The paper's t5 → t6 after a release that held (`Reorient`, then `Enclose`). A power grasp
    is formed when the palm and at least four fingers, the thumb among them, touch the handle.
    The knife must stay within `release_still_m` / `release_still_deg` of the board's frame
    throughout (phases 1-5 of issue 4)."""
    reorient = Reorient(ep.settings)
    out = {"formed": False, "turn_deg": 0.0, "links": [], "reason": ""}
    record = run(reorient)
    out["turn_deg"] = reorient.turn_deg
    if not record.success:
        out["reason"] = "reorient: " + record.reason
        return out
    ep.palm_target = reorient.end_target()
    record = run(Enclose(ep.settings, board=reorient.board))  # still relative to where the reorient began
    if not record.success:
        out["reason"] = "enclose: " + record.reason
        return out
    links = links_holding(ep.log.link_force[ep.log.rows("enclose")[-HOLDING_TICKS:]], ep.names)
    out["links"] = links
    out["formed"], shape = power_grasp_shape(links)
    out["reason"] = ("power grasp: " if out["formed"] else "no power grasp: ") + shape + " on the handle"
    if not out["formed"]:
        record.success, record.reason = False, out["reason"]
    return out


class StillPhase(GraspPhase):
    """A phase of the paper's route: it fails as soon as the knife moves more than
    `release_still_m` / `release_still_deg` relative to the board since `board` (a
    `GraspEpisode.board_mark`; None: where it is when the phase starts), or leaves the hand."""

    def __init__(self, settings: GraspSettings, board: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        super().__init__(settings)
        self.board = board

    def enter(self, ep: GraspEpisode, t: float) -> None:
        super().enter(ep, t)
        if self.board is None:
            self.board = ep.board_mark()

    def check(self, ep: GraspEpisode) -> str:
        s = self.s
        moved, turned = ep.moved_from(self.board)  # the point and the butt, as the phase-2 motion
        if s.release_still_m is not None and (moved > s.release_still_m or turned > s.release_still_deg):
            return f"the knife moved {1000 * moved:.1f} mm / {turned:.1f}° relative to the board"
        if ep.left_hand():
            return f"no hand link has touched the knife for {LEFT_HAND_TICKS} ticks"
        return ""


class Release(GraspPhase):
    """Thumb and index open under joint PD toward the pre-grasp posture while palm and fingers
    3-5 hold (III-C); it fails if the knife slides or turns more than `drop_m` / `drop_deg`
    relative to the palm or `release_still_m` / `_deg` relative to the board, or leaves the hand."""

    name = "release"

    def enter(self, ep: GraspEpisode, t: float) -> None:
        super().enter(ep, t)
        s = self.s
        self.timeout = s.release_duration + s.release_check + 0.5
        r = ep.reading
        ep.joint_ref[:] = ep.pinch.hold_ref
        self.q0 = q0 = r.hand_q.copy()
        ep.release_from = q0
        ep.joint_ref[:] = np.where(np.isin(np.arange(len(q0)), ep.columns(("th", "ff"))), q0, ep.joint_ref)
        self.q_open = ep.plan.pregrasp.hand_q()
        self.cols = ep.columns(("th", "ff"))
        ep.hand_mode = "joints"
        self.palm_ref = ep.knife_in_palm()
        self.worst = [0.0, 0.0]
        """The knife's largest motion relative to the palm [m, deg]."""
        self.board = ep.board_mark()
        self.still = [0.0, 0.0]
        """The knife's largest motion relative to the board (sensed) [m, deg]."""
        self.t_judge = t + s.release_duration + s.release_check - 1e-9

    def done(self, ep: GraspEpisode) -> str | None:
        s, cols, q0 = self.s, self.cols, self.q0
        a = min((ep.t - self.start) / s.release_duration, 1.0)
        ep.joint_ref[cols] = q0[cols] + a * (self.q_open[cols] - q0[cols])
        moved_m, turned_deg = ep.drift_in_palm(*self.palm_ref)
        self.worst[0], self.worst[1] = max(self.worst[0], moved_m), max(self.worst[1], turned_deg)
        moved, turned = ep.moved_from(self.board)
        self.still[0], self.still[1] = max(self.still[0], moved), max(self.still[1], turned)
        if ep.t >= self.t_judge and ep.reading.tactile_normal_force.sum() > 0.0:
            return "thumb and index released, the knife stayed in the hand"
        return None

    def check(self, ep: GraspEpisode) -> str:
        s, still_, worst = self.s, self.still, self.worst
        if ep.t >= self.t_judge and ep.reading.tactile_normal_force.sum() <= 0.0:
            return f"{FAILED}: with thumb and index open no hand link touches the knife"
        if s.release_still_m is not None and (still_[0] > s.release_still_m or still_[1] > s.release_still_deg):
            return (f"{FAILED}: with thumb and index opening the knife moved "
                    f"{1000 * still_[0]:.1f} mm / {still_[1]:.1f}° relative to the board (the knife must stay "
                    f"within {1000 * s.release_still_m:g} mm / {s.release_still_deg:g}° until the grasp is formed)")
        if worst[0] > s.drop_m or worst[1] > s.drop_deg:
            return (f"{FAILED}: with thumb and index open the knife moved "
                    f"{1000 * worst[0]:.0f} mm / {worst[1]:.0f}° relative to the palm")
        return ""


class Reorient(StillPhase):
    """The palm turns about p5 (the little finger's distal link) onto the knife frame
    (`aligned_palm_rotation`), fingers 3-5 holding their tips where they are (`TipHold`; with
    `reorient_hold_tips` off, their joint targets stay and they follow the palm)."""

    name = "reorient"

    def __init__(self, settings: GraspSettings) -> None:
        super().__init__(settings)
        self.turn_deg = 0.0
        """The palm's turn [deg]."""

    def enter(self, ep: GraspEpisode, t: float) -> None:
        super().enter(ep, t)
        s = self.s
        self.timeout = s.reorient_duration + s.dwell + 0.5
        r = ep.reading
        lf = ep.model.body("rh_lfdistal").id
        p5 = ep.robot.data.xipos[lf].copy()
        _, palm_rot = ep.palm_pose()
        goal = aligned_palm_rotation(palm_rot, r.knife_rot)
        start = ep.palm_target
        rotvec = Rotation.from_matrix(goal @ palm_rot.T).as_rotvec()
        self.move = TurnAbout(p5, start.position, start.rotation, rotvec, np.zeros(3), s.reorient_duration, t)
        self.turn_deg = float(np.degrees(np.linalg.norm(rotvec)))
        self.hold = tip_hold(ep) if s.reorient_hold_tips else None
        if self.hold is not None:
            self.hold.start()

    def target(self, ep: GraspEpisode, t: float) -> PoseTarget:
        return self.move(t)

    def done(self, ep: GraspEpisode) -> str | None:
        if self.hold is not None:
            self.hold.correct(ep.joint_ref)
        if ep.t >= self.move.end_time + self.s.dwell - 1e-9:
            return f"palm turned {self.turn_deg:.1f}° about p5"
        return None

    def end_target(self) -> PoseTarget:
        """The turned palm at rest."""
        end = self.move(self.move.end_time)
        return still(end.position, end.rotation)


class Enclose(StillPhase):
    """Thumb and index close again along the line from their open posture through the pinch
    posture (at most `enclose_overshoot` times it, at `enclose_speed`) until one of their links
    touches."""

    name = "enclose"

    def enter(self, ep: GraspEpisode, t: float) -> None:
        super().enter(ep, t)
        s = self.s
        self.timeout = s.enclose_timeout
        self.cols = cols = ep.columns(("th", "ff"))
        self.q_open = ep.reading.hand_q[cols].copy()
        q_pinch = ep.release_from[cols]  # the pinch posture the release opened from
        self.step = q_pinch - self.q_open
        self.length = float(np.max(np.abs(self.step)))
        self.lo, self.hi = np.array([ep.model.joint(HAND_JOINTS[c]).range for c in cols]).T
        self.progress = {"th": 0.0, "ff": 0.0}
        self.stopped: dict[str, str] = {}
        self.finger_cols = {f: np.isin(cols, ep.columns((f,))) for f in self.progress}
        self.finger_slots = {f: [ep.slot[n] for n in ep.names if n.startswith(f"rh_C_{f}")] for f in self.progress}
        self.t_last = t

    def done(self, ep: GraspEpisode) -> str | None:
        s, k, progress, stopped = self.s, ep.reading, self.progress, self.stopped
        dt = k.time - self.t_last
        self.t_last = k.time
        for f in progress:
            if f in stopped:
                continue
            if (k.tactile_normal_force[self.finger_slots[f]] > s.wrap.touch).any():
                stopped[f] = "contact"
                continue
            progress[f] += s.enclose_speed * dt / max(self.length, 1e-9)
            if progress[f] >= s.enclose_overshoot:
                stopped[f] = "end of path"
        target = ep.joint_ref[self.cols].copy()
        for f, a in progress.items():
            m = self.finger_cols[f]
            target[m] = np.clip(self.q_open[m] + a * self.step[m], self.lo[m], self.hi[m])
        ep.joint_ref[self.cols] = target
        if len(stopped) == len(progress):
            return "; ".join(f"{f}: {why}" for f, why in stopped.items())
        return None


def tip_hold(ep: GraspEpisode) -> TipHold:
    """Fingers 3-5 holding their distal links' centres where they are."""
    return TipHold(ep.robot, tuple(TipChain.finger(ep.model.body(f"rh_{f}distal").id, FINGER_JOINTS[f], ep.col)
                                   for f in WRAP_FINGERS))


__all__ = ["FAILED", "Enclose", "Release", "Reorient", "StillPhase", "reorient_and_enclose", "tip_hold",
           "try_release"]
