"""`knifegrip summarize`: Wilson intervals, rates per knife and bin, ranked reasons, heat maps, exports."""

import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from sweep_fakes import fake_episode

from knifegrip.sweep.heatmap import success_grid
from knifegrip.sweep.plan import plan_sweep
from knifegrip.sweep.results import load_results
from knifegrip.sweep.runner import run_sweep
from knifegrip.sweep.spec import sweep_from_mapping
from knifegrip.sweep.store import ResultStore
from knifegrip.sweep.summary import summarize
from knifegrip.sweep.tables import binned_rates, failure_reasons, reason_key, success_rates
from knifegrip.sweep.wilson import wilson_interval
from knifegrip.sweep.worker import execute

SWEEP = """
seed = 4
runs = 40
[base]
phases = "settle"
[axes]
knife = { values = ["chef", "paring"] }
mu = { range = [0.5, 1.45] }
mu_board = { range = [0.0, 0.1] }
eta = { range = [0.005, 0.05] }
"""


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),  # Newcombe (1998), Statistics in Medicine 17, table II, method 3
    [(81, 263, 0.2553, 0.3662), (15, 148, 0.0624, 0.1605), (0, 20, 0.0, 0.1611), (1, 29, 0.0061, 0.1718),
     (29, 29, 0.8830, 1.0)],
)
def test_wilson_interval_matches_published_values(k, n, low, high) -> None:
    got = wilson_interval(k, n)
    assert got == pytest.approx((low, high), abs=5e-5)


def test_wilson_interval_rejects_impossible_counts() -> None:
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def test_reason_key_groups_reasons_that_differ_only_in_numbers() -> None:
    assert reason_key("the point slid 5.7 mm on the board (limit 5 mm)") == reason_key("the point slid 12.0 mm on the board (limit 5 mm)")
    assert reason_key("the knife left the fingers at t = 4.30 s") == "the knife left the fingers at t = # s"
    assert reason_key(None) == "(no reason given)"


def test_success_grid_counts_each_point_in_its_cell() -> None:
    x = pd.Series([0.0, 0.1, 0.9, 1.0])
    y = pd.Series([0.0, 0.0, 1.0, 1.0])
    ok = pd.Series([True, False, True, True])
    xe, ye, wins, runs = success_grid(x, y, ok, bins=2)
    assert xe.tolist() == [0.0, 0.5, 1.0] and ye.tolist() == [0.0, 0.5, 1.0]
    assert runs.tolist() == [[2, 0], [0, 2]] and wins.tolist() == [[1, 0], [0, 2]]


@pytest.fixture(scope="module")
def db(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sweep") / "results.db"
    planned = plan_sweep(sweep_from_mapping(tomllib.loads(SWEEP)))
    planned.append(plan_sweep(sweep_from_mapping(tomllib.loads("[axes]\nmu = { values = [1.5] }\n")))[0])  # raises
    with ResultStore(path) as store:
        run_sweep(planned, store, lambda runs: (execute(r, fake_episode) for r in runs), quiet=True)
    return path


def test_rates_count_successes_per_knife_and_per_bin(db: Path) -> None:
    table = load_results(db)
    assert len(table) == 41
    results = table[table["status"] != "error"]
    wins = int((results["mu"] >= 1.0).sum())
    overall = success_rates(table).iloc[0]
    assert (overall.runs, overall.successes) == (40, wins)
    assert (overall.ci_low, overall.ci_high) == pytest.approx(wilson_interval(wins, 40))
    per_knife = success_rates(table, "knife").set_index("group")
    for knife in ("chef", "paring"):
        mine = results[results["knife"] == knife]
        assert per_knife.loc[knife, "runs"] == len(mine)
        assert per_knife.loc[knife, "successes"] == int((mine["mu"] >= 1.0).sum())
    bins = binned_rates(table, "mu")
    assert len(bins) == 5 and bins["runs"].sum() == 40
    for row in bins.itertuples():
        if row.group.right < 1.0:
            assert row.successes == 0
        if row.group.left >= 1.0:
            assert row.successes == row.runs


def test_failure_reasons_are_ranked_with_errors_apart(db: Path) -> None:
    table = load_results(db)
    reasons = failure_reasons(table)
    assert reasons.iloc[0].reason == "the point slid # mm on the board"
    assert reasons.iloc[0].runs == int((table["status"] == "failed").sum())
    error = reasons[reasons["status"] == "error"].iloc[0]
    assert error.runs == 1 and error.example == "ValueError: boom at mu 1.5"
    assert list(reasons["runs"]) == sorted(reasons["runs"], reverse=True)


def test_summarize_writes_markdown_heat_maps_csv_and_parquet(db: Path, tmp_path: Path) -> None:
    files = summarize(db, tmp_path / "summary")
    names = {p.name for p in files}
    assert names == {"summary.md", "success_mu_eta.png", "success_mu_mu_board.png", "runs.csv", "runs.parquet"}
    for png in (p for p in files if p.suffix == ".png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (tmp_path / "summary" / "summary.md").read_text()
    for part in ("41 runs", "1 raised an error", "## Per knife", "| chef |", "Wilson 95 %", "## Per μ (knife–finger)",
                 "the point slid # mm on the board", "![success_mu_eta](success_mu_eta.png)"):
        assert part in text
    parquet = pd.read_parquet(tmp_path / "summary" / "runs.parquet")
    csv = pd.read_csv(tmp_path / "summary" / "runs.csv")
    table = load_results(db)
    assert list(parquet["run_id"]) == list(table["run_id"]) == list(csv["run_id"])
    assert np.allclose(parquet["mu"], table["mu"])


def test_the_summary_rates_the_bands_of_torsion_against_friction_and_every_swept_field(tmp_path: Path) -> None:
    # eta / mu bands at 0.01 and 0.02 (a 17 and a 34 mm patch: eta = (3 pi / 16) mu a), and a
    # section field (knowledge.mu) rated like the top-level parameters
    from knifegrip.sweep.tables import patch_radius, torsion_band

    assert patch_radius(0.01) == pytest.approx(0.01698, abs=1e-5)
    assert 3 * np.pi / 16 * 2.0 * patch_radius(0.01) == pytest.approx(0.01 * 2.0)  # eta back from the radius
    path = tmp_path / "bands.db"
    sweep = "runs = 30\nseed = 3\n[axes]\nmu = { range = [0.5, 2.0] }\neta = { range = [0.002, 0.05] }\n" \
            "\"knowledge.mu\" = { range = [0.4, 2.5] }\n"
    with ResultStore(path) as store:
        run_sweep(plan_sweep(sweep_from_mapping(tomllib.loads(sweep))), store,
                  lambda runs: (execute(r, fake_episode) for r in runs), quiet=True)
    table = load_results(path)
    band = torsion_band(table)
    ratio = table["eta"] / table["mu"]
    assert all((b.left < r <= b.right) for b, r in zip(band, ratio))
    summarize(path, tmp_path / "out")
    text = (tmp_path / "out" / "summary.md").read_text()
    assert "## Per band of η/μ" in text and "η ≤ 0.01 μ (patch ≤ 17 mm)" in text and "## Per knowledge.mu" in text
    rows = [line for line in text.splitlines() if line.startswith(("| η ≤", "| η >", "| 0.01 μ"))]
    assert sum(int(line.split("|")[2]) for line in rows) == 30  # every run in one band
