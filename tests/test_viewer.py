"""`--view`: a clear message without a display; with one, the viewer watches copies, at real time."""

from __future__ import annotations

import contextlib
import json
import time

import mujoco
import pytest

from knifegrip.cli import main


def test_view_without_a_display_is_one_sentence_and_exit_2(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", "--phases", "settle", "--view", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("knifegrip: error: --view needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); "
                   "use --video to record the episode instead")
    assert not (tmp_path / "report.json").exists()  # refused before the episode ran


SETTLE_S = 0.5
"""Simulated length of `run --phases settle` [s]."""


class _FakeViewer:
    """Stands in for `mujoco.viewer.launch_passive`'s handle (there is no display in the tests).

    Its "user" closes the window as soon as it shows the end of the episode."""

    def __init__(self, model, data):
        self.model, self.data = model, data
        self.shown: list[tuple[float, float]] = []
        """(wall clock [s], simulated time [s]) of every frame shown."""
        self.opt, self.cam = mujoco.MjvOption(), mujoco.MjvCamera()

    def lock(self):
        return contextlib.nullcontext()

    def sync(self):
        self.shown.append((time.perf_counter(), self.data.time))

    def is_running(self):
        return self.data.time < SETTLE_S - 1e-9

    def close(self):
        pass


def test_view_plays_copies_at_the_requested_speed(tmp_path, capsys, monkeypatch) -> None:
    import mujoco.viewer  # noqa: PLC0415

    opened = []

    def launch(model, data):
        opened.append(_FakeViewer(model, data))
        return opened[-1]

    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(mujoco.viewer, "launch_passive", launch)
    argv = ["run", "--phases", "settle", "--quiet"]
    assert main([*argv, "--out", str(tmp_path / "plain")]) == 0
    assert main([*argv, "--view", "--speed", "0.5", "--out", str(tmp_path / "view")]) == 0
    plain, viewed = (json.loads((tmp_path / d / "report.json").read_text()) for d in ("plain", "view"))
    sim_s = viewed["timing"]["sim_s"]
    for report in (plain, viewed):
        del report["timing"]
    assert plain == viewed
    (viewer,) = opened
    assert isinstance(viewer.model, mujoco.MjModel)
    # played at half real time: no frame is shown before its simulated time, twice over, has come
    (w0, t0), *rest = viewer.shown
    assert len(rest) >= 30
    assert all(w - w0 >= (t - t0) / 0.5 - 1e-3 for w, t in rest)
    assert viewer.opt.flags[mujoco.mjtVisFlag.mjVIS_CONTACTPOINT] and viewer.opt.flags[mujoco.mjtVisFlag.mjVIS_CONTACTFORCE]
    assert viewer.cam.type == mujoco.mjtCamera.mjCAMERA_FIXED and viewer.model.camera(viewer.cam.fixedcamid).name == "hand"
    # at the end it showed the final state, in its own copies of the model and the data
    assert viewer.data.time == sim_s == pytest.approx(SETTLE_S)
    assert "close the viewer window" in capsys.readouterr().err


def test_a_rerun_of_a_viewed_run_opens_no_viewer(tmp_path, capsys, monkeypatch) -> None:
    """--view is not stored in the scenario: report.json reruns without a window (and headless)."""
    import mujoco.viewer  # noqa: PLC0415

    opened = []
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(mujoco.viewer, "launch_passive", lambda m, d: opened.append(_FakeViewer(m, d)) or opened[-1])
    assert main(["run", "--phases", "settle", "--quiet", "--view", "--speed", "4", "--out", str(tmp_path / "a")]) == 0
    assert len(opened) == 1
    monkeypatch.delenv("DISPLAY")
    assert main(["run", "--config", str(tmp_path / "a" / "report.json"), "--quiet", "--out", str(tmp_path / "b")]) == 0
    assert len(opened) == 1


def test_speed_without_view_is_exit_2(tmp_path, capsys) -> None:
    assert main(["run", "--phases", "settle", "--speed", "2", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == "knifegrip: error: --speed sets the viewer's playback speed; it needs --view."
