"""The test session's set-up, shared by every test module.

* Offscreen rendering: MuJoCo reads MUJOCO_GL once, at its first import, so the backend is chosen
  here, before any test module imports mujoco (EGL without a display, as the command line does).
* Episodes several test modules read are run once per process (session fixtures below).
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

ROOT = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- shared episodes


@pytest.fixture(scope="session")
def pin_report():
    """benchmarks/pin_report.py as a module."""
    spec = importlib.util.spec_from_file_location("pin_report", ROOT / "benchmarks" / "pin_report.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def default_chef_pivot(pin_report):
    """(scene, run) of the default chef phase-1 episode, compiled kernels on (`pin_report.run_default`).

    Its users read only the run's phases, plan, metrics and log."""
    from knifegrip import jit  # noqa: PLC0415

    before = jit.enabled()
    jit.enable(True)
    try:
        return pin_report.run_default()
    finally:
        jit.enable(before)


@pytest.fixture(scope="session")
def compiled_chef_episode(pin_report, default_chef_pivot) -> dict:
    """`pin_report`'s summary of the default chef phase-1 episode, run compiled in this process."""
    return pin_report.summarize(default_chef_pivot[1])
