"""Success rates with Wilson 95 % intervals (overall, per knife, per binned parameter) and ranked
failure reasons, from the table of `knifegrip.sweep.results.load_results`.

A success rate counts the runs that gave a result (status ok or failed); runs that raised
(status error) are counted apart.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

from knifegrip.sweep.wilson import wilson_interval

RATE_COLUMNS = ["group", "runs", "successes", "rate", "ci_low", "ci_high"]
_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def judged(table: pd.DataFrame) -> pd.DataFrame:
    """The runs that gave a result (not an error)."""
    return table[table["status"] != "error"]


def rate_row(group: object, ok: pd.Series) -> dict[str, object]:
    """One row of a rate table from a boolean series of successes."""
    n, k = int(len(ok)), int(ok.sum())
    low, high = wilson_interval(k, n)
    return {"group": group, "runs": n, "successes": k, "rate": k / n if n else float("nan"),
            "ci_low": low, "ci_high": high}


def success_rates(table: pd.DataFrame, by: str | None = None) -> pd.DataFrame:
    """Rate per value of column `by` (a category or an interval), or one row "all" if None."""
    runs = judged(table)
    ok = runs["status"] == "ok"
    if by is None:
        return pd.DataFrame([rate_row("all", ok)], columns=RATE_COLUMNS)
    groups = runs[by]
    rows = [rate_row(g, ok[groups == g]) for g in sorted(groups.dropna().unique())]
    return pd.DataFrame(rows, columns=RATE_COLUMNS)


def equal_edges(values: pd.Series, bins: int) -> np.ndarray:
    """`bins` + 1 equal-width edges over the observed range (a constant gets a tiny width)."""
    lo, hi = float(values.min()), float(values.max())
    return np.linspace(lo, hi if hi > lo else lo + 1e-9, bins + 1)


def bin_parameter(values: pd.Series, bins: int = 5, max_distinct: int = 6) -> pd.Series:
    """Equal-width bins [a, b) over the observed range (the last one holds the maximum); a
    parameter with at most `max_distinct` distinct values (a grid axis) keeps its values."""
    if values.nunique() <= max_distinct:
        return values
    edges = equal_edges(values, bins)
    edges[-1] = np.nextafter(edges[-1], np.inf)
    return pd.cut(values.astype(float), bins=edges, right=False)


def binned_rates(table: pd.DataFrame, column: str, bins: int = 5) -> pd.DataFrame:
    """Success rate per bin of a numeric parameter (empty if the parameter does not vary)."""
    values = table[column]
    if values.nunique() <= 1:
        return pd.DataFrame(columns=RATE_COLUMNS)
    return success_rates(table.assign(_bin=bin_parameter(values, bins)), "_bin")


TORSION_BANDS = (0.01, 0.02)
"""Edges of the bands of η/μ the summary rates apart. A fingertip's circular patch of radius a
gives η ≈ (3π/16) μ a, so η/μ = 0.01 is a 17 mm patch (every real fingertip) and 0.02 a 34 mm one."""


def patch_radius(eta_per_mu: float) -> float:
    """The radius [m] of the circular contact patch whose torsion gives η/μ = `eta_per_mu` [m]:
    a = 16 (η/μ) / (3π)."""
    return 16.0 * eta_per_mu / (3.0 * np.pi)


def torsion_band(table: pd.DataFrame) -> pd.Series:
    """Each run's band of η/μ (`TORSION_BANDS`) as an interval [m]."""
    edges = [0.0, *TORSION_BANDS, np.inf]
    return pd.cut(table["eta"].astype(float) / table["mu"].astype(float), bins=edges, right=True)


def band_label(band: pd.Interval) -> str:
    """A band of η/μ as text, with the patch radii it spans."""
    lo, hi = band.left, band.right
    if lo <= 0.0:
        return f"η ≤ {hi:g} μ (patch ≤ {1000 * patch_radius(hi):.0f} mm)"
    if not np.isfinite(hi):
        return f"η > {lo:g} μ (patch > {1000 * patch_radius(lo):.0f} mm)"
    return f"{lo:g} μ < η ≤ {hi:g} μ (patch {1000 * patch_radius(lo):.0f}–{1000 * patch_radius(hi):.0f} mm)"


def reason_key(reason: object) -> str:
    """A failure reason with its numbers replaced by #, so equal causes group together."""
    return _NUMBER.sub("#", reason) if isinstance(reason, str) and reason else "(no reason given)"


def failure_reasons(table: pd.DataFrame) -> pd.DataFrame:
    """Failed and error runs grouped by (status, phase, reason with numbers as #), most frequent first."""
    bad = table[table["status"] != "ok"]
    text = bad["reason"].where(bad["status"] == "failed", bad["error"])
    keyed = pd.DataFrame({"status": bad["status"], "phase": bad["failure_phase"].fillna("-"),
                          "reason": text.map(reason_key), "example": text.fillna("")})
    ranked = (keyed.groupby(["status", "phase", "reason"], sort=False)
              .agg(runs=("example", "size"), example=("example", "first")).reset_index())
    return ranked.sort_values(["runs", "reason"], ascending=[False, True], ignore_index=True)


__all__ = ["RATE_COLUMNS", "TORSION_BANDS", "band_label", "binned_rates", "bin_parameter", "equal_edges",
           "failure_reasons", "judged", "patch_radius", "rate_row", "reason_key", "success_rates", "torsion_band"]
