"""Phase 2's tick in compiled kernels: the carried pinch command, the fused controllers, the log row.

Plain Python over numpy arrays and floats with a fixed order of operations, compiled by
`knifegrip.jit` (the same bits either way): phase 2 runs one kernel call for the arm, the
pinch carried with the palm and the motors (`carried_pinch_tick`) and one for its log row and
saved state (`record_tick`) per tick.
"""

from __future__ import annotations

import numpy as np

from knifegrip.control.arm_controller import arm_tick
from knifegrip.control.finger_controller import pinch_tick
from knifegrip.geometry.fixed_order import cross, mat3_vec
from knifegrip.mujoco_c import mj_geomDistance, mj_getState
from knifegrip.world.motors import motor_ctrl

CARRIED = ("thumb_point", "index_point", "thumb_normal", "thumb_ff", "index_ff")
"""The palm-frame vectors of the frozen pinch command, in `carried_command`'s order."""


def carried_command(p, rot, v, omega, palm, push, out) -> None:
    """The palm-frame pinch command carried with the palm's pose (p, rot) and twist (v, omega):
    out rows = points, thumb normal, thumb and index feed-forwards (the index's less push times
    the normal), the points' velocities v + omega x (x - p)."""
    rot9, arm, turn = rot.reshape(9), np.empty(3), np.empty(3)
    for k in range(5):
        mat3_vec(rot9, palm[k], out[k])
    for k in range(2):
        for i in range(3):
            out[k, i] += p[i]
    for i in range(3):
        out[4, i] = out[4, i] - push * out[2, i]
    for k in range(2):
        for i in range(3):
            arm[i] = out[k, i] - p[i]
        cross(omega, arm, turn)
        for i in range(3):
            out[5 + k, i] = v[i] + turn[i]


def carried_pinch_tick(arm, carry, pinch, motors, ctrl, sim_ctrl) -> bool:
    """One tick of the arm and the carried pinch down to the motors, in one call: `arm_tick`,
    `carried_command`, `pinch_tick` and `motor_ctrl` on their argument tuples (the classes'
    `tick_arguments`, `ctrl_arguments`; the pinch's command vectors are rows of
    `carried_command`'s output), in the order of the separate calls, then `ctrl` into the
    simulation's (sim_ctrl).
    False, with only the arm's tick done, when its J_a J_a^T is singular."""
    if not arm_tick(*arm):
        return False
    carried_command(*carry)
    pinch_tick(*pinch)
    motor_ctrl(*motors)
    for i in range(ctrl.shape[0]):
        sim_ctrl[i] = ctrl[i]
    return True


def knife_tip(knife_pos, knife_rot, point_k, out) -> None:
    """out = x + K point_k: the knife's point in the world (K row by row, a fixed order)."""
    for i in range(3):
        out[i] = knife_pos[i] + ((0.0 + knife_rot[i, 0] * point_k[0]) + knife_rot[i, 1] * point_k[1]
                                 + knife_rot[i, 2] * point_k[2])


def board_gap(m, d, board, knife_geoms, fromto) -> float:
    """The least distance of the knife's geoms to the board [m] (MuJoCo's mj_geomDistance up to
    0.5 m on the simulation's addresses m, d), the first least one as Python's `min` takes it."""
    gap = 0.0
    for i in range(knife_geoms.shape[0]):
        dist = mj_geomDistance(m, d, board, knife_geoms[i], 0.5, fromto)
        if i == 0 or dist < gap:
            gap = dist
    return gap


def record_tick(k, time, phase, knife_pos, knife_rot, palm_pos, palm_rot9, point_k, tactile, th_slot, sat, m, d, board,
             knife_geoms, fromto, spec, pre_step, log_t, log_phase, log_knife_pos, log_knife_rot, log_palm_pos,
             log_palm_rot, log_tip, log_link_force, log_thumb_normal, log_saturated, log_board_gap):
    """The end of a tick before its step: the simulation's state (`spec`) into `pre_step`
    (mj_getState, for `snapshot`), and row k of the log (`grasp_log_row`)."""
    mj_getState(m, d, pre_step, spec)
    grasp_log_row(k, time, phase, knife_pos, knife_rot, palm_pos, palm_rot9, point_k, tactile, th_slot, sat, m, d,
                  board, knife_geoms, fromto, log_t, log_phase, log_knife_pos, log_knife_rot, log_palm_pos,
                  log_palm_rot, log_tip, log_link_force, log_thumb_normal, log_saturated, log_board_gap)


def grasp_log_row(k, time, phase, knife_pos, knife_rot, palm_pos, palm_rot9, point_k, tactile, th_slot, sat, m, d,
                  board, knife_geoms, fromto, log_t, log_phase, log_knife_pos, log_knife_rot, log_palm_pos,
                  log_palm_rot, log_tip, log_link_force, log_thumb_normal, log_saturated, log_board_gap):
    """Row k of the phase-2 log: the time and phase, the sensed knife pose and point, the palm's
    pose (the robot model's), the links' tactile normal forces, the thumb's, whether a motor
    saturated, the knife's distance to the board (truth: `board_gap`)."""
    log_t[k] = time
    log_phase[k] = phase
    for i in range(3):
        log_knife_pos[k, i] = knife_pos[i]
        log_palm_pos[k, i] = palm_pos[i]
        for j in range(3):
            log_knife_rot[k, i, j] = knife_rot[i, j]
            log_palm_rot[k, i, j] = palm_rot9[3 * i + j]
    knife_tip(knife_pos, knife_rot, point_k, log_tip[k])
    for i in range(tactile.shape[0]):
        log_link_force[k, i] = tactile[i]
    log_thumb_normal[k] = tactile[th_slot]
    saturated = False
    for i in range(sat.shape[0]):
        saturated = saturated or sat[i]
    log_saturated[k] = saturated
    log_board_gap[k] = board_gap(m, d, board, knife_geoms, fromto)


__all__ = ["CARRIED", "board_gap", "carried_command", "carried_pinch_tick", "grasp_log_row", "knife_tip", "record_tick"]
