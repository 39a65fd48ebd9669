"""Running a sweep into SQLite: a row per finished run, errors recorded, Ctrl-C and resume lose nothing."""

import json
import sqlite3
import tomllib
from pathlib import Path

import pytest
from sweep_fakes import fake_episode

from knifegrip.errors import InputError
from knifegrip.sweep.local_pool import run_local
from knifegrip.sweep.plan import plan_sweep, scenario_json
from knifegrip.sweep.runner import make_backend, run_sweep
from knifegrip.sweep.spec import sweep_from_mapping
from knifegrip.sweep.store import ResultStore
from knifegrip.sweep.worker import execute

SWEEP = """
[base]
phases = "settle"
[axes]
knife = { values = ["chef", "paring"] }
mu = { grid = [0.5, 2.0, 7] }
"""  # mu = 0.5, 0.75, ..., 2.0: 1.5 raises, 1.75 kills its worker (tests/sweep_fakes.py)


def _planned(mu_grid: str = "[0.5, 2.0, 7]"):
    return plan_sweep(sweep_from_mapping(tomllib.loads(SWEEP.replace("[0.5, 2.0, 7]", mu_grid))))


def serial(runs):
    """An in-process back-end with the fake episode (what the pool does, minus processes)."""
    return (execute(r, fake_episode) for r in runs)


def _rows(path: Path) -> dict[str, dict]:
    with sqlite3.connect(path) as db:
        db.row_factory = sqlite3.Row
        return {r["run_id"]: dict(r) for r in db.execute("SELECT * FROM runs")}


def test_every_run_is_a_row_with_its_scenario_swept_fields_and_metrics(tmp_path: Path) -> None:
    planned = _planned("[0.5, 1.25, 4]")  # no raising or killing mu
    with ResultStore(tmp_path / "r.db") as store:
        tally = run_sweep(planned, store, serial, quiet=True)
    assert tally.counts == {"ok": 4, "failed": 4} and not tally.interrupted
    rows = _rows(tmp_path / "r.db")
    assert set(rows) == {r.run_id for r in planned}
    for run in planned:
        row = rows[run.run_id]
        assert row["knife"] == run.scenario.knife and row["mu"] == run.scenario.mu
        assert row["scenario_json"] == scenario_json(run.scenario)
        assert row["status"] == ("ok" if run.scenario.mu >= 1.0 else "failed")
        assert row["success"] == (run.scenario.mu >= 1.0)
        assert row["metrics.tip_slip_max_m"] == pytest.approx(0.01 * run.scenario.mu)
        assert row["metrics.handle_palm_contact"] in (0, 1)
        assert json.loads(row["metrics.window_N"]) == [1.0, 2.0]
        assert row["failure_phase"] == (None if row["success"] else "invariants")
        assert row["mujoco_version"] and row["knifegrip_version"] and row["platform"]
        assert row["wall_s"] >= 0.0
    with sqlite3.connect(tmp_path / "r.db") as db:
        assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_a_run_that_raises_is_recorded_as_an_error_and_the_sweep_goes_on(tmp_path: Path) -> None:
    planned = [r for r in _planned() if r.scenario.mu != 1.75]
    with ResultStore(tmp_path / "r.db") as store:
        tally = run_sweep(planned, store, serial, quiet=True)
    rows = _rows(tmp_path / "r.db")
    assert len(rows) == len(planned) == 12
    errors = [r for r in rows.values() if r["status"] == "error"]
    assert len(errors) == 2 and tally.counts["error"] == 2
    assert all(r["error"] == "ValueError: boom at mu 1.5" and r["mu"] == 1.5 for r in errors)
    assert all("Traceback" in r["traceback"] and r["success"] is None for r in errors)


def _interrupted_after(n: int):
    def backend(runs):
        for k, run in enumerate(runs):
            if k == n:
                raise KeyboardInterrupt
            yield execute(run, fake_episode)
    return backend


def test_resume_after_an_interrupted_sweep_runs_only_the_missing_runs(tmp_path: Path) -> None:
    planned = _planned("[0.5, 1.25, 4]")
    db = tmp_path / "r.db"
    with ResultStore(db) as store:
        first = run_sweep(planned, store, _interrupted_after(3), quiet=True)
    assert first.interrupted and sum(first.counts.values()) == 3
    assert set(_rows(db)) == {r.run_id for r in planned[:3]}  # every finished run was kept
    with ResultStore(db) as store, pytest.raises(InputError, match="--resume"):
        run_sweep(planned, store, serial, quiet=True)
    given = []

    def recording(runs):
        given.extend(r.run_id for r in runs)
        return serial(runs)

    with ResultStore(db) as store:
        second = run_sweep(planned, store, recording, resume=True, quiet=True)
    assert given == [r.run_id for r in planned[3:]]
    assert second.skipped == 3 and not second.interrupted
    assert set(_rows(db)) == {r.run_id for r in planned}


def test_the_local_pool_survives_a_killed_worker_and_names_the_run(tmp_path: Path) -> None:
    planned = _planned()  # 14 runs, two of which (mu = 1.75) kill their worker
    outcomes = {o.run_id: o for o in run_local(planned, workers=2, episode=fake_episode)}
    assert set(outcomes) == {r.run_id for r in planned}
    for run in planned:
        o = outcomes[run.run_id]
        if run.scenario.mu == 1.75:
            assert o.status == "error" and o.error.startswith("WorkerDied")
        elif run.scenario.mu == 1.5:
            assert o.status == "error" and "boom" in o.error
        else:
            assert o.status == ("ok" if run.scenario.mu >= 1.0 else "failed")
            assert o.report == fake_episode(run.scenario)


def test_backend_choices_are_checked() -> None:
    with pytest.raises(InputError, match="workers"):
        make_backend("local", workers=0)
    with pytest.raises(InputError, match="local, ray"):
        make_backend("dask")
    with pytest.raises(InputError, match="--address"):
        make_backend("local", address="auto")


def test_the_failure_phase_is_the_one_that_ended_the_episode() -> None:
    # Phase 2 tries the paper's release from a saved state and undoes it when it fails; the
    # episode then goes on and may fail later (here in the lift), which is what the row must say.
    from knifegrip.sweep.store import outcome_row
    from knifegrip.sweep.worker import RunOutcome

    phases = [{"name": n, "success": ok} for n, ok in
              (("pivot", True), ("wrap", True), ("release", False), ("tighten", True), ("lift", False))]
    report = {"success": False, "reason": "phase 2: the knife moved", "phases": phases, "metrics": {}}
    run = _planned()[0]
    row = outcome_row(run, RunOutcome(run.run_id, "failed", report, None, None, 1.0))
    assert row["failure_phase"] == "lift"


def test_the_episode_s_own_failure_phase_wins() -> None:
    # A pivot that ran to its end but failed the judge: phase 2 still ran (and its undone
    # release attempt failed), yet the episode failed on phase 1's invariants.
    from knifegrip.sweep.store import outcome_row
    from knifegrip.sweep.worker import RunOutcome

    phases = [{"name": "pivot", "success": True}, {"name": "release", "success": False}, {"name": "hold", "success": True}]
    report = {"success": False, "reason": "the point slid", "failure_phase": "invariants", "phases": phases, "metrics": {}}
    run = _planned()[0]
    assert outcome_row(run, RunOutcome(run.run_id, "failed", report, None, None, 1.0))["failure_phase"] == "invariants"
