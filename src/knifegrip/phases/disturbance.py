"""Disturbance test after the hold (issue 4, step 8): the largest pulse the grasp survives.

Pulses of `pulse` s in `xfrc_applied` at the knife's centre of mass (the one documented
exception to the honest-physics rule): forces along ±x, ±y, ±z of the world and torques about
the knife's own body axes (taken each tick). After the pulse the controllers keep holding for
`recover` s; the knife survives when it is back within `tol_m` / `tol_deg` of its pre-pulse
pose relative to the palm and still touches the hand. Per direction the magnitude is found by
bisection on [0, max], every trial from a fresh restore of the held state (simulation by
mj_getState/mj_setState with mjSTATE_INTEGRATION, and the controllers). Trials are not logged.

A trial whose simulation diverges (MuJoCo warns of a bad acceleration and resets its data: a
1 N m pulse about the handle spins the 50 g paring knife at ~10⁵ rad/s²) is not survived, and
is reported in ``disturbance_unstable_trials``: its outcome is MuJoCo's reset, not physics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from knifegrip.phases.grasp_episode import GraspEpisode
from knifegrip.world.scene import warning_count

DIRECTIONS = ("+x_N", "-x_N", "+y_N", "-y_N", "+z_N", "-z_N",
              "+rx_Nm", "-rx_Nm", "+ry_Nm", "-ry_Nm", "+rz_Nm", "-rz_Nm")


@dataclass(frozen=True)
class DisturbanceSettings:
    """The pulses of the test and how the knife is judged after them."""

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
    steps: int = 8
    """Bisection steps (resolution max / 2**steps)."""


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
    touching = bool(ep.reading.tactile_normal_force.sum() > 0.0)
    unstable = warning_count(ep.data) != warned or float(ep.data.time) < t0
    ep.log.n, ep.observer = n0, observer
    ep.restore(snap)
    ok = not unstable and touching and moved <= s.tol_m and turned <= s.tol_deg
    return {"ok": ok, "moved_m": moved, "turned_deg": turned, "unstable": unstable}


def disturbance_limits(ep: GraspEpisode, settings: DisturbanceSettings = DisturbanceSettings()) -> dict:
    """Per direction the largest magnitude survived (bisection), with the search's resolution.
    A direction whose upper end is survived reports that end (a lower bound); the trials whose
    simulation diverged are listed (direction, magnitude)."""
    s = settings
    snap = ep.snapshot()
    limits: dict[str, float] = {}
    capped: list[str] = []
    unstable: list[list] = []

    def trial(d: str, magnitude: float) -> bool:
        out = survives(ep, snap, d, magnitude, s)
        if out["unstable"]:
            unstable.append([d, magnitude])
        return out["ok"]

    for d in DIRECTIONS:
        hi = s.max_force if d.endswith("_N") else s.max_torque
        if trial(d, hi):
            limits[d] = hi
            capped.append(d)
            continue
        lo = 0.0
        for _ in range(s.steps):
            mid = 0.5 * (lo + hi)
            if trial(d, mid):
                lo = mid
            else:
                hi = mid
        limits[d] = lo
    return {"disturbance_limits": limits, "disturbance_capped": capped, "disturbance_unstable_trials": unstable,
            "disturbance_resolution": {"N": s.max_force / 2**s.steps, "Nm": s.max_torque / 2**s.steps},
            "disturbance_settings": {"pulse_s": s.pulse, "recover_s": s.recover, "tol_m": s.tol_m,
                                     "tol_deg": s.tol_deg}}


__all__ = ["DIRECTIONS", "DisturbanceSettings", "disturbance_limits", "survives"]
