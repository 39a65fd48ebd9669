"""The sweep's results database (SQLite, WAL): one row per run, each written in its own transaction.

Table `runs`: the fixed columns below, then one column per swept field (`mu`, `knife_offset_m.0`,
`timing.t12`, ...) and one per metric of the report (`metrics.tip_slip_max_m`, ...; booleans as
0/1, lists as JSON text), created as they first appear. Table `meta`: the sweep file and its seed.
A row is committed (synchronous=FULL) before the next run is stored, so an interrupted sweep keeps
every run that finished.
"""

from __future__ import annotations

import datetime
import json
import sqlite3
from collections.abc import Mapping
from pathlib import Path

from knifegrip.sweep.plan import PlannedRun, scenario_json
from knifegrip.sweep.worker import RunOutcome

FIXED_COLUMNS = {
    "run_id": "TEXT PRIMARY KEY",
    "run_index": "INTEGER",
    "status": "TEXT",          # ok | failed | error
    "success": "INTEGER",
    "failure_phase": "TEXT",   # the phase that ended the episode; "invariants" when every phase ran
    "reason": "TEXT",
    "error": "TEXT",
    "traceback": "TEXT",
    "wall_s": "REAL",          # [s] the episode in its worker
    "sim_s": "REAL",
    "knifegrip_version": "TEXT",
    "mujoco_version": "TEXT",
    "python_version": "TEXT",
    "platform": "TEXT",
    "host": "TEXT",
    "finished_at": "TEXT",     # UTC, ISO 8601
    "scenario_json": "TEXT",
    "report_json": "TEXT",
}


def quote(name: str) -> str:
    """An SQL identifier for any column name (`metrics.f0_min_N`, `knife_offset_m.0`)."""
    return '"' + name.replace('"', '""') + '"'


def _cell(value: object) -> object:
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value)
    return value


def _failure_phase(report: Mapping) -> str | None:
    """The phase that ended a failed episode: the last one that failed. Phase 2 tries the paper's
    release from a saved state and undoes it when it fails, so an earlier failed phase need not be
    the one the episode stopped in."""
    if report.get("success"):
        return None
    if "failure_phase" in report:  # the episode knows (knifegrip run's reports do)
        return report["failure_phase"]
    failed = [p["name"] for p in report.get("phases", []) if not p.get("success")]
    return failed[-1] if failed else "invariants"


def outcome_row(run: PlannedRun, outcome: RunOutcome) -> dict[str, object]:
    """The row of one finished run."""
    report = outcome.report or {}
    row: dict[str, object] = {
        "run_id": run.run_id,
        "run_index": run.index,
        "status": outcome.status,
        "success": bool(report.get("success")) if outcome.report is not None else None,
        "failure_phase": _failure_phase(report) if outcome.report is not None else None,
        "reason": report.get("reason"),
        "error": outcome.error,
        "traceback": outcome.traceback,
        "wall_s": outcome.wall_s,
        "sim_s": report.get("timing", {}).get("sim_s"),
        "knifegrip_version": outcome.versions.get("knifegrip"),
        "mujoco_version": outcome.versions.get("mujoco"),
        "python_version": outcome.versions.get("python"),
        "platform": outcome.versions.get("platform"),
        "host": outcome.versions.get("host"),
        "finished_at": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "scenario_json": scenario_json(run.scenario),
        "report_json": json.dumps(report) if outcome.report is not None else None,
    }
    row.update(run.swept)
    row.update({f"metrics.{k}": v for k, v in report.get("metrics", {}).items()})
    return {k: _cell(v) for k, v in row.items()}


class ResultStore:
    """The open results database; write rows with `record`, read finished ids with `run_ids`."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(self.path)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        with self._db:
            columns = ", ".join(f"{quote(k)} {t}" for k, t in FIXED_COLUMNS.items())
            self._db.execute(f"CREATE TABLE IF NOT EXISTS runs ({columns})")
            self._db.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
        self._columns = {r[1] for r in self._db.execute("PRAGMA table_info(runs)")}

    def run_ids(self) -> set[str]:
        """The ids of every stored run (ok, failed or error)."""
        return {r[0] for r in self._db.execute("SELECT run_id FROM runs")}

    def meta(self) -> dict[str, str]:
        return dict(self._db.execute("SELECT key, value FROM meta"))

    def set_meta(self, values: Mapping[str, str]) -> None:
        with self._db:
            self._db.executemany("INSERT OR REPLACE INTO meta VALUES (?, ?)", list(values.items()))

    def record(self, run: PlannedRun, outcome: RunOutcome) -> None:
        """Store one run in its own transaction (adding any new column first)."""
        row = outcome_row(run, outcome)
        with self._db:
            for name in row:
                if name not in self._columns:
                    self._db.execute(f"ALTER TABLE runs ADD COLUMN {quote(name)}")
                    self._columns.add(name)
            names = ", ".join(quote(n) for n in row)
            marks = ", ".join("?" for _ in row)
            self._db.execute(f"INSERT OR REPLACE INTO runs ({names}) VALUES ({marks})", list(row.values()))

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = ["FIXED_COLUMNS", "ResultStore", "outcome_row", "quote"]
