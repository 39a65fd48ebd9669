"""Stop-on-contact closing of fingers 3-5 around the handle (paper III-A).

Each finger closes its flexion joints one after the other, from the palm outwards (J3, then
J2 with J1 coupled to it; the little finger then its metacarpal J5). The moving joint's target
advances at `speed`; the joint stops as soon as one of its descendant links senses the knife
(tactile normal force > `touch`), it reaches its limit, or it is blocked (its target
runs `stall` ahead of it); a joint closes only after the one that carries it has stopped, and
only while none of its own descendant links touches. A joint stopped by contact is held `squeeze / kp`
past the angle it stopped at (it presses with about `squeeze` [N m]); with `force_law` its target
then moves by `press_gain` (press_force − F) per second, F the normal force on its links, so it
presses its links with `press_force` on average. Joints stopped at a limit or a block keep their
position. The closer only produces joint targets; the hand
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
    force_law: bool = False
    """After contact a joint's target integrates the force error of its links (below). Off by
    default: on the chef it did not remove the chatter (decisions.md, phase 2)."""
    press_force: float = 0.3
    """Normal force on its links that a joint stopped by contact regulates to [N]."""
    press_gain: float = 0.01
    """Rate of its target per newton of force error [rad/(s N)]."""


class WrapCloser:
    """Joint targets of the closing fingers, tick by tick."""

    def __init__(self, fingers: dict[str, list[WrapJoint]], start_q: np.ndarray, settings: WrapSettings = WrapSettings()) -> None:
        self.fingers = fingers
        self.settings = settings
        self.targets = {j.column: float(start_q[j.column]) for joints in fingers.values() for j in joints}
        self._stage = {f: 0 for f in fingers}
        self.stop_reason: dict[str, list[str]] = {f: [] for f in fingers}
        self._last: float | None = None
        self.pressing: set[int] = set()
        """Columns of the joints stopped by contact (under the force law)."""

    def longest_close(self) -> float:
        """The time the closing is allowed [s]: the slowest finger's joints one after the other,
        each from its target now through its whole travel to its limit at `speed`, and a further
        `stall` at that speed for its lag behind its target (a joint still closing lags by less)."""
        s = self.settings
        return max((sum(max(j.upper - self.targets[j.column], 0.0) + s.stall for j in joints) / s.speed
                    for joints in self.fingers.values()), default=0.0)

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
        if self.pressing:
            for joints in self.fingers.values():
                for j in joints:
                    if j.column in self.pressing:
                        error = s.press_force - float(reading.tactile_normal_force[list(j.descendant_slots)].sum())
                        self.targets[j.column] = min(self.targets[j.column] + s.press_gain * error * dt, j.upper)
        force = None  # the links' normal forces as Python floats, read once if a joint is moving
        for finger, joints in self.fingers.items():
            k = self._stage[finger]
            if k >= len(joints):
                continue
            joint = joints[k]
            q = float(reading.hand_q[joint.column])
            if force is None:
                force = reading.tactile_normal_force.tolist()
            if any(force[slot] > s.touch for slot in joint.descendant_slots):
                self.targets[joint.column] = min(q + s.squeeze / s.kp, joint.upper)
                self.stop_reason[finger].append("contact")
                if s.force_law:
                    self.pressing.add(joint.column)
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
