"""Per-tick record of phase 2 (wrap → … → hold): ground truth for the judge, never for control."""

from __future__ import annotations

import numpy as np


class GraspLog:
    """Preallocated arrays, one row per 2 ms control tick; `n` rows are filled.

    Field names shared with `knifegrip.sim.episode_log.EpisodeLog` (t, f0, thumb_normal,
    pivot_angle) keep the live progress line working through phase 2."""

    def __init__(self, n_ticks: int, n_links: int, phase_names: tuple[str, ...]) -> None:
        self.phase_names = phase_names
        self.link_names: list[str] = []
        """Names of the hand links, in the order of `link_force`'s columns."""
        self.n = 0
        self.t = np.zeros(n_ticks)
        self.phase = np.zeros(n_ticks, dtype=int)
        self.knife_pos = np.zeros((n_ticks, 3))
        """Knife-frame origin [m]."""
        self.knife_rot = np.zeros((n_ticks, 3, 3))
        self.palm_pos = np.zeros((n_ticks, 3))
        self.palm_rot = np.zeros((n_ticks, 3, 3))
        self.tip = np.zeros((n_ticks, 3))
        """The knife's point p0 [m]."""
        self.board_gap = np.zeros(n_ticks)
        """Smallest distance knife-board [m] (0 or less: touching)."""
        self.link_force = np.zeros((n_ticks, n_links))
        """Normal force of the knife on each hand link [N] (the tactile order)."""
        self.f0 = np.zeros(n_ticks)
        """Board's normal force on the knife [N]."""
        self.thumb_normal = np.zeros(n_ticks)
        self.pivot_angle = np.zeros(n_ticks)
        self.saturated = np.zeros(n_ticks, dtype=bool)

    def grow(self, extra: int) -> None:
        """Make room for `extra` more rows."""
        rows = self.t.shape
        for name, value in list(vars(self).items()):
            if isinstance(value, np.ndarray) and value.shape[:1] == rows:
                pad = np.zeros((extra, *value.shape[1:]), dtype=value.dtype)
                setattr(self, name, np.concatenate([value, pad]))

    def rows(self, phase: str) -> np.ndarray:
        """Indices of the filled rows logged in `phase`."""
        return np.flatnonzero(self.phase[: self.n] == self.phase_names.index(phase))


__all__ = ["GraspLog"]
