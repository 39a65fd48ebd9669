"""Ground truth read from the simulation for logging and metrics, never for control.

The controllers see only `knifegrip.control.sensing`; the episode's judge may look at
everything. Keeping the two apart is what makes the reported success honest. Both sum the
contacts with the same loop (`knifegrip.world.contact_sums`).
"""

from __future__ import annotations

import mujoco
import numpy as np

from knifegrip import jit
from knifegrip.world.contact_sums import ON_KNIFE, SUM_COLUMNS, contact_frame_forces, contact_sums


_HAND = 3
"""The row of `ContactTruth.GROUPS` whose geoms `ContactTruth.hand_geoms` lists ("hand")."""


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
        self._kernel = jit.compiled(contact_sums)
        self._sums = np.zeros((len(self.GROUPS), SUM_COLUMNS))
        self._knife_table = model.geom_bodyid == knife_body
        self._others = np.zeros(0, dtype=np.int64)

    def forces(self, data: mujoco.MjData) -> np.ndarray:
        """(4, 3) world force on the knife from each group [N]; `hand_geoms` lists the other links touching."""
        self.hand_geoms = set()
        if not data.ncon:
            return np.zeros((len(self.GROUPS), 3))
        contacts = data.contact
        if len(self._others) < data.ncon:
            self._others = np.zeros(data.ncon, dtype=np.int64)
        k = self._kernel(contacts.geom, contacts.frame, contacts.pos,
                         *contact_frame_forces(self._model, data, self._elliptic, contacts), self._group,
                         self._knife_table, ON_KNIFE, self._sums, _HAND, self._others)
        if k:
            self.hand_geoms = set(self._others[:k].tolist())
        return self._sums[:, :3].copy()


__all__ = ["ContactTruth"]
