"""Let the knife settle on the board while the robot holds its home pose.

This is the first thing every episode does, and the check that the resting pose K0 computed
by `knifegrip.geometry.resting` agrees with the simulation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from knifegrip.control.joint_hold import JointHold
from knifegrip.control.wiring import Wiring
from knifegrip.geometry import handle_end, point_p0
from knifegrip.geometry.motion import probe_motion, probe_points, turn_deg
from knifegrip.world.scene import FT_SITE, Scene, warning_count


@dataclass(frozen=True)
class SettleResult:
    duration_s: float
    knife_motion_m: float
    """Largest displacement of the knife's point or butt [m]."""
    knife_rotation_deg: float
    ft_force_world: np.ndarray
    """Mean F/T force over the last 0.1 s, rotated to world axes [N]."""
    max_arm_torque_fraction: float
    warnings: int


def hold_and_settle(
    scene: Scene, data: mujoco.MjData, wiring: Wiring, *, duration: float = 0.5,
    observer: Callable[[mujoco.MjData, str, None, int], None] | None = None,
) -> SettleResult:
    """Hold the robot at its current pose for `duration` [s] and measure the knife's motion.

    `observer`, if given, is called every step after `ctrl` is set and before the step, as
    observer(data, "settle", None, step) (settling keeps no log); it must only read `data`."""
    model = scene.model
    reading = wiring.sensors.read(data)
    hold = JointHold(wiring.robot, arm_ref=reading.arm_q, hand_ref=reading.hand_q)
    knife = scene.knife_body_id
    start_pos = data.xpos[knife].copy()
    start_rot = data.xmat[knife].reshape(3, 3).copy()
    # The point and the butt are the knife's extreme points along its axis: any rigid motion
    # moves one of them at least as far as it moves the centre of mass.
    probes = np.array([point_p0(scene.config.knife), handle_end(scene.config.knife)])
    start_probes = probe_points(start_pos, start_rot, probes)
    ft_site = model.site(FT_SITE).id
    adr = wiring.sensors.layout.force_adr
    steps = int(round(duration / model.opt.timestep))
    tail = max(1, int(round(0.1 / model.opt.timestep)))
    ft_sum = np.zeros(3)
    worst = 0.0
    limits = np.abs(wiring.actuators.high[: wiring.actuators.n_arm])
    for k in range(steps):
        reading = wiring.sensors.read(data)
        arm_tau, hand_tau = hold.joint_torques(reading)
        ctrl, _ = wiring.actuators.ctrl(arm_tau, hand_tau)
        data.ctrl[:] = ctrl
        worst = max(worst, float(np.max(np.abs(ctrl[wiring.actuators.motor_ids[:6]]) / limits)))
        if observer is not None:
            observer(data, "settle", None, k)
        mujoco.mj_step(model, data)
        if k >= steps - tail:
            ft_sum += data.site_xmat[ft_site].reshape(3, 3) @ data.sensordata[adr : adr + 3]
    rot = data.xmat[knife].reshape(3, 3)
    return SettleResult(
        duration_s=duration,
        knife_motion_m=probe_motion(data.xpos[knife], rot, probes, start_probes),
        knife_rotation_deg=turn_deg(rot, start_rot),
        ft_force_world=ft_sum / tail,
        max_arm_torque_fraction=worst,
        warnings=warning_count(data),
    )
