"""The Ray back-end: the same `execute` as a Ray task, on a cluster or a local Ray instance.

With an address it joins that cluster (every node needs knifegrip installed); without one it
starts a local instance with `num_cpus=workers` and shuts it down at the end. A task whose worker
dies is not retried (`max_retries=0`): it is recorded as an error and the sweep goes on.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

from knifegrip.errors import InputError
from knifegrip.sweep.plan import PlannedRun
from knifegrip.sweep.worker import Episode, RunOutcome, default_episode, execute, lost_outcome


def _ray():
    try:
        import ray  # noqa: PLC0415 (optional dependency)
    except ImportError as err:
        raise InputError("--backend ray needs Ray: pip install 'knifegrip[ray]'") from err
    return ray


def run_ray(runs: Sequence[PlannedRun], *, workers: int | None, address: str | None = None,
            episode: Episode = default_episode) -> Iterator[RunOutcome]:
    """Yield the outcome of every run, in the order they finish.

    Args:
        workers: CPUs of the local instance; with an address, the most runs in flight
            (None: the cluster's CPU count).
        address: an existing cluster ("auto", "ray://host:10001", ...), or None for a local one.
    """
    ray = _ray()
    started = not ray.is_initialized()
    if started:
        options = {"address": address} if address else {"num_cpus": workers, "include_dashboard": False}
        ray.init(**options, logging_level="ERROR", configure_logging=True, log_to_driver=False)
    window = workers or int(ray.cluster_resources().get("CPU", 1))
    task = ray.remote(num_cpus=1, max_retries=0)(execute)
    queue = list(reversed(runs))
    in_flight: dict = {}
    try:
        while queue or in_flight:
            while queue and len(in_flight) < window:
                run = queue.pop()
                in_flight[task.remote(run, episode)] = run
            ready, _ = ray.wait(list(in_flight), num_returns=1)
            for ref in ready:
                run = in_flight.pop(ref)
                try:
                    yield ray.get(ref)
                except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError,
                        ray.exceptions.RaySystemError) as err:
                    yield lost_outcome(run, f"the Ray worker died while running this scenario ({type(err).__name__})")
    finally:
        for ref in in_flight:
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()


__all__ = ["run_ray"]
