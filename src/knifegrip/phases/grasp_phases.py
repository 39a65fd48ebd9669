"""Phase 2's own phases: wrap, cage, tighten, lift, present, hold_present (paper III, and beyond).

* wrap (III-A): fingers 3-5 close joint by joint, each joint stopping on a tactile touch of a
  descendant link, its limit or a block (`knifegrip.control.wrap`); thumb and index keep
  the pivot's last command (thumb normal force, index position), carried with the palm.
* cage (III-B): the palm turns about the horizontal axis through the knife's point p0 that
  lowers the palm's centre, until tan ξ < μ with a margin (ξ: angle of p_h − p0 to the board).
* tighten: the thumb squeezes harder and the wrapped joints press harder, the knife still on the
  board (the pivot's upper bound on the squeeze is behind).
* lift: the palm rises `lift_height`; present: it turns about the knife's centre of mass until
  the blade plane is vertical, edge down, spine horizontal; hold_present: `hold` s still, the
  pressed joints of fingers 3-5 holding their posture stiffly (`hold_stiffness`) from its start.

Each runs on a `knifegrip.phases.grasp_episode.GraspEpisode` (`ep`), completes before a tick
(`done`), fails on `check` or its timeout; its controller is the episode's, toward the palm's
target of `target`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from knifegrip.control.arm_controller import PoseTarget
from knifegrip.control.wrap import WrapCloser
from knifegrip.mechanics.pinch_strength import pinch_strength
from knifegrip.phases.grasp_episode import GraspEpisode
from knifegrip.phases.grasp_settings import GraspSettings
from knifegrip.phases.machine import Phase
from knifegrip.phases.poses import TurnAbout, still

ENGAGED_RAD = 0.05
"""A wrapped joint past this [rad] at the tighten's start presses the handle (its press is raised)."""
PRESENT_LIMIT_DEG = 10.0
"""Largest cutting-ready pose error the present may end with [deg]."""


class GraspPhase(Phase):
    """A phase of phase 2: the episode's controller toward the palm's `target` (by default where
    the palm is held, `ep.palm_target`)."""

    def __init__(self, settings: GraspSettings) -> None:
        self.s = settings

    def enter(self, ep: GraspEpisode, t: float) -> None:
        self.start = t

    def target(self, ep: GraspEpisode, t: float) -> PoseTarget:
        """The palm's target at time `t` [s]."""
        return ep.palm_target

    def control(self, ep: GraspEpisode) -> None:
        ep.command(self.name, self.target(ep, ep.t))


class OnBoardPhase(GraspPhase):
    """A phase with the knife on the board: it fails when the knife leaves the board or the hand."""

    def check(self, ep: GraspEpisode) -> str:
        return ep.off_board()


class InPalmPhase(GraspPhase):
    """A phase with the knife held up in the palm: it fails when the knife slips in it."""

    def check(self, ep: GraspEpisode) -> str:
        return ep.slipped_in_palm()


class Wrap(OnBoardPhase):
    """Fingers 3-5 close around the handle (III-A) while the squeeze ramps to `wrap_squeeze`."""

    name = "wrap"

    def enter(self, ep: GraspEpisode, t: float) -> None:
        super().enter(ep, t)
        s = self.s
        self.closer = WrapCloser(ep.wrap_joints(), ep.reading.hand_q, s.wrap)
        self.timeout = s.wrap_time(self.closer)
        self.settle_until: float | None = None
        self.f_pivot = ep.cmd_palm["force"]

    def done(self, ep: GraspEpisode) -> str | None:
        s, closer = self.s, self.closer
        if s.wrap_squeeze is not None:
            a = min((ep.t - self.start) / s.wrap_squeeze_ramp, 1.0)
            ep.cmd_palm["force"] = self.f_pivot + a * (s.wrap_squeeze - self.f_pivot)
        ep.set_refs(closer.update(ep.reading))
        if closer.done and self.settle_until is None:
            self.settle_until = ep.t + s.dwell
        if self.settle_until is not None and ep.t >= self.settle_until - 1e-9:
            return "; ".join(f"{f}: {'/'.join(r)}" for f, r in closer.stop_reason.items())
        return None


class Cage(OnBoardPhase):
    """The palm turns about the knife's point until tan ξ < μ by `cage_margin_deg` (III-B)."""

    name = "cage"

    def enter(self, ep: GraspEpisode, t: float) -> None:
        super().enter(ep, t)
        s = self.s
        self.timeout = s.cage_duration + s.dwell + 1.0
        self.xi0 = xi0 = ep.xi()
        goal = np.arctan(ep.mu) - np.radians(s.cage_margin_deg)
        p0 = ep.knife_point(ep.reading)
        d = ep.robot.data.xipos[ep.palm_id] - p0
        axis = np.cross([0.0, 0.0, 1.0], d)
        axis /= np.linalg.norm(axis)
        turn = max(xi0 - goal, 0.0)
        start = ep.palm_target
        self.move = TurnAbout(p0, start.position, start.rotation, axis * turn, np.zeros(3), s.cage_duration, t)
        ep.notes.cage = {"xi_start_deg": float(np.degrees(xi0)), "turn_deg": float(np.degrees(turn)),
                         "axis": axis.tolist(), "atan_mu_deg": float(np.degrees(np.arctan(ep.mu)))}

    def target(self, ep: GraspEpisode, t: float) -> PoseTarget:
        return self.move(t)

    def done(self, ep: GraspEpisode) -> str | None:
        if ep.t < self.move.end_time + self.s.dwell - 1e-9:
            return None
        xi = ep.xi()
        ep.notes.cage["xi_end_deg"] = float(np.degrees(xi))
        if np.tan(xi) < ep.mu:
            return f"tan ξ = {np.tan(xi):.2f} < μ = {ep.mu:g} (ξ {np.degrees(self.xi0):.1f}° → {np.degrees(xi):.1f}°)"
        return None

    def end_target(self) -> PoseTarget:
        """The caged palm at rest: where the arm holds it from now on."""
        end = self.move(self.move.end_time)
        return still(end.position, end.rotation)


@dataclass
class WrapPress:
    """How the wrapped joints of fingers 3-5 press from the tighten on: their targets when it
    started, the ones that press, and the extra target of the press on the board and in the air."""

    ref0: dict[int, float]
    """Hand column -> joint target [rad] at the tighten's start (the rewrap's for its joints)."""
    touched: set[int] = field(default_factory=set)
    """The columns that press (past `ENGAGED_RAD`, or rewrapped)."""
    on_board_torque: float = 0.0
    """The press on the board [N m] (`tighten_wrap_torque`)."""
    extra: float = 0.0
    """Their target's extra in the tighten [rad] (the press, or the opening)."""
    extra_lift: float = 0.0
    """Their target's extra from the end of the lift on [rad]."""


class Tighten(OnBoardPhase):
    """More squeeze and wrap torque now that the pivot's bound is behind, ramped over `tighten`."""

    name = "tighten"

    def __init__(self, settings: GraspSettings, grasp_type: str) -> None:
        super().__init__(settings)
        self.grasp_type = grasp_type

    def enter(self, ep: GraspEpisode, t: float) -> None:
        super().enter(ep, t)
        s = self.s
        self.timeout = s.tighten + 0.5
        self.f_start = ep.cmd_palm["force"]
        self.lift_squeeze = lift_squeeze(ep, s)
        ref0 = {c: float(ep.pinch.hold_ref[c]) for joints in ep.wrap_joints().values() for c in
                [j.column for j in joints] + [j.follower for j in joints if j.follower is not None]}
        torque = s.lift_wrap_torque if s.tighten_wrap_torque is None else s.tighten_wrap_torque
        self.press = WrapPress(
            ref0=ref0, touched={c for c in ref0 if ep.reading.hand_q[c] > ENGAGED_RAD}, on_board_torque=torque,
            extra=-s.wrap_open if s.wrap_open > 0.0 else (torque - s.wrap.squeeze) / s.wrap.kp,
            extra_lift=-s.wrap_open if s.wrap_open > 0.0 else (s.lift_wrap_torque - s.wrap.squeeze) / s.wrap.kp)

    def done(self, ep: GraspEpisode) -> str | None:
        s, press = self.s, self.press
        a = min((ep.t - self.start) / s.tighten, 1.0)
        ep.cmd_palm["force"] = self.f_start + a * (self.lift_squeeze - self.f_start)
        ep.set_refs({c: press.ref0[c] + a * press.extra for c in press.touched})
        wrap = f"fingers 3-5 opened {s.wrap_open:g} rad" if s.wrap_open > 0.0 else f"wrap {press.on_board_torque:g} N m"
        grip = "thumb and index enclosing" if self.grasp_type == "power" else f"thumb {self.lift_squeeze:.3g} N"
        return f"{grip}, {wrap}" if a >= 1.0 else None


class Lift(InPalmPhase):
    """The palm rises `lift_height`, the index's push-back fading and the wrap's press rising."""

    name = "lift"

    def __init__(self, settings: GraspSettings, press: WrapPress) -> None:
        super().__init__(settings)
        self.press = press

    def enter(self, ep: GraspEpisode, t: float) -> None:
        super().enter(ep, t)
        s = self.s
        self.timeout = s.lift_duration + s.dwell + 0.5
        start = ep.palm_target
        self.move = TurnAbout(start.position, start.position, start.rotation, np.zeros(3),
                              np.array([0.0, 0.0, s.lift_height]), s.lift_duration, t)

    def target(self, ep: GraspEpisode, t: float) -> PoseTarget:
        return self.move(t)

    def done(self, ep: GraspEpisode) -> str | None:
        s, press = self.s, self.press
        if s.pushback_fade_lift:
            ep.pushback_fade = max(1.0 - (ep.t - self.start) / s.lift_duration, 0.0)
        if press.extra_lift != press.extra:  # the wrap presses harder once the knife leaves the board
            a = min((ep.t - self.start) / s.lift_duration, 1.0)
            ep.set_refs({c: press.ref0[c] + press.extra + a * (press.extra_lift - press.extra) for c in press.touched})
        if ep.t < self.move.end_time + s.dwell - 1e-9:
            return None
        gap = ep.board_gap()
        return f"lowest knife point {1000 * gap:.0f} mm above the board" if gap >= s.min_clearance else None


class Present(InPalmPhase):
    """The palm turns about the knife's centre of mass to the cutting-ready pose (`present_turn`)."""

    name = "present"

    def __init__(self, settings: GraspSettings, lift: Lift) -> None:
        super().__init__(settings)
        self.lift = lift

    def enter(self, ep: GraspEpisode, t: float) -> None:
        super().enter(ep, t)
        s = self.s
        self.timeout = s.present_duration + s.dwell + 0.5
        r = ep.reading
        rotvec = present_turn(r.knife_rot, ep.pinch_line_knife())
        ep.notes.present_turn = {"angle_deg": float(np.degrees(np.linalg.norm(rotvec))),
                                 "about_pinch_line_deg": float(np.degrees((r.knife_rot.T @ rotvec) @ ep.pinch_line_knife()))}
        com = r.knife_pos + r.knife_rot @ ep.com_k
        lift = self.lift.move
        start = lift(lift.end_time)
        self.move = TurnAbout(com, start.position, start.rotation, rotvec, np.zeros(3), s.present_duration, t)

    def target(self, ep: GraspEpisode, t: float) -> PoseTarget:
        return self.move(t)

    def done(self, ep: GraspEpisode) -> str | None:
        if ep.t < self.move.end_time + self.s.dwell - 1e-9:
            return None
        err = pose_error_deg(ep.reading.knife_rot)
        ep.notes.present_error = err
        worst = max(err.values())
        return f"pose error {worst:.1f}° (limit 10°)" if worst <= PRESENT_LIMIT_DEG else None

    def end_target(self) -> PoseTarget:
        """The presented palm at rest."""
        end = self.move(self.move.end_time)
        return still(end.position, end.rotation)


class HoldPresent(InPalmPhase):
    """`hold` s still in the cutting-ready pose, the pressed joints held stiffly."""

    name = "hold_present"

    def __init__(self, settings: GraspSettings, press: WrapPress) -> None:
        super().__init__(settings)
        self.press = press

    def enter(self, ep: GraspEpisode, t: float) -> None:
        super().enter(ep, t)
        self.timeout = self.s.hold + 0.5
        ep.stiffen(self.press.touched, self.s.hold_stiffness)

    def done(self, ep: GraspEpisode) -> str | None:
        return "held" if ep.t >= self.start + self.s.hold - 1e-9 else None


def lift_squeeze(ep: GraspEpisode, s: GraspSettings) -> float:
    """The thumb's normal force from the tighten on [N] (see `GraspSettings.lift_friction_ref`).

    The thumb's strength is that of the sensed posture (the controller's robot model, fed by the
    encoders), pushing along its commanded normal."""
    if s.lift_friction_ref is None or ep.mu >= s.lift_friction_ref:
        return s.lift_squeeze
    wanted = s.lift_squeeze * s.lift_friction_ref / ep.mu
    normal = ep.palm_target.rotation @ ep.cmd_palm["thumb_normal"]
    strength = pinch_strength(ep.robot.model, ep.robot.data.qpos.copy(), (("thumb", ep.pinch.thumb, normal),),
                              ep.robot.layout.hand_dof, ep.wiring.actuators)
    return max(s.lift_squeeze, min(wanted, strength.force))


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


__all__ = ["ENGAGED_RAD", "PRESENT_LIMIT_DEG", "Cage", "GraspPhase", "HoldPresent", "InPalmPhase", "Lift",
           "OnBoardPhase", "Present", "Tighten", "Wrap", "WrapPress", "lift_squeeze", "pose_error_deg",
           "present_turn"]
