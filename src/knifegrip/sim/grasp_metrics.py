"""Metrics of phase 2 from its ground-truth log (`GraspLog`)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from knifegrip.world.scene import warning_count


CONTACT_N = 0.01
"""A hand link touches the knife when its normal force exceeds this [N]."""


def _angle_deg(R: np.ndarray) -> float:
    return float(np.degrees(np.linalg.norm(Rotation.from_matrix(R).as_rotvec())))


def _motion_vs_board(log, rows: np.ndarray, probes: np.ndarray, end=None) -> tuple[float, float]:
    """Largest displacement of the probes [m] and rotation [deg] of the knife over `rows`,
    relative to the first row (the board is fixed in the world), every row counted; `end`: the
    sensed (position, rotation) the phase ended on, which no row holds (a row is written before
    its tick's step, so the reading a phase is judged on at its end is not one of its rows)."""
    if not len(rows):
        return 0.0, 0.0
    i0 = rows[0]
    pos, rot = log.knife_pos[rows], log.knife_rot[rows]
    if end is not None:
        pos, rot = np.concatenate([pos, end[0][None]]), np.concatenate([rot, end[1][None]])
    start = log.knife_pos[i0] + probes @ log.knife_rot[i0].T
    points = pos[:, None, :] + np.einsum("pj,nij->npi", probes, rot)
    moved = float(np.max(np.linalg.norm(points - start, axis=2)))
    turned = float(np.degrees(np.max(Rotation.from_matrix(rot @ log.knife_rot[i0].T).magnitude())))
    return moved, turned


def _in_palm(log, i: int) -> tuple[np.ndarray, np.ndarray]:
    R = log.palm_rot[i]
    return R.T @ (log.knife_pos[i] - log.palm_pos[i]), R.T @ log.knife_rot[i]


def _drift_vs_palm(log, rows: np.ndarray) -> tuple[float, float]:
    if not len(rows):
        return 0.0, 0.0
    p0, R0 = _in_palm(log, rows[0])
    moved = turned = 0.0
    for i in rows[:: max(1, len(rows) // 400)]:
        p, R = _in_palm(log, i)
        moved, turned = max(moved, float(np.linalg.norm(p - p0))), max(turned, _angle_deg(R @ R0.T))
    return moved, turned


HOLDING_TICKS = 50
"""The grasp's links are those touching on a quarter of the phase's last 50 ticks (0.1 s)."""
LEFT_HAND_TICKS = 50
"""With no hand link touching the knife for this many ticks (0.1 s), it has left the hand:
wrapped links chatter, so one empty tick is not a loss."""

PALM_LINKS = ("rh_C_palm0", "rh_C_palm1", "rh_C_lfmetacarpal")
"""The palm's collision geoms. The Shadow Hand's palm is split at the little finger's
metacarpal joint (LFJ5, which cups the palm): `rh_C_lfmetacarpal` is the palm's ulnar edge, the
hypothenar, not a phalanx."""
DIGITS = ("th", "ff", "mf", "rf", "lf")


def links_touching(ep, row: int) -> list[str]:
    return [ep.names[k] for k in np.flatnonzero(ep.log.link_force[row] > CONTACT_N)]


def links_holding(ep, rows: np.ndarray, share: float = 0.25) -> list[str]:
    """The links touching the knife on at least `share` of the ticks `rows`: wrapped links
    chatter (in contact on alternate ticks), so one tick's contacts undercount them."""
    if not len(rows):
        return []
    touching = (ep.log.link_force[rows] > CONTACT_N).mean(axis=0)
    return [ep.names[k] for k in np.flatnonzero(touching >= share)]


def power_grasp_shape(links: list[str]) -> tuple[bool, str]:
    """Whether `links` make issue 4's power grasp: the palm and at least four digits, the thumb
    among them, on the handle; and a one-line description."""
    palm = any(n in PALM_LINKS for n in links)
    digits = sorted({n[5:7] for n in links if n not in PALM_LINKS and n[5:7] in DIGITS}, key=DIGITS.index)
    ok = palm and "th" in digits and len(digits) >= 4
    return ok, f"{'palm' if palm else 'no palm'} and {len(digits)} digits ({' '.join(digits) or 'none'})"


def grasp_metrics(ep, board_ref) -> dict:
    log = ep.log
    probes = ep.probes
    out: dict = {}
    # stillness relative to the board (issue 4, phases 1-5), each phase from its own start: wrap,
    # release, reorient and enclose (attempts count, undone or not) and tighten; the cage turns the knife
    # with the hand about its point on purpose: there the point's slip on the board is what counts
    worst_m = worst_deg = 0.0
    for name in ("wrap", "release", "reorient", "enclose", "tighten", "palm_seat", "rewrap"):
        m, d = _motion_vs_board(log, log.rows(name), probes, ep.phase_end_knife.get(name))
        out[f"{name}_knife_motion_m"], out[f"{name}_knife_motion_deg"] = m, d
        worst_m, worst_deg = max(worst_m, m), max(worst_deg, d)
    cage = log.rows("cage")
    if len(cage):
        out["cage_point_slip_m"] = float(np.max(np.linalg.norm(log.tip[cage] - log.tip[cage[0]], axis=1)))
        out["cage_knife_vs_palm_m"], out["cage_knife_vs_palm_deg"] = _drift_vs_palm(log, cage)
        out["cage"] = getattr(ep, "cage", None)
    out["phase2_knife_motion_m"], out["phase2_knife_motion_deg"] = worst_m, worst_deg
    if getattr(ep, "seat", None) is not None:  # the palm seat and rewrap ran (fallback route)
        out["seat"] = ep.seat
    wrap = log.rows("wrap")
    if len(wrap):
        out["wrap_links"] = links_touching(ep, wrap[-1])
    grasp = np.concatenate([log.rows(name) for name in ("enclose", "tighten", "palm_seat", "rewrap")])
    if len(grasp):  # issue 4: the links touching at the end of phase 5 (the grasp formed)
        out["power_grasp_links"] = links_touching(ep, int(grasp.max()))
    if getattr(ep, "grasp_shape", None) is not None:
        out["grasp_shape"] = ep.grasp_shape[1]
    out["grasp_route"] = getattr(ep, "grasp_route", "")
    for name in ("lift", "present", "hold_present"):
        rows = log.rows(name)
        if len(rows):
            out[f"{name}_drift_m"], out[f"{name}_drift_deg"] = _drift_vs_palm(log, rows)
    lift = log.rows("lift")
    if len(lift):
        out["lift_height_m"] = float(log.board_gap[lift[-1]])
        out["lift_links"] = links_touching(ep, lift[-1])
    hold = log.rows("hold_present")
    if len(hold):
        out["hold_drift_m"], out["hold_drift_deg"] = out["hold_present_drift_m"], out["hold_present_drift_deg"]
        out["hold_links"] = links_touching(ep, hold[-1])
        out["hold_link_force_N"] = {ep.names[k]: float(log.link_force[hold[-1], k])
                                    for k in np.flatnonzero(log.link_force[hold[-1]] > CONTACT_N)}
        out["min_board_gap_m"] = float(log.board_gap[hold].min())
    if hasattr(ep, "present_turn"):
        out["present_turn"] = ep.present_turn
    if hasattr(ep, "present_error"):
        out["present_pose_error_deg"] = max(ep.present_error.values())
        out["present_pose_errors_deg"] = ep.present_error
    if log.n:
        out["fingers_touching_at_end"] = sorted({n[5:7] for n in links_touching(ep, log.n - 1) if n[5:7] in
                                                 DIGITS} | ({"palm"} if any(
                                                     "palm" in n for n in links_touching(ep, log.n - 1)) else set()))
        out["saturated_fraction"] = float(np.mean(log.saturated[: log.n]))
    now = warning_count(ep.data)
    # below phase 1's count only if MuJoCo reset the data on a diverged step (counters cleared)
    out["phase2_mujoco_warnings"] = now - ep.warnings_at_start if now >= ep.warnings_at_start else now
    out["phase2_warned_in"] = ep.first_warned_phase
    return out


__all__ = ["CONTACT_N", "DIGITS", "PALM_LINKS", "grasp_metrics", "links_holding", "links_touching", "power_grasp_shape"]
