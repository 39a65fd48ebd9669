"""What a run shows and writes beside `report.json`: video, live viewer, final picture, report.html.

`knifegrip.episode.run_scenario` makes a `RunOutputs` before the episode (so a missing display
or GL backend fails before any simulation), lets its `observer` watch the episode, and at the
end has it write the files::

    with RunOutputs(scene.model, out, scenario.outputs, view_speed=None) as outputs:
        run = run_pivot(scene, settings, observer=fan_out(progress, outputs.observer))
        report = ...                   # the report dict of the run
        outputs.finish(report)         # episode.mp4 closed, final_grasp.png; names in report["outputs"]
        outputs.write_html(report)     # report.html
    # leaving the block waits for the viewer window, if one is open

With `out_dir=None` (sweeps) nothing is rendered or written; only a viewer asked for by
`view_speed` is opened. `regenerate(out)` is `knifegrip plot DIR`: the plots again from
`timeseries.npz`, and the page.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import TracebackType
from typing import Protocol

import mujoco

from knifegrip.errors import InputError, KnifegripError
from knifegrip.phases.machine import TickObserver
from knifegrip.report import offload
from knifegrip.phases.observers import fan_out
from knifegrip.record.episode_log import EpisodeLog, load_timeseries
from knifegrip.report.html import FINAL_GRASP_PNG, REPORT_HTML, VIDEO_MP4, write_html_report
from knifegrip.report.render import RenderError, check_camera, render_final_grasp
from knifegrip.report.video import VideoRecorder
from knifegrip.report.viewer import LiveViewer
from knifegrip.world.scene import Camera

TIMESERIES_NPZ = "timeseries.npz"
REPORT_JSON = "report.json"


class OutputOptions(Protocol):
    """What a run writes besides its report (`knifegrip.scenario_sections.OutputsScenario` is one)."""

    @property
    def video(self) -> bool:
        """Whether to write episode.mp4."""
        ...

    @property
    def html(self) -> bool:
        """Whether to write report.html and the final picture."""
        ...

    @property
    def camera(self) -> Camera:
        """The camera of the video, the final picture and the viewer."""
        ...


class RunOutputs:
    """The observers of one run and the writer of its outputs (see the module docstring).

    Args:
        model: the episode's model (only read; pictures use copies of it).
        out_dir: the run's directory; None renders and writes nothing.
        options: which files to write (`video`, `html`) and from which `camera`.
        view_speed: play the episode live in the viewer at this multiple of real time; None: no viewer.

    Raises:
        InputError: an unknown camera, no display for the viewer, a non-positive speed.
        RenderError: no offscreen GL for the video.
    """

    def __init__(self, model: mujoco.MjModel, out_dir: Path | None, options: OutputOptions, *,
                 view_speed: float | None = None) -> None:
        check_camera(model, options.camera)
        self._model = model
        self._out = None if out_dir is None else Path(out_dir)
        self._options = options
        self._data: mujoco.MjData | None = None
        self._viewer = None if view_speed is None else LiveViewer(model, speed=view_speed, camera=options.camera)
        self._video = None
        if self._out is not None and options.video:
            self._out.mkdir(parents=True, exist_ok=True)
            try:
                self._video = VideoRecorder(model, self._out / VIDEO_MP4, camera=options.camera)
            except BaseException:
                self.close(wait=False)
                raise
        self._pictured = self._out is not None and options.html
        self.observer: TickObserver | None = fan_out(self._video, self._viewer, self._keep if self._pictured else None)
        """What watches the episode (None when nothing does)."""

    def _keep(self, data: mujoco.MjData, phase: str, log: EpisodeLog | None, tick: int) -> None:
        """Keeps the episode's data, to picture its last state."""
        self._data = data

    def finish(self, report: dict) -> dict:
        """Close the video and picture the final state; record them in `report` (changed in place).

        Adds `final_grasp` ({"file", "camera"} or {"file": None, "error"}), the files it will
        have written to `report["outputs"]` (report.html included, written by `write_html`),
        and the video's rendering wall time to `report["timing"]`.
        """
        written = []
        if self._video is not None:
            summary = self._video.close()
            report.setdefault("timing", {})["video_wall_s"] = summary.render_wall_s
            written.append(VIDEO_MP4)
        if self._pictured:
            report["final_grasp"] = self._picture_final_state()
            if report["final_grasp"]["file"]:
                written.append(FINAL_GRASP_PNG)
            written.append(REPORT_HTML)
        report["outputs"] = [*report.get("outputs", []), *written]
        return report

    def write_html(self, report: dict) -> Path | None:
        """Write report.html of `report` (plain JSON data) if the options ask for it."""
        return write_html_report(report, self._out) if self._pictured else None

    def _picture_final_state(self) -> dict:
        if self._data is None:
            return {"file": None, "error": "the episode never ran a control tick"}
        try:
            render_final_grasp(self._model, self._data, self._out / FINAL_GRASP_PNG, self._options.camera)
        except RenderError as err:
            print(f"knifegrip: no picture of the final state: {err}", file=sys.stderr)
            return {"file": None, "error": str(err).rstrip(".")}
        return {"file": FINAL_GRASP_PNG, "camera": self._options.camera}

    def close(self, *, wait: bool = True) -> None:
        """Finish the video file (if `finish` did not) and close the viewer, first waiting for
        the user to close its window if `wait`."""
        if self._video is not None:
            self._video.close()
        if self._viewer is not None:
            self._viewer.close(wait=wait)

    def __enter__(self) -> RunOutputs:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.close(wait=exc_type is None)


PLOTS_TIMEOUT_S = 600.0
"""Longest the plots' process may take [s]."""


def start_plots(out_dir: Path) -> subprocess.Popen:
    """Draw the plots of DIR/timeseries.npz in a process of their own (`knifegrip.report.offload`:
    matplotlib's ~80 MB never join the episode's process), while the caller goes on."""
    return offload.start("knifegrip.report.plots", str(out_dir))


def finish_plots(child: subprocess.Popen) -> list[str]:
    """The names of the plots `start_plots` wrote, once it has.

    Raises:
        KnifegripError: the plots could not be drawn (the message says why).
    """
    out, failure = offload.finish(child, timeout=PLOTS_TIMEOUT_S)
    if failure is not None:
        raise KnifegripError(f"the plots could not be drawn: {failure}")
    return out.decode().split()


def regenerate(out_dir: Path) -> list[Path]:
    """`knifegrip plot DIR`: rewrite the plots from DIR/timeseries.npz and DIR/report.html.

    Raises:
        InputError: DIR/timeseries.npz or DIR/report.json missing or malformed.
    """
    from knifegrip.report.plots import plot_timeseries  # noqa: PLC0415 (matplotlib is slow to import)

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


__all__ = ["OutputOptions", "RunOutputs", "finish_plots", "regenerate", "start_plots"]
