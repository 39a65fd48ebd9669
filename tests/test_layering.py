"""The package is layered one way: each layer imports only the layers before it."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "knifegrip"
ORDER = ["geometry", "planning", "mechanics", "control", "sim"]
TOP = {"cli", "commands", "report"}
BASE = {"errors", "__init__", "jit", "provenance", "tolerances", "mujoco_warnings"}
"""Shared by every layer (jit loads _kernels, which imports mechanics, lazily)."""
LEAVES = ("provenance", "tolerances", "mujoco_warnings")
"""Base modules that import no other part of knifegrip but the package's `__init__`."""


def _layer(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "knifegrip" or len(parts) < 2:
        return None
    return parts[1]


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return found


@pytest.mark.parametrize("layer", ORDER)
def test_layer_imports_only_earlier_layers(layer: str) -> None:
    allowed = set(ORDER[: ORDER.index(layer) + 1]) | BASE
    for path in (SRC / layer).glob("*.py"):
        for module in _imports(path):
            target = _layer(module)
            if target is None:
                continue
            assert target in allowed, f"{path.name} ({layer}) imports {module}"


@pytest.mark.parametrize("name", LEAVES)
def test_leaf_base_modules_import_no_layer(name: str) -> None:
    for module in _imports(SRC / f"{name}.py"):
        assert _layer(module) is None, f"{name}.py imports {module}"
