"""Heat maps of the success rate over two parameters (matplotlib's Figure API, no pyplot)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from knifegrip.sweep.tables import equal_edges


def success_grid(x: pd.Series, y: pd.Series, ok: pd.Series, bins: int = 5) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(x edges, y edges, successes, runs) over `bins` equal-width bins of each observed range;
    the arrays are indexed [y bin, x bin]."""
    xe, ye = equal_edges(x, bins), equal_edges(y, bins)
    runs, _, _ = np.histogram2d(y, x, bins=(ye, xe))
    wins, _, _ = np.histogram2d(y[ok], x[ok], bins=(ye, xe))
    return xe, ye, wins.astype(int), runs.astype(int)


def plot_heatmap(table: pd.DataFrame, x: str, y: str, path: Path, *, xlabel: str, ylabel: str,
                 ok: pd.Series, bins: int = 5, title: str = "success rate") -> Path:
    """Write a PNG: each cell coloured by its success rate and labelled successes/runs."""
    xe, ye, wins, runs = success_grid(table[x].astype(float), table[y].astype(float), ok, bins)
    rate = np.where(runs > 0, wins / np.maximum(runs, 1), np.nan)
    fig = Figure(figsize=(6.0, 4.8), layout="constrained")
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(rate), cmap="RdYlGn", vmin=0.0, vmax=1.0)
    for i in range(runs.shape[0]):
        for j in range(runs.shape[1]):
            if runs[i, j]:
                ax.text(0.5 * (xe[j] + xe[j + 1]), 0.5 * (ye[i] + ye[i + 1]), f"{wins[i, j]}/{runs[i, j]}",
                        ha="center", va="center", fontsize=8)
    fig.colorbar(mesh, ax=ax, label=title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(f"{title} ({int(runs.sum())} runs; cells: successes/runs)")
    fig.savefig(path, dpi=120)
    return path


__all__ = ["plot_heatmap", "success_grid"]
