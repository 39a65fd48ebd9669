"""The sweep file and its plan: deterministic scenarios and run ids, grids, errors that name the key."""

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from knifegrip.errors import InputError
from knifegrip.geometry import BUILTIN_KNIVES
from knifegrip.sweep.plan import plan_sweep, run_id
from knifegrip.sweep.spec import load_sweep, sweep_from_mapping

RANDOM = """
seed = 1
runs = 6
[base]
phases = "settle"
[axes]
knife = { values = ["chef", "santoku", "paring"] }
mu = { range = [0.5, 2.0] }
eta = { grid = [0.005, 0.05, 4] }
knife_offset_m = { range = [-0.02, 0.02] }
"""


def _spec(text: str, source: str = "sweep.toml"):
    return sweep_from_mapping(tomllib.loads(text), source=source)


def test_same_file_and_seed_give_the_same_list_and_ids() -> None:
    a, b = plan_sweep(_spec(RANDOM)), plan_sweep(_spec(RANDOM))
    assert [r.run_id for r in a] == [r.run_id for r in b]
    assert [r.scenario for r in a] == [r.scenario for r in b]
    assert len({r.run_id for r in a}) == 6
    other = plan_sweep(_spec(RANDOM.replace("seed = 1", "seed = 2")))
    assert {r.run_id for r in other}.isdisjoint({r.run_id for r in a})


def test_run_id_hashes_the_resolved_scenario() -> None:
    for run in plan_sweep(_spec(RANDOM)):
        assert run.run_id == run_id(run.scenario)


def test_run_ids_do_not_depend_on_the_process(tmp_path: Path) -> None:
    path = tmp_path / "sweep.toml"
    path.write_text(RANDOM)
    code = ("import sys; from knifegrip.sweep.spec import load_sweep; from knifegrip.sweep.plan import plan_sweep; "
            "print(' '.join(r.run_id for r in plan_sweep(load_sweep(sys.argv[1]))))")
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.split() == [r.run_id for r in plan_sweep(load_sweep(path))]


def test_draws_stay_in_their_ranges_and_vectors_draw_each_component() -> None:
    runs = plan_sweep(_spec(RANDOM), runs=40)
    grid = {0.005, 0.02, 0.035, 0.05}
    for r in runs:
        s = r.scenario
        assert s.knife in {"chef", "santoku", "paring"}
        assert 0.5 <= s.mu < 2.0 and r.swept["mu"] == s.mu
        assert min(abs(s.eta - g) for g in grid) < 1e-12
        assert all(-0.02 <= v < 0.02 for v in s.knife_offset_m)
        assert (r.swept["knife_offset_m.0"], r.swept["knife_offset_m.1"]) == tuple(s.knife_offset_m)
        assert s.phases == "settle"
    assert len({s.scenario.knife_offset_m[0] for s in runs}) == 40
    assert len({s.scenario.knife for s in runs}) == 3


def test_runs_override_and_a_shorter_sweep_is_a_prefix_of_a_longer_one() -> None:
    spec = _spec(RANDOM)
    assert len(plan_sweep(spec, runs=3)) == 3
    assert [r.run_id for r in plan_sweep(spec, runs=3)] == [r.run_id for r in plan_sweep(spec)][:3]


def test_without_runs_the_grid_is_the_full_product_last_axis_fastest() -> None:
    text = """
[axes]
knife = { values = ["chef", "bread"] }
mu = { grid = [0.5, 2.0, 4] }
"""
    runs = plan_sweep(_spec(text))
    assert [(r.scenario.knife, r.scenario.mu) for r in runs] == [
        (k, m) for k in ("chef", "bread") for m in (0.5, 1.0, 1.5, 2.0)
    ]
    assert [r.index for r in runs] == list(range(8))


def test_a_vector_grid_takes_every_combination_of_components() -> None:
    runs = plan_sweep(_spec("[axes]\nknife_offset_m = { grid = [-0.01, 0.01, 2] }\n"))
    assert [tuple(r.scenario.knife_offset_m) for r in runs] == [(-0.01, -0.01), (-0.01, 0.01), (0.01, -0.01), (0.01, 0.01)]


def test_dotted_axes_reach_nested_fields() -> None:
    runs = plan_sweep(_spec("[axes]\ntiming.approach = { values = [1.5, 2.5] }\n"))
    assert [r.scenario.timing.approach for r in runs] == [1.5, 2.5]
    assert list(runs[0].swept) == ["timing.approach"]


def test_a_scenario_drawn_twice_keeps_one_id_per_occurrence() -> None:
    runs = plan_sweep(_spec("runs = 3\n[axes]\nknife = { values = ['chef'] }\n"))
    first = runs[0].run_id
    assert [r.run_id for r in runs] == [first, f"{first}-2", f"{first}-3"]


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("runs = 3\nseeds = 1\n", ["seeds"]),
        ("runs = 0\n", ["runs"]),
        ("seed = -1\n", ["seed"]),
        ("[axes]\nmu = { range = [0.5, 2.0] }\n", ["axes.mu", "runs"]),
        ("runs = 2\n[axes]\nmu = { range = [2.0, 0.5] }\n", ["axes.mu.range"]),
        ("runs = 2\n[axes]\nmu = { grid = [0.5, 2.0, 0] }\n", ["axes.mu.grid"]),
        ("runs = 2\n[axes]\nmu = { values = [] }\n", ["axes.mu.values"]),
        ("runs = 2\n[axes]\nmu = { value = [1.0] }\n", ["axes.mu"]),
        ("runs = 2\n[axes]\nmux = { values = [1.0] }\n", ["mux"]),
        ("runs = 2\n[axes]\ntiming = { values = [1.0] }\n", ["timing"]),
        ("[base]\nknife_yaw_deg = 400\n", ["[base]", "knife_yaw_deg"]),
        ("[axes]\nknife_yaw_deg = { values = [0, 400] }\n", ["run 1", "knife_yaw_deg"]),
    ],
)
def test_bad_sweep_files_name_the_key(text: str, words: list[str]) -> None:
    with pytest.raises(InputError) as err:
        plan_sweep(_spec(text))
    for word in words:
        assert word in str(err.value)


def test_load_sweep_reports_a_missing_file_and_bad_toml(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        load_sweep(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("runs = [\n")
    with pytest.raises(InputError, match="bad.toml is not valid TOML"):
        load_sweep(bad)


def test_the_shipped_sweep_files_plan() -> None:
    root = Path(__file__).resolve().parents[1] / "sweeps"
    paper = plan_sweep(load_sweep(root / "paper_ranges.toml"))
    assert len(paper) == 300
    assert {r.scenario.knife for r in paper} == set(BUILTIN_KNIVES)
    assert len(plan_sweep(load_sweep(root / "smoke.toml"))) <= 6
