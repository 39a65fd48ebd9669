"""The wrist's hold gains, derived from the hand's inertia and the arm's bandwidth.

The arm's task-space controller (`knifegrip.control.arm_controller`) steers the palm, which sits
beyond the two wrist joints; the hand controller holds those joints with a PD. The palm's pose is
then controlled through a compliant joint that the arm does not actuate: a non-collocated loop.
If the wrist's own mode (its hold stiffness against the hand's inertia about the joint) is close
to the arm's closed-loop natural frequency sqrt(K_a,p), the two exchange energy. With the former
fixed gains (30 N m/rad, 0.5 N m s/rad: 7.0 and 8.5 Hz against the arm's 5.0 Hz) the arm rang at
~18 Hz once the handle touched the palm on a grippy board and threw the knife (a cleaver of the
paper-range sweep; whether it did depended on the last bits of the plan).

So each wrist joint is held as a critically damped mode `WRIST_SEPARATION` times faster than the
arm: k = I (N ω_a)², c = 2 ζ sqrt(k I) less the joint's own (modelled) damping, with I the hand's
inertia about the joint at the sensed posture (the controller's private model: armature included).
"""

from __future__ import annotations

import numpy as np

from knifegrip.control.robot_model import RobotModel
from knifegrip.world.shadow_hand import HAND_JOINTS, WRIST_JOINTS

WRIST_COLUMNS = np.array([HAND_JOINTS.index(j) for j in WRIST_JOINTS])
"""The wrist joints' columns in the hand's joint vector."""
WRIST_SEPARATION = 3.0
"""Ratio of the wrist hold's natural frequency to the arm's task-space one [-]: the usual factor
that separates a fast inner mode from a slower loop acting through it (2 and 4 give the same
verdicts on the built-in knives and the paper-range cleaver that rang at the old gains)."""
WRIST_DAMPING_RATIO = 1.0
"""Damping ratio of the wrist hold [-]: critically damped, the fastest settling without overshoot."""


def wrist_hold_gains(robot: RobotModel, arm_kp: float, columns: np.ndarray = WRIST_COLUMNS, *,
                     separation: float = WRIST_SEPARATION,
                     damping_ratio: float = WRIST_DAMPING_RATIO) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness [N m/rad] and damping [N m s/rad] of each wrist joint's hold (module docstring).

    Args:
        robot: the controller's robot model, updated with the sensed state (its inertia is read).
        arm_kp: the arm's task-space position gain K_a,p [1/s²] (its largest diagonal entry).
        columns: the wrist joints' columns in the hand's joint vector (`WRIST_COLUMNS`).
        separation: `WRIST_SEPARATION`.
        damping_ratio: `WRIST_DAMPING_RATIO`.

    Returns:
        (kp, kd), one entry per column; kd excludes the damping the model's joints already have.
    """
    dofs = np.asarray(robot.layout.hand_dof, dtype=int)[np.asarray(columns, dtype=int)]
    mass = robot.mass_matrix()
    inertia = mass[dofs, dofs]
    omega = separation * np.sqrt(arm_kp)
    kp = inertia * omega**2
    kd = np.maximum(2.0 * damping_ratio * np.sqrt(kp * inertia) - robot.model.dof_damping[dofs], 0.0)
    return kp, kd


__all__ = ["WRIST_COLUMNS", "WRIST_DAMPING_RATIO", "WRIST_SEPARATION", "wrist_hold_gains"]
