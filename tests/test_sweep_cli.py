"""`knifegrip sweep` and `knifegrip summarize` from the command line."""

import sqlite3
from pathlib import Path

import pytest

from knifegrip.cli import main

SMALL = """
[base]
phases = "settle"
[axes]
knife = { values = ["paring", "utility"] }
"""


def _error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("knifegrip: error:") and "\n" not in err
    return err


def test_sweep_then_summarize(tmp_path: Path, capsys) -> None:
    config = tmp_path / "small.toml"
    config.write_text(SMALL)
    db = tmp_path / "results.db"
    assert main(["sweep", "--config", str(config), "--out", str(db), "--workers", "1", "--quiet"]) == 0
    with sqlite3.connect(db) as con:
        assert sorted(con.execute("SELECT knife, status FROM runs")) == [("paring", "ok"), ("utility", "ok")]
        assert con.execute("SELECT value FROM meta WHERE key = 'planned_runs'").fetchone() == ("2",)
    assert "already holds 2 runs" in _error(capsys, ["sweep", "--config", str(config), "--out", str(db)])
    assert main(["sweep", "--config", str(config), "--out", str(db), "--resume"]) == 0
    assert "2 runs planned, 2 already stored; nothing to run" in capsys.readouterr().out
    assert main(["summarize", str(db)]) == 0
    assert "results_summary/" in capsys.readouterr().out
    assert (tmp_path / "results_summary" / "summary.md").is_file()


@pytest.mark.parametrize(
    ("text", "word"),
    [("runs = 2\n[axes]\nmu = { range = [0.5] }\n", "axes.mu.range"),
     ("[axes]\nmu = { values = [-1.0] }\n", "mu"),
     ("[base]\nknife = 'spork'\n", "spork")],
)
def test_a_bad_sweep_file_is_one_sentence_and_exit_2(tmp_path: Path, capsys, text, word) -> None:
    config = tmp_path / "bad.toml"
    config.write_text(text)
    err = _error(capsys, ["sweep", "--config", str(config), "--out", str(tmp_path / "r.db")])
    assert word in err and "bad.toml" in err
    assert not (tmp_path / "r.db").exists()


def test_bad_sweep_options_and_a_missing_database_are_exit_2(tmp_path: Path, capsys) -> None:
    config = tmp_path / "small.toml"
    config.write_text(SMALL)
    assert "--runs" in _error(capsys, ["sweep", "--config", str(config), "--out", str(tmp_path / "r.db"), "--runs", "0"])
    assert "--workers" in _error(capsys, ["sweep", "--config", str(config), "--out", str(tmp_path / "r.db"), "--workers", "0"])
    assert "does not exist" in _error(capsys, ["summarize", str(tmp_path / "none.db")])
