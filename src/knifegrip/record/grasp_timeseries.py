"""Phase 1 and phase 2 in one time series: the pivot's `EpisodeLog` followed by the rows of
phase 2's `GraspLog`, in one `EpisodeLog` (what `timeseries.npz` holds for ``phases = "all"``).

Phase-2 rows fill the fields phase 2 logs: t, phase, c (knife centre of mass), R, tip,
palm_pos, thumb_normal, saturated and the contact flags (thumb, index, palm from the per-link
normal forces; board from the knife-board distance); the rest stay NaN ("not applicable").
Two fields are added for the whole episode: ``link_force`` (normal force of the knife on each
hand link, NaN in phase-1 rows, which do not log it) and ``board_gap``. The hand links'
names go into the meta entry ``link_names``.
"""

from __future__ import annotations

import numpy as np

from knifegrip.record.episode_log import TIMESERIES_FIELDS, EpisodeLog, FieldSpec
from knifegrip.record.grasp_links import CONTACT_N
from knifegrip.record.grasp_log import GraspLog


def merged_fields(n_links: int) -> dict[str, FieldSpec]:
    return {**TIMESERIES_FIELDS,
            "link_force": FieldSpec((n_links,), "float64", "N",
                                    "normal force of the knife on each hand link (meta link_names); phase 2 only"),
            "board_gap": FieldSpec((), "float64", "m", "smallest knife-board distance; phase 2 only")}


def merge_logs(pivot_log: EpisodeLog, grasp_log: GraspLog, link_names: list[str], com_k: np.ndarray) -> EpisodeLog:
    """One log of both phases (the inputs are left unchanged)."""
    n1, n2 = pivot_log.n, grasp_log.n
    names = tuple(pivot_log.phase_names) + tuple(grasp_log.phase_names)
    out = EpisodeLog(max(n1 + n2, 1), phase_names=names, fields=merged_fields(len(link_names)))
    for name in pivot_log.fields:
        out[name][:n1] = pivot_log[name][:n1]
    g = slice(n1, n1 + n2)
    out.t[g] = grasp_log.t[:n2]
    out.phase[g] = grasp_log.phase[:n2] + len(pivot_log.phase_names)
    rot = grasp_log.knife_rot[:n2]
    out.R[g] = rot
    out.c[g] = grasp_log.knife_pos[:n2] + rot @ np.asarray(com_k, float)
    out.tip[g] = grasp_log.tip[:n2]
    out.palm_pos[g] = grasp_log.palm_pos[:n2]
    out.thumb_normal[g] = grasp_log.thumb_normal[:n2]
    out.saturated[g] = grasp_log.saturated[:n2]
    force = grasp_log.link_force[:n2]
    out["link_force"][g] = force
    out["board_gap"][g] = grasp_log.board_gap[:n2]
    slot = {n: k for k, n in enumerate(link_names)}
    touching = force > CONTACT_N
    out.thumb_contact[g] = touching[:, slot["rh_C_thdistal"]]
    out.index_contact[g] = touching[:, slot["rh_C_ffdistal"]]
    out.palm_contact[g] = touching[:, [k for n, k in slot.items() if "palm" in n]].any(axis=1)
    out.board_contact[g] = grasp_log.board_gap[:n2] <= 0.0
    out.n = n1 + n2
    return out


__all__ = ["merge_logs", "merged_fields"]
