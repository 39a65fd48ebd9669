"""The per-tick episode log: preallocation, NaN defaults, bit-exact save/load, clear file errors."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from knifegrip.errors import InputError, ParameterError
from knifegrip.record.episode_log import (
    NO_PHASE,
    SCHEMA_VERSION,
    TIMESERIES_FIELDS,
    EpisodeLog,
    FieldSpec,
    LogCapacityError,
    load_timeseries,
)

PHASES = ("settle", "squeeze", "pivot")


def _filled(capacity: int, n: int, seed: int = 0) -> EpisodeLog:
    """A log whose first `n` rows hold random values in every field, NaNs sprinkled in."""
    rng = np.random.default_rng(seed)
    log = EpisodeLog(capacity, phase_names=PHASES)
    for name, spec in TIMESERIES_FIELDS.items():
        arr = log[name]
        if arr.dtype.kind == "f":
            arr[:n] = rng.standard_normal((n, *spec.shape))
            arr[:n][rng.random((n, *spec.shape)) < 0.1] = np.nan
        elif arr.dtype.kind == "b":
            arr[:n] = rng.random((n, *spec.shape)) < 0.5
        else:
            arr[:n] = rng.integers(NO_PHASE, len(PHASES), (n, *spec.shape))
    log.commit(n - 1)
    return log


def test_every_field_is_preallocated_with_its_shape_dtype_and_default() -> None:
    log = EpisodeLog(7, phase_names=PHASES)
    assert log.n == 0 and log.capacity == 7
    for name, spec in TIMESERIES_FIELDS.items():
        arr = getattr(log, name)
        assert arr is log[name]
        assert arr.shape == (7, *spec.shape) and arr.dtype == np.dtype(spec.dtype), name
        if arr.dtype.kind == "f":
            assert np.isnan(arr).all(), name
        elif arr.dtype.kind == "b":
            assert not arr.any(), name
        else:
            assert (arr == NO_PHASE).all(), name


def test_class_annotations_declare_exactly_the_standard_fields() -> None:
    assert list(EpisodeLog.__annotations__) == list(TIMESERIES_FIELDS)


def test_round_trip_is_bit_exact_and_truncates_to_n(tmp_path: Path) -> None:
    log = _filled(50, 37)
    log.t[40] = 123.0  # written but never committed: must not reach the file
    meta = {"knife": "chef", "p0": np.array([0.1, 0.2, 0.0]), "params": {"mu": 0.5, "seed": 3}}
    path = log.save(tmp_path / "ts.npz", meta=meta)
    assert path == tmp_path / "ts.npz" and path.is_file()
    ts = load_timeseries(path)
    assert ts.n == 37 and ts.phase_names == PHASES
    assert ts.meta == {"knife": "chef", "p0": [0.1, 0.2, 0.0], "params": {"mu": 0.5, "seed": 3}}
    assert list(ts) == list(TIMESERIES_FIELDS)
    for name in TIMESERIES_FIELDS:
        got, want = ts[name], log[name][:37]
        assert got.dtype == want.dtype and got.shape == want.shape, name
        assert got.tobytes() == want.tobytes(), name  # bit for bit, NaN payloads included
    assert ts.field_info["f0"] == ("N", TIMESERIES_FIELDS["f0"].description)
    with np.load(path) as raw:
        assert int(raw["schema_version"]) == SCHEMA_VERSION
        assert json.loads(str(raw["meta"][()]))["knife"] == "chef"


def test_loaded_arrays_are_read_only(tmp_path: Path) -> None:
    ts = load_timeseries(_filled(5, 5).save(tmp_path / "ts.npz"))
    with pytest.raises(ValueError):
        ts["t"][0] = 1.0


def test_in_memory_timeseries_equals_the_loaded_one(tmp_path: Path) -> None:
    log = _filled(20, 11)
    mem, disk = log.timeseries(), load_timeseries(log.save(tmp_path / "ts.npz"))
    assert mem.n == disk.n and mem.phase_names == disk.phase_names
    for name in TIMESERIES_FIELDS:
        assert mem[name].tobytes() == disk[name].tobytes(), name
    log.t[0] = -5.0
    assert mem["t"][0] != -5.0  # a copy, not a view of the live log


def test_capacity_overflow_raises() -> None:
    log = EpisodeLog(3, phase_names=PHASES)
    for i in range(3):
        log.record(i, t=0.002 * i, phase=2, f0=1.0)
    assert log.n == 3 and log.f0[2] == 1.0 and np.isnan(log.f0_des[2])
    with pytest.raises(LogCapacityError, match="capacity of 3"):
        log.commit(3)
    with pytest.raises(LogCapacityError):
        log.record(3, t=1.0)
    with pytest.raises(IndexError):
        log.t[3] = 1.0
    assert log.n == 3


def test_record_rejects_a_misspelt_field_and_names_the_real_ones() -> None:
    log = EpisodeLog(3, phase_names=PHASES)
    with pytest.raises(KeyError, match="thumb_normal"):
        log.record(0, thumb_norml=1.0)


def test_extra_fields_are_logged_and_saved(tmp_path: Path) -> None:
    fields = {**TIMESERIES_FIELDS, "psi": FieldSpec((2,), "float64", "rad", "finger gait angles")}
    log = EpisodeLog(4, phase_names=PHASES, fields=fields)
    log.psi[1] = (0.5, -0.5)
    log.commit(1)
    ts = load_timeseries(log.save(tmp_path / "ts.npz"))
    assert ts["psi"].shape == (2, 2) and np.isnan(ts["psi"][0]).all()
    assert ts["psi"][1].tolist() == [0.5, -0.5] and ts.field_info["psi"][0] == "rad"


@pytest.mark.parametrize("name", ["save", "n", "meta", "phase_names", "_x", "not valid"])
def test_field_names_that_would_hide_the_api_are_refused(name: str) -> None:
    with pytest.raises(ParameterError, match=repr(name)):
        EpisodeLog(2, phase_names=PHASES, fields={name: FieldSpec((), "float64", "1", "")})


@pytest.mark.parametrize("kwargs", [{"capacity": 0}, {"phase_names": ()}, {"phase_names": ("a", "a")}])
def test_bad_construction_is_a_parameter_error(kwargs: dict) -> None:
    args = {"capacity": 2, "phase_names": PHASES, **kwargs}
    with pytest.raises(ParameterError):
        EpisodeLog(args.pop("capacity"), **args)


def test_phase_segments_follow_the_phase_field() -> None:
    log = EpisodeLog(6, phase_names=PHASES)
    log.phase[:6] = [0, 0, 2, 2, 2, NO_PHASE]
    log.commit(5)
    assert log.timeseries().phase_segments() == [("settle", 0, 2), ("pivot", 2, 5)]


def _one_sentence(err: pytest.ExceptionInfo[InputError]) -> None:
    text = str(err.value)
    assert text.endswith(".") and "\n" not in text and len(text) < 300


def test_missing_file_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no time-series file") as err:
        load_timeseries(tmp_path / "nope.npz")
    _one_sentence(err)


def test_garbage_file_is_an_input_error(tmp_path: Path) -> None:
    path = tmp_path / "ts.npz"
    path.write_bytes(b"this is not a zip archive")
    with pytest.raises(InputError, match="not a readable") as err:
        load_timeseries(path)
    _one_sentence(err)


def test_truncated_file_is_an_input_error(tmp_path: Path) -> None:
    path = _filled(200, 200).save(tmp_path / "ts.npz")
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(InputError) as err:
        load_timeseries(path)
    _one_sentence(err)


def test_a_foreign_npz_is_an_input_error(tmp_path: Path) -> None:
    path = tmp_path / "other.npz"
    np.savez(path, x=np.zeros(3))
    with pytest.raises(InputError, match="schema_version") as err:
        load_timeseries(path)
    _one_sentence(err)


def test_a_newer_schema_is_an_input_error(tmp_path: Path) -> None:
    src = _filled(3, 3).save(tmp_path / "ts.npz")
    dst = tmp_path / "future.npz"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.namelist():
            if item != "schema_version.npy":
                zout.writestr(item, zin.read(item))
    with open(tmp_path / "v.npy", "wb") as f:
        np.save(f, np.array(SCHEMA_VERSION + 1))
    with zipfile.ZipFile(dst, "a") as zout:
        zout.write(tmp_path / "v.npy", "schema_version.npy")
    with pytest.raises(InputError, match=f"version {SCHEMA_VERSION + 1}") as err:
        load_timeseries(dst)
    _one_sentence(err)


def test_save_writes_exactly_the_given_path(tmp_path: Path) -> None:
    path = _filled(3, 3).save(tmp_path / "episode.log")  # numpy alone would append .npz
    assert path.is_file() and sorted(p.name for p in tmp_path.iterdir()) == ["episode.log"]
    assert load_timeseries(path).n == 3
