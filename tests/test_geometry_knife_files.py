"""Knife files and the built-in library: valid files load, every bad input names file and field."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
import tomli_w

from knifegrip.errors import InputError, KnifeFileError, UnknownKnifeError
from knifegrip.geometry import BUILTIN_KNIVES, KnifeSpec, load_knife_file, resolve_knife
from knifegrip.geometry.knife_spec import MAX_HANDLE_HEIGHT, MAX_HANDLE_THICKNESS

DATA = Path(__file__).parent / "data" / "knives"

VALID: dict[str, Any] = {
    "name": "my-chef",
    "blade": {"length": 0.20, "height": 0.045, "thickness": 0.0022, "tip": "pointed", "density": 8000},
    "handle": {"length": 0.12, "height": 0.025, "thickness": 0.019, "shape": "oval", "density": 600},
}


def test_valid_file_loads_with_si_values() -> None:
    spec = load_knife_file(DATA / "my-chef.toml")
    assert spec == KnifeSpec.model_validate(VALID)
    assert spec.blade.length == 0.20 and spec.handle.shape == "oval"


def test_optional_densities_default_to_steel_and_wood() -> None:
    spec = load_knife_file(DATA / "box-cleaver.toml")
    assert (spec.blade.density, spec.handle.density) == (8000.0, 600.0)
    assert (spec.blade.tip, spec.handle.shape) == ("square", "box")


def test_spec_is_frozen() -> None:
    spec = load_knife_file(DATA / "my-chef.toml")
    with pytest.raises(Exception):
        spec.blade.length = 1.0  # type: ignore[misc]


def _edit(path: tuple[str, ...], value: Any) -> dict[str, Any]:
    data = copy.deepcopy(VALID)
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


_DELETE = object()

BAD = [
    # (case id, data edit, field named, words that must appear)
    ("negative length", ("blade", "length"), -0.2, "blade.length", "must be positive (got -0.2)"),
    ("zero density", ("handle", "density"), 0, "handle.density", "must be positive"),
    ("missing field", ("blade", "height"), _DELETE, "blade.height", "is missing"),
    ("missing section", ("handle",), _DELETE, "handle", "is missing"),
    ("unknown field", ("blade", "colour"), "red", "blade.colour", "not a known field in [blade]"),
    ("unknown top field", ("owner",), "me", "owner", "not a known field at the top level"),
    ("wrong type", ("blade", "thickness"), "thin", "blade.thickness", "must be a number"),
    ("bool is not a number", ("handle", "length"), True, "handle.length", "must be a number"),
    ("section not a table", ("blade",), 3, "blade", "must be a table"),
    ("unknown tip", ("blade", "tip"), "round", "blade.tip", "'pointed' or 'square'"),
    ("unknown shape", ("handle", "shape"), "octagon", "handle.shape", "'oval' or 'box'"),
    ("bad name", ("name",), "my chef!", "name", "letters, digits"),
    ("non-finite", ("blade", "length"), float("inf"), "blade.length", "finite"),
    ("handle too high for the pinch", ("handle", "height"), 0.05, "handle.height", f"at most {MAX_HANDLE_HEIGHT}"),
    ("handle too thick for the wrap", ("handle", "thickness"), 0.045, "handle.thickness", f"at most {MAX_HANDLE_THICKNESS}"),
    ("blade thicker than handle", ("blade", "thickness"), 0.02, "blade.thickness", "smaller than handle.thickness"),
    ("handle too short for the pinch", ("handle", "length"), 0.02, "handle.length", "at least"),
    ("blade far too long (mm as m)", ("blade", "length"), 200.0, "blade.length", "at most 0.5 m"),
    ("denser than any metal", ("blade", "density"), 80000, "blade.density", "at most 25000.0 kg/m³"),
]


@pytest.mark.parametrize(("edit", "value", "field", "words"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_values_name_file_and_field(tmp_path: Path, edit: tuple[str, ...], value: Any, field: str, words: str) -> None:
    path = tmp_path / "my.toml"
    path.write_text(tomli_w.dumps(_edit(edit, value)))
    with pytest.raises(KnifeFileError) as info:
        load_knife_file(path)
    message = str(info.value)
    assert message.startswith(f"knife file {path}: ")
    assert field in message and words in message
    assert message.endswith(".") and message.count("\n") == 0


def test_malformed_toml(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text('name = "x"\n[blade\nlength = 0.2\n')
    with pytest.raises(KnifeFileError, match=r"knife file .*broken\.toml: is not valid TOML"):
        load_knife_file(path)


def test_unreadable_file(tmp_path: Path) -> None:
    with pytest.raises(KnifeFileError, match=r"knife file .*missing\.toml: cannot be read"):
        load_knife_file(tmp_path / "missing.toml")
    with pytest.raises(KnifeFileError, match="cannot be read"):
        load_knife_file(tmp_path)  # a directory


def test_knife_file_errors_are_input_errors() -> None:
    assert issubclass(KnifeFileError, InputError) and issubclass(UnknownKnifeError, InputError)


def test_resolve_builtin_and_file() -> None:
    assert resolve_knife("chef") is BUILTIN_KNIVES["chef"]
    assert resolve_knife(str(DATA / "my-chef.toml")).name == "my-chef"


def test_resolve_missing_toml_path_is_a_file_error() -> None:
    with pytest.raises(KnifeFileError, match="cannot be read"):
        resolve_knife("no/such/knife.toml")


def test_unknown_builtin_lists_the_names() -> None:
    with pytest.raises(UnknownKnifeError) as info:
        resolve_knife("katana")
    message = str(info.value)
    assert "'katana'" in message
    for name in BUILTIN_KNIVES:
        assert name in message


def test_library_has_the_required_knives() -> None:
    assert {"chef", "santoku", "paring", "utility", "bread", "cleaver", "nakiri"} <= set(BUILTIN_KNIVES)
    assert (BUILTIN_KNIVES["cleaver"].blade.tip, BUILTIN_KNIVES["cleaver"].handle.shape) == ("square", "box")
    assert (BUILTIN_KNIVES["nakiri"].blade.tip, BUILTIN_KNIVES["nakiri"].handle.shape) == ("square", "oval")
    for name, spec in BUILTIN_KNIVES.items():
        assert spec.name == name
        assert KnifeSpec.model_validate(spec.model_dump()) == spec  # round-trips the file schema
