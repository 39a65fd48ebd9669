"""The paper's route to the power grasp (III-C), as an opt-in what-if of phase 2.

Release thumb and index (t4 → t5) while the palm and fingers 3-5 hold the knife; then turn the
palm about p5, the little finger's distal link, onto the knife frame with the tips of fingers 3-5
held in place (`control.tip_hold`), and close thumb and index again along the line from their
open posture through the pinch posture (t5 → t6). `run_power_grasp` runs these from a saved state
only with `GraspSettings.try_release` (and `power_route`) and restores that state unless they end
in a power grasp: a rewind no real system can make, hence off by default (docs/decisions.md).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from knifegrip.control.tip_hold import TipChain, TipHold
from knifegrip.planning.power_grasp import aligned_palm_rotation
from knifegrip.sim.grasp_metrics import HOLDING_TICKS, LEFT_HAND_TICKS, links_holding, power_grasp_shape
from knifegrip.planning.pivot_geometry import WRAP_FINGERS
from knifegrip.sim.poses import TurnAbout, rotation_deg, still
from knifegrip.world.shadow_hand import FINGER_JOINTS, HAND_JOINTS

if TYPE_CHECKING:  # the episode that calls these (no import at run time: it imports this module)
    from knifegrip.sim.power_grasp_episode import GraspEpisode


def try_release(ep: GraspEpisode, hold_target) -> dict:
    """Open thumb and index (joint PD toward the pre-grasp posture) and watch the knife."""
    s = ep.settings
    r = ep.reading
    ep.joint_ref[:] = ep.pinch.hold_ref
    q0 = r.hand_q.copy()
    ep.release_from = q0
    ep.joint_ref[:] = np.where(np.isin(np.arange(len(q0)), ep.columns(("th", "ff"))), q0, ep.joint_ref)
    q_open = ep.plan.pregrasp.hand_q()
    cols = ep.columns(("th", "ff"))
    ep.hand_mode = "joints"
    t0 = float(ep.data.time)
    palm_ref = ep.knife_in_palm()
    worst = [0.0, 0.0]
    board = ep.board_mark()
    still = [0.0, 0.0]  # the knife's motion relative to the board (sensed)

    t_judge = t0 + s.release_duration + s.release_check - 1e-9

    def released() -> str | None:
        a = min((ep.data.time - t0) / s.release_duration, 1.0)
        ep.joint_ref[cols] = q0[cols] + a * (q_open[cols] - q0[cols])
        pos, rot = ep.knife_in_palm()
        worst[0] = max(worst[0], float(np.linalg.norm(pos - palm_ref[0])))
        worst[1] = max(worst[1], rotation_deg(rot @ palm_ref[1].T))
        moved, turned = ep.moved_from(board)
        still[0], still[1] = max(still[0], moved), max(still[1], turned)
        if ep.data.time >= t_judge and ep.reading.tactile_normal_force.sum() > 0.0:
            return "thumb and index released, the knife stayed in the hand"
        return None

    def kept() -> str:
        if ep.data.time >= t_judge and ep.reading.tactile_normal_force.sum() <= 0.0:
            return "the paper's release (III-C) failed: with thumb and index open no hand link touches the knife"
        if s.release_still_m is not None and (still[0] > s.release_still_m or still[1] > s.release_still_deg):
            return (f"the paper's release (III-C) failed: with thumb and index opening the knife moved "
                    f"{1000 * still[0]:.1f} mm / {still[1]:.1f}° relative to the board (the knife must stay "
                    f"within {1000 * s.release_still_m:g} mm / {s.release_still_deg:g}° until the grasp is formed)")
        if worst[0] > s.drop_m or worst[1] > s.drop_deg:
            return (f"the paper's release (III-C) failed: with thumb and index open the knife moved "
                    f"{1000 * worst[0]:.0f} mm / {worst[1]:.0f}° relative to the palm")
        return ""

    held = ep.run_phase("release", hold_target, released, s.release_duration + s.release_check + 0.5, kept)
    links = [ep.names[k] for k in np.flatnonzero(ep.reading.tactile_normal_force > 0)]
    return {"held": held, "moved_m": worst[0], "turned_deg": worst[1], "links_at_end": links,
            "reason": ep.phases[-1].reason}


def reorient_and_enclose(ep: GraspEpisode) -> dict:
    """The paper's t5 → t6 after a release that held: the palm turns about p5 (the little
    finger's distal link) onto the knife frame (`aligned_palm_rotation`), fingers 3-5 holding
    their tips where they are (`TipHold`; with `reorient_hold_tips` off, their joint targets
    stay and they follow the palm); then thumb and index close
    again along the line from their open posture through the pinch posture until one of their
    links touches. A power grasp is formed when the palm and at least four fingers, the thumb
    among them, touch the handle. The knife must stay within `release_still_m` /
    `release_still_deg` of the board's frame throughout (phases 1-5 of issue 4)."""
    s = ep.settings
    r = ep.reading
    lf = ep.model.body("rh_lfdistal").id
    p5 = ep.robot.data.xipos[lf].copy()
    _, palm_rot = ep.palm_pose()
    goal = aligned_palm_rotation(palm_rot, r.knife_rot)
    start = ep.palm_target
    rotvec = Rotation.from_matrix(goal @ palm_rot.T).as_rotvec()
    turn = TurnAbout(p5, start.position, start.rotation, rotvec, np.zeros(3), s.reorient_duration, float(ep.data.time))
    board = ep.board_mark()
    out = {"formed": False, "turn_deg": float(np.degrees(np.linalg.norm(rotvec))), "links": [], "reason": ""}

    def kept() -> str:
        moved, turned = ep.moved_from(board)  # the point and the butt, as the phase-2 motion
        if s.release_still_m is not None and (moved > s.release_still_m or turned > s.release_still_deg):
            return f"the knife moved {1000 * moved:.1f} mm / {turned:.1f}° relative to the board"
        if ep.left_hand():
            return f"no hand link has touched the knife for {LEFT_HAND_TICKS} ticks"
        return ""

    hold = _tip_hold(ep) if s.reorient_hold_tips else None
    if hold is not None:
        hold.start()

    def turned() -> str | None:
        if hold is not None:
            hold.correct(ep.joint_ref)
        return f"palm turned {out['turn_deg']:.1f}° about p5" if ep.data.time >= turn.end_time + s.dwell - 1e-9 else None

    if not ep.run_phase("reorient", turn, turned, s.reorient_duration + s.dwell + 0.5, kept):
        out["reason"] = "reorient: " + ep.phases[-1].reason
        return out
    end = turn(turn.end_time)
    ep.palm_target = still(end.position, end.rotation)

    cols = ep.columns(("th", "ff"))
    q_open = ep.reading.hand_q[cols].copy()
    q_pinch = ep.release_from[cols]  # the pinch posture the release opened from
    step = q_pinch - q_open
    length = float(np.max(np.abs(step)))
    lo, hi = np.array([ep.model.joint(HAND_JOINTS[c]).range for c in cols]).T
    progress = {"th": 0.0, "ff": 0.0}
    stopped: dict[str, str] = {}
    finger_cols = {f: np.isin(cols, ep.columns((f,))) for f in progress}
    finger_slots = {f: [ep.slot[n] for n in ep.names if n.startswith(f"rh_C_{f}")] for f in progress}
    t_last = [float(ep.data.time)]

    def enclosed() -> str | None:
        k = ep.reading
        dt = k.time - t_last[0]
        t_last[0] = k.time
        for f in progress:
            if f in stopped:
                continue
            if (k.tactile_normal_force[finger_slots[f]] > s.wrap.touch).any():
                stopped[f] = "contact"
                continue
            progress[f] += s.enclose_speed * dt / max(length, 1e-9)
            if progress[f] >= s.enclose_overshoot:
                stopped[f] = "end of path"
        target = ep.joint_ref[cols].copy()
        for f, a in progress.items():
            m = finger_cols[f]
            target[m] = np.clip(q_open[m] + a * step[m], lo[m], hi[m])
        ep.joint_ref[cols] = target
        if len(stopped) == len(progress):
            return "; ".join(f"{f}: {why}" for f, why in stopped.items())
        return None

    if not ep.run_phase("enclose", lambda t: ep.palm_target, enclosed, s.enclose_timeout, kept):
        out["reason"] = "enclose: " + ep.phases[-1].reason
        return out
    links = links_holding(ep, ep.log.rows("enclose")[-HOLDING_TICKS:])
    out["links"] = links
    out["formed"], shape = power_grasp_shape(links)
    out["reason"] = ("power grasp: " if out["formed"] else "no power grasp: ") + shape + " on the handle"
    if not out["formed"]:
        ep.phases[-1].success = False
        ep.phases[-1].reason = out["reason"]
    return out


def _tip_hold(ep: GraspEpisode) -> TipHold:
    """Fingers 3-5 holding their distal links' centres where they are."""
    return TipHold(ep.robot, tuple(TipChain.finger(ep.model.body(f"rh_{f}distal").id, FINGER_JOINTS[f], ep.col)
                                   for f in WRAP_FINGERS))


__all__ = ["reorient_and_enclose", "try_release"]
