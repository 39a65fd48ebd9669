"""The benchmark's measuring instruments (not its timings: no test here depends on speed)."""

import json

import numpy as np
import pytest

import mujoco

from knifegrip import bench, step_recorder
from knifegrip.cli import main
from knifegrip.phases.pivot_run import PHASES
from knifegrip.scenario import Scenario, override

pytestmark = pytest.mark.xdist_group("test_bench")
"""On one xdist worker: the replay tests share `recorded`, an instrumented episode."""


@pytest.fixture(scope="module")
def recorded():
    """Phase 1 only: every step a control tick, no restore (phase 2 has its own test below)."""
    return step_recorder.instrumented(bench.scenario("chef", "pivot"))


def test_the_bench_runs_the_default_episode_of_knifegrip_run():
    scen = bench.scenario("chef")
    assert scen == Scenario(knife="chef", disturbance=False)
    assert scen.phases == Scenario().phases  # follows the default, whatever it becomes
    assert bench.scenario("chef", "all", True).disturbance and bench.scenario("chef", "all").phases == "all"


def test_replaying_the_recorded_ctrl_retraces_the_episode(recorded):
    """The robot moves only through ctrl and nothing else writes the state: the open-loop replay
    of the episode's ctrl from its initial state ends in the same state, bit for bit."""
    rec = recorded.recorder
    assert rec.n == len(rec.tick_phase) and rec.n > 4000
    assert rec.control[: rec.n].all() and not rec.restores  # phase 1: every step is a control tick
    assert mujoco.mj_step is rec._step and mujoco.mj_setState is rec._set  # unwrapped after
    _, identical, _ = step_recorder.replay(rec)
    assert identical


def test_a_perturbed_ctrl_does_not_retrace(recorded):
    rec = recorded.recorder
    rec.ctrl[rec.n // 2, 0] += 1e-9
    try:
        _, identical, _ = step_recorder.replay(rec)
    finally:
        rec.ctrl[rec.n // 2, 0] -= 1e-9
    assert not identical


def test_every_tick_is_split_into_controller_and_planning(recorded):
    inst = recorded
    phase = inst.recorder.tick_phase
    switches = sum(a != b for a, b in zip(phase[:-1], phase[1:]))
    assert len(inst.controller_us) == inst.recorder.n - 1 - switches
    assert np.all(inst.controller_us > 0)
    assert list(inst.phase_us) == list(PHASES)
    assert inst.report["success"] and inst.setup_s > 0 and inst.finish_s > 0


def test_phase_2_is_recorded_with_its_restore_and_retraced():
    """With the paper's release tried (a what-if from a saved state, off by default) phase 2
    rewinds once; the replay sets the same state at the same step and still ends bit for bit
    where the episode ended."""
    inst = step_recorder.instrumented(override(bench.scenario("chef", "all"), {"grasp.try_release": True}))
    rec = inst.recorder
    assert rec.restores and not rec.control[min(rec.restores)]  # the step after a restore has no tick
    assert set(PHASES) < set(inst.phase_us)
    _, identical, _ = step_recorder.replay(rec)
    assert identical


def test_the_default_episode_never_sets_the_simulation_state_after_reset():
    """Honest physics: every phase of the default episode (the disturbance search aside, whose
    trials start from the restored held state by the issue's definition) only steps."""
    inst = step_recorder.instrumented(bench.scenario("chef", "all"))
    assert inst.report["success"] and not inst.recorder.restores
    assert "release" not in inst.phase_us


def test_compare_reports_speed_ups_both_ways():
    old = {"episode_us_per_step": 600.0, "realtime_factor": 3.0, "ratio": 9.0}
    new = {"episode_us_per_step": 200.0, "realtime_factor": 9.0, "ratio": 3.0}
    rows = {key: speed for key, _, _, speed in bench.compare(old, new)}
    assert rows == {"episode_us_per_step": 3.0, "realtime_factor": 3.0, "ratio": 3.0}


def test_cli_compare_prints_the_table(tmp_path, capsys):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps({"episode_us_per_step": 600.0}))
    b.write_text(json.dumps({"episode_us_per_step": 300.0}))
    assert main(["bench", "--compare", str(a), str(b)]) == 0
    assert "2.00x" in capsys.readouterr().out


def test_cli_compare_of_a_missing_file_is_bad_input(tmp_path, capsys):
    assert main(["bench", "--compare", str(tmp_path / "nope.json"), str(tmp_path / "nope.json")]) == 2
    assert "cannot read bench result" in capsys.readouterr().err
