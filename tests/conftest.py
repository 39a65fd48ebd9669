"""The test session's set-up, shared by every test module.

* Offscreen rendering: MuJoCo reads MUJOCO_GL once, at its first import, so the backend is chosen
  here, before any test module imports mujoco (EGL without a display, as the command line does).
* MuJoCo's warnings go to the ``knifegrip.mujoco`` logger (`knifegrip.mujoco_warnings`), not to
  a MUJOCO_LOG.TXT in the working directory.
* The suite leaves the repository as it found it: at the end of the session no file may be new
  in the work tree (`git status`, ignored files included, caches left out), else the session
  fails and names them. Skipped where git or the work tree is not at hand.
* Episodes several test modules read are run once per process (session fixtures below).
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

from knifegrip.mujoco_warnings import route_mujoco_warnings  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
route_mujoco_warnings()

CACHE_PARTS = ("__pycache__", ".pytest_cache")
"""Path components of files the suite may add: Python's bytecode and numba's kernel cache, pytest's cache."""


# --------------------------------------------------------------------------- the tree stays clean


def _new_files_listing() -> set[str] | None:
    """Untracked and ignored files of the work tree, each by its path (with ``-uall`` git lists the
    files inside ignored directories too), caches and a virtual environment inside the tree left
    out; None without git or a work tree."""
    git = shutil.which("git")
    if git is None:
        return None
    try:
        out = subprocess.run([git, "-C", str(ROOT), "status", "--porcelain", "--untracked-files=all", "--ignored"],
                             capture_output=True, text=True, check=True, timeout=60).stdout
    except (subprocess.SubprocessError, OSError):
        return None
    venv = Path(sys.prefix).resolve()
    venv_dir = str(venv.relative_to(ROOT)) + "/" if venv.is_relative_to(ROOT) else None  # CI's .venv/
    paths = {line[3:] for line in out.splitlines() if line[:2] in ("??", "!!")}
    return {p for p in paths if not any(part in CACHE_PARTS for part in Path(p).parts)
            and not (venv_dir and p.startswith(venv_dir))}


_BEFORE = pytest.StashKey[set[str] | None]()


def _is_worker(config: pytest.Config) -> bool:
    """An xdist worker (the controller alone compares the tree before and after)."""
    return hasattr(config, "workerinput")


def pytest_configure(config: pytest.Config) -> None:
    if not _is_worker(config):
        config.stash[_BEFORE] = _new_files_listing()


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    config = session.config
    before = config.stash.get(_BEFORE, None)
    if _is_worker(config) or before is None or config.option.collectonly:
        return
    after = _new_files_listing()
    new = sorted((after or set()) - before)
    if new:
        reporter = config.pluginmanager.get_plugin("terminalreporter")
        message = "the test session left new files in the repository: " + ", ".join(new)
        if reporter is not None:
            reporter.write("\n")
            reporter.write_sep("!", message, red=True, bold=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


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
