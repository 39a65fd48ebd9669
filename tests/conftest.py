"""The test session's set-up, shared by every test module.

* Offscreen rendering: MuJoCo reads MUJOCO_GL once, at its first import, so the backend is chosen
  here, before any test module imports mujoco (EGL without a display, as the command line does).
* One BLAS thread per process: the suite runs on `-n auto` xdist workers (pyproject.toml), each
  running one episode at a time on matrices far too small to split; more OpenBLAS threads would
  only contend for the same cores. Set in the environment too, for the processes tests start
  (the command line, sweep workers, Ray).
* Ray's workers at the priority of every other process (Ray's default niceness is 15): beside the
  other xdist worker a niced worker gets a fraction of a core, and the Ray test took 2-4 times as
  long as the local pool on the same runs.
* MuJoCo's warnings go to the ``knifegrip.mujoco`` logger (`knifegrip.mujoco_warnings`), not to
  a MUJOCO_LOG.TXT in the working directory.
* The suite leaves the repository as it found it: at the end of the session no file may be new
  in the work tree (`git status`, ignored files included, caches left out), else the session
  fails and names them. Skipped where git or the work tree is not at hand.
* Episodes several test modules read are run once per worker (session fixtures below); tests
  that share one are grouped onto one xdist worker (``xdist_group``) where it is expensive.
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
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"
os.environ.setdefault("RAY_worker_niceness", "0")

import threadpoolctl  # noqa: E402

from knifegrip.mujoco_warnings import route_mujoco_warnings  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
_BLAS_LIMIT = threadpoolctl.threadpool_limits(limits=1, user_api="blas")  # libraries already loaded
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


# --------------------------------------------------------------------------- the longest first

LONGEST_FIRST = (
    "tests/test_cli.py::test_run_reruns_bit_for_bit_from_its_report_with_live_progress",  # two full default episodes
    "tests/test_sweep_backends.py",  # four phase-1-and-2 episodes in worker processes (local pool, Ray)
    "tests/test_power_grasp.py",  # with the cradle test of test_pivot_episode.py (the μ = 0.5 planning)
    "tests/test_pivot_episode.py::test_the_chef_at_low_friction_pivots_in_a_cradle_pinch",
    "tests/test_palm_seat.py",
    "tests/test_bench.py",
    "tests/test_jit.py",
)
"""Node-id prefixes run before all other tests, in this order (measured with --durations). With
``--no-loadscope-reorder`` xdist hands out work in collection order, so the longest runs start
first and no worker is left with one of them at the end. Order only: a stale entry costs time,
never a result."""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    def rank(item: pytest.Item) -> int:
        return next((k for k, prefix in enumerate(LONGEST_FIRST) if item.nodeid.startswith(prefix)), len(LONGEST_FIRST))

    items.sort(key=rank)  # stable: the collection order within each rank
    # xdist queues the next unit on each worker before its first ends, and the one queued behind
    # the first entry (two episodes with their disturbance searches) waits for it: make the third
    # unit in line one quick ungrouped test, so the third entry goes to the other worker.
    lead = sum(1 for item in items if rank(item) < 2)
    quick = next((k for k, item in enumerate(items) if rank(item) == len(LONGEST_FIRST)
                  and item.get_closest_marker("xdist_group") is None), None)
    if quick is not None:
        items.insert(lead, items.pop(quick))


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

    Read-only for all but one test: `test_power_grasp.py`'s phase-2 fixture continues its live
    state; every other user reads only the run's phases, plan, metrics and log, which phase 2
    leaves as they are."""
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


@pytest.fixture(scope="session")
def chef_mu_half_pivot():
    """(scenario, scene, run) of the chef's phase 1 at μ = 0.5 (the cradle pinch; ≈ 15 s of planning).

    Read by `test_pivot_episode.py`'s cradle test; its live state is continued by
    `test_power_grasp.py`'s roll-torque test alone. Both are in the xdist group "test_power_grasp"."""
    from knifegrip.scenario import Scenario  # noqa: PLC0415
    from knifegrip.phases.pivot_run import run_pivot  # noqa: PLC0415
    from knifegrip.world.scene import compile_scene  # noqa: PLC0415

    scenario = Scenario(knife="chef", mu=0.5)
    scene = compile_scene(scenario.scene_config())
    return scenario, scene, run_pivot(scene, scenario.pivot_settings())
