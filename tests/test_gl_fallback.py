"""Offscreen GL: EGL without a display, OSMesa when EGL fails, one sentence when neither works.

Each case runs the command line in a child process, since MuJoCo picks its GL backend once,
when it is first imported. EGL is broken by pointing GLVND at no vendor library; both are broken
by a PyOpenGL platform that neither of MuJoCo's headless back-ends accepts.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from knifegrip.report import gl

SRC = Path(__file__).resolve().parents[1] / "src"


def _knifegrip(tmp_path: Path, *args: str, **env: str) -> subprocess.CompletedProcess:
    base = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL", "PYOPENGL_PLATFORM")}
    base["PYTHONPATH"] = os.pathsep.join([str(SRC), *filter(None, [os.environ.get("PYTHONPATH")])])
    return subprocess.run([sys.executable, "-m", "knifegrip.cli", *args], env={**base, **env}, cwd=tmp_path,
                          capture_output=True, text=True, timeout=300, check=False)


def test_no_display_renders_with_egl(tmp_path) -> None:
    done = _knifegrip(tmp_path, "scene", "--render", "home.png", "--camera", "hand")
    assert done.returncode == 0, done.stderr
    assert done.stderr == "" and (tmp_path / "home.png").stat().st_size > 10_000


def test_broken_egl_falls_back_to_osmesa_with_a_message(tmp_path) -> None:
    if gl.probe("osmesa") is not None:
        pytest.skip(f"OSMesa does not work here ({gl.probe('osmesa')}); the CI installs libosmesa6")
    done = _knifegrip(tmp_path, "scene", "--render", "home.png", __EGL_VENDOR_LIBRARY_FILENAMES="/nonexistent.json")
    assert done.returncode == 0, done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("knifegrip: EGL offscreen rendering failed (") and "MUJOCO_GL=osmesa" in line
    assert (tmp_path / "home.png").stat().st_size > 10_000


def test_no_backend_at_all_is_one_sentence_and_exit_2(tmp_path) -> None:
    done = _knifegrip(tmp_path, "run", "--phases", "settle", "--video", "--out", "out", PYOPENGL_PLATFORM="glx")
    assert done.returncode == 2
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("knifegrip: error: cannot render offscreen: EGL failed (")
    assert "OSMesa failed (" in line and "libosmesa6" in line
    assert not (tmp_path / "out" / "report.json").exists()


def test_without_a_backend_a_run_still_reports_without_a_picture(tmp_path) -> None:
    done = _knifegrip(tmp_path, "run", "--phases", "settle", "--quiet", "--out", "out", PYOPENGL_PLATFORM="glx")
    assert done.returncode == 0, done.stderr
    assert "no picture of the final state: cannot render offscreen" in done.stderr
    assert "No picture: cannot render offscreen" in (tmp_path / "out" / "report.html").read_text(encoding="utf-8")
