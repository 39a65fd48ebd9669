"""`run_scenario` and its outputs: observers combine, watching changes nothing, out=None renders nothing."""

from __future__ import annotations

import contextlib
import io
import json

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest
from rich.console import Console

from knifegrip.episode import run_scenario
from knifegrip.phases.observers import fan_out
from knifegrip.progress import LiveProgress
from knifegrip.report.video import FPS
from knifegrip.scenario import Scenario, override
from knifegrip.sweep.worker import default_episode

SHORT = {"timing.settle": 0.1, "timing.approach": 0.3, "timing.descend": 0.2, "timing.close": 0.2,
         "timing.preload": 0.1, "timing.t01": 0.3, "timing.t12": 0.4, "timing.hold": 0.05,
         "phases": "pivot"}
"""A 1.65 s phase-1 episode through every phase, knife in the fingers (it fails on point slip)."""


def test_fan_out_calls_each_in_order_and_drops_none() -> None:
    calls = []

    def a(*args):
        calls.append(("a", args))

    def b(*args):
        calls.append(("b", args))

    assert fan_out() is None and fan_out(None, None) is None
    assert fan_out(None, a) is a
    fan_out(a, None, fan_out(b, a))("data", "pivot", "log", 7)
    assert calls == [("a", ("data", "pivot", "log", 7)), ("b", ("data", "pivot", "log", 7)), ("a", ("data", "pivot", "log", 7))]


class _Window:
    """Stands in for `mujoco.viewer.launch_passive`'s handle; its "user" closes it once it shows
    the state at `end_s`."""

    def __init__(self, model, data, end_s: float) -> None:
        self.data, self.end_s, self.shown = data, end_s, []
        self.opt, self.cam = mujoco.MjvOption(), mujoco.MjvCamera()

    def lock(self):
        return contextlib.nullcontext()

    def sync(self):
        self.shown.append(float(self.data.time))

    def is_running(self):
        return self.data.time < self.end_s - 1e-9

    def close(self):
        pass


def test_progress_video_and_viewer_together_change_nothing(tmp_path, monkeypatch) -> None:
    import mujoco.viewer  # noqa: PLC0415

    scenario = override(Scenario(), SHORT)
    plain = run_scenario(scenario, tmp_path / "plain")
    end_s = plain["timing"]["sim_s"]
    windows = []
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(mujoco.viewer, "launch_passive", lambda m, d: windows.append(_Window(m, d, end_s)) or windows[-1])
    ticks = []
    stream = io.StringIO()
    with LiveProgress(Console(file=stream, force_terminal=True, width=120)) as live:
        observer = fan_out(live, lambda data, phase, log, tick: ticks.append(tick))
        watched = run_scenario(override(scenario, {"outputs.video": True}), tmp_path / "watched",
                               observer=observer, view_speed=5.0)
    # every observer saw every control tick: the recorder each once, the line and the viewer drew
    with np.load(tmp_path / "plain" / "timeseries.npz") as x, np.load(tmp_path / "watched" / "timeseries.npz") as y:
        n = int(x["t"].shape[0])
        assert ticks == list(range(n)) and n == 825
        for name in x.files:
            assert np.array_equal(x[name], y[name], equal_nan=x[name].dtype.kind == "f"), name
    assert live.draws >= 1 and "real time" in stream.getvalue()
    (window,) = windows
    assert len(window.shown) >= 10 and window.shown[-1] == pytest.approx(end_s)
    with imageio.get_reader(tmp_path / "watched" / "episode.mp4") as reader:
        assert sum(1 for _ in reader) == int(np.floor(end_s * FPS + 0.5))
    # the same report, but for the machine's timing, the list of files and the video switch
    assert {"episode.mp4", "final_grasp.png", "report.html"} <= set(watched["outputs"])
    assert "episode.mp4" not in plain["outputs"] and "video_wall_s" in watched["timing"]
    for report in (plain, watched):
        del report["timing"], report["outputs"], report["scenario"]["outputs"]["video"]
    assert plain == watched
    assert json.loads((tmp_path / "watched" / "report.json").read_text())["final_grasp"]["camera"] == "hand"


def test_a_sweep_run_renders_and_writes_nothing(tmp_path, monkeypatch) -> None:
    def refuse(*args, **kwargs):
        raise AssertionError("a run with out=None must not render or open a window")

    for name in ("VideoRecorder", "LiveViewer", "render_final_grasp"):
        monkeypatch.setattr(f"knifegrip.report.outputs.{name}", refuse)
    monkeypatch.chdir(tmp_path)
    report = default_episode(override(Scenario(), {"phases": "settle", "outputs.video": True, "outputs.html": True}))
    assert report["success"] and "final_grasp" not in report and "video_wall_s" not in report["timing"]
    assert not {"episode.mp4", "report.html", "final_grasp.png"} & set(report["outputs"])
    assert list(tmp_path.iterdir()) == []


def test_a_full_episode_reports_the_phase_2_metrics_of_issue_4() -> None:
    """phases = "lift": through lift, present and hold, no disturbance test (whatever `disturbance` says)."""
    from knifegrip.episode import PHASE2_METRICS  # noqa: PLC0415
    from knifegrip.phases.pivot_run import PHASES  # noqa: PLC0415

    report = run_scenario(override(Scenario(knife="chef"), {"phases": "lift", "disturbance": True}))
    metrics, phase2 = report["metrics"], report["phase2"]
    names = [p["name"] for p in report["phases"]]
    assert names[:len(PHASES)] == list(PHASES) and names[-4:] == ["tighten", "lift", "present", "hold_present"]
    assert report["success"] and phase2["grasp_type"] == "power"  # palm and five digits on the handle
    assert set(PHASE2_METRICS) <= set(metrics) and metrics["disturbance_limits"] is None  # not run: null
    assert "disturbance_limits" not in phase2
    for key in set(PHASE2_METRICS) - {"disturbance_limits"}:
        assert metrics[key] == phase2[key], key
    assert metrics["lift_height_m"] >= 0.10  # the lowest point of the knife 10 cm above the board
    assert {"rh_C_thdistal", "rh_C_ffdistal"} <= set(metrics["power_grasp_links"])
    assert metrics["hold_drift_m"] < 0.005 and metrics["hold_drift_deg"] < 3.0


def test_phases_grasp_stops_once_the_grasp_is_formed() -> None:
    """phases = "grasp": phase 2 ends after the tighten (issue 4's phase 5); the metrics of the
    lift, present, hold and disturbance test are null, the grasp's are there."""
    from knifegrip.episode import PHASE2_METRICS  # noqa: PLC0415

    report = run_scenario(override(Scenario(knife="chef"), {"phases": "grasp"}))
    names = [p["name"] for p in report["phases"]]
    assert names[-1] == "tighten" and not {"lift", "present", "hold_present"} & set(names)
    assert names.index("wrap") < names.index("cage") < names.index("tighten")
    metrics = report["metrics"]
    assert report["success"] and report["failure_phase"] is None and set(PHASE2_METRICS) <= set(metrics)
    for key in ("lift_height_m", "hold_drift_m", "hold_drift_deg", "present_pose_error_deg", "disturbance_limits"):
        assert metrics[key] is None, key
    assert metrics["grasp_type"] == "power"
    assert {"rh_C_thdistal", "rh_C_ffdistal"} <= set(metrics["power_grasp_links"])  # the pinch is kept
    assert metrics["phase2_knife_motion_m"] is not None


def test_phases_pivot_reports_phase_2_metrics_as_null() -> None:
    from knifegrip.episode import PHASE2_METRICS  # noqa: PLC0415

    report = run_scenario(override(Scenario(), SHORT))
    assert "phase2" not in report and all(report["metrics"][k] is None for k in PHASE2_METRICS)
    assert "wrap" not in [p["name"] for p in report["phases"]]


def test_the_report_names_the_hand_motor_that_bounds_the_squeeze() -> None:
    report = run_scenario(override(Scenario(knife="cleaver"), SHORT))
    window, strength = report["squeeze_window"], report["squeeze_window"]["hand_strength"]
    assert strength["finger"] == "index" and strength["motor"] == "rh_FFJ2"
    assert window["upper_limit"] == "strength" and window["f_max_N"] == strength["f_max_N"]
    assert report["metrics"]["squeeze_window_N"][1] == strength["f_max_N"]
