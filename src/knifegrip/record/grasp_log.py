"""What phase 2 (wrap → … → hold) leaves: its per-tick log and the notes its phases take.

The log's rows are what the judge reads (the knife's pose as vision sees it, the palm's, the
tactile forces of every hand link, the knife's distance to the board: truth); the notes are the
phases' own record of what they chose and measured (the cage's turn, the seat's travel, the
grasp's shape, ...). The metrics (`knifegrip.record.grasp_metrics`) are computed from both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class GraspLog:
    """Preallocated arrays, one row per 2 ms control tick; `n` rows are filled.

    Field names shared with `knifegrip.record.episode_log.EpisodeLog` (t, f0, thumb_normal,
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
        self.phase_end_knife: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        """The sensed knife pose (position [m], rotation) each phase ended on (its last run), which
        its rows do not hold: a row is written before its tick's step."""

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


@dataclass
class GraspNotes:
    """What the phases of phase 2 note beside the log, for the metrics (None: that phase did not
    run, or noted nothing)."""

    warnings_at_start: int = 0
    """MuJoCo's warnings when phase 2 took over the simulation (phase 1's)."""
    first_warned_phase: str | None = None
    """The first phase at whose end MuJoCo had warned (None: none has)."""
    cage: dict | None = None
    """The cage's ξ at its start and end, its turn and axis, atan μ [deg]."""
    seat: dict | None = None
    """The palm seat's travel [m] and direction, the fingers the rewrap closed."""
    grasp_shape: tuple[bool, str] | None = None
    """`power_grasp_shape` of the links holding the knife at the end of phase 5."""
    grasp_route: str = ""
    """How a power grasp was reached (empty: none was)."""
    present_turn: dict | None = None
    """The present's turn [deg] and its part about the pinch line."""
    present_error: dict[str, float] | None = None
    """The cutting-ready pose errors at the end of the present [deg]."""


__all__ = ["GraspLog", "GraspNotes"]
