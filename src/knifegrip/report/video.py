"""An episode's video: offscreen frames at 30 fps of simulated time, written as H.264 MP4.

`VideoRecorder` is a per-tick observer of the episode (`knifegrip.phases.machine.TickObserver`)::

    with VideoRecorder(scene.model, out / "episode.mp4", camera="hand") as video:
        run = run_pivot(scene, settings, observer=video)
    print(video.summary)

It reads `mjData` only, so the episode is the same with and without it (tested). Frames are
picked by simulated time: frame k shows the first control tick at or after k / fps. Each frame
has the phase name and the simulated time drawn on it, and the contact points and forces.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

import mujoco
import numpy as np
from numpy.typing import NDArray

from knifegrip.report.render import DEFAULT_CAMERA, HEIGHT, WIDTH, check_camera, contact_option, draw, offscreen

FPS: int = 30
"""Frames per second of simulated time."""
MACRO_BLOCK: int = 16
"""H.264 encodes in 16 x 16 blocks: the frame size must be a multiple of it."""
FONT_SIZE: int = 22
"""Size of the overlay text [px]."""
SAMPLES: int = 0
"""Multisamples per pixel: none, which halves the frame time in software GL; the encoder
smooths the edges anyway."""


@dataclass(frozen=True)
class VideoSummary:
    path: Path
    frames: int
    sim_s: float
    """Simulated time the video covers [s]."""
    render_wall_s: float
    """Wall time spent rendering, drawing and handing frames to the encoder [s]."""

    @property
    def wall_per_sim_s(self) -> float:
        """Wall seconds of rendering per simulated second."""
        return self.render_wall_s / self.sim_s if self.sim_s > 0 else float("nan")


class VideoRecorder:
    """Renders the episode from `camera` into an MP4 at `path` while it runs.

    Raises:
        RenderError: no offscreen GL context, an unknown camera.
        ValueError: a frame size that is not a multiple of 16 px or below 640 x 480.
    """

    def __init__(self, model: mujoco.MjModel, path: Path, *, camera: str = DEFAULT_CAMERA, fps: int = FPS,
                 width: int = WIDTH, height: int = HEIGHT) -> None:
        if width % MACRO_BLOCK or height % MACRO_BLOCK or width < 640 or height < 480:
            raise ValueError(f"video frames must be at least 640 x 480 px in multiples of {MACRO_BLOCK}, got {width} x {height}.")
        check_camera(model, camera)
        import imageio.v2 as imageio  # noqa: PLC0415 (only video needs ffmpeg)
        from PIL import ImageFont  # noqa: PLC0415

        self.path = Path(path)
        self.camera = camera
        self.fps = fps
        self._half_step = 0.5 * float(model.opt.timestep)
        self._renderer = offscreen(model, width=width, height=height, samples=SAMPLES)
        self._option = contact_option()
        self._font = ImageFont.load_default(size=FONT_SIZE)
        self._writer = imageio.get_writer(
            self.path, format="FFMPEG", mode="I", fps=fps, codec="libx264", pixelformat="yuv420p",
            macro_block_size=MACRO_BLOCK, ffmpeg_log_level="error", output_params=["-preset", "fast", "-crf", "23"],
        )
        self._frames = 0
        self._t_first = self._t_last = 0.0
        self._wall = 0.0
        self.summary: VideoSummary | None = None

    def __call__(self, data: mujoco.MjData, phase: str, log: object, tick: int) -> None:
        """Observer hook: render a frame when simulated time reaches the next frame's time."""
        t = float(data.time)
        if t + self._half_step < self._frames / self.fps:
            return
        start = time.perf_counter()
        frame = draw(self._renderer, data, self.camera, self._option)
        self._writer.append_data(self._caption(frame, phase, t))
        if self._frames == 0:
            self._t_first = t
        self._t_last = t
        self._frames += 1
        self._wall += time.perf_counter() - start

    def _caption(self, frame: NDArray[np.uint8], phase: str, t: float) -> NDArray[np.uint8]:
        from PIL import Image, ImageDraw  # noqa: PLC0415

        image = Image.fromarray(frame)
        pen = ImageDraw.Draw(image, "RGBA")
        text = f"{phase}   t = {t:5.2f} s"
        left, top, right, bottom = pen.textbbox((14, 12), text, font=self._font)
        pen.rectangle((left - 8, top - 6, right + 8, bottom + 6), fill=(0, 0, 0, 150))
        pen.text((14, 12), text, font=self._font, fill=(255, 255, 255, 255))
        return np.asarray(image)

    def close(self) -> VideoSummary:
        """Finish the file (idempotent); the summary of what was written."""
        if self.summary is None:
            self._writer.close()
            self._renderer.close()
            span = self._t_last - self._t_first + 1.0 / self.fps if self._frames else 0.0
            self.summary = VideoSummary(self.path, self._frames, span, self._wall)
        return self.summary

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.close()


__all__ = ["FPS", "VideoRecorder", "VideoSummary"]
