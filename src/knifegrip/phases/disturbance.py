"""Disturbance test after the hold: the largest pulse the grasp survives, in 12 directions.

Pulses of `pulse` s in `xfrc_applied` at the knife's centre of mass (the one documented
exception to the honest-physics rule): forces along ±x, ±y, ±z of the world and torques about
the knife's own body axes (taken each tick). After the pulse the controllers keep holding for
`recover` s; the knife survives when it is back within `tol_m` / `tol_deg` of its pre-pulse
pose relative to the palm and still touches the hand. Per direction the search (`search`) tries
the upper end, then the direction's target (the judge's question: the knife's weight, or the
weight times 0.05 m), then bisects only as far as the verdict needs; every trial starts from a
fresh restore of the held state (simulation by mj_getState/mj_setState with mjSTATE_INTEGRATION,
and the controllers), so the directions run in parallel in forked copies of the episode. Trials
are not logged.

A trial whose simulation diverges (MuJoCo warns of a bad acceleration and resets its data: a
1 N m pulse about the handle spins the 50 g paring knife at ~10⁵ rad/s²) is not survived, and
is reported in ``disturbance_unstable_trials``: its outcome is MuJoCo's reset, not physics.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from knifegrip.fork_map import fork_map
from knifegrip.phases.grasp_episode import GraspEpisode
from knifegrip.world.scene import warning_count

DIRECTIONS = ("+x_N", "-x_N", "+y_N", "-y_N", "+z_N", "-z_N",
              "+rx_Nm", "-rx_Nm", "+ry_Nm", "-ry_Nm", "+rz_Nm", "-rz_Nm")


@dataclass(frozen=True)
class DisturbanceSettings:
    """The pulses of the test, how the knife is judged after them, and how far each search goes."""

    pulse: float = 0.5
    """[s]"""
    recover: float = 1.0
    """Holding after the pulse before the knife is judged [s]."""
    tol_m: float = 0.01
    tol_deg: float = 10.0
    max_force: float = 20.0
    """Upper end of the force search [N]."""
    max_torque: float = 1.0
    """Upper end of the torque search [N m]."""
    resolution: float = 0.1
    """Width, relative to the direction's target, at which a search stops: the verdict compares
    the limit with the target, so a tenth of it is resolved [-]."""
    decisive: float = 2.0
    """A search also stops once a magnitude this many times the target is survived: far above its
    target a limit needs no more digits (it is reported as the largest survived) [-]."""


def _wrench(direction: str, magnitude: float, knife_rot: np.ndarray) -> np.ndarray:
    sign = 1.0 if direction[0] == "+" else -1.0
    out = np.zeros(6)
    if direction.endswith("_N"):
        out["xyz".index(direction[1])] = sign * magnitude
    else:
        out[3:] = sign * magnitude * knife_rot[:, "xyz".index(direction[2])]
    return out


def survives(ep: GraspEpisode, snap: tuple, direction: str, magnitude: float, settings: DisturbanceSettings) -> dict:
    """One trial from the held state `snap`: does the knife come back after the pulse?
    ``unstable``: the simulation diverged during the trial (then not ``ok``)."""
    s = settings
    ep.restore(snap)
    # MuJoCo's reset on divergence clears the warning counters before counting its own, and
    # sends the time back to 0: either change tells a diverged trial
    warned, t0 = warning_count(ep.data), float(ep.data.time)
    n0, observer = ep.log.n, ep.observer
    ep.observer = None
    body = ep.scene.knife_body_id
    ref_p, ref_R = ep.knife_in_palm()
    target = ep.palm_target
    dt = ep.model.opt.timestep
    for _ in range(round(s.pulse / dt)):
        ep.data.xfrc_applied[body] = _wrench(direction, magnitude, ep.data.xmat[body].reshape(3, 3))
        ep.tick("hold_present", target)
    ep.data.xfrc_applied[body] = 0.0
    for _ in range(round(s.recover / dt)):
        ep.tick("hold_present", target)
    moved, turned = ep.drift_in_palm(ref_p, ref_R)
    touching = bool(ep.true_reading.tactile_normal_force.sum() > 0.0)  # the judge's: exact
    unstable = warning_count(ep.data) != warned or float(ep.data.time) < t0
    ep.log.n, ep.observer = n0, observer
    ep.restore(snap)
    ok = not unstable and touching and moved <= s.tol_m and turned <= s.tol_deg
    return {"ok": ok, "moved_m": moved, "turned_deg": turned, "unstable": unstable}


@dataclass(frozen=True)
class Search:
    """One direction's search: the largest magnitude survived and the bracket it was found in."""

    limit: float
    """The largest magnitude survived (0 if none was) [N or N m]."""
    failed_at: float | None
    """The least magnitude not survived (None: the upper end was survived, `limit` is a lower bound)."""
    trials: int
    unstable: tuple[float, ...]
    """Magnitudes whose trial diverged (not survived)."""


def search(trial: Callable[[float], dict], target: float, top: float, settings: DisturbanceSettings) -> Search:
    """The limit of one direction: the upper end `top` first, then the `target` itself (the
    verdict's question, answered by a trial), then bisection until the bracket is
    `settings.resolution` of the target wide or its lower end `settings.decisive` times the
    target. `trial(magnitude)` returns `survives`'s dict."""
    results: dict[float, dict] = {}

    def ok(magnitude: float) -> bool:
        results[magnitude] = trial(magnitude)
        return results[magnitude]["ok"]

    lo, hi = 0.0, top
    if ok(top):
        lo, hi = top, None
    elif 0.0 < target < top:
        if ok(target):
            lo = target
        else:
            hi = target
    if hi is not None:
        scale = target if target > 0.0 else top
        while hi - lo > settings.resolution * scale and not (target > 0.0 and lo >= settings.decisive * target):
            mid = 0.5 * (lo + hi)
            if ok(mid):
                lo = mid
            else:
                hi = mid
    unstable = tuple(m for m, r in results.items() if r["unstable"])
    return Search(limit=lo, failed_at=hi, trials=len(results), unstable=unstable)


def disturbance_limits(ep: GraspEpisode, targets: Mapping[str, float],
                       settings: DisturbanceSettings = DisturbanceSettings(), *, workers: int = 1) -> dict:
    """Per direction the largest magnitude survived (`search` against `targets`, keyed by
    `DIRECTIONS`), the directions run in `workers` forked copies of the held episode
    (`knifegrip.fork_map`; every trial starts from the same restored state, so the result is the
    serial one on any number of workers)."""
    s = settings
    snap = ep.snapshot()

    def one(direction: str) -> Search:
        top = s.max_force if direction.endswith("_N") else s.max_torque
        return search(lambda m: survives(ep, snap, direction, m, s), float(targets[direction]), top, s)

    found = dict(zip(DIRECTIONS, fork_map(one, DIRECTIONS, workers)))
    return {"disturbance_limits": {d: r.limit for d, r in found.items()},
            "disturbance_capped": [d for d, r in found.items() if r.failed_at is None],
            "disturbance_failed_at": {d: r.failed_at for d, r in found.items()},
            "disturbance_unstable_trials": [[d, m] for d, r in found.items() for m in r.unstable],
            "disturbance_trials": sum(r.trials for r in found.values()),
            "disturbance_workers": min(max(int(workers), 1), len(DIRECTIONS)),
            "disturbance_resolution": {"relative_to_target": s.resolution, "decisive_multiple": s.decisive},
            "disturbance_settings": {"pulse_s": s.pulse, "recover_s": s.recover, "tol_m": s.tol_m,
                                     "tol_deg": s.tol_deg, "max_force_N": s.max_force, "max_torque_Nm": s.max_torque}}


def targets_for(force: float, torque: float) -> dict[str, float]:
    """The target of every direction: `force` [N] along the world axes, `torque` [N m] about the
    knife's."""
    return {d: (force if d.endswith("_N") else torque) for d in DIRECTIONS}


__all__ = ["DIRECTIONS", "DisturbanceSettings", "Search", "disturbance_limits", "search", "survives", "targets_for"]
