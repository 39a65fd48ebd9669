"""The sweep file: a seed, a number of random runs (or none, for a grid), a base scenario, axes.

```toml
seed = 1
runs = 300                        # random draws; leave it out for the full grid of `values`/`grid` axes
[base]                            # any scenario field, as in a scenario file
phases = "pivot"
[axes]                            # any scenario field, dotted for nested ones (timing.t12 = {...})
knife = { values = ["chef", "santoku"] }
mu = { range = [0.5, 2.0] }       # uniform draws
eta = { grid = [0.005, 0.05, 4] } # 4 evenly spaced values
```
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from knifegrip.errors import InputError

_TOP_KEYS = ("seed", "runs", "base", "axes")
_AXIS_KINDS = ("values", "range", "grid")


@dataclass(frozen=True)
class ValuesAxis:
    """A list of values: every one in a grid, one chosen uniformly per random run."""

    name: str
    values: tuple

    def grid_values(self) -> tuple:
        return self.values


@dataclass(frozen=True)
class RangeAxis:
    """Uniform draws in [low, high) (one per component of a vector field); random runs only."""

    name: str
    low: float
    high: float


@dataclass(frozen=True)
class GridAxis:
    """`count` evenly spaced values from low to high inclusive (numpy.linspace)."""

    name: str
    low: float
    high: float
    count: int

    def grid_values(self) -> tuple:
        return tuple(float(v) for v in np.linspace(self.low, self.high, self.count))


Axis = ValuesAxis | RangeAxis | GridAxis


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file. `runs` None means the full grid."""

    seed: int
    runs: int | None
    base: Mapping
    axes: tuple[Axis, ...]
    source: str = "<sweep>"


def _number(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise InputError(f"{where} must be a finite number (got {value!r})")
    return float(value)


def _parse_axis(name: str, table: Mapping, where: str) -> Axis:
    kinds = [k for k in table if k in _AXIS_KINDS]
    extra = [k for k in table if k not in _AXIS_KINDS]
    if extra or len(kinds) != 1:
        raise InputError(f"{where} must be one of {{ values = [...] }}, {{ range = [low, high] }} or "
                         f"{{ grid = [low, high, count] }} (got keys {sorted(table)})")
    kind = kinds[0]
    spec = table[kind]
    at = f"{where}.{kind}"
    if kind == "values":
        if not isinstance(spec, list) or not spec:
            raise InputError(f"{at} must be a non-empty list")
        return ValuesAxis(name, tuple(tuple(v) if isinstance(v, list) else v for v in spec))
    if kind == "range":
        if not isinstance(spec, list) or len(spec) != 2:
            raise InputError(f"{at} must be [low, high]")
        low, high = _number(spec[0], f"{at}[0]"), _number(spec[1], f"{at}[1]")
        if not low < high:
            raise InputError(f"{at} needs low < high (got {spec})")
        return RangeAxis(name, low, high)
    if not isinstance(spec, list) or len(spec) != 3:
        raise InputError(f"{at} must be [low, high, count]")
    low, high = _number(spec[0], f"{at}[0]"), _number(spec[1], f"{at}[1]")
    count = spec[2]
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise InputError(f"{at}[2] (the count) must be a positive integer (got {count!r})")
    return GridAxis(name, low, high, count)


def _collect_axes(table: Mapping, prefix: str, where: str) -> list[Axis]:
    """Axes in file order; a TOML dotted key (timing.t12 = {...}) arrives as a nested table."""
    axes: list[Axis] = []
    for key, value in table.items():
        name = f"{prefix}{key}"
        if not isinstance(value, dict):
            raise InputError(f"{where}.{name} must be a table such as {{ values = [...] }} (got {value!r})")
        if any(k in _AXIS_KINDS for k in value):
            axes.append(_parse_axis(name, value, f"{where}.{name}"))
        else:
            axes.extend(_collect_axes(value, f"{name}.", where))
    return axes


def sweep_from_mapping(data: Mapping, source: str = "<sweep>") -> SweepSpec:
    """Validate a parsed sweep file.

    Raises:
        InputError: naming the key (`seed`, `runs`, `axes.mu.range`, ...) that is wrong.
    """
    unknown = [k for k in data if k not in _TOP_KEYS]
    if unknown:
        raise InputError(f"{source}: unknown key {unknown[0]!r} (a sweep file has {', '.join(_TOP_KEYS)})")
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"{source}: seed must be a non-negative integer (got {seed!r})")
    runs = data.get("runs")
    if runs is not None and (isinstance(runs, bool) or not isinstance(runs, int) or runs < 1):
        raise InputError(f"{source}: runs must be a positive integer (got {runs!r})")
    base = data.get("base", {})
    if not isinstance(base, dict):
        raise InputError(f"{source}: base must be a table of scenario fields")
    axes_table = data.get("axes", {})
    if not isinstance(axes_table, dict):
        raise InputError(f"{source}: axes must be a table")
    axes = tuple(_collect_axes(axes_table, "", f"{source}: axes"))
    return SweepSpec(seed=seed, runs=runs, base=base, axes=axes, source=source)


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file (.toml).

    Raises:
        InputError: the file is missing, is not TOML, or a key is wrong (the message names it).
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError as err:
        raise InputError(f"sweep file {path} does not exist") from err
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"sweep file {path} is not valid TOML ({err})") from err
    return sweep_from_mapping(data, source=str(path))


__all__ = ["Axis", "GridAxis", "RangeAxis", "SweepSpec", "ValuesAxis", "load_sweep", "sweep_from_mapping"]
