"""Phase 1 up to the pivot: settle (and plan), approach, descend, close, preload.

Each phase runs on a `knifegrip.phases.pivot_episode.PivotEpisode` (`ep`): it reads `ep.reading`,
leaves this tick's torques in `ep.arm_tau` / `ep.hand_tau` (and the pinch command in `ep.cmd`),
and hands over after its controller (`advance`), as the phase-1 loop always has: the tick on
which a phase ends is logged under the next one, its torques the ending phase's.
"""

from __future__ import annotations

import numpy as np

from knifegrip.control.finger_controller import FingerCommand, PinchController
from knifegrip.control.joint_hold import JointHold
from knifegrip.control.joint_move import JointMove
from knifegrip.control.wrist_hold import wrist_hold_gains
from knifegrip.geometry import handle_end
from knifegrip.phases.machine import NEXT, Phase, Stop
from knifegrip.phases.pivot_episode import PivotEpisode
from knifegrip.planning.grasp_plan import BACKOFF, GraspPlanError
from knifegrip.planning.pinch_plan import SqueezeRefusal, plan_pinch, squeeze_of
from knifegrip.planning.timing import quintic_profile

PINCH_FELT_FRACTION = 0.25
"""The preload is complete when thumb and index each feel at least this share of the squeeze."""
REFUSED = "refused before lifting"
"""The start of the reason of an episode whose strategy has no solution (a verdict made before
anything moves; `knifegrip.sweep.results.INFEASIBLE_PREFIX` counts them apart)."""


class Settle(Phase):
    """Joint hold at home while the knife settles; then K0 from vision and the whole pinch
    planned (`plan_pinch`), or the episode refused before anything moves."""

    name = "settle"

    def enter(self, ep: PivotEpisode, t: float) -> None:
        start = ep.start_reading
        self.hold = JointHold(ep.robot, arm_ref=start.arm_q, hand_ref=start.hand_q)

    def control(self, ep: PivotEpisode) -> None:
        ep.arm_tau, ep.hand_tau = self.hold.joint_torques(ep.reading)

    def advance(self, ep: PivotEpisode) -> object | None:
        if ep.t < ep.timing.settle - 1e-9:
            return None
        reading = ep.reading
        # K0 from vision; plan the pinch, the squeeze and the path before anything moves.
        k_pos, k_rot = reading.knife_pos.copy(), reading.knife_rot.copy()
        try:
            planned = plan_pinch(ep.scene, ep.wiring.actuators, ep.params, ep.settings.pinch_plan(), k_pos, k_rot,
                                 ep.robot.data.qpos.copy(), reading.arm_q.copy())
        except (GraspPlanError, SqueezeRefusal) as exc:
            # No pinch realises the strategy on this knife and hand, or none leaves a squeeze
            # window: a verdict on the strategy, made before anything moves.
            return Stop(f"{REFUSED}: {exc}")
        ep.plan, ep.psi, ep.point_k, ep.path, ep.phi = planned.plan, planned.psi, planned.point_k, planned.path, planned.phi
        ep.window, ep.strength, ep.thumb, ep.index = planned.window, planned.strength, planned.thumb, planned.index
        ep.n1_k, ep.n2_k = ep.plan.pinch.n1, ep.plan.pinch.n2
        ep.probes = np.array([ep.point_k, handle_end(ep.spec)])
        path = ep.path
        ep.p0 = path.sample(0.0).p0.copy()
        ep.R1 = path.sample(path.t1).R.copy()
        ep.x_w = path.world_frame.rotation[:, 0].copy()
        try:
            ep.squeeze = squeeze_of(planned.window, ep.settings.squeeze)
        except SqueezeRefusal as exc:
            return Stop(f"{REFUSED}: {exc}")
        return NEXT


class _JointPhase(Phase):
    """A joint move of arm and hand (`JointMove`) between two planned postures."""

    def control(self, ep: PivotEpisode) -> None:
        ep.arm_tau, ep.hand_tau = ep.tracker.torques(ep.reading)


class Approach(_JointPhase):
    """Arm and hand to the above-grasp posture."""

    name = "approach"

    def enter(self, ep: PivotEpisode, t: float) -> None:
        reading, above = ep.reading, ep.plan.above
        ep.tracker = JointMove(ep.robot, reading.arm_q, above.arm_q(), reading.hand_q, above.hand_q(), t,
                               ep.timing.approach)
        self.end = t + ep.timing.approach

    def advance(self, ep: PivotEpisode) -> object | None:
        return NEXT if ep.t >= self.end - 1e-9 else None


class Descend(_JointPhase):
    """Arm and hand to the pre-grasp posture."""

    name = "descend"

    def enter(self, ep: PivotEpisode, t: float) -> None:
        plan = ep.plan
        ep.tracker = JointMove(ep.robot, plan.above.arm_q(), plan.pregrasp.arm_q(), plan.above.hand_q(),
                               plan.pregrasp.hand_q(), t, ep.timing.descend)
        self.end = t + ep.timing.descend

    def advance(self, ep: PivotEpisode) -> object | None:
        return NEXT if ep.t >= self.end - 1e-9 else None


class _PinchPhase(Phase):
    """The arm on to the grasp posture; the fingertips on the contacts where the knife lay at
    K0 (chasing the sensed knife would let any push drag the targets along with it)."""

    def pinch_reference(self, ep: PivotEpisode) -> tuple[np.ndarray, ...]:
        """p1, p2 [m] and n1, n2 at K0, world (the first plan's: the path is re-planned only
        at the end of the preload)."""
        if ep.pinch_ref is None:
            s0 = ep.path.sample(0.0)
            ep.pinch_ref = (s0.p1, s0.p2, s0.R @ ep.n1_k, s0.R @ ep.n2_k)
        return ep.pinch_ref


class Close(_PinchPhase):
    """Both fingertips close on the contacts under position control, from the pre-grasp's
    `BACKOFF` outside."""

    name = "close"

    def enter(self, ep: PivotEpisode, t: float) -> None:
        plan = ep.plan
        ep.tracker = JointMove(ep.robot, plan.pregrasp.arm_q(), plan.grasp.arm_q(), plan.pregrasp.hand_q(),
                               plan.grasp.hand_q(), t, ep.timing.close)
        # thumb, index: the fingertip points of the grasp posture, found at settle
        ep.pinch = PinchController(ep.robot, ep.thumb, ep.index, hold_ref=plan.grasp.hand_q(),
                                   gains=ep.settings.finger_gains,
                                   wrist_gains=wrist_hold_gains(ep.robot, max(ep.settings.arm.kp)))
        self.start = t

    def control(self, ep: PivotEpisode) -> None:
        reading, close = ep.reading, ep.timing.close
        ep.arm_tau, _ = ep.tracker.torques(reading, hand=False)
        s = quintic_profile(min(reading.time - self.start, close), close)[0]
        p1, p2, n1, n2 = self.pinch_reference(ep)
        back = (1.0 - s) * BACKOFF
        ep.cmd = FingerCommand(p1 - back * n1, p2 - back * n2, n1, None, np.zeros(3), np.zeros(3))
        ep.hand_tau = ep.pinch.joint_torques(reading, ep.cmd, robot_updated=True)

    def advance(self, ep: PivotEpisode) -> object | None:
        return NEXT if ep.t >= self.start + ep.timing.close - 1e-9 else None


class Preload(_PinchPhase):
    """The thumb switches to normal-force control and ramps to the squeeze; complete when thumb
    and index each feel `PINCH_FELT_FRACTION` of it, failed `preload_timeout` later."""

    name = "preload"

    def enter(self, ep: PivotEpisode, t: float) -> None:
        self.start = t

    def control(self, ep: PivotEpisode) -> None:
        reading, preload = ep.reading, ep.timing.preload
        ep.arm_tau, _ = ep.tracker.torques(reading, hand=False)
        p1, p2, n1, n2 = self.pinch_reference(ep)
        ramp = quintic_profile(min(reading.time - self.start, preload), preload)[0]
        force = ramp * ep.squeeze
        # The index (position control) pushes back with the squeeze the thumb's tactile
        # pad feels, not the one commanded: the thumb's force error (0.5 N over 4.5 N) then
        # no longer shoves the knife along ℓ against the index's spring, which on a
        # near-frictionless board slid it 1.0-1.6 mm before the pivot (now 0.4-0.7 mm).
        felt = float(reading.tactile_normal_force[ep.pinch.thumb.tactile_slot])
        ep.cmd = FingerCommand(p1, p2, n1, force, np.zeros(3), felt * n2)
        ep.hand_tau = ep.pinch.joint_torques(reading, ep.cmd, robot_updated=True)

    def advance(self, ep: PivotEpisode) -> object | None:
        t, timing = ep.t, ep.timing
        if t < self.start + timing.preload - 1e-9:
            return None
        felt_th, felt_ff = pinch_forces(ep)
        if min(felt_th, felt_ff) >= PINCH_FELT_FRACTION * ep.squeeze:
            return NEXT
        if t >= self.start + timing.preload + timing.preload_timeout - 1e-9:
            return Stop(f"the pinch did not close: {timing.preload_timeout:g} s after the preload the thumb "
                        f"felt {felt_th:.2f} N and the index {felt_ff:.2f} N of the {ep.squeeze:.2f} N squeeze")
        return None


def pinch_forces(ep: PivotEpisode) -> tuple[float, float]:
    """The normal forces the thumb's and the index's tactile pads feel now [N]."""
    force = ep.reading.tactile_normal_force
    return float(force[ep.pinch.thumb.tactile_slot]), float(force[ep.pinch.index.tactile_slot])


__all__ = ["PINCH_FELT_FRACTION", "REFUSED", "Approach", "Close", "Descend", "Preload", "Settle",
           "pinch_forces"]
