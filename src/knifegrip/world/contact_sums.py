"""The contact forces on the knife, summed geom by geom: the one loop over MuJoCo's contacts.

Two readers need the same sums of `mjData.contact`: the sensing boundary (the tactile pads feel
the force the knife puts on each hand link, `knifegrip.control.sensing`) and the judge's ground
truth (the force the board and the hand put on the knife, `knifegrip.record.truth`). Both call
`contact_sums` on the contacts' own-frame forces of `contact_frame_forces`; only the sign of
the sum (on the knife or on the geom) and what they keep of it differ.

The functions are plain Python over numpy arrays with a fixed order of operations, so that
`knifegrip.jit.compiled` runs them compiled with the same bits.
"""

from __future__ import annotations

import mujoco
import numpy as np

ON_KNIFE = 1.0
"""`contact_sums`'s `toward`: sum the force each geom puts on the knife."""
ON_GEOM = -1.0
"""`contact_sums`'s `toward`: sum the force the knife puts on each geom."""
SUM_COLUMNS = 8
"""Columns of a row of `contact_sums`: force (3) [N], normal force [N], normal force times the
contact point (3) [N m], touched (1.0 once a contact was summed into the row)."""


def contact_frame_forces(model: mujoco.MjModel, data: mujoco.MjData, elliptic: bool, contacts=None) -> tuple:
    """(forces, address, dim): contact i's force in its own frame is forces[address[i]:][:dim[i]]
    (normal first; zero where address < 0). On elliptic cones these are the efc forces as they
    are (what mj_contactForce returns there); on other cones mj_contactForce's, one call a contact.
    `contacts`: `data.contact` if the caller has it already."""
    contacts = data.contact if contacts is None else contacts
    if elliptic:
        return data.efc_force, contacts.efc_address, contacts.dim
    n = data.ncon
    forces, w = np.zeros(3 * n), np.zeros(6)
    for i in range(n):
        mujoco.mj_contactForce(model, data, i, w)
        forces[3 * i:3 * i + 3] = w[:3]
    return forces, np.arange(0, 3 * n, 3, dtype=np.int32), np.full(n, 3, dtype=np.int32)


def contact_force(frame9, efc_force, adr, dim, w) -> float:
    """A contact's force in world axes into w (frame^T f, f its own-frame force: normal, then
    the two tangential components when dim > 1) and its normal force returned [N]."""
    f0 = f1 = f2 = 0.0
    if adr >= 0:
        f0 = efc_force[adr]
        if dim > 1:
            f1 = efc_force[adr + 1]
            f2 = efc_force[adr + 2]
    for j in range(3):
        w[j] = frame9[j] * f0 + frame9[3 + j] * f1 + frame9[6 + j] * f2
    return f0


def contact_sums(geom, frame, pos, efc_force, efc_adr, dim, row_of, knife, toward, sums, other_row, others) -> int:
    """Sum the contacts between the knife and the geoms that have a row, in contact order.

    Args:
        geom, frame, pos: `mjData.contact`'s geom pairs, frames (row-major 9) and points [m].
        efc_force, efc_adr, dim: the contacts' own-frame forces (`contact_frame_forces`).
        row_of: (ngeom,) the row of `sums` each geom adds to, -1 for none.
        knife: (ngeom,) whether a geom belongs to the knife.
        toward: `ON_KNIFE` or `ON_GEOM`, whose force columns 0-2 sum.
        sums: (rows, `SUM_COLUMNS`) zeroed, then filled: force [N] (world), normal force [N],
            normal force times the contact point [N m], 1.0 when touched.
        other_row: the row whose geoms are listed into `others` (-1: none).
        others: the geom of each contact summed into `other_row`, in contact order, repeats kept.

    Returns:
        How many entries of `others` were written.
    """
    w = np.zeros(3)
    for r in range(sums.shape[0]):
        for j in range(8):
            sums[r, j] = 0.0
    k = 0
    for i in range(geom.shape[0]):
        g1, g2 = geom[i, 0], geom[i, 1]
        r1, r2 = row_of[g1], row_of[g2]
        if r1 >= 0 and knife[g2]:  # the contact force acts from geom1 on geom2
            row, sign, other = r1, toward, g1
        elif r2 >= 0 and knife[g1]:
            row, sign, other = r2, -toward, g2
        else:
            continue
        f_n = contact_force(frame[i], efc_force, efc_adr[i], dim[i], w)
        sums[row, 0] += sign * w[0]
        sums[row, 1] += sign * w[1]
        sums[row, 2] += sign * w[2]
        sums[row, 3] += f_n
        sums[row, 4] += f_n * pos[i, 0]
        sums[row, 5] += f_n * pos[i, 1]
        sums[row, 6] += f_n * pos[i, 2]
        sums[row, 7] = 1.0
        if row == other_row:
            others[k] = other
            k += 1
    return k


__all__ = ["ON_GEOM", "ON_KNIFE", "SUM_COLUMNS", "contact_force", "contact_frame_forces", "contact_sums"]
