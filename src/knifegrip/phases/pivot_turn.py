"""Phase 1's pivot and hold: the knife turned about its point, then held (paper II-C-II-G).

The arm follows the paper's palm trajectory p_a(t), R_a(t) (II-F, `PalmPath`) under the
task-space controller; the thumb presses the squeeze along its normal and the index holds
position, both along the desired contacts of the knife's path, with the desired forces of II-D
as feed-forward; each fingertip steers the knife's material point it holds through the
contacts' creep. The pivot stops at the hand's first touch of the handle (tactile), turns
`seat_deg` further and freezes; the hold keeps that frozen reference. Both phases share one
`PivotTurn` (the path, the frozen reference, the steering's integral).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from knifegrip.control.arm_controller import ArmController, PoseTarget
from knifegrip.control.finger_controller import FingerCommand
from knifegrip.geometry.vec3 import cross3
from knifegrip.mechanics.contact_forces import ContactForceSolution, solve_contact_forces
from knifegrip.phases.machine import NEXT, Phase, Stop
from knifegrip.phases.pivot_episode import PivotEpisode
from knifegrip.phases.pivot_settings import SEARCH_DURATION, SEARCH_EXTRA_DEG
from knifegrip.planning.pivot_path import PivotPath, plan_pivot

TOUCH_FORCE = 0.05
"""Tactile normal force on a non-pinching hand link that ends the pivot [N]."""
STOP_SETTLE = 0.1
"""Time the frozen pivot target is held before the hold phase starts [s]."""
LIFT_OFF_M = 0.03
"""Height of the knife's point above where it started beyond which it has left the board [m]."""
LOST_TICKS = 50
"""Ticks without a contact of thumb or index after which the knife has left the fingers."""


class PivotTurn:
    """What the pivot and the hold share: the path (re-planned about the contact line the
    fingertips make), the palm's trajectory, the touch time it freezes at, the frozen
    reference, the fingertips' steering of the held points; this tick's desired values."""

    def __init__(self, ep: PivotEpisode, t: float) -> None:
        reading, plan, timing = ep.reading, ep.plan, ep.timing
        palm0_pos, palm0_rot = ep.palm_pose()
        # Re-plan the path about the contact line the fingertips actually make (tactile
        # contact points, in the knife frame seen by vision): turning about a line even
        # a degree off the physical one yaws the knife and sweeps its point sideways.
        measured = reading.tactile_point[[ep.pinch.thumb.tactile_slot, ep.pinch.index.tactile_slot]]
        if np.all(np.isfinite(measured)):
            k_rot, k_pos = reading.knife_rot, reading.knife_pos
            c1, c2 = ((m - k_pos) @ k_rot for m in measured)
            ep.path = plan_pivot(k_rot, k_pos, ep.point_k, ep.mass.com, c1, c2, phi=ep.phi, psi=ep.psi,
                                 t01=timing.t01, t12=timing.t12)
            ep.R1 = ep.path.sample(ep.path.t1).R.copy()
            ep.x_w = ep.path.world_frame.rotation[:, 0].copy()
        else:
            c1, c2 = plan.pinch.p1, plan.pinch.p2
        self.held_k = np.zeros((2, 3))
        """The knife's material points under thumb and index (knife frame) [m]."""
        self.held_k[:] = (c1, c2)
        # The fingertips aim where the preload left them, carried with the knife along the path:
        # the sensed contacts sit up to a millimetre from the points the fingertips were aimed
        # at, and stepping the aim onto them shoves the knife (slicing knife, 250 mm blade: a
        # 1 mm step of the thumb along the handle slid the point 10.7 mm across the board).
        s0 = ep.path.sample(0.0)
        self.aim_k = np.zeros((2, 3))
        """The fingertips' aim relative to the held points, knife frame [m]: constant."""
        if ep.cmd is not None:
            self.aim_k[:] = (np.array([ep.cmd.thumb_point, ep.cmd.index_point]) - np.array([s0.p1, s0.p2])) @ s0.R
        self.err_sum = np.zeros((2, 3))
        settings = ep.settings
        self.steer_ki = max(settings.steer_ki_min, settings.steer_ki_per_newton * ep.squeeze)
        self.steer_kp = settings.steer_kp
        self.seat = np.radians(settings.seat_deg)
        ep.pinch.gains = replace(ep.pinch.gains, kd=ep.pinch.gains.kd_holding)
        ep.arm = ArmController(ep.model, ep.sensors.layout, settings.arm)
        ep.pre_pivot_ref = (reading.knife_pos.copy(), reading.knife_rot.copy())
        self.palm_path = PalmPath(ep.path, palm0_pos, palm0_rot)
        self.start = t
        """When the pivot started [s] (path time 0)."""
        self.stop_at: float | None = None
        """Path time [s] the pivot freezes at, once the hand has felt the handle."""
        self.held_ref: tuple | None = None
        """The references once frozen (they no longer change)."""
        self.frozen = False
        self.tau_path = 0.0
        """This tick's path time [s] (the frozen one once frozen)."""
        self.sample = None
        """This tick's desired knife state (`PivotSample`)."""
        self.target: PoseTarget | None = None
        """This tick's palm target."""
        self.f0_d, self.f1_d, self.f2_d = 0.0, np.zeros(3), np.zeros(3)
        """This tick's desired board force [N] and thumb and index forces [N]."""

    def control(self, ep: PivotEpisode, searching: bool) -> None:
        """This tick's arm and hand torques; `searching`: the path may go on past its planned
        end when no touch was felt (the pivot phase; not the hold)."""
        reading, path = ep.reading, ep.path
        tau_path = min(reading.time - self.start, path.duration)
        # Stop at the first touch of the hand (tactile), as the findings advise: pressing
        # on past it takes the load off the board.
        if self.stop_at is None and tau_path > path.t1 and float(
                reading.tactile_normal_force[ep.other_slots].max()) > TOUCH_FORCE:
            self.stop_at = path.time_after_turn(tau_path, self.seat)
        if self.stop_at is None and path.t23 == 0.0 and tau_path >= path.duration - 1e-9 and searching:
            # The planned end reached and no touch felt: go on slowly until the hand feels it.
            ep.path = path = path.searching(np.radians(SEARCH_EXTRA_DEG), SEARCH_DURATION)
        frozen = self.stop_at is not None and tau_path >= self.stop_at
        if frozen:
            tau_path = self.stop_at
        if self.held_ref is None:  # while the pivot is frozen, the references are those of stop_at
            sample = path.sample(tau_path)
            if frozen:
                zero = np.zeros(3)
                sample = sample._replace(omega=zero, omega_dot=zero, c_dot=zero, c_ddot=zero)
            target = self.palm_path.target(sample, tau_path)
            n1, n2 = sample.R @ ep.n1_k, sample.R @ ep.n2_k
            desired = np.array([sample.p1, sample.p2])
            spin = float(sample.omega @ ep.x_w) if tau_path > path.t1 else 0.0
            sol = solve_contact_forces(ep.params, r0=sample.p0 - sample.c, r1=sample.p1 - sample.c,
                                       r2=sample.p2 - sample.c, n1=n1, n2=n2,
                                       Q=sample.R @ ep.believed_mass.inertia @ sample.R.T, omega=sample.omega,
                                       omega_dot=sample.omega_dot, relative_spin=spin)
            f1_d, f2_d, f0_d = at_squeeze(sol, n1, ep.squeeze)
            v1 = cross3(sample.omega, sample.p1 - sample.p0)
            v2 = cross3(sample.omega, sample.p2 - sample.p0)
            if frozen:
                self.held_ref = (sample, target, n1, n2, desired, f1_d, f2_d, f0_d, v1, v2)
        else:
            sample, target, n1, n2, desired, f1_d, f2_d, f0_d, v1, v2 = self.held_ref
        ep.target = target
        ep.arm_tau = ep.arm.joint_torques(reading, target)
        # Steer the knife's pose through the tangential creep: under MuJoCo's coupled
        # torsion-sliding law each contact creeps like a viscous joint under its share of
        # the weight, the one carrying more faster (the share is set by statics), which
        # rolls the knife and sweeps its point across the board. Each fingertip is moved,
        # in its contact's tangent plane only (along the normal the thumb is force
        # controlled and the index sets where the knife sits on ℓ), against the error of
        # the knife's material point it holds (vision), PI: the finger carries the creep
        # while the knife stays on its path.
        held = reading.knife_pos + self.held_k @ reading.knife_rot.T
        err = held - desired
        err -= (err @ n1)[:, None] * n1  # np.outer(err @ n1, n1), without its Python layer
        self.err_sum += err * ep.dt
        aim1, aim2 = desired + self.aim_k @ sample.R.T - self.steer_kp * err - self.steer_ki * self.err_sum
        ep.cmd = FingerCommand(aim1, aim2, n1, ep.squeeze, f1_d, f2_d, v1, v2)
        ep.hand_tau = ep.pinch.joint_torques(reading, ep.cmd, robot_updated=True)
        self.frozen, self.tau_path, self.sample, self.target = frozen, tau_path, sample, target
        self.f0_d, self.f1_d, self.f2_d = f0_d, f1_d, f2_d

    def record(self, ep: PivotEpisode, row: int) -> None:
        """The desired forces and pose, the palm's target and pose, of this tick's row."""
        log, sample, target = ep.log, self.sample, self.target
        log.f0_des[row] = self.f0_d
        log.f1_des[row] = self.f1_d
        log.f2_des[row] = self.f2_d
        log.c_des[row] = sample.c
        log.R_des[row] = sample.R
        log.omega_des[row] = sample.omega
        ep.pivoted[row], ep.past_k1[row] = True, self.tau_path > ep.path.t1
        log.palm_pos_des[row] = target.position
        palm_pos, palm_rot = ep.palm_pose()
        log.palm_pos[row] = palm_pos
        ep.palm_rot_err[row] = target.rotation @ palm_rot.T

    def watch(self, ep: PivotEpisode) -> str:
        """The knife dropped, or its point left the board for good, on the row just logged."""
        log, p0, row = ep.log, ep.p0, ep.row
        if not np.isfinite(p0[0]):
            return ""
        t, tip = log.t[row], log.tip[row]
        if tip[2] - p0[2] > LIFT_OFF_M:
            return f"the knife's point lifted {1000 * (tip[2] - p0[2]):.0f} mm off the board at t = {t:.2f} s"
        recent = slice(max(0, ep.tick - LOST_TICKS), ep.tick)
        if not (np.count_nonzero(log.thumb_contact[recent]) or np.count_nonzero(log.index_contact[recent])):
            return f"the knife left the fingers at t = {t:.2f} s"
        return ""


class Pivot(Phase):
    """The knife turned about its point along the path, up to the hand's touch; the hold
    follows at the path's end, or `STOP_SETTLE` after the frozen touch."""

    name = "pivot"

    def enter(self, ep: PivotEpisode, t: float) -> None:
        ep.turn = PivotTurn(ep, t)

    def control(self, ep: PivotEpisode) -> None:
        ep.turn.control(ep, searching=True)

    def advance(self, ep: PivotEpisode) -> object | None:
        turn, t = ep.turn, ep.t
        if t >= turn.start + ep.path.duration - 1e-9 or (turn.frozen and t >= turn.start + turn.stop_at + STOP_SETTLE):
            return NEXT
        return None

    def record(self, ep: PivotEpisode, row: int) -> None:
        ep.turn.record(ep, row)

    def watch(self, ep: PivotEpisode) -> str:
        return ep.turn.watch(ep)


class Hold(Phase):
    """The end pose, held for `PivotTiming.hold`; then phase 1 is complete."""

    name = "hold"

    def enter(self, ep: PivotEpisode, t: float) -> None:
        self.end = t + ep.timing.hold

    def control(self, ep: PivotEpisode) -> None:
        ep.turn.control(ep, searching=False)

    def advance(self, ep: PivotEpisode) -> object | None:
        return Stop() if ep.t >= self.end - 1e-9 else None

    def record(self, ep: PivotEpisode, row: int) -> None:
        ep.turn.record(ep, row)

    def watch(self, ep: PivotEpisode) -> str:
        return ep.turn.watch(ep)


def at_squeeze(sol: ContactForceSolution, n1: np.ndarray, squeeze: float) -> tuple[np.ndarray, np.ndarray, float]:
    """The point of the solution line of (3) where the thumb's normal force equals `squeeze`
    [N]: the thumb's and the index's desired forces [N] and the board's f0 [N]."""
    f_star, f_hat = np.asarray(sol.f_star), np.asarray(sol.f_hat)
    slope = float(f_hat[1:4] @ n1)
    lam = (squeeze - float(f_star[1:4] @ n1)) / slope if abs(slope) > 1e-12 else sol.lam
    x = f_star + lam * f_hat
    return x[1:4].copy(), x[4:7].copy(), float(x[0])


class PalmPath:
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


__all__ = ["LIFT_OFF_M", "LOST_TICKS", "STOP_SETTLE", "TOUCH_FORCE", "Hold",
           "PalmPath", "Pivot", "PivotTurn", "at_squeeze"]
