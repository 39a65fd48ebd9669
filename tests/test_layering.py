"""The package's imports run one way, make no circle, and take no private name from another module.

Layers, each importing only the layers before it (and itself)::

    base (errors, jit, _kernels, mujoco_c) -> geometry -> world -> mechanics -> planning
        -> control -> record -> phases -> report -> top level (scenario, episode, sweep, bench, ...)

Every import counts: at module level, inside functions, and under ``TYPE_CHECKING``.
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "knifegrip"
BASE = ("__init__", "errors", "jit", "_kernels", "mujoco_c", "provenance", "tolerances",
        "mujoco_warnings", "fork_map")
"""The package's root modules that every layer may use."""
LAYERS = ("geometry", "world", "mechanics", "planning", "control", "record", "phases", "report")
"""The subpackages, in import order."""
TOP = ("scenario_sections", "scenario", "episode", "step_recorder", "bench", "progress", "commands", "cli", "sweep")
"""The top level: the scenario, one episode from it, sweeps, the bench, the command line."""
LEAVES = ("provenance", "tolerances", "mujoco_warnings", "fork_map")
"""Base modules that import no other part of knifegrip but the package's `__init__` and `errors`."""


def _module_name(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@cache
def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in SRC.rglob("*.py")}


def _rank(module: str) -> int:
    """0 for the base, 1.. for the layers in order, one more for the top level."""
    parts = module.split(".")
    head = parts[1] if len(parts) > 1 else "__init__"
    if head in BASE:
        return 0
    if head in LAYERS:
        return 1 + LAYERS.index(head)
    if head in TOP:
        return 1 + len(LAYERS)
    raise AssertionError(f"{module} belongs to no layer: add it to BASE, LAYERS or TOP in tests/test_layering.py")


def _target(module: str, name: str | None = None) -> str | None:
    """The package module an import of `module` (``from module import name``) reaches."""
    modules = _modules()
    if name is not None and f"{module}.{name}" in modules:
        return f"{module}.{name}"
    return module if module in modules else None


@cache
def _imports(module: str) -> tuple[tuple[str, str | None, int], ...]:
    """(imported package module, name taken from it or None, line) of every import in `module`."""
    tree = ast.parse(_modules()[module].read_text())
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("knifegrip") and not node.level:
            for alias in node.names:
                target = _target(node.module, alias.name)
                if target is not None:
                    taken = None if target == f"{node.module}.{alias.name}" else alias.name
                    found.append((target, taken, node.lineno))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("knifegrip") and _target(alias.name) is not None:
                    found.append((alias.name, None, node.lineno))
    return tuple(found)


def test_every_module_has_a_layer() -> None:
    for module in _modules():
        _rank(module)


@pytest.mark.parametrize("module", sorted(_modules()))
def test_a_module_imports_only_its_layer_and_the_layers_before_it(module: str) -> None:
    here = _rank(module)
    for target, _, line in _imports(module):
        assert _rank(target) <= here, f"{module} (line {line}) imports {target}, a later layer"


def test_no_module_takes_a_private_name_from_another() -> None:
    taken = [f"{module}:{line} takes {name} from {target}" for module in _modules()
             for target, name, line in _imports(module)
             if name is not None and name.startswith("_") and not name.startswith("__") and target != module]
    assert not taken, "\n".join(taken)


def test_no_import_circle() -> None:
    graph = {m: sorted({t for t, _, _ in _imports(m) if t != m}) for m in _modules()}
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        path.append(m)
        for t in graph[m]:
            if state.get(t) == 1:
                return path[path.index(t):] + [t]
            if t not in state and (circle := visit(t)):
                return circle
        path.pop()
        state[m] = 2
        return None

    for m in graph:
        if m not in state and (circle := visit(m)):
            pytest.fail("import circle: " + " -> ".join(circle))


def test_the_layers_are_the_package_s_directories() -> None:
    folders = {p.name for p in SRC.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert folders == set(LAYERS) | {"sweep"}


def test_the_record_reads_back_without_the_phases(tmp_path: Path) -> None:
    """What an episode leaves is read back (a time series, phase 2's metrics) without importing the
    episode's phases or controllers."""
    import subprocess  # noqa: PLC0415
    import sys  # noqa: PLC0415

    code = ("import sys, numpy as np\n"
            "from knifegrip.record.episode_log import EpisodeLog, load_timeseries\n"
            "from knifegrip.record.grasp_log import GraspLog, GraspNotes\n"
            "from knifegrip.record.grasp_metrics import grasp_metrics\n"
            "log = EpisodeLog(3, phase_names=('a',))\n"
            "log.t[0] = 1.0\n"
            "log.commit(0)\n"
            f"assert load_timeseries(log.save({str(tmp_path / 'ts.npz')!r})).n == 1\n"
            "g = GraspLog(4, 2, ('wrap', 'cage', 'release', 'reorient', 'enclose', 'tighten', 'palm_seat', 'rewrap',"
            " 'lift', 'present', 'hold_present'))\n"
            "g.link_names = ['rh_C_palm0', 'rh_C_thdistal']\n"
            "g.knife_rot[:] = np.eye(3)\n"
            "g.palm_rot[:] = np.eye(3)\n"
            "g.n = 4\n"
            "m = grasp_metrics(g, np.zeros((2, 3)), GraspNotes(), 0)\n"
            "assert m['wrap_knife_motion_m'] == 0.0 and m['phase2_mujoco_warnings'] == 0\n"
            "loaded = [n for n in sys.modules if n.startswith(('knifegrip.phases', 'knifegrip.control'))]\n"
            "assert not loaded, loaded\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={
        "PYTHONPATH": str(SRC.parent), "KNIFEGRIP_JIT": "0", "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("name", LEAVES)
def test_leaf_base_modules_import_no_layer(name: str) -> None:
    for target, _, line in _imports(f"knifegrip.{name}"):
        assert target in ("knifegrip", "knifegrip.errors"), f"{name}.py (line {line}) imports {target}"
