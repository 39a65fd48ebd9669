"""A results database read back as one pandas table, with the parameters the summary bins by."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pandas as pd

from knifegrip.errors import InputError

# (column, label) of the parameters the summary reports on, read from each run's scenario.
PARAMETERS = (
    ("mu", "μ (knife–finger)"),
    ("mu_board", "μ_board (knife–board)"),
    ("eta", "η [m] (torsion)"),
    ("knife_yaw_deg", "yaw [deg]"),
    ("knife_offset_x_m", "offset x [m]"),
    ("knife_offset_y_m", "offset y [m]"),
)
INFEASIBLE_PREFIX = "refused before lifting"  # the episode's reason when the strategy has no solution


def _parameters(scenario_text: str) -> dict[str, object]:
    s = json.loads(scenario_text)
    dx, dy = s.get("knife_offset_m", (None, None))
    return {"knife": s.get("knife"), "mu": s.get("mu"), "mu_board": s.get("mu_board"), "eta": s.get("eta"),
            "knife_yaw_deg": s.get("knife_yaw_deg"), "knife_offset_x_m": dx, "knife_offset_y_m": dy}


def _feasible(report_text: object, reason: object) -> bool | None:
    """False where the strategy itself has no solution (the report says so), None for errors."""
    if not isinstance(report_text, str):
        return None
    if json.loads(report_text).get("feasible") is False:
        return False
    return not (isinstance(reason, str) and reason.startswith(INFEASIBLE_PREFIX))


def swept_fields(table: pd.DataFrame) -> list[str]:
    """The table's numeric columns of swept fields of the scenario's sections (the `sensing.*`,
    `knowledge.*`, `timing.*`, ... of a sweep's axes: the store names each by its dotted key;
    the top-level fields it rates are `PARAMETERS`)."""
    return [c for c in table.columns if "." in c and not c.startswith(("metrics.", "knife_offset_m."))
            and pd.api.types.is_numeric_dtype(table[c])]


def load_results(path: str | Path) -> pd.DataFrame:
    """Every run of a results database; the scenario's parameters overwrite same-named columns.

    Raises:
        InputError: the file is missing or is not a knifegrip results database.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"results database {path} does not exist")
    try:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
            table = pd.read_sql_query("SELECT * FROM runs ORDER BY run_index, run_id", db)
    except (sqlite3.DatabaseError, pd.errors.DatabaseError) as err:
        raise InputError(f"{path} is not a knifegrip results database ({err})") from err
    params = pd.DataFrame([_parameters(s) for s in table["scenario_json"]], index=table.index)
    table = table.drop(columns=[c for c in params.columns if c in table.columns])
    table = pd.concat([table, params], axis=1)
    table["feasible"] = [_feasible(r, why) for r, why in zip(table["report_json"], table["reason"])]
    return table


__all__ = ["INFEASIBLE_PREFIX", "PARAMETERS", "load_results", "swept_fields"]
