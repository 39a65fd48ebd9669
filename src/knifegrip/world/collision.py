"""Collision bit masks shared by every part of the scene.

MuJoCo lets two geoms collide when ``(contype1 & conaffinity2) or (contype2 & conaffinity1)``.
The robot never collides with itself through these bits (the Shadow Hand keeps its own explicit
finger-finger ``<pair>`` elements); everything the robot can touch carries both robot bits in
its ``conaffinity``.
"""

from __future__ import annotations

HAND_CONTYPE = 1
"""Shadow Hand collision geoms (the gymnasium model's own value)."""
HAND_CONAFFINITY = 0

ARM_CONTYPE = 2
"""UR10 link capsules and the F/T sensor housing."""
ARM_CONAFFINITY = 0

WORLD_CONTYPE = 1
"""Table, cutting board and knife: touched by the hand, the arm and each other."""
WORLD_CONAFFINITY = HAND_CONTYPE | ARM_CONTYPE

SURFACE_CONTYPE = 4
"""The cutting board's top face as a plane, touched by the knife alone."""
SURFACE_CONAFFINITY = 0

KNIFE_CONAFFINITY = WORLD_CONAFFINITY | SURFACE_CONTYPE
