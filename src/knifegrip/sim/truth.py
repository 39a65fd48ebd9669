"""Ground truth read from the simulation for logging and metrics, never for control.

The controllers see only `knifegrip.control.sensing`; the episode's judge may look at
everything. Keeping the two apart is what makes the reported success honest.
"""

from __future__ import annotations

import mujoco
import numpy as np

from knifegrip import jit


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
        self._group_of: list[int] = self._group.tolist()
        self._knife_geom: list[bool] = (model.geom_bodyid == knife_body).tolist()
        self.hand_geoms: set[int] = set()
        # the compiled contact loop (knifegrip.jit, the same numbers), for elliptic cones only
        self._kernel = jit.kernel("truth") if jit.enabled() and model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC else None
        self._knife_table = np.array(self._knife_geom, dtype=bool)
        self._others = np.zeros(0, dtype=np.int64)

    def forces(self, data: mujoco.MjData) -> np.ndarray:
        """(4, 3) world force on the knife from each group [N]; `hand_geoms` lists the other links touching."""
        self.hand_geoms = set()
        if not data.ncon:
            return np.zeros((4, 3))
        contacts = data.contact
        if self._kernel is not None:
            sums = np.zeros((4, 3))
            if len(self._others) < data.ncon:
                self._others = np.zeros(data.ncon, dtype=np.int64)
            k = self._kernel(contacts.geom, contacts.frame, data.efc_force, contacts.efc_address, contacts.dim,
                             self._group, self._knife_table, sums, self._others)
            if k:
                self.hand_geoms = set(self._others[:k].tolist())
            return sums
        group_of, knife = self._group_of, self._knife_geom
        frames = None
        w = self._wrench
        sums = [[0.0, 0.0, 0.0] for _ in range(4)]  # Python floats: the same additions as numpy rows
        for i, (g1, g2) in enumerate(contacts.geom.tolist()):
            if knife[g2] and group_of[g1] >= 0:
                group, sign, other = group_of[g1], 1.0, g1
            elif knife[g1] and group_of[g2] >= 0:
                group, sign, other = group_of[g2], -1.0, g2
            else:
                continue
            if frames is None:
                frames = contacts.frame
            mujoco.mj_contactForce(self._model, data, i, w)
            # The contact force acts from geom1 on geom2, in the contact frame.
            fx, fy, fz = (frames[i].reshape(3, 3).T @ w[:3]).tolist()
            acc = sums[group]
            acc[0] += sign * fx
            acc[1] += sign * fy
            acc[2] += sign * fz
            if group == 3:
                self.hand_geoms.add(other)
        return np.array(sums)


__all__ = ["ContactTruth"]
