"""Stop-on-contact closing of fingers 3-5 around the handle (paper III-A).

Each finger closes its flexion joints one after the other, from the palm outwards (J3, then
J2 with J1 coupled to it; the little finger then its metacarpal J5). The moving joint's target
advances at `speed`; the joint stops as soon as one of its descendant links senses the knife
(tactile normal force > `touch`), it reaches its limit, or it is blocked (its target
runs `stall` ahead of it); a joint closes only after the one that carries it has stopped, and
only while none of its own descendant links touches. A stopped joint is held `squeeze / kp` past the angle it stopped at, so it
presses with about `squeeze` [N m]. The closer only produces joint targets; the hand
controller holds them (PD plus bias compensation). It reads a `Reading` and nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from knifegrip.control.sensing import Reading


@dataclass(frozen=True)
class WrapJoint:
    """One closing joint: its column in the hand vector, its follower's, the links it carries."""

    column: int
    follower: int | None
    """Column of a joint coupled 1:1 to this one (J1 follows J2), or None."""
    upper: float
    """Upper limit of the joint [rad]."""
    descendant_slots: tuple[int, ...]
    """Tactile slots of the links this joint moves."""


@dataclass(frozen=True)
class WrapSettings:
    speed: float = 0.3
    """Closing speed of a joint's target [rad/s]."""
    touch: float = 0.05
    """Tactile normal force that stops a joint [N]."""
    squeeze: float = 0.03
    """Torque a stopped joint keeps pressing with [N m]."""
    kp: float = 2.0
    """Joint stiffness of the hand controller that holds the targets [N m/rad]."""
    limit_margin: float = 0.02
    """A joint this close to its upper limit has reached it [rad]."""
    stall: float = 0.3
    """A joint lagging its target by this much is blocked (by a link other than the knife's,
    or a fixed neighbour) and stops where it is [rad]."""


class WrapCloser:
    """Joint targets of the closing fingers, tick by tick."""

    def __init__(self, fingers: dict[str, list[WrapJoint]], start_q: np.ndarray, settings: WrapSettings = WrapSettings()) -> None:
        self.fingers = fingers
        self.settings = settings
        self.targets = {j.column: float(start_q[j.column]) for joints in fingers.values() for j in joints}
        self._stage = {f: 0 for f in fingers}
        self.stop_reason: dict[str, list[str]] = {f: [] for f in fingers}
        self._last: float | None = None

    @property
    def done(self) -> bool:
        """Every joint of every finger has stopped."""
        return all(self._stage[f] >= len(j) for f, j in self.fingers.items())

    def update(self, reading: Reading) -> dict[int, float]:
        """Advance the moving joints and return every closing joint's target (column -> rad),
        followers included."""
        s = self.settings
        dt = 0.0 if self._last is None else reading.time - self._last
        self._last = reading.time
        touching = reading.tactile_normal_force > s.touch
        for finger, joints in self.fingers.items():
            k = self._stage[finger]
            if k >= len(joints):
                continue
            joint = joints[k]
            q = float(reading.hand_q[joint.column])
            if any(touching[list(joint.descendant_slots)]):
                self.targets[joint.column] = min(q + s.squeeze / s.kp, joint.upper)
                self.stop_reason[finger].append("contact")
                self._stage[finger] = k + 1
            elif q >= joint.upper - s.limit_margin:
                self.targets[joint.column] = joint.upper
                self.stop_reason[finger].append("limit")
                self._stage[finger] = k + 1
            elif self.targets[joint.column] - q > s.stall:
                self.targets[joint.column] = q + s.squeeze / s.kp
                self.stop_reason[finger].append("blocked")
                self._stage[finger] = k + 1
            else:
                self.targets[joint.column] = min(self.targets[joint.column] + s.speed * dt, joint.upper)
        out = dict(self.targets)
        for joints in self.fingers.values():
            for j in joints:
                if j.follower is not None:
                    out[j.follower] = out[j.column]
        return out


__all__ = ["WrapCloser", "WrapJoint", "WrapSettings"]
