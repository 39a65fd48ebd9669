"""Watching an episode live in MuJoCo's viewer (`mujoco.viewer.launch_passive`).

`LiveViewer` is a per-tick observer of the episode. The viewer gets its own copy of the model
and of the data: whatever is clicked, dragged or toggled in the window (perturbations, physics
options) acts on the copies, never on the episode. The episode's state is copied into the
viewer's and shown every `speed`/60 s of simulated time (60 frames a second of playback); before
each frame the episode sleeps until the wall clock has caught up with it, so it
plays at `speed` times real time (or slower, when the machine cannot keep up).
"""

from __future__ import annotations

import copy
import os
import sys
import threading
import time
from types import TracebackType

import mujoco

from knifegrip.errors import InputError
from knifegrip.report.gl import one_line
from knifegrip.report.render import DEFAULT_CAMERA, check_camera

FRAME_RATE_HZ = 60.0
"""Frames per second of playback."""
CLOSE_TIMEOUT_S = 5.0
"""Longest wait for the viewer's thread to tear its window down [s]."""


def require_display(instead: str = "use --video to record the episode instead") -> None:
    """Raises:
        InputError: on Linux, neither DISPLAY nor WAYLAND_DISPLAY is set (the message ends with `instead`)."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError(f"--view needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); {instead}")


class LiveViewer:
    """Shows the episode in a passive viewer window at `speed` x real time, contacts and forces drawn.

    Closing the window does not stop the episode; it runs on at full speed. At the end the
    window shows the final state until it is closed.

    Raises:
        InputError: no display, a non-positive speed, the window cannot be opened.
        RenderError: an unknown camera.
    """

    def __init__(self, model: mujoco.MjModel, *, speed: float = 1.0, camera: str = DEFAULT_CAMERA) -> None:
        if not speed > 0:
            raise InputError(f"--speed must be a positive factor of real time (got {speed}).")
        check_camera(model, camera)
        require_display()
        import mujoco.viewer  # noqa: PLC0415 (needs a display)

        self.speed = float(speed)
        self._model = copy.copy(model)
        self._data = mujoco.MjData(self._model)
        before = set(threading.enumerate())
        try:
            self._handle = mujoco.viewer.launch_passive(self._model, self._data)
        except Exception as err:  # noqa: BLE001 (GLFW/driver failures)
            raise InputError(f"cannot open the viewer ({one_line(err)})") from None
        # The window lives in a thread of its own; a process that exits while it is still
        # being torn down crashes, so `close` joins it.
        self._threads = [t for t in threading.enumerate() if t not in before]
        with self._handle.lock():
            self._handle.opt.flags[mujoco.mjtVisFlag.mjVIS_CONTACTPOINT] = True
            self._handle.opt.flags[mujoco.mjtVisFlag.mjVIS_CONTACTFORCE] = True
            self._handle.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            self._handle.cam.fixedcamid = model.camera(camera).id
        self._wall0: float | None = None
        self._next_frame_t = 0.0
        self._source: mujoco.MjData | None = None

    def __call__(self, data: mujoco.MjData, phase: str, log: object, tick: int) -> None:
        """Observer hook: a frame every 1/60 s of playback, each shown when its time has come."""
        self._source = data
        t = float(data.time)
        if t < self._next_frame_t or not self._handle.is_running():
            return
        now = time.perf_counter()
        if self._wall0 is None:
            self._wall0 = now - t / self.speed
        due = self._wall0 + t / self.speed
        if due > now:
            time.sleep(due - now)
        self._show(data)
        self._next_frame_t = t + self.speed / FRAME_RATE_HZ

    def _show(self, data: mujoco.MjData) -> None:
        with self._handle.lock():
            mujoco.mj_copyData(self._data, self._model, data)
        self._handle.sync()

    def close(self, *, wait: bool = True) -> None:
        """Show the last state and, if `wait`, keep the window until the user closes it."""
        if wait and self._handle.is_running():
            if self._source is not None:
                self._show(self._source)
            print("knifegrip: the episode is over; close the viewer window to finish.", file=sys.stderr)
            while self._handle.is_running():
                time.sleep(0.05)
        self._handle.close()
        for thread in self._threads:
            thread.join(timeout=CLOSE_TIMEOUT_S)

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.close(wait=exc_type is None)


__all__ = ["FRAME_RATE_HZ", "LiveViewer", "require_display"]
