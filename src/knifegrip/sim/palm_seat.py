"""The palm seat and the rewrap: phase 2's last step where the tightened grasp is no power grasp.

A short handle can end the tighten with the palm a fraction of a millimetre off it and the ring
and little fingers come away (the paring). The arm then moves the palm toward the handle until
a palm link touches (`palm_seat`), and the fingers of 3-5 that lost the handle close again with
the wrap's closer (`rewrap`). docs/decisions.md, Phase 2, has the measurements.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from knifegrip.control.wrap import WrapCloser, WrapJoint
from knifegrip.sim.grasp_metrics import HOLDING_TICKS, PALM_LINKS
from knifegrip.sim.poses import still

if TYPE_CHECKING:  # the episode that calls these (no import at run time: it imports this module)
    from knifegrip.sim.power_grasp_episode import GraspEpisode


def _recently_touching(ep: GraspEpisode, slots: list[int]) -> bool:
    """Whether one of the tactile `slots` sensed the knife in the last `HOLDING_TICKS` ticks
    (the log's link forces are the tactile readings; wrapped links chatter, so one tick is not
    enough to say a link is off the handle)."""
    log = ep.log
    recent = log.link_force[max(log.n - HOLDING_TICKS, 0):log.n][:, slots]
    return bool((recent > ep.settings.wrap.touch).any())


def seat(ep: GraspEpisode, check: Callable[[], str]) -> tuple[str, dict[int, float]]:
    """`palm_seat` if no palm link touches the handle, then `rewrap` for the fingers of 3-5 none
    of whose links touch it, each ending early if `check()` names a failure (the knife off the
    board or out of the hand). Returns the last phase run and the rewrapped joints' targets
    (column -> rad, followers included)."""
    last = "tighten"
    ep.seat = {"travel_m": 0.0, "rewrap": []}
    if not _recently_touching(ep, [ep.slot[n] for n in PALM_LINKS]):
        if not _palm_seat(ep, check):
            return "palm_seat", {}
        last = "palm_seat"
    fingers = ep.wrap_joints()
    lost = {f: js for f, js in fingers.items() if not _recently_touching(ep, list(js[0].descendant_slots))}
    if not lost:
        return last, {}
    return "rewrap", _rewrap(ep, lost, check)


def _palm_to_handle(ep: GraspEpisode, reach: float = 0.02) -> np.ndarray | None:
    """Unit direction (world) from the palm's point nearest the knife to the knife's nearest
    point, in the controller's own model: the robot at its encoders and the knife at its vision
    pose (its shape is known, as the planner knows it), in a scratch copy of the robot model's
    data. None if no palm link is within `reach` [m] of the knife."""
    m = ep.robot.model
    d = mujoco.MjData(m)
    d.qpos[:] = ep.robot.data.qpos
    adr = int(m.jnt_qposadr[m.body_jntadr[ep.scene.knife_body_id]])
    r = ep.reading
    d.qpos[adr:adr + 3] = r.knife_pos
    mujoco.mju_mat2Quat(d.qpos[adr + 3:adr + 7], np.ascontiguousarray(r.knife_rot).reshape(9))
    mujoco.mj_kinematics(m, d)
    best, fromto = reach, np.zeros(6)
    direction = None
    for name in PALM_LINKS:
        for g in ep.knife_geoms:
            gap = mujoco.mj_geomDistance(m, d, m.geom(name).id, g, reach, fromto)
            span = fromto[3:] - fromto[:3]
            if 0.0 < gap < best and np.linalg.norm(span) > 1e-9:
                best, direction = gap, span / np.linalg.norm(span)
    return direction


def _palm_seat(ep: GraspEpisode, check: Callable[[], str]) -> bool:
    """The arm moves the palm toward the handle (`_palm_to_handle`, else along the palm normal)
    at `seat_speed`, at most `seat_travel`, until a palm link senses the knife, then dwells. The
    thumb's and the index's fingertip targets stay where they are in the world (the palm moves,
    not the knife); fingers 3-5 keep their joint targets. The palm stops advancing if the knife
    moves more than `release_still_m` / `_deg` relative to the board (issue 4's bound until the
    grasp is formed). Toward the handle rather than along the normal: a short handle stops at
    the palm box's distal edge, 34-37° from the normal toward the fingers (paring at μ = 1.5:
    3 mm along the normal left a 0.1 mm gap, 2.2 mm toward the handle touched)."""
    s = ep.settings
    slots = [ep.slot[n] for n in PALM_LINKS]
    p0, R = ep.palm_target.position.copy(), ep.palm_target.rotation.copy()
    toward = _palm_to_handle(ep)
    normal = R @ np.array([0.0, -1.0, 0.0]) if toward is None else toward
    ep.seat["direction_in_palm"] = (R.T @ normal).tolist()
    c = ep._cmd_palm
    thumb_w, index_w = p0 + R @ c["thumb_point"], p0 + R @ c["index_point"]
    board = ep.board_mark()
    t0 = float(ep.data.time)
    state = {"stop": None, "d": 0.0, "why": ""}
    bound_m = s.release_still_m if s.release_still_m is not None else math.inf

    def target(t: float):
        if state["stop"] is None:
            state["d"] = min(s.seat_speed * (t - t0), s.seat_travel)
        p = p0 + state["d"] * normal
        c["thumb_point"], c["index_point"] = R.T @ (thumb_w - p), R.T @ (index_w - p)
        ep.palm_target = still(p, R)
        return ep.palm_target

    def seated() -> str | None:
        k = ep.reading
        if state["stop"] is None:
            moved, turned = ep.moved_from(board)
            if (k.tactile_normal_force[slots] > s.wrap.touch).any():
                state["why"] = "the palm touches the handle"
            elif moved > bound_m or turned > s.release_still_deg:
                state["why"] = "the knife moved with the palm"
            elif state["d"] >= s.seat_travel - 1e-12:
                state["why"] = "full travel, no palm touch"
            if state["why"]:
                state["stop"] = float(ep.data.time)
        if state["stop"] is not None and ep.data.time >= state["stop"] + s.seat_dwell - 1e-9:
            return f"palm moved {1000 * state['d']:.1f} mm toward the handle: {state['why']}"
        return None

    ok = ep.run_phase("palm_seat", target, seated, s.seat_travel / s.seat_speed + s.seat_dwell + 0.5, check)
    ep.seat["travel_m"] = state["d"]
    return ok


def _rewrap(ep: GraspEpisode, lost: dict[str, list[WrapJoint]], check: Callable[[], str]) -> dict[int, float]:
    """The wrap's closer again on the fingers in `lost`, each joint from where it is (stopping on
    a touch, its limit or a block), then a dwell. Returns the targets (column -> rad, followers
    included) of the joints that ended past 0.05 rad (the ones the lift presses harder)."""
    s = ep.settings
    closer = WrapCloser(lost, ep.reading.hand_q, s.wrap)
    ep.seat["rewrap"] = sorted(lost)
    done_at = [None]
    stops: dict[int, float] = {}

    def rewrapped() -> str | None:
        refs = closer.update(ep.reading)
        ep.set_refs(refs)
        if closer.done and done_at[0] is None:
            done_at[0] = float(ep.data.time)
            stops.update({c: v for c, v in refs.items() if ep.reading.hand_q[c] > 0.05})
        if done_at[0] is not None and ep.data.time >= done_at[0] + s.seat_dwell - 1e-9:
            return "; ".join(f"{f}: {'/'.join(r)}" for f, r in closer.stop_reason.items())
        return None

    ep.run_phase("rewrap", lambda t: ep.palm_target, rewrapped, s.wrap_timeout, check)
    return stops


__all__ = ["seat"]
