"""The benchmark's measuring instruments (not its timings: no test here depends on speed)."""

import json

import numpy as np
import pytest

from knifegrip import bench
from knifegrip.cli import main
from knifegrip.geometry import resolve_knife
from knifegrip.sim.scene import SceneConfig, compile_scene


@pytest.fixture(scope="module")
def recorded():
    scene = compile_scene(SceneConfig(knife=resolve_knife("chef")))
    return scene, bench._instrumented(scene)


def test_replaying_the_recorded_ctrl_retraces_the_episode(recorded):
    """The robot moves only through ctrl and nothing else writes the state: the open-loop replay
    of the episode's ctrl from its initial state ends in the same state, bit for bit."""
    scene, inst = recorded
    assert inst.recorder.n == inst.run.log.n
    _, identical = bench._replay(scene, inst.recorder)
    assert identical


def test_a_perturbed_ctrl_does_not_retrace(recorded):
    scene, inst = recorded
    rec = inst.recorder
    rec.ctrl[rec.n // 2, 0] += 1e-9
    try:
        _, identical = bench._replay(scene, rec)
    finally:
        rec.ctrl[rec.n // 2, 0] -= 1e-9
    assert not identical


def test_every_tick_is_split_into_controller_and_planning(recorded):
    _, inst = recorded
    n = inst.recorder.n
    switches = int(np.count_nonzero(np.diff(inst.run.log.phase[:n])))
    assert len(inst.controller_us) == n - 1 - switches
    assert np.all(inst.controller_us > 0)
    assert set(inst.phase_us) == set(inst.run.log.phase_names)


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
