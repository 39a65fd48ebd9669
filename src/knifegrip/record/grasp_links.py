"""Which hand links hold the knife, and whether they make a power grasp (issue 4).

Read from the per-link tactile normal forces of phase 2's log (`GraspLog.link_force`): the
phases ask it (the seat and the grasp's type depend on it) and the metrics report it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

CONTACT_N = 0.01
"""A hand link touches the knife when its normal force exceeds this [N]."""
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


def links_touching(link_force: np.ndarray, names: Sequence[str]) -> list[str]:
    """The links whose normal force in one row of `GraspLog.link_force` (n_links,) [N] exceeds
    `CONTACT_N`; `names`: the links, in its columns' order."""
    return [names[k] for k in np.flatnonzero(link_force > CONTACT_N)]


def links_holding(link_force: np.ndarray, names: Sequence[str], share: float = 0.25) -> list[str]:
    """The links touching the knife on at least `share` of the rows of `link_force` (ticks,
    n_links) [N]: wrapped links chatter (in contact on alternate ticks), so one tick's contacts
    undercount them."""
    if not len(link_force):
        return []
    touching = (link_force > CONTACT_N).mean(axis=0)
    return [names[k] for k in np.flatnonzero(touching >= share)]


def power_grasp_shape(links: list[str]) -> tuple[bool, str]:
    """Whether `links` make issue 4's power grasp: the palm and at least four digits, the thumb
    among them, on the handle; and a one-line description."""
    palm = any(n in PALM_LINKS for n in links)
    digits = sorted({n[5:7] for n in links if n not in PALM_LINKS and n[5:7] in DIGITS}, key=DIGITS.index)
    ok = palm and "th" in digits and len(digits) >= 4
    return ok, f"{'palm' if palm else 'no palm'} and {len(digits)} digits ({' '.join(digits) or 'none'})"


__all__ = ["CONTACT_N", "DIGITS", "HOLDING_TICKS", "LEFT_HAND_TICKS", "PALM_LINKS", "links_holding", "links_touching",
           "power_grasp_shape"]
