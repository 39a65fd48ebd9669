"""Metrics of phase 2, from what it left: its log (`GraspLog`) and its phases' notes (`GraspNotes`).

The knife's motion relative to the board and its drift in the palm are the one implementation of
each (`knifegrip.geometry.motion`), the one the phases check with while they run.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from knifegrip import jit
from knifegrip.geometry.motion import drift, in_frame, probe_motion, probe_points, relative_angle_deg
from knifegrip.record.grasp_links import CONTACT_N, DIGITS, links_touching
from knifegrip.record.grasp_log import GraspLog, GraspNotes

STILL_PHASES = ("wrap", "release", "reorient", "enclose", "tighten", "palm_seat", "rewrap")
"""The phases in which the knife must stay still relative to the board (issue 4, phases 1-5),
each measured from its own start; the cage turns the knife with the hand about its point on
purpose, so there the point's slip on the board is what counts."""
DRIFT_SAMPLES = 400
"""About how many rows of a phase its drift in the palm is measured on."""


def motion_vs_board(log: GraspLog, rows: np.ndarray, probes: np.ndarray,
                    end: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[float, float]:
    """Largest displacement of the probes [m] and rotation [deg] of the knife over `rows`,
    relative to the first row (the board is fixed in the world), every row counted; `end`: the
    sensed (position, rotation) the phase ended on, which no row holds (a row is written before
    its tick's step, so the reading a phase is judged on at its end is not one of its rows)."""
    if not len(rows):
        return 0.0, 0.0
    i0 = rows[0]
    start_rot = log.knife_rot[i0]
    start = probe_points(log.knife_pos[i0], start_rot, probes)
    angle, turn = jit.compiled(relative_angle_deg), np.empty((3, 3))
    poses = [(log.knife_pos[i], log.knife_rot[i]) for i in rows] + ([end] if end is not None else [])
    moved = turned = 0.0
    for pos, rot in poses:
        moved = max(moved, probe_motion(pos, rot, probes, start))
        turned = max(turned, angle(rot, start_rot, turn))
    return moved, turned


def drift_vs_palm(log: GraspLog, rows: np.ndarray) -> tuple[float, float]:
    """Largest drift [m, deg] of the knife in the palm over `rows` (about `DRIFT_SAMPLES` of
    them), from its pose in the palm at the first row."""
    if not len(rows):
        return 0.0, 0.0
    i0 = rows[0]
    ref_pos, ref_rot = np.empty(3), np.empty((3, 3))
    in_frame(log.palm_pos[i0], log.palm_rot[i0].reshape(9), log.knife_pos[i0], log.knife_rot[i0], ref_pos, ref_rot)
    measure = jit.compiled(drift)
    moved = turned = 0.0
    for i in rows[:: max(1, len(rows) // DRIFT_SAMPLES)]:
        m, d = measure(log.palm_pos[i], log.palm_rot[i].reshape(9), log.knife_pos[i], log.knife_rot[i], ref_pos, ref_rot)
        moved, turned = max(moved, m), max(turned, d)
    return moved, turned


def grasp_metrics(log: GraspLog, probes: np.ndarray, notes: GraspNotes, warnings_now: int) -> dict:
    """Phase 2's metrics (plain data; the report's ``phase2`` entry).

    Args:
        log: the phases' log, `phase_end_knife` included.
        probes: the knife's point and butt, knife frame (2, 3) [m]: where its motion relative to
            the board is measured.
        notes: what the phases noted.
        warnings_now: MuJoCo's warning count at the end of phase 2.
    """
    names = log.link_names
    out: dict = {}
    worst_m = worst_deg = 0.0
    for name in STILL_PHASES:  # attempts count, undone or not
        m, d = motion_vs_board(log, log.rows(name), probes, log.phase_end_knife.get(name))
        out[f"{name}_knife_motion_m"], out[f"{name}_knife_motion_deg"] = m, d
        worst_m, worst_deg = max(worst_m, m), max(worst_deg, d)
    cage = log.rows("cage")
    if len(cage):
        out["cage_point_slip_m"] = float(np.max(np.linalg.norm(log.tip[cage] - log.tip[cage[0]], axis=1)))
        out["cage_knife_vs_palm_m"], out["cage_knife_vs_palm_deg"] = drift_vs_palm(log, cage)
        out["cage"] = notes.cage
    out["phase2_knife_motion_m"], out["phase2_knife_motion_deg"] = worst_m, worst_deg
    if notes.seat is not None:  # the palm seat and rewrap ran (fallback route)
        out["seat"] = notes.seat
    wrap = log.rows("wrap")
    if len(wrap):
        out["wrap_links"] = links_touching(log.link_force[wrap[-1]], names)
    grasp = np.concatenate([log.rows(name) for name in ("enclose", "tighten", "palm_seat", "rewrap")])
    if len(grasp):  # issue 4: the links touching at the end of phase 5 (the grasp formed)
        out["power_grasp_links"] = links_touching(log.link_force[int(grasp.max())], names)
    if notes.grasp_shape is not None:
        out["grasp_shape"] = notes.grasp_shape[1]
    out["grasp_route"] = notes.grasp_route
    for name in ("lift", "present", "hold_present"):
        rows = log.rows(name)
        if len(rows):
            out[f"{name}_drift_m"], out[f"{name}_drift_deg"] = drift_vs_palm(log, rows)
    lift = log.rows("lift")
    if len(lift):
        out["lift_height_m"] = float(log.board_gap[lift[-1]])
        out["lift_links"] = links_touching(log.link_force[lift[-1]], names)
    hold = log.rows("hold_present")
    if len(hold):
        out["hold_drift_m"], out["hold_drift_deg"] = out["hold_present_drift_m"], out["hold_present_drift_deg"]
        out["hold_links"] = links_touching(log.link_force[hold[-1]], names)
        out["hold_link_force_N"] = {names[k]: float(log.link_force[hold[-1], k])
                                    for k in np.flatnonzero(log.link_force[hold[-1]] > CONTACT_N)}
        out["min_board_gap_m"] = float(log.board_gap[hold].min())
    if notes.present_turn is not None:
        out["present_turn"] = notes.present_turn
    if notes.present_error is not None:
        out["present_pose_error_deg"] = max(notes.present_error.values())
        out["present_pose_errors_deg"] = notes.present_error
    if log.n:
        out["fingers_touching_at_end"] = _fingers(links_touching(log.link_force[log.n - 1], names))
        out["saturated_fraction"] = float(np.mean(log.saturated[: log.n]))
    # below phase 1's count only if MuJoCo reset the data on a diverged step (counters cleared)
    start = notes.warnings_at_start
    out["phase2_mujoco_warnings"] = warnings_now - start if warnings_now >= start else warnings_now
    out["phase2_warned_in"] = notes.first_warned_phase
    return out


def _fingers(links: Sequence[str]) -> list[str]:
    """The digits (and "palm") among `links`, sorted."""
    return sorted({n[5:7] for n in links if n[5:7] in DIGITS} | ({"palm"} if any("palm" in n for n in links) else set()))


__all__ = ["DRIFT_SAMPLES", "STILL_PHASES", "drift_vs_palm", "grasp_metrics", "motion_vs_board"]
