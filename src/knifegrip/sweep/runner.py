"""A sweep from its planned runs to the database: skip what is stored, store each run as it ends."""

from __future__ import annotations

import functools
import os
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

from knifegrip.errors import InputError
from knifegrip.sweep.plan import PlannedRun
from knifegrip.sweep.progress import SweepProgress
from knifegrip.sweep.store import ResultStore
from knifegrip.sweep.worker import RunOutcome

Backend = Callable[[Sequence[PlannedRun]], Iterator[RunOutcome]]
BACKENDS = ("local", "ray")


def make_backend(name: str, *, workers: int | None = None, address: str | None = None) -> Backend:
    """The local process pool (default `workers`: os.cpu_count()) or Ray.

    Raises:
        InputError: an unknown back-end, fewer than 1 worker, or an address without Ray.
    """
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be at least 1 (got {workers})")
    if name == "local":
        if address:
            raise InputError("--address is for --backend ray")
        from knifegrip.sweep.local_pool import run_local  # noqa: PLC0415

        return functools.partial(run_local, workers=workers or os.cpu_count() or 1)
    if name == "ray":
        from knifegrip.sweep.ray_backend import run_ray  # noqa: PLC0415

        return functools.partial(run_ray, workers=workers or (None if address else os.cpu_count()), address=address)
    raise InputError(f"unknown back-end {name!r}; use one of {', '.join(BACKENDS)}")


@dataclass(frozen=True)
class SweepTally:
    """What a sweep invocation did: runs planned, found already stored, and stored now by status."""

    planned: int
    skipped: int
    counts: Counter
    interrupted: bool


def run_sweep(planned: Sequence[PlannedRun], store: ResultStore, backend: Backend, *,
              resume: bool = False, quiet: bool = False) -> SweepTally:
    """Run every planned run the store lacks; Ctrl-C stops cleanly with every finished run stored.

    Raises:
        InputError: the store already holds runs and `resume` is False.
    """
    stored = store.run_ids()
    if stored and not resume:
        raise InputError(f"{store.path} already holds {len(stored)} runs; pass --resume to run only "
                         "the missing ones, or choose another --out")
    todo = [r for r in planned if r.run_id not in stored]
    by_id = {r.run_id: r for r in todo}
    progress = SweepProgress(len(planned), len(planned) - len(todo), quiet=quiet)
    outcomes = backend(todo)
    interrupted = False
    with progress:
        try:
            for outcome in outcomes:
                store.record(by_id[outcome.run_id], outcome)
                progress.advance(outcome.status)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            if hasattr(outcomes, "close"):
                outcomes.close()
    return SweepTally(len(planned), len(planned) - len(todo), progress.counts, interrupted)


__all__ = ["BACKENDS", "Backend", "SweepTally", "make_backend", "run_sweep"]
