"""A sweep file expanded into its deterministic list of scenarios, each with a stable run id.

Random runs draw from one `numpy.random.Generator(seed)`, run after run and axis after axis in
file order, so the first n runs of a longer sweep are the n runs of a shorter one. Without `runs`
the list is the full product of the `values` and `grid` axes (the last axis varies fastest).
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from knifegrip.errors import InputError
from knifegrip.scenario import Scenario, override, scenario_from_mapping
from knifegrip.sweep.spec import Axis, GridAxis, RangeAxis, SweepSpec, ValuesAxis


@dataclass(frozen=True)
class PlannedRun:
    """One run of a sweep: its id, its index in the list, the scenario and the swept values."""

    run_id: str
    index: int
    scenario: Scenario
    swept: Mapping[str, object]  # column name -> value; a vector field gives `name.0`, `name.1`, ...


def scenario_json(scenario: Scenario) -> str:
    """The canonical JSON of a scenario (sorted keys, no spaces): what the run id hashes."""
    return json.dumps(scenario.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))


def run_id(scenario: Scenario) -> str:
    """16 hex digits of the SHA-256 of the scenario's canonical JSON."""
    return hashlib.sha256(scenario_json(scenario).encode()).hexdigest()[:16]


def _field(dump: Mapping, dotted: str) -> object:
    value: object = dump
    for part in dotted.split("."):
        if not isinstance(value, Mapping) or part not in value:
            raise InputError(f"axes.{dotted}: the scenario has no field {dotted!r}")
        value = value[part]
    return value


def _components(base: Mapping, axis: Axis) -> int:
    """0 for a scalar field, else the length of the vector field (knife_offset_m: 2)."""
    value = _field(base, axis.name)
    if isinstance(value, Mapping):
        raise InputError(f"axes.{axis.name} is a group of fields; sweep one of its fields instead")
    return len(value) if isinstance(value, (list, tuple)) else 0


def _draw(axis: Axis, n: int, rng: np.random.Generator) -> object:
    if isinstance(axis, ValuesAxis):
        return axis.values[int(rng.integers(len(axis.values)))]
    if isinstance(axis, RangeAxis):
        if n == 0:
            return float(rng.uniform(axis.low, axis.high))
        return tuple(float(v) for v in rng.uniform(axis.low, axis.high, size=n))
    grid = axis.grid_values()
    if n == 0:
        return grid[int(rng.integers(len(grid)))]
    return tuple(grid[int(k)] for k in rng.integers(len(grid), size=n))


def _grid_options(axis: Axis, n: int) -> tuple:
    if isinstance(axis, RangeAxis):
        raise InputError(f"axes.{axis.name}: a range axis draws random values, so the sweep needs "
                         "`runs` (or --runs); use { grid = [low, high, count] } for a grid")
    if isinstance(axis, GridAxis) and n > 0:
        return tuple(itertools.product(axis.grid_values(), repeat=n))
    return axis.grid_values()


def _assignments(spec: SweepSpec, sizes: list[int], runs: int | None) -> Iterator[dict[str, object]]:
    if runs is None:
        options = [_grid_options(a, n) for a, n in zip(spec.axes, sizes)]
        for combo in itertools.product(*options):
            yield {a.name: v for a, v in zip(spec.axes, combo)}
        return
    rng = np.random.Generator(np.random.PCG64(spec.seed))
    for _ in range(runs):
        yield {a.name: _draw(a, n, rng) for a, n in zip(spec.axes, sizes)}


def _columns(changes: Mapping[str, object]) -> dict[str, object]:
    columns: dict[str, object] = {}
    for name, value in changes.items():
        if isinstance(value, tuple):
            columns.update({f"{name}.{i}": v for i, v in enumerate(value)})
        else:
            columns[name] = value
    return columns


def plan_sweep(spec: SweepSpec, runs: int | None = None) -> list[PlannedRun]:
    """The sweep's scenarios in order; `runs` (e.g. from --runs) overrides the file's.

    A scenario drawn twice keeps one id per occurrence (`<hash>-2` for the second).

    Raises:
        InputError: the base is not a valid scenario, an axis names no scenario field, or an
            axis value makes an invalid scenario (the message names the key and the run).
    """
    runs = spec.runs if runs is None else runs
    if runs is not None and runs < 1:
        raise InputError(f"--runs must be a positive integer (got {runs})")
    base = scenario_from_mapping(spec.base, source=f"{spec.source} [base]")
    dump = base.model_dump(mode="json")
    sizes = [_components(dump, a) for a in spec.axes]
    planned: list[PlannedRun] = []
    seen: dict[str, int] = {}
    for index, changes in enumerate(_assignments(spec, sizes, runs)):
        shown = ", ".join(f"{k} = {v!r}" for k, v in changes.items())
        scenario = override(base, {k: list(v) if isinstance(v, tuple) else v for k, v in changes.items()},
                            source=f"{spec.source} run {index} ({shown})")
        rid = run_id(scenario)
        seen[rid] = seen.get(rid, 0) + 1
        if seen[rid] > 1:
            rid = f"{rid}-{seen[rid]}"
        planned.append(PlannedRun(rid, index, scenario, _columns(changes)))
    return planned


__all__ = ["PlannedRun", "plan_sweep", "run_id", "scenario_json"]
