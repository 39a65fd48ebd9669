"""Ground truth read from the simulation for logging and metrics, never for control.

The controllers see only `knifegrip.control.sensing`; the episode's judge may look at
everything. Keeping the two apart is what makes the reported success honest.
"""

from __future__ import annotations

import mujoco
import numpy as np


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
        self._wrench = np.zeros(6)
        self.hand_geoms: set[int] = set()

    def forces(self, data: mujoco.MjData) -> np.ndarray:
        """(4, 3) world force on the knife from each group [N]; `hand_geoms` lists the other links touching."""
        out = np.zeros((4, 3))
        self.hand_geoms = set()
        body = self._model.geom_bodyid
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if body[g2] == self._knife and self._group[g1] >= 0:
                group, sign, other = self._group[g1], 1.0, g1
            elif body[g1] == self._knife and self._group[g2] >= 0:
                group, sign, other = self._group[g2], -1.0, g2
            else:
                continue
            mujoco.mj_contactForce(self._model, data, i, self._wrench)
            # The contact force acts from geom1 on geom2, in the contact frame.
            out[group] += sign * (c.frame.reshape(3, 3).T @ self._wrench[:3])
            if group == 3:
                self.hand_geoms.add(other)
        return out


__all__ = ["ContactTruth"]
