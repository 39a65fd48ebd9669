"""The controllers know the world only through `knifegrip.control.sensing`.

The layering test checks imports; these check the code itself. A phase decides (its `enter`,
`control`, `advance`, `done` and `target`) from the episode's sensed reading, the robot model fed
by the encoders, the plan and its own state — never from the simulation's `mjData`, the judge's
truth or the log of the judge's forces. A controller module touches no `mjData` but the private
one of its robot model. Each rule is a fact about the source, checked on every module.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import knifegrip

PACKAGE = Path(knifegrip.__file__).parent
DECISIONS = {"enter", "control", "advance", "done", "target"}
"""The methods of a phase that choose what the robot does next."""
WORLD = {"data", "truth", "true_reading", "log"}
"""The episode's attributes that hold the simulation and the judge's view of it."""
JUDGE_GATES = {("grasp_phases.py", "Lift", "done", "board_gap")}
"""Where a phase's end is the judge's verdict on the truth, not a control decision: the lift
ends once the judge sees the knife clear of the board (else it times out as a failure)."""


def _phase_modules() -> list[Path]:
    return sorted((PACKAGE / "phases").glob("*.py"))


def _decision_reads(path: Path) -> list[tuple[str, str, str, str]]:
    """(file, class, method, attribute) for every `ep.<attribute>` in a phase's decisions, and
    ('data' as attribute) for every bare name `data` read there."""
    found = []
    for cls in (n for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, ast.ClassDef)):
        for fn in (n for n in cls.body if isinstance(n, ast.FunctionDef) and n.name in DECISIONS):
            for node in ast.walk(fn):
                if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "ep":
                    found.append((path.name, cls.name, fn.name, node.attr))
                elif isinstance(node, ast.Name) and node.id == "data" and isinstance(node.ctx, ast.Load):
                    found.append((path.name, cls.name, fn.name, "data"))
    return found


@pytest.mark.parametrize("path", _phase_modules(), ids=lambda p: p.name)
def test_no_phase_decides_from_the_simulation_or_the_judge(path: Path) -> None:
    reads = _decision_reads(path)
    world = [r for r in reads if r[3] in WORLD]
    assert not world, f"phase decisions that read the world: {world}"
    gates = {r for r in reads if r[3] == "board_gap"}
    assert gates <= JUDGE_GATES, f"truth read outside the judge's gates: {gates - JUDGE_GATES}"


def test_the_scan_sees_a_phase_that_reads_the_simulation(tmp_path: Path) -> None:
    """The rule above catches what it is meant to (a phase planning from the world's qpos)."""
    bad = tmp_path / "bad_phase.py"
    bad.write_text("class P:\n    def advance(self, ep):\n        q = ep.data.qpos.copy()\n"
                   "    def done(self, ep):\n        data = ep.reading\n        return data\n")
    assert [r[2:] for r in _decision_reads(bad)] == [("advance", "data"), ("done", "reading"), ("done", "data")]


def _mjdata_sources(path: Path) -> list[str]:
    """How each function in `path` may reach an `mjData`: the names of its parameters annotated
    `mujoco.MjData`, as 'function(parameter)'."""
    out = []
    for fn in (n for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, ast.FunctionDef)):
        for arg in fn.args.args + fn.args.kwonlyargs:
            if arg.annotation is not None and ast.unparse(arg.annotation).endswith("MjData"):
                out.append(f"{fn.name}({arg.arg})")
    return out


PRIVATE_DATA = {"robot_model.py": ["load_sensed_state(data)"]}
"""Control functions that take an `mjData`: the robot model's private one only (its caller
passes `RobotModel.data`, never the simulation's)."""


@pytest.mark.parametrize("path", sorted(p for p in (PACKAGE / "control").glob("*.py") if p.name != "sensing.py"),
                         ids=lambda p: p.name)
def test_only_the_sensing_module_takes_the_simulation(path: Path) -> None:
    """sensing.py, the boundary itself, is the one module left out."""
    assert _mjdata_sources(path) == PRIVATE_DATA.get(path.name, [])
