"""Phase 1 as an episode: settle → approach → descend → close → preload → pivot → hold.

500 Hz control on 2 ms physics steps. Every tick: read the sensors (the only door to the
physics for control), compute arm and hand torques, clip them to the motors, step, log.
The knife is never touched but by contact.

Phases and their controllers (`knifegrip.phases.pivot_phases`, `knifegrip.phases.pivot_turn`):

* settle: joint hold at home while the knife settles; then K0 is read from vision and the
  pinch is planned (`knifegrip.planning.pinch_plan`: the pinch, the squeeze window and the
  pivot path).
* approach, descend: joint-space computed torque of the arm to the above-grasp, then the
  pre-grasp posture; hand joints PD to the same postures.
* close: the arm moves to the grasp posture; both fingertips close on the contacts under
  position control.
* preload: the thumb switches to normal-force control and ramps to the chosen squeeze.
* pivot: the paper's arm trajectory (II-F) under the task-space controller; thumb force and
  index position along the desired contacts of the knife's path; desired forces from II-D.
* hold: the end pose, held.

`knifegrip.phases.pivot_episode.PivotEpisode` is the live cell the phases run on (its side of
a tick: the motors, the log, the observer, the step); `run_pivot` runs the phases of
`PIVOT_PHASES` on it with the `knifegrip.phases.machine.PhaseMachine`.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from knifegrip.geometry.motion import probe_motion, probe_points
from knifegrip.phases.machine import Phase, PhaseMachine, PhaseRecord, TickObserver
from knifegrip.phases.pivot_episode import PivotEpisode
from knifegrip.phases.pivot_phases import Approach, Close, Descend, Preload, Settle
from knifegrip.phases.pivot_settings import PivotSettings
from knifegrip.phases.pivot_turn import Hold, Pivot
from knifegrip.planning.grasp_plan import GraspPlan
from knifegrip.planning.pivot_path import PivotPath
from knifegrip.record.episode_log import EpisodeLog
from knifegrip.world.scene import Scene, warning_count

PIVOT_PHASES: tuple[type[Phase], ...] = (Settle, Approach, Descend, Close, Preload, Pivot, Hold)
"""Phase 1's phases, in the order they hand over (a new phase: its class, here)."""
PHASES = tuple(p.name for p in PIVOT_PHASES)
"""Their names: the log's phase index is the position here."""


@dataclass
class PivotRun:
    """What the runner hands to the report."""

    success: bool
    reason: str
    phases: list[PhaseRecord]
    log: EpisodeLog
    plan: GraspPlan | None
    path: PivotPath | None
    squeeze: float
    squeeze_window: tuple[float, float]
    knife_motion_before_pivot_m: float
    psi: float
    p0: np.ndarray
    wall_s: float
    sim_s: float
    warnings: int
    extra: dict = field(default_factory=dict)


def run_pivot(scene: Scene, settings: PivotSettings = PivotSettings(),
              observer: TickObserver | None = None) -> PivotRun:
    """Run phase 1 on `scene` and return the log and the outcome (never raises for a failed grasp).

    `observer`, if given, is called every control tick (see `TickObserver`)."""
    wall0 = _time.perf_counter()
    ep = PivotEpisode(scene, settings, observer, PHASES)
    table = tuple(phase() for phase in PIVOT_PHASES)
    last = PhaseMachine(ep, table).run(table[0])
    failure = "" if last.success else last.reason
    _log_angles(ep.log, ep.pivoted, ep.past_k1, ep.palm_rot_err, ep.R1, ep.x_w)
    knife_motion = 0.0  # of the knife between the settled pose and the start of the pivot
    if ep.plan is not None and ep.pre_pivot_ref is not None:
        i0 = int(round(settings.timing.settle / ep.dt))
        i1 = int(round(ep.phases[PHASES.index("pivot")].t_start / ep.dt))
        knife_motion = _max_probe_motion(ep.log, ep.probes, ep.mass.com, i0, i1)
    data, window = ep.data, ep.window
    plan = ep.plan
    return PivotRun(
        success=not failure, reason=failure, phases=ep.phases, log=ep.log, plan=plan, path=ep.path,
        squeeze=float(ep.squeeze),
        squeeze_window=(np.nan, np.nan) if window is None else (float(window.f_min), float(window.f_max)),
        knife_motion_before_pivot_m=float(knife_motion), psi=float(ep.psi), p0=ep.p0,
        wall_s=_time.perf_counter() - wall0, sim_s=float(data.time), warnings=warning_count(data),
        extra={"window": window, "psi_geometry": float(plan.geometry.psi) if plan else np.nan,
               "stopped_at_touch_s": None if ep.turn is None else ep.turn.stop_at, "point_k": ep.point_k,
               "phi": ep.phi, "strength": ep.strength,
               # the live end state, for an episode that continues (phase 2): read, never rerun
               "state": {"data": data, "wiring": ep.wiring, "pinch": ep.pinch, "arm": ep.arm, "mu": ep.params.mu,
                         "command": ep.cmd, "palm_target": ep.target, "truth": ep.truth}},
    )


def _rotvecs(matrices: list[np.ndarray]) -> np.ndarray:
    """Rotation vectors of rotation matrices, one scipy call for all (row k = that of matrix k)."""
    return Rotation.from_matrix(np.array(matrices)).as_rotvec() if matrices else np.zeros((0, 3))


def _log_angles(log: EpisodeLog, pivoted: np.ndarray, past_k1: np.ndarray, palm_rot_err: np.ndarray,
                R1: np.ndarray, x_w: np.ndarray) -> None:
    """Fill the logged angles of the committed rows: the pivot angle about x_w since K1 (rows
    logged in the pivot or hold phase), and, on rows that ran the pivot controller, the desired
    one (0 before K1) and the palm's orientation error (rotation vector of R_a,d R_a^T given).
    Row by row the same operations as one scipy call per tick, bit for bit."""
    n = log.n
    rows = np.flatnonzero(np.isin(log.phase[:n], (PHASES.index("pivot"), PHASES.index("hold"))))
    for k, v in zip(rows, _rotvecs([log.R[k] @ R1.T for k in rows])):
        log.pivot_angle[k] = float(v @ x_w)
    ran = np.flatnonzero(pivoted[:n])
    log.pivot_angle_des[ran] = 0.0
    late = ran[past_k1[ran]]
    for k, v in zip(late, _rotvecs([log.R_des[k] @ R1.T for k in late])):
        log.pivot_angle_des[k] = float(v @ x_w)
    for k, v in zip(ran, _rotvecs([palm_rot_err[k] for k in ran])):
        log.palm_rot_err[k] = np.linalg.norm(v)


def _max_probe_motion(log: EpisodeLog, probes: np.ndarray, com: np.ndarray, i0: int, i1: int) -> float:
    """Largest displacement of the point or the butt between ticks i0 and i1 [m] (the knife's
    origin from the logged centre of mass)."""
    start = probe_points(log.c[i0] - log.R[i0] @ com, log.R[i0], probes)
    worst = 0.0
    for i in range(i0, min(i1, log.n)):
        worst = max(worst, probe_motion(log.c[i] - log.R[i] @ com, log.R[i], probes, start))
    return worst


__all__ = ["PHASES", "PIVOT_PHASES", "PivotRun", "run_pivot"]
