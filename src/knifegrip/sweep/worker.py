"""One run of a sweep, as executed by any back-end: the episode, timed, with every exception caught."""

from __future__ import annotations

import platform
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field

from knifegrip import jit
from knifegrip.episode import run_scenario, versions
from knifegrip.scenario import Scenario
from knifegrip.sweep.plan import PlannedRun

Episode = Callable[[Scenario], dict]


def default_episode(scenario: Scenario) -> dict:
    """The episode a sweep runs: `run_scenario(scenario, out=None)` (writes nothing), with the
    compiled kernels unless ``KNIFEGRIP_JIT=0`` (`knifegrip.jit.use_in_worker`; the default
    everywhere, and the same episode bit for bit either way)."""
    if not jit.enabled():
        jit.use_in_worker()
    return run_scenario(scenario, out=None)


def _versions() -> dict[str, str]:
    return {**versions(), "host": platform.node()}


@dataclass(frozen=True)
class RunOutcome:
    """What one run gave: status "ok" (success), "failed" (a failed grasp) or "error" (it raised)."""

    run_id: str
    status: str
    report: dict | None
    error: str | None
    traceback: str | None
    wall_s: float  # [s] wall time of the episode in the worker
    versions: dict[str, str] = field(default_factory=_versions)


def execute(run: PlannedRun, episode: Episode = default_episode) -> RunOutcome:
    """Run one scenario; an exception becomes an "error" outcome carrying its message."""
    start = time.perf_counter()
    try:
        report = episode(run.scenario)  # plain JSON data
    except Exception as err:  # noqa: BLE001 (a sweep records every failure and goes on)
        return RunOutcome(run.run_id, "error", None, f"{type(err).__name__}: {err}",
                          traceback.format_exc(), time.perf_counter() - start)
    status = "ok" if report.get("success") else "failed"
    return RunOutcome(run.run_id, status, report, None, None, time.perf_counter() - start)


def lost_outcome(run: PlannedRun, why: str) -> RunOutcome:
    """The outcome of a run whose worker process died (a crash in the episode, or a kill)."""
    return RunOutcome(run.run_id, "error", None, f"WorkerDied: {why}", None, float("nan"))


__all__ = ["Episode", "RunOutcome", "default_episode", "execute", "lost_outcome"]
