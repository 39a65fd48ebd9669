"""What a run shows and writes beside `report.json`: video, live viewer, final picture, report.html.

`RunOutputs` is made before the episode (so a missing display or GL backend fails before any
simulation), observes it tick by tick, and at the end writes the outputs::

    outputs = RunOutputs(scene.model, out, OutputOptions(video=True))
    run = run_pivot(scene, settings, observer=outputs)
    report = ...                       # the report dict of the run
    outputs.finish(report)             # episode.mp4 closed, final_grasp.png, report.html
    (out / "report.json").write_text(json.dumps(report))
    outputs.close()                    # waits for the viewer window, if one is open

`regenerate(out)` is `knifegrip plot DIR`: the plots again from `timeseries.npz`, and the page.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import mujoco

from knifegrip.errors import InputError
from knifegrip.report.html import FINAL_GRASP_PNG, REPORT_HTML, VIDEO_MP4, write_html_report
from knifegrip.report.plots import plot_timeseries
from knifegrip.report.render import DEFAULT_CAMERA, RenderError, check_camera, render_final_grasp
from knifegrip.report.video import VideoRecorder
from knifegrip.report.viewer import LiveViewer
from knifegrip.sim.episode_log import load_timeseries

TIMESERIES_NPZ = "timeseries.npz"
REPORT_JSON = "report.json"


@dataclass(frozen=True)
class OutputOptions:
    """Which outputs a run makes besides report.json (the `outputs` of a scenario)."""

    video: bool = False
    """Write episode.mp4."""
    camera: str = DEFAULT_CAMERA
    """Camera of the video, the final picture and the viewer."""
    html: bool = True
    """Write report.html (and final_grasp.png)."""
    view: bool = False
    """Play the episode live in the viewer."""
    speed: float = 1.0
    """Viewer playback speed, as a multiple of real time."""


class RunOutputs:
    """The observer of one run and the writer of its outputs (see the module docstring).

    Raises:
        InputError: an unknown camera, no display for the viewer, no offscreen GL for the video.
    """

    def __init__(self, model: mujoco.MjModel, out_dir: Path, options: OutputOptions = OutputOptions()) -> None:
        check_camera(model, options.camera)
        self._model = model
        self._out = Path(out_dir)
        self._options = options
        self._data: mujoco.MjData | None = None
        self._viewer = LiveViewer(model, speed=options.speed, camera=options.camera) if options.view else None
        self._video = VideoRecorder(model, self._out / VIDEO_MP4, camera=options.camera) if options.video else None

    def __call__(self, data: mujoco.MjData, phase: str, log: object, tick: int) -> None:
        """Observer hook (reads `data` only); keeps the episode's data to picture its last state."""
        self._data = data
        if self._video is not None:
            self._video(data, phase, log, tick)
        if self._viewer is not None:
            self._viewer(data, phase, log, tick)

    def finish(self, report: dict) -> dict:
        """Close the video, picture the final state and write report.html; record them in `report`.

        Adds `final_grasp` ({"file", "camera"} or {"file": None, "error"}) and the new files to
        `report["outputs"]`, and the video's rendering wall time to `report["timing"]`.
        """
        written = []
        if self._video is not None:
            summary = self._video.close()
            report.setdefault("timing", {})["video_wall_s"] = summary.render_wall_s
            written.append(VIDEO_MP4)
        if self._options.html:
            report["final_grasp"] = self._picture_final_state()
            if report["final_grasp"]["file"]:
                written.append(FINAL_GRASP_PNG)
            written.append(REPORT_HTML)
        report["outputs"] = [*report.get("outputs", []), *written]
        if self._options.html:
            write_html_report(report, self._out)
        return report

    def _picture_final_state(self) -> dict:
        if self._data is None:
            return {"file": None, "error": "the episode never ran a control tick"}
        try:
            render_final_grasp(self._model, self._data, self._out / FINAL_GRASP_PNG, self._options.camera)
        except RenderError as err:
            print(f"knifegrip: no picture of the final state: {err}", file=sys.stderr)
            return {"file": None, "error": str(err).rstrip(".")}
        return {"file": FINAL_GRASP_PNG, "camera": self._options.camera}

    def close(self) -> None:
        """Wait for the viewer window to be closed, if one is open."""
        if self._viewer is not None:
            self._viewer.close()


def regenerate(out_dir: Path) -> list[Path]:
    """`knifegrip plot DIR`: rewrite the plots from DIR/timeseries.npz and DIR/report.html.

    Raises:
        InputError: DIR/timeseries.npz or DIR/report.json missing or malformed.
    """
    out_dir = Path(out_dir)
    ts = load_timeseries(out_dir / TIMESERIES_NPZ)
    report_path = out_dir / REPORT_JSON
    try:
        report = json.loads(report_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"there is no {REPORT_JSON} in {out_dir}.") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(f"{report_path} is not a readable JSON report ({err}).") from None
    if not isinstance(report, dict):
        raise InputError(f"{report_path} is not a JSON object.")
    return [*plot_timeseries(ts, out_dir), write_html_report(report, out_dir)]


__all__ = ["OutputOptions", "RunOutputs", "regenerate"]
