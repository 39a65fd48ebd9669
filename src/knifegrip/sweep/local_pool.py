"""The default back-end: a local pool of spawned worker processes (concurrent.futures).

At most `workers` runs are in flight; each finished run is yielded at once, so the caller can
store it before anything else can go wrong. A worker process that dies (a crash inside MuJoCo, a
kill) breaks the pool: finished runs are kept, the pool is restarted, and the runs that were in
flight are run again one at a time, so the one that kills its worker again is recorded as an
error and the sweep goes on.
"""

from __future__ import annotations

import multiprocessing
from collections import deque
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from knifegrip.sweep.plan import PlannedRun
from knifegrip.sweep.worker import Episode, RunOutcome, default_episode, execute, lost_outcome


def _settle(in_flight: dict[Future, PlannedRun]) -> tuple[list[RunOutcome], list[PlannedRun]]:
    """After the pool broke: the runs that still finished, and those that were lost."""
    wait(in_flight)
    done, lost = [], []
    for future, run in in_flight.items():
        try:
            done.append(future.result())
        except BrokenProcessPool:
            lost.append(run)
    return done, lost


def _drain(pool: ProcessPoolExecutor, queue: deque[PlannedRun], suspects: deque[PlannedRun], alone: set[str],
           workers: int, episode: Episode) -> Iterator[RunOutcome]:
    """Run until nothing is left (returns []) or the pool breaks (returns the runs it lost)."""
    in_flight: dict[Future, PlannedRun] = {}
    while queue or suspects or in_flight:
        isolating = bool(suspects) or any(r.run_id in alone for r in in_flight.values())
        while len(in_flight) < (1 if isolating else workers) and (suspects or queue):
            run = suspects.popleft() if suspects else queue.popleft()
            in_flight[pool.submit(execute, run, episode)] = run
            isolating = isolating or run.run_id in alone
        done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
        if any(isinstance(f.exception(), BrokenProcessPool) for f in done):
            finished, lost = _settle(in_flight)
            yield from finished
            return lost
        for future in done:
            in_flight.pop(future)
            yield future.result()
    return []


def run_local(runs: Sequence[PlannedRun], *, workers: int, episode: Episode = default_episode) -> Iterator[RunOutcome]:
    """Yield the outcome of every run, in the order they finish."""
    context = multiprocessing.get_context("spawn")  # same start method on Linux, macOS and Windows
    queue: deque[PlannedRun] = deque(runs)
    suspects: deque[PlannedRun] = deque()  # in flight when a worker died: rerun one at a time
    alone: set[str] = set()
    while queue or suspects:
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)
        try:
            lost = yield from _drain(pool, queue, suspects, alone, workers, episode)
        finally:
            pool.shutdown(wait=False, cancel_futures=True)
        if len(lost) == 1:
            yield lost_outcome(lost[0], "the worker process died while running this scenario")
        else:
            suspects.extend(lost)
            alone.update(r.run_id for r in lost)


__all__ = ["run_local"]
