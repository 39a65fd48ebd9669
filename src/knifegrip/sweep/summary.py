"""`knifegrip summarize`: a results database into summary.md, heat maps (PNG), runs.csv, runs.parquet."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from knifegrip.sweep.heatmap import plot_heatmap
from knifegrip.sweep.results import PARAMETERS, load_results, swept_fields
from knifegrip.sweep.tables import band_label, binned_rates, failure_reasons, judged, success_rates, torsion_band

LABELS = dict(PARAMETERS)
HEATMAPS = (("mu", "eta"), ("mu", "mu_board"))


def _md_table(headers: Sequence[str], rows: Sequence[Sequence[object]]) -> list[str]:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return [*lines, ""]


def _rates_md(rates: pd.DataFrame, label: str) -> list[str]:
    rows = [(r.group, r.runs, r.successes, f"{100 * r.rate:.1f} %", f"{100 * r.ci_low:.1f}–{100 * r.ci_high:.1f} %")
            for r in rates.itertuples()]
    return _md_table([label, "runs", "successes", "success rate", "Wilson 95 %"], rows)


def _group_label(value: object) -> str:
    if isinstance(value, pd.Interval):
        return f"{value.left:.4g} – {value.right:.4g}"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _bands_md(table: pd.DataFrame) -> list[str]:
    """The success rate per band of η/μ (`torsion_band`), with the runs the strategy refused."""
    runs = judged(table)
    if runs["eta"].isna().all() or runs["mu"].isna().all():
        return []
    band = torsion_band(runs)
    rates = success_rates(runs.assign(_band=band), "_band")
    refused = (runs["feasible"] == False).groupby(band, observed=True).sum()  # noqa: E712
    rows = [(band_label(r.group), r.runs, r.successes, f"{100 * r.rate:.1f} %",
             f"{100 * r.ci_low:.1f}–{100 * r.ci_high:.1f} %", int(refused.get(r.group, 0))) for r in rates.itertuples()]
    return ["## Per band of η/μ (torsion against friction: η ≈ (3π/16) μ a for a patch of radius a)", "",
            *_md_table(["band", "runs", "succeeded", "rate", "Wilson 95 %", "refused"], rows)]


def _exportable(table: pd.DataFrame) -> pd.DataFrame:
    """Columns of mixed Python types (a metric that is sometimes a list) become text, for Parquet."""
    out = table.copy()
    for name in out.columns:
        if out[name].dtype == object:
            kinds = {type(v) for v in out[name].dropna()}
            if len(kinds) > 1:
                out[name] = out[name].map(lambda v: None if v is None or v != v else str(v))
    return out


def summarize(db: str | Path, out: str | Path) -> list[Path]:
    """Write the summary of a results database into `out`; returns the files written.

    Raises:
        InputError: the database is missing or not a results database.
    """
    table = load_results(db)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ok = table["status"] == "ok"
    counts = table["status"].value_counts()
    lines = [f"# Sweep summary: {Path(db).name}", ""]
    lines += [f"{len(table)} runs: {counts.get('ok', 0)} succeeded, {counts.get('failed', 0)} failed, "
              f"{counts.get('error', 0)} raised an error (not counted in the rates below). "
              f"knifegrip {', '.join(sorted(table['knifegrip_version'].dropna().unique()))}, "
              f"MuJoCo {', '.join(sorted(table['mujoco_version'].dropna().unique()))}; "
              f"median wall time per run {table['wall_s'].median():.2f} s.", ""]
    lines += ["## Success rate", ""]
    overall = success_rates(table)
    infeasible = table["feasible"] == False  # noqa: E712 (None for errors stays apart)
    if infeasible.any():
        feasible = success_rates(table[table["feasible"] == True]).assign(group="feasible")  # noqa: E712
        overall = pd.concat([overall, feasible], ignore_index=True)
        lines += [f"Runs the strategy itself declared infeasible (no squeeze window, ...): {int(infeasible.sum())}.", ""]
    lines += _rates_md(overall, "set")
    lines += ["## Per knife", "", *_rates_md(success_rates(table, "knife"), "knife")]
    for column, label in PARAMETERS:
        rates = binned_rates(table, column)
        if len(rates):
            rates["group"] = rates["group"].map(_group_label)
            lines += [f"## Per {label}", "", *_rates_md(rates, label)]
    lines += _bands_md(table)
    for column in swept_fields(table):
        rates = binned_rates(table, column)
        if len(rates):
            rates["group"] = rates["group"].map(_group_label)
            lines += [f"## Per {column}", "", *_rates_md(rates, column)]
    reasons = failure_reasons(table)
    lines += ["## Failure reasons (numbers as #)", ""]
    lines += _md_table(["runs", "status", "phase", "reason", "example"],
                       [(r.runs, r.status, r.phase, r.reason, r.example) for r in reasons.itertuples()])
    written = []
    maps = [(x, y, ok, "success rate") for x, y in HEATMAPS]
    if infeasible.any():
        maps.append(("mu", "eta", table["feasible"] == True, "feasible"))  # noqa: E712
    runs = judged(table)
    for x, y, flags, title in maps:
        if runs[x].nunique() > 1 and runs[y].nunique() > 1:
            name = f"{'feasible' if title == 'feasible' else 'success'}_{x}_{y}.png"
            written.append(plot_heatmap(runs, x, y, out / name, xlabel=LABELS[x], ylabel=LABELS[y],
                                        ok=flags[runs.index], title=title))
    if written:
        lines += ["## Heat maps", "", *[f"![{p.stem}]({p.name})" for p in written], ""]
    exportable = _exportable(table)
    exportable.to_csv(out / "runs.csv", index=False)
    exportable.to_parquet(out / "runs.parquet", index=False)
    lines += ["Every run: `runs.csv`, `runs.parquet` (one row per run, the columns of the database).", ""]
    (out / "summary.md").write_text("\n".join(lines))
    return [out / "summary.md", *written, out / "runs.csv", out / "runs.parquet"]


__all__ = ["summarize"]
