"""Map a function over items in forked copies of this process, one chunk per core.

For work that starts from a live state no pickle can carry (a running simulation with its
controllers, compiled kernels and private models): a forked child inherits the whole process,
runs its share of the items and sends back only the results, which must pickle. The parent's
state is never touched by a child, so the results are those of a serial map, item by item, in
the items' order, on any number of workers. Where the platform cannot fork (Windows, or a
process that asked for another start method), the map runs serially in the caller.
"""

from __future__ import annotations

import multiprocessing
import os
import traceback
from collections.abc import Callable, Sequence
from typing import TypeVar

from knifegrip.errors import KnifegripError

T = TypeVar("T")
R = TypeVar("R")


class ForkedWorkerError(KnifegripError):
    """A forked worker raised or died; the message carries its traceback or exit status."""


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the platform tells it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def can_fork() -> bool:
    """Whether `fork_map` runs workers (the 'fork' start method exists here)."""
    return "fork" in multiprocessing.get_all_start_methods()


def fork_map(fn: Callable[[T], R], items: Sequence[T], workers: int) -> list[R]:
    """[fn(item) for item in items], the items dealt round-robin to `workers` forked children.

    Args:
        fn: called in a child with one item; its result must pickle.
        items: the work, in the order of the results.
        workers: processes to fork (at most one per item); 1 or less, or no fork on this
            platform: a serial map in this process.

    Raises:
        ForkedWorkerError: a child raised (its traceback is in the message) or died.
    """
    n = min(int(workers), len(items))
    if n <= 1 or not can_fork():
        return [fn(item) for item in items]
    context = multiprocessing.get_context("fork")
    shares = [list(range(k, len(items), n)) for k in range(n)]
    running = []
    for share in shares:
        receive, send = context.Pipe(duplex=False)
        child = context.Process(target=_work, args=(fn, [items[i] for i in share], send), daemon=True)
        child.start()
        send.close()
        running.append((share, child, receive))
    results: list = [None] * len(items)
    failure = ""
    for share, child, receive in running:
        try:
            ok, payload = receive.recv()
        except EOFError:
            ok, payload = False, "the worker ended without a result"
        child.join()
        if not ok:
            failure = failure or f"{payload} (exit status {child.exitcode})"
            continue
        for i, result in zip(share, payload):
            results[i] = result
    if failure:
        raise ForkedWorkerError(f"a forked worker failed: {failure}")
    return results


def _work(fn, items, send) -> None:
    try:
        send.send((True, [fn(item) for item in items]))
    except BaseException:  # noqa: BLE001 - reported to the parent, which raises
        send.send((False, traceback.format_exc()))
    finally:
        send.close()


__all__ = ["ForkedWorkerError", "available_cores", "can_fork", "fork_map"]
