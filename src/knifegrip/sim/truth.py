"""Ground truth read from the simulation for logging and metrics, never for control.

The controllers see only `knifegrip.control.sensing`; the episode's judge may look at
everything. Keeping the two apart is what makes the reported success honest.
"""

from __future__ import annotations

import mujoco
import numpy as np

from knifegrip import jit
from knifegrip.control.sensing import contact_force, contact_frame_forces


class ContactTruth:
    """Net contact force on the knife from the board, the thumb tip, the index tip, the rest of the hand."""

    GROUPS = ("board", "thumb", "index", "hand")

    def __init__(self, model: mujoco.MjModel, knife_body: int) -> None:
        self._model = model
        self._knife = knife_body
        self._group = np.full(model.ngeom, -1, dtype=int)
        self._group[model.geom("board_surface").id] = 0
        for g in range(model.ngeom):
            name = model.geom(g).name
            if name.startswith("rh_C_"):
                self._group[g] = 1 if name == "rh_C_thdistal" else 2 if name == "rh_C_ffdistal" else 3
        self.hand_geoms: set[int] = set()
        self._elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self._kernel = jit.compiled(_group_sums)
        self._knife_table = model.geom_bodyid == knife_body
        self._others = np.zeros(0, dtype=np.int64)

    def forces(self, data: mujoco.MjData) -> np.ndarray:
        """(4, 3) world force on the knife from each group [N]; `hand_geoms` lists the other links touching."""
        self.hand_geoms = set()
        sums = np.zeros((4, 3))
        if not data.ncon:
            return sums
        contacts = data.contact
        if len(self._others) < data.ncon:
            self._others = np.zeros(data.ncon, dtype=np.int64)
        k = self._kernel(contacts.geom, contacts.frame, *contact_frame_forces(self._model, data, self._elliptic, contacts),
                         self._group, self._knife_table, sums, self._others)
        if k:
            self.hand_geoms = set(self._others[:k].tolist())
        return sums


def _group_sums(geom, frame, efc_force, efc_adr, dim, group_of, knife, sums, others) -> int:
    """sums[group] += the force on the knife of each contact with a grouped geom, in contact
    order; the other links' geoms touching it into others[:k] (k returned, repeats kept)."""
    w = np.zeros(3)
    k = 0
    for i in range(geom.shape[0]):
        g1, g2 = geom[i, 0], geom[i, 1]
        if knife[g2] and group_of[g1] >= 0:
            group, sign, other = group_of[g1], 1.0, g1
        elif knife[g1] and group_of[g2] >= 0:
            group, sign, other = group_of[g2], -1.0, g2
        else:
            continue
        contact_force(frame[i], efc_force, efc_adr[i], dim[i], w)  # from geom1 on geom2
        sums[group, 0] += sign * w[0]
        sums[group, 1] += sign * w[1]
        sums[group, 2] += sign * w[2]
        if group == 3:
            others[k] = other
            k += 1
    return k


__all__ = ["ContactTruth"]
