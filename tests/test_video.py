"""The episode video: H.264 at 30 fps of simulated time, and watching changes nothing."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest

from knifegrip.cli import main
from knifegrip.geometry import resolve_knife
from knifegrip.phases.pivot_run import run_pivot
from knifegrip.phases.pivot_settings import PivotSettings, PivotTiming
from knifegrip.report.render import RenderError
from knifegrip.report.video import FPS, VideoRecorder
from knifegrip.world.scene import SceneConfig, compile_scene

SHORT = PivotTiming(settle=0.3, approach=0.5, descend=0.3, close=0.3, preload=0.2, t01=0.3, t12=0.4, hold=0.1)
"""A 2.4 s episode through every phase (it need not succeed: it has contacts to draw)."""


def _frames(path: Path) -> tuple[dict, list[np.ndarray]]:
    with imageio.get_reader(path) as reader:
        return reader.get_meta_data(), [frame for frame in reader]  # list() would ask len(): inf


@pytest.fixture(scope="module")
def scene():
    return compile_scene(SceneConfig(knife=resolve_knife("chef")))


def test_recorder_changes_nothing_in_the_episode(scene, tmp_path) -> None:
    plain = run_pivot(scene, PivotSettings(timing=SHORT))
    # 10 fps keeps the test short; which ticks are drawn does not matter to the claim
    with VideoRecorder(scene.model, tmp_path / "short.mp4", width=640, height=480, fps=10) as video:
        watched = run_pivot(scene, PivotSettings(timing=SHORT), observer=video)
    assert watched.log.n == plain.log.n > 0
    assert plain.log.thumb_contact[: plain.log.n].any()  # the fingers touched the knife: forces were drawn
    a, b = plain.log.timeseries(), watched.log.timeseries()
    for name in a:
        assert np.array_equal(a[name], b[name], equal_nan=True), name
    assert (watched.success, watched.reason, watched.squeeze) == (plain.success, plain.reason, plain.squeeze)
    assert [(p.name, p.t_start, p.t_end) for p in watched.phases] == [(p.name, p.t_start, p.t_end) for p in plain.phases]
    # one frame every 0.1 s of simulated time, the first at t = 0, the last at or before the last
    # tick the recorder saw (within half a step)
    summary = video.summary
    last_tick = float(watched.log.t[watched.log.n - 1])
    assert summary.frames == int(np.floor((last_tick + scene.model.opt.timestep / 2) * 10)) + 1
    meta, frames = _frames(tmp_path / "short.mp4")
    assert meta["codec"] == "h264" and meta["fps"] == 10 and meta["size"] == (640, 480)
    assert len(frames) == summary.frames


def test_run_video_is_30_fps_h264_and_the_report_is_the_same_without_it(tmp_path, capsys) -> None:
    argv = ["run", "--phases", "settle", "--quiet", "--camera", "side"]
    assert main([*argv, "--out", str(tmp_path / "plain")]) == 0
    assert main([*argv, "--video", "--out", str(tmp_path / "video")]) == 0
    plain, video = (json.loads((tmp_path / d / "report.json").read_text()) for d in ("plain", "video"))
    assert "episode.mp4" in video["outputs"] and "episode.mp4" not in plain["outputs"]
    assert (plain["scenario"]["outputs"]["video"], video["scenario"]["outputs"]["video"]) == (False, True)
    for report in (plain, video):
        del report["timing"], report["outputs"], report["scenario"]["outputs"]["video"]
    assert plain == video
    meta, frames = _frames(tmp_path / "video" / "episode.mp4")
    assert meta["codec"] == "h264" and meta["fps"] == FPS
    assert meta["size"][0] >= 640 and meta["size"][1] >= 480
    assert len(frames) == 15  # 0.5 s of settling at 30 fps
    # the caption box (dark) is drawn over the top-left corner of every frame
    assert all(f[14:30, 14:60].mean() < f[200:, :].mean() for f in frames)


def test_unknown_camera_is_one_sentence_naming_the_cameras(tmp_path, capsys) -> None:
    assert main(["run", "--phases", "settle", "--video", "--camera", "nope", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("knifegrip: error:") and "\n" not in err
    assert "'nope'" in err and "hand" in err and "side" in err
    assert not (tmp_path / "report.json").exists()  # refused before the episode ran


def test_frame_size_must_suit_h264(scene, tmp_path) -> None:
    with pytest.raises(ValueError, match="640 x 480"):
        VideoRecorder(scene.model, tmp_path / "x.mp4", width=600, height=480)
    with pytest.raises(RenderError, match="unknown camera"):
        VideoRecorder(scene.model, tmp_path / "x.mp4", camera="nope")
