"""The episode's per-tick time series: preallocated once, filled in the 2 ms loop, saved at the end.

The runner knows the largest number of control ticks before it starts, so every field is one
array of ``capacity`` rows allocated up front, and recording a tick is plain numpy item
assignment into attributes of the log::

    log = EpisodeLog(n_ticks, phase_names=("settle", "squeeze", "pivot"))
    t, c = log.t, log.c                # bind once, outside the loop
    for i in range(n_ticks):
        t[i] = data.time
        c[i] = data.xpos[knife]
        ...
        log.commit(i)                  # rows 0..i are now part of the log
    log.save(out / "timeseries.npz", meta={"knife": name, "p0": p0, "params": params})

No dict is built and nothing is allocated per tick. Float rows start as NaN, which means
"not applicable" (a desired value outside the phase that defines it), so a field the runner
does not write in some phase needs no code at all.

The file is a compressed ``.npz``; :func:`load_timeseries` reads it back as a read-only
:class:`TimeSeries`.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from knifegrip.errors import InputError, KnifegripError, ParameterError

SCHEMA_VERSION: int = 1
"""Version of the file layout written by :meth:`EpisodeLog.save`; bump on any incompatible change."""

NO_PHASE: int = -1
"""Value of ``phase`` (and every integer field) in a row nobody wrote."""


class FieldSpec(NamedTuple):
    """One logged quantity: the shape of one row, its dtype, its unit and what it is."""

    shape: tuple[int, ...]
    dtype: str
    unit: str
    description: str


_F = "float64"
TIMESERIES_FIELDS: Mapping[str, FieldSpec] = MappingProxyType({
    "t": FieldSpec((), _F, "s", "simulation time"),
    "phase": FieldSpec((), "int8", "1", "index into phase_names (-1: none)"),
    "c_des": FieldSpec((3,), _F, "m", "desired knife centre of mass, world"),
    "c": FieldSpec((3,), _F, "m", "knife centre of mass, world"),
    "R_des": FieldSpec((3, 3), _F, "1", "desired knife orientation, world"),
    "R": FieldSpec((3, 3), _F, "1", "knife orientation, world"),
    "omega_des": FieldSpec((3,), _F, "rad/s", "desired knife angular velocity, world"),
    "omega": FieldSpec((3,), _F, "rad/s", "knife angular velocity, world"),
    "pivot_angle_des": FieldSpec((), _F, "rad", "desired rotation about the pivot axis since K1"),
    "pivot_angle": FieldSpec((), _F, "rad", "rotation about the pivot axis since K1"),
    "f0_des": FieldSpec((), _F, "N", "desired board normal force on the knife point"),
    "f0": FieldSpec((), _F, "N", "board normal force on the knife point"),
    "f1_des": FieldSpec((3,), _F, "N", "desired thumb contact force on the knife, world"),
    "f1": FieldSpec((3,), _F, "N", "thumb contact force on the knife, world"),
    "f2_des": FieldSpec((3,), _F, "N", "desired index contact force on the knife, world"),
    "f2": FieldSpec((3,), _F, "N", "index contact force on the knife, world"),
    "thumb_normal_des": FieldSpec((), _F, "N", "desired thumb normal force"),
    "thumb_normal": FieldSpec((), _F, "N", "thumb normal force"),
    "tip": FieldSpec((3,), _F, "m", "knife point position, world"),
    "palm_pos_des": FieldSpec((3,), _F, "m", "desired palm frame origin, world"),
    "palm_pos": FieldSpec((3,), _F, "m", "palm frame origin, world"),
    "palm_rot_err": FieldSpec((), _F, "rad", "palm orientation error"),
    "tau_arm": FieldSpec((6,), _F, "N·m", "arm joint torques"),
    "ctrl_hand": FieldSpec((20,), _F, "N·m", "hand motor torques"),
    "saturated": FieldSpec((), "bool", "1", "any motor at its limit"),
    "thumb_contact": FieldSpec((), "bool", "1", "thumb touches the knife"),
    "index_contact": FieldSpec((), "bool", "1", "index finger touches the knife"),
    "board_contact": FieldSpec((), "bool", "1", "knife touches the board"),
    "palm_contact": FieldSpec((), "bool", "1", "palm touches the knife"),
})
"""The standard fields, name -> spec. Add fields with ``{**TIMESERIES_FIELDS, "xi": FieldSpec(...)}``."""

RESERVED_NAMES: frozenset[str] = frozenset({"phase_names", "schema_version", "meta", "field_info", "n"})
"""File entries that are not fields, so no field may take their name."""

_INSTANCE_ATTRS = frozenset({"capacity", "phase_names", "fields", "n"})
_DTYPES = frozenset({"float64", "float32", "int8", "int16", "int32", "int64", "bool"})


class LogCapacityError(KnifegripError, IndexError):
    """A tick beyond the capacity the log was created with (a bug in the runner's tick count)."""


class TimeSeriesFileError(InputError):
    """A time-series file that is missing, unreadable or not one knifegrip wrote."""


def _fill_value(dtype: np.dtype[Any]) -> float | int | bool:
    if dtype.kind == "f":
        return np.nan
    if dtype.kind == "b":
        return False
    return NO_PHASE


def _check_fields(fields: Mapping[str, FieldSpec]) -> None:
    # Fields become attributes of EpisodeLog, so a field named after a method would hide it.
    taken = RESERVED_NAMES | _INSTANCE_ATTRS | {a for a in dir(EpisodeLog) if not a.startswith("__")}
    for name, spec in fields.items():
        if not name.isidentifier() or name.startswith("_") or name in taken:
            raise ParameterError(
                f"field name {name!r} must be a public identifier and not one of {sorted(taken)}."
            )
        if spec.dtype not in _DTYPES:
            raise ParameterError(f"field {name!r} has dtype {spec.dtype!r}; use one of {sorted(_DTYPES)}.")
        if any(not isinstance(d, int) or d < 1 for d in spec.shape):
            raise ParameterError(f"field {name!r} has shape {spec.shape}; dimensions must be positive ints.")


def _check_phase_names(phase_names: Sequence[str]) -> tuple[str, ...]:
    names = tuple(phase_names)
    if not names or len(set(names)) != len(names) or not all(isinstance(p, str) and p for p in names):
        raise ParameterError(f"phase_names must be distinct non-empty strings, got {names!r}.")
    if len(names) > np.iinfo(np.int8).max:
        raise ParameterError(f"at most 127 phases fit the int8 phase field, got {len(names)}.")
    return names


def _json_default(value: object) -> object:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"meta value of type {type(value).__name__} is not JSON serialisable")


class EpisodeLog:
    """A fixed-capacity per-tick log; each field is an attribute holding a ``(capacity, *shape)`` array.

    Write row ``i`` by item assignment (``log.f0[i] = f``, ``log.c[i] = pos``), then call
    :meth:`commit`. Rows past :attr:`n` are ignored by :meth:`save`.

    Args:
        capacity: largest number of ticks the episode can run [1], >= 1.
        phase_names: names the ``phase`` field indexes, in order.
        fields: name -> spec of every field; the standard set by default.

    Raises:
        ParameterError: a capacity below 1, bad phase names or a bad field spec.
    """

    # The standard fields, declared for readers and type checkers; __init__ sets them.
    t: NDArray[np.float64]
    phase: NDArray[np.int8]
    c_des: NDArray[np.float64]
    c: NDArray[np.float64]
    R_des: NDArray[np.float64]
    R: NDArray[np.float64]
    omega_des: NDArray[np.float64]
    omega: NDArray[np.float64]
    pivot_angle_des: NDArray[np.float64]
    pivot_angle: NDArray[np.float64]
    f0_des: NDArray[np.float64]
    f0: NDArray[np.float64]
    f1_des: NDArray[np.float64]
    f1: NDArray[np.float64]
    f2_des: NDArray[np.float64]
    f2: NDArray[np.float64]
    thumb_normal_des: NDArray[np.float64]
    thumb_normal: NDArray[np.float64]
    tip: NDArray[np.float64]
    palm_pos_des: NDArray[np.float64]
    palm_pos: NDArray[np.float64]
    palm_rot_err: NDArray[np.float64]
    tau_arm: NDArray[np.float64]
    ctrl_hand: NDArray[np.float64]
    saturated: NDArray[np.bool_]
    thumb_contact: NDArray[np.bool_]
    index_contact: NDArray[np.bool_]
    board_contact: NDArray[np.bool_]
    palm_contact: NDArray[np.bool_]

    def __init__(
        self,
        capacity: int,
        *,
        phase_names: Sequence[str],
        fields: Mapping[str, FieldSpec] = TIMESERIES_FIELDS,
    ) -> None:
        if not isinstance(capacity, (int, np.integer)) or capacity < 1:
            raise ParameterError(f"capacity must be a positive int, got {capacity!r}.")
        _check_fields(fields)
        self.capacity = int(capacity)
        self.phase_names = _check_phase_names(phase_names)
        self.fields: Mapping[str, FieldSpec] = MappingProxyType(dict(fields))
        self.n = 0
        """Number of committed rows."""
        self._arrays: dict[str, np.ndarray] = {}
        for name, spec in self.fields.items():
            dtype = np.dtype(spec.dtype)
            arr = np.full((self.capacity, *spec.shape), _fill_value(dtype), dtype=dtype)
            self._arrays[name] = arr
            setattr(self, name, arr)

    def __getitem__(self, name: str) -> np.ndarray:
        """The full ``(capacity, *shape)`` array of field `name`."""
        try:
            return self._arrays[name]
        except KeyError:
            raise KeyError(f"no field {name!r}; the fields are {list(self._arrays)}") from None

    def commit(self, i: int) -> None:
        """Mark rows ``0..i`` as written (``n = i + 1``); call once per tick after writing row `i`.

        Raises:
            LogCapacityError: `i` outside ``[0, capacity)``.
        """
        if not 0 <= i < self.capacity:
            raise LogCapacityError(f"tick {i} is outside the log's capacity of {self.capacity} rows.")
        self.n = i + 1

    def record(self, i: int, **values: ArrayLike) -> None:
        """Write the given fields of row `i` and commit it: the convenient, slower path.

        Raises:
            KeyError: a name that is not a field (the message lists the fields).
            LogCapacityError: `i` outside ``[0, capacity)``.
        """
        if not 0 <= i < self.capacity:
            raise LogCapacityError(f"tick {i} is outside the log's capacity of {self.capacity} rows.")
        for name, value in values.items():
            self[name][i] = value
        self.n = i + 1

    def timeseries(self, *, meta: Mapping[str, Any] | None = None) -> TimeSeries:
        """A read-only copy of the committed rows, as :func:`load_timeseries` would return it."""
        arrays = {name: arr[: self.n].copy() for name, arr in self._arrays.items()}
        info = {name: (spec.unit, spec.description) for name, spec in self.fields.items()}
        return TimeSeries(arrays, phase_names=self.phase_names, meta=dict(meta or {}),
                          n=self.n, field_info=info)

    def save(self, path: str | os.PathLike[str], *, meta: Mapping[str, Any] | None = None) -> Path:
        """Write the committed rows to a compressed ``.npz`` at exactly `path`, atomically.

        The file holds each field truncated to :attr:`n` rows, ``phase_names`` (str array),
        ``schema_version`` (int), ``n`` (int), ``meta`` (JSON string of `meta`; numpy values
        become lists) and ``field_info`` (JSON: name -> [unit, description]).

        Raises:
            TypeError: a value in `meta` that JSON cannot represent.
        """
        path = Path(path)
        entries: dict[str, np.ndarray] = {name: arr[: self.n] for name, arr in self._arrays.items()}
        entries["phase_names"] = np.array(self.phase_names, dtype=str)
        entries["schema_version"] = np.array(SCHEMA_VERSION, dtype=np.int64)
        entries["n"] = np.array(self.n, dtype=np.int64)
        entries["meta"] = np.array(json.dumps(dict(meta or {}), default=_json_default))
        info = {name: [spec.unit, spec.description] for name, spec in self.fields.items()}
        entries["field_info"] = np.array(json.dumps(info))
        # Write to a sibling and rename, so an interrupted run never leaves half a file behind.
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez_compressed(f, **entries)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return path


class TimeSeries(Mapping[str, NDArray[Any]]):
    """A loaded episode log: a read-only mapping field name -> ``(n, *shape)`` array.

    The constructor takes ownership of `arrays` and marks them read-only.

    Attributes:
        phase_names: names the ``phase`` field indexes.
        meta: the dict the runner saved (knife name, p0, parameters, ...).
        n: number of rows.
        field_info: name -> (unit, description) of every field.
    """

    def __init__(
        self,
        arrays: Mapping[str, np.ndarray],
        *,
        phase_names: Sequence[str],
        meta: dict[str, Any],
        n: int,
        field_info: Mapping[str, tuple[str, str]],
    ) -> None:
        for arr in arrays.values():
            arr.flags.writeable = False
        self._arrays = dict(arrays)
        self.phase_names: tuple[str, ...] = tuple(phase_names)
        self.meta = meta
        self.n = n
        self.field_info: Mapping[str, tuple[str, str]] = MappingProxyType(dict(field_info))

    def __getitem__(self, name: str) -> NDArray[Any]:
        try:
            return self._arrays[name]
        except KeyError:
            raise KeyError(f"no field {name!r}; the fields are {list(self._arrays)}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)

    def __repr__(self) -> str:
        return f"TimeSeries(n={self.n}, fields={list(self._arrays)}, phases={list(self.phase_names)})"

    def phase_segments(self) -> list[tuple[str, int, int]]:
        """Maximal runs of equal ``phase`` as ``(name, start_row, stop_row)``, stop exclusive.

        Rows with no phase (-1) are left out; an empty list when there is no ``phase`` field.
        """
        if "phase" not in self._arrays or self.n == 0:
            return []
        phase = self._arrays["phase"]
        cuts = np.flatnonzero(np.diff(phase)) + 1
        starts = np.concatenate(([0], cuts))
        stops = np.concatenate((cuts, [self.n]))
        return [(self.phase_names[int(phase[a])], int(a), int(b))
                for a, b in zip(starts, stops) if 0 <= phase[a] < len(self.phase_names)]


def _scalar_json(npz: np.lib.npyio.NpzFile, key: str, where: Path) -> Any:
    try:
        return json.loads(str(npz[key][()]))
    except (KeyError, ValueError) as err:
        raise TimeSeriesFileError(f"{where} has no valid {key} entry ({err}).") from None


def load_timeseries(path: str | os.PathLike[str]) -> TimeSeries:
    """Read a file written by :meth:`EpisodeLog.save`.

    Raises:
        TimeSeriesFileError: the file is missing, not an ``.npz``, of another schema version,
            or its entries disagree (the message says which).
    """
    path = Path(path)
    if not path.is_file():
        raise TimeSeriesFileError(f"there is no time-series file at {path}.")
    # np.load leaks its file handle when the archive is damaged, so the handle is ours.
    with open(path, "rb") as fh:
        try:
            npz = np.load(fh, allow_pickle=False)
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as err:
            raise TimeSeriesFileError(f"{path} is not a readable .npz time-series file ({err}).") from None
        if not isinstance(npz, np.lib.npyio.NpzFile):
            raise TimeSeriesFileError(f"{path} is a single .npy array, not an .npz time-series file.")
        with npz:
            try:
                keys = set(npz.files)
                if "schema_version" not in keys:
                    raise TimeSeriesFileError(
                        f"{path} is not a knifegrip time series: it has no schema_version entry."
                    )
                version = int(npz["schema_version"])
                if version != SCHEMA_VERSION:
                    raise TimeSeriesFileError(
                        f"{path} has time-series schema version {version}, "
                        f"but this knifegrip reads {SCHEMA_VERSION}."
                    )
                missing = {"phase_names", "n", "meta", "field_info"} - keys
                if missing:
                    raise TimeSeriesFileError(f"{path} lacks the entries {sorted(missing)}.")
                n = int(npz["n"])
                phase_names = tuple(str(p) for p in npz["phase_names"])
                meta = _scalar_json(npz, "meta", path)
                info = {k: (str(v[0]), str(v[1])) for k, v in _scalar_json(npz, "field_info", path).items()}
                arrays = {k: npz[k] for k in sorted(keys - RESERVED_NAMES)}
            except (zipfile.BadZipFile, ValueError, OSError, EOFError) as err:
                raise TimeSeriesFileError(f"{path} is a damaged .npz time-series file ({err}).") from None
    order = [k for k in info if k in arrays] + [k for k in arrays if k not in info]
    arrays = {k: arrays[k] for k in order}
    short = [k for k, a in arrays.items() if a.ndim == 0 or a.shape[0] != n]
    if short:
        raise TimeSeriesFileError(f"{path} says it has {n} rows but the fields {short} do not.")
    if "phase" in arrays and n and (arrays["phase"].min() < NO_PHASE or arrays["phase"].max() >= len(phase_names)):
        raise TimeSeriesFileError(f"{path} has phase indices outside its {len(phase_names)} phase_names.")
    if not isinstance(meta, dict):
        raise TimeSeriesFileError(f"{path} has a meta entry that is not a JSON object.")
    return TimeSeries(arrays, phase_names=phase_names, meta=meta, n=n, field_info=info)
