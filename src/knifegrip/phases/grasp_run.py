"""Phase 2 (paper III, and beyond), continuing the live end state of phase 1.

    wrap → cage → [release → reorient → enclose] → tighten → [palm_seat → rewrap] → lift → present → hold_present

The phases (`knifegrip.phases.grasp_phases`, `seat`, `paper_route`) run on one
`GraspEpisode` with the `knifegrip.phases.machine.PhaseMachine`; `run_power_grasp` is their
route: which runs next, and what an ending phase decides.

* release, reorient, enclose (III-C; only with `try_release`, a what-if that rewinds the
  simulation): thumb and index open while palm and fingers 3-5 hold; after a release that held
  (and with `power_route`), the palm turns about p5 onto the knife frame and thumb and index
  close again. Unless that forms a power grasp, the episode restores the state saved at the end
  of the cage (simulation and controllers) and continues on the fallback route (pinch and wrap
  kept), labelled as such.
* palm_seat, rewrap (the fallback route, only when the tightened grasp is not a power grasp):
  the palm moves toward the handle until it touches, and the fingers of 3-5 that lost the
  handle close again. The grasp is judged at the end of the last of them.

Every phase has a completion condition and a timeout; one that cannot complete ends the
episode with its reason. Controllers read `Reading`s only; the log is ground truth.
"""

from __future__ import annotations

from dataclasses import dataclass

from knifegrip.phases.grasp_episode import GraspEpisode
from knifegrip.phases.grasp_phases import Cage, HoldPresent, Lift, Present, Tighten, Wrap
from knifegrip.phases.grasp_settings import GraspSettings
from knifegrip.phases.machine import Phase, PhaseMachine, PhaseRecord, TickObserver
from knifegrip.phases.paper_route import Enclose, Release, Reorient, reorient_and_enclose, try_release
from knifegrip.phases.pivot_run import PivotRun
from knifegrip.phases.seat import PalmSeat, Rewrap, seat
from knifegrip.record.grasp_links import HOLDING_TICKS, links_holding, power_grasp_shape
from knifegrip.record.grasp_log import GraspLog
from knifegrip.record.grasp_metrics import grasp_metrics
from knifegrip.world.scene import Scene, warning_count

GRASP_PHASES: tuple[type[Phase], ...] = (Wrap, Cage, Release, Reorient, Enclose, Tighten, PalmSeat, Rewrap, Lift,
                                          Present, HoldPresent)
"""Phase 2's phases (a new phase: its class, here, and its place in `run_power_grasp`)."""
PHASES2 = tuple(p.name for p in GRASP_PHASES)
"""Their names: the log's phase index is the position here."""
STOPS = ("grasp", "hold")
"""Where `run_power_grasp` may stop: once the grasp is formed, or after the hold."""


@dataclass
class GraspRun:
    """What phase 2 hands to the report: its outcome, its phases, its log and metrics."""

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


def run_power_grasp(scene: Scene, pivot: PivotRun, settings: GraspSettings = GraspSettings(),
                    observer: TickObserver | None = None, stop_after: str = "hold") -> GraspRun:
    """Continue a successful phase-1 run (its live state in `pivot.extra["state"]`).

    stop_after: "hold" (default) runs every phase through the hold; "grasp" stops once the grasp
    is formed (after the tighten, the end of phase 5 of issue 4), a success if it formed.

    Raises:
        ValueError: `stop_after` is not one of `STOPS`.
    """
    if stop_after not in STOPS:
        raise ValueError(f"stop_after must be 'grasp' or 'hold', not {stop_after!r}")
    s = settings
    ep = GraspEpisode(scene, pivot, settings, observer, PHASES2)
    run = PhaseMachine(ep).run

    def failed() -> GraspRun:
        return GraspRun(False, ep.phases[-1].reason, "none", ep.phases, ep.log, _metrics(ep), None)

    if not run(Wrap(s)).success:
        return failed()
    cage = Cage(s)
    if not run(cage).success:
        return failed()
    ep.palm_target = cage.end_target()

    # release (III-C), tried from a saved state; if it holds, reorient and enclose
    attempt = None
    grasp_type = "fallback pinch-wrap"
    if s.try_release:
        snap = ep.snapshot()
        attempt = try_release(ep, run)
        if attempt["held"] and s.power_route:
            attempt["power"] = reorient_and_enclose(ep, run)
            if attempt["power"]["formed"]:
                grasp_type = "power"
                ep.notes.grasp_route = "paper: release, reorient about p5, enclose"
        if grasp_type != "power":
            ep.restore(snap)
            ep.phases[-1].reason += f"; restored the caged state at t = {ep.t:.3f} s, fallback: pinch and wrap kept"

    if s.wrap_open > 0.0:
        grasp_type = "fallback pinch"
    tighten = Tighten(s, grasp_type)
    if not run(tighten).success:
        return failed()
    press = tighten.press
    if grasp_type != "power":
        # the pinch kept, fingers 3-5 wrapped: a power grasp if the palm and four digits hold it
        ep.notes.grasp_shape = _grasp_shape(ep, "tighten")
        if s.seat and not ep.notes.grasp_shape[0] and grasp_type == "fallback pinch-wrap":
            last, stops = seat(ep, run)
            if not ep.phases[-1].success:
                return failed()
            # the lift ramps the rewrapped joints on from where the rewrap left them
            press.ref0.update({c: v - press.extra for c, v in stops.items()})
            press.touched |= set(stops)
            ep.notes.grasp_shape = _grasp_shape(ep, last)
        if ep.notes.grasp_shape[0]:
            grasp_type = "power"
            ep.notes.grasp_route = "pinch kept, fingers 3-5 and palm wrapped"
        ep.phases[-1].reason += f"; {ep.notes.grasp_shape[1]} on the handle"
    if stop_after == "grasp":
        return GraspRun(True, "", grasp_type, ep.phases, ep.log, _metrics(ep), attempt, ep)

    ep.palm_ref = ep.knife_in_palm()  # the lift, the present and the hold keep it in the palm
    lift = Lift(s, press)
    if not run(lift).success:
        return failed()
    # present: blade plane vertical, edge down, spine horizontal
    present = Present(s, lift)
    if not run(present).success:
        return failed()
    ep.palm_target = present.end_target()
    if not run(HoldPresent(s, press)).success:
        return failed()
    return GraspRun(True, "", grasp_type, ep.phases, ep.log, _metrics(ep), attempt, ep)


def _grasp_shape(ep: GraspEpisode, phase: str) -> tuple[bool, str]:
    """`power_grasp_shape` of the links holding the knife at the end of `phase`."""
    return power_grasp_shape(links_holding(ep.log.link_force[ep.log.rows(phase)[-HOLDING_TICKS:]], ep.names))


def _metrics(ep: GraspEpisode) -> dict:
    return grasp_metrics(ep.log, ep.probes, ep.notes, warning_count(ep.data))


__all__ = ["GRASP_PHASES", "PHASES2", "STOPS", "GraspRun", "run_power_grasp"]
