"""Offscreen rendering in the tests: MuJoCo reads MUJOCO_GL once, at its first import, so the
backend is chosen here, before any test module imports mujoco (EGL without a display, as the
command line does)."""

import os

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"
