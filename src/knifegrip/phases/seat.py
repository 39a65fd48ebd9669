"""The palm seat and the rewrap: phase 2's last step where the tightened grasp is no power grasp.

A short handle can end the tighten with the palm a fraction of a millimetre off it and the ring
and little fingers come away (the paring). The arm then moves the palm toward the handle until
a palm link touches (`PalmSeat`), and the fingers of 3-5 that lost the handle close again with
the wrap's closer (`Rewrap`). docs/decisions.md, Phase 2, has the measurements.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np

from knifegrip.control.arm_controller import PoseTarget
from knifegrip.control.wrap import WrapCloser, WrapJoint
from knifegrip.phases.grasp_episode import GraspEpisode
from knifegrip.phases.grasp_phases import ENGAGED_RAD, OnBoardPhase
from knifegrip.phases.grasp_settings import GraspSettings
from knifegrip.phases.machine import Phase, PhaseRecord
from knifegrip.phases.poses import still
from knifegrip.record.grasp_links import HOLDING_TICKS, PALM_LINKS

PALM_REACH = 0.02
"""Farthest a palm link may be from the knife for the seat to aim at the handle [m]."""


def recently_touching(ep: GraspEpisode, slots: list[int]) -> bool:
    """Whether one of the tactile `slots` sensed the knife in the last `HOLDING_TICKS` ticks
    (the log's link forces are the tactile readings; wrapped links chatter, so one tick is not
    enough to say a link is off the handle)."""
    log = ep.log
    recent = log.link_force[max(log.n - HOLDING_TICKS, 0):log.n][:, slots]
    return bool((recent > ep.settings.wrap.touch).any())


def seat(ep: GraspEpisode, run: Callable[[Phase], PhaseRecord]) -> tuple[str, dict[int, float]]:
    """`palm_seat` if no palm link touches the handle, then `rewrap` for the fingers of 3-5 none
    of whose links touch it, each run by `run` (the phase machine's). Returns the last phase run
    and the rewrapped joints' targets (column -> rad, followers included); the last phase's
    record says whether it failed (the knife off the board or out of the hand)."""
    last = "tighten"
    ep.notes.seat = {"travel_m": 0.0, "rewrap": []}
    if not recently_touching(ep, [ep.slot[n] for n in PALM_LINKS]):
        palm_seat = PalmSeat(ep.settings)
        record = run(palm_seat)
        ep.notes.seat["travel_m"] = palm_seat.travel
        if not record.success:
            return "palm_seat", {}
        last = "palm_seat"
    fingers = ep.wrap_joints()
    lost = {f: js for f, js in fingers.items() if not recently_touching(ep, list(js[0].descendant_slots))}
    if not lost:
        return last, {}
    rewrap = Rewrap(ep.settings, lost)
    run(rewrap)
    return "rewrap", rewrap.stops


def palm_to_handle(ep: GraspEpisode, reach: float = PALM_REACH) -> tuple[np.ndarray, float] | None:
    """Unit direction (world) from the palm's point nearest the knife to the knife's nearest
    point, and that gap [m], in the controller's own model: the robot at its encoders and the
    knife at its vision pose (its shape is known, as the planner knows it), in a scratch copy of
    the robot model's data. None if no palm link is within `reach` [m] of the knife."""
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
    return None if direction is None else (direction, best)


class PalmSeat(OnBoardPhase):
    """The arm moves the palm toward the handle (`palm_to_handle`, else along the palm normal)
    at `seat_speed` until a palm link senses the knife, then dwells; at most `seat_travel`
    (default `PALM_REACH`), and no further once the knife moves with the palm. The
    thumb's and the index's fingertip targets stay where they are in the world (the palm moves,
    not the knife); fingers 3-5 keep their joint targets. The palm stops advancing if the knife
    moves more than `release_still_m` / `_deg` relative to the board (issue 4's bound until the
    grasp is formed). Toward the handle rather than along the normal: a short handle stops at
    the palm box's distal edge, 34-37° from the normal toward the fingers (paring at μ = 1.5:
    3 mm along the normal left a 0.1 mm gap, 2.2 mm toward the handle touched)."""

    name = "palm_seat"

    def __init__(self, settings: GraspSettings) -> None:
        super().__init__(settings)
        self.travel = 0.0
        """How far the palm has moved toward the handle [m]."""

    def enter(self, ep: GraspEpisode, t: float) -> None:
        super().enter(ep, t)
        s = self.s
        self.slots = [ep.slot[n] for n in PALM_LINKS]
        self.p0, self.R = ep.palm_target.position.copy(), ep.palm_target.rotation.copy()
        toward = palm_to_handle(ep)
        if toward is None:
            self.normal, gap = self.R @ np.array([0.0, -1.0, 0.0]), None
        else:
            self.normal, gap = toward
        self.limit = PALM_REACH if s.seat_travel is None else s.seat_travel
        self.timeout = self.limit / s.seat_speed + s.seat_dwell + 0.5
        ep.notes.seat["direction_in_palm"] = (self.R.T @ self.normal).tolist()
        ep.notes.seat["sensed_gap_m"] = gap
        c = ep.cmd_palm
        self.thumb_w, self.index_w = self.p0 + self.R @ c["thumb_point"], self.p0 + self.R @ c["index_point"]
        self.board = ep.board_mark()
        self.stop: float | None = None
        self.why = ""
        self.bound_m = s.release_still_m if s.release_still_m is not None else math.inf

    def target(self, ep: GraspEpisode, t: float) -> PoseTarget:
        s, c, R = self.s, ep.cmd_palm, self.R
        if self.stop is None:
            self.travel = min(s.seat_speed * (t - self.start), self.limit)
        p = self.p0 + self.travel * self.normal
        c["thumb_point"], c["index_point"] = R.T @ (self.thumb_w - p), R.T @ (self.index_w - p)
        ep.palm_target = still(p, R)
        return ep.palm_target

    def done(self, ep: GraspEpisode) -> str | None:
        s, k = self.s, ep.reading
        if self.stop is None:
            moved, turned = ep.moved_from(self.board)
            if (k.tactile_normal_force[self.slots] > s.wrap.touch).any():
                self.why = "the palm touches the handle"
            elif moved > self.bound_m or turned > s.release_still_deg:
                self.why = "the knife moved with the palm"
            elif self.travel >= self.limit - 1e-12:
                self.why = "full travel, no palm touch"
            if self.why:
                self.stop = ep.t
        if self.stop is not None and ep.t >= self.stop + s.seat_dwell - 1e-9:
            return f"palm moved {1000 * self.travel:.1f} mm toward the handle: {self.why}"
        return None


class Rewrap(OnBoardPhase):
    """The wrap's closer again on the fingers that lost the handle, each joint from where it is
    (stopping on a touch, its limit or a block), then a dwell; `stops`: the targets (column ->
    rad, followers included) of the joints that ended past `ENGAGED_RAD` (the lift presses them)."""

    name = "rewrap"

    def __init__(self, settings: GraspSettings, lost: dict[str, list[WrapJoint]]) -> None:
        super().__init__(settings)
        self.lost = lost
        self.stops: dict[int, float] = {}

    def enter(self, ep: GraspEpisode, t: float) -> None:
        super().enter(ep, t)
        self.closer = WrapCloser(self.lost, ep.reading.hand_q, self.s.wrap)
        self.timeout = self.s.wrap_time(self.closer)
        ep.notes.seat["rewrap"] = sorted(self.lost)
        self.done_at: float | None = None

    def done(self, ep: GraspEpisode) -> str | None:
        closer = self.closer
        refs = closer.update(ep.reading)
        ep.set_refs(refs)
        if closer.done and self.done_at is None:
            self.done_at = ep.t
            self.stops.update({c: v for c, v in refs.items() if ep.reading.hand_q[c] > ENGAGED_RAD})
        if self.done_at is not None and ep.t >= self.done_at + self.s.seat_dwell - 1e-9:
            return "; ".join(f"{f}: {'/'.join(r)}" for f, r in closer.stop_reason.items())
        return None


__all__ = ["PALM_REACH", "PalmSeat", "Rewrap", "palm_to_handle", "recently_touching", "seat"]
