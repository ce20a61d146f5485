"""Dask clients for the studies: a local cluster by default, or an existing scheduler.

Every multi-run study submits one task per run to a :class:`distributed.Client`. This module
only makes that client (from the options that :func:`hipocp.cli.add_cluster` adds to a script);
:mod:`hipocp.studies.engine` runs the tasks.
"""

from __future__ import annotations

import argparse
import copy
from contextlib import contextmanager
from dataclasses import dataclass


@dataclass(frozen=True)
class ClusterOptions:
    """Where the runs of a study go.

    Parameters
    ----------
    workers : worker processes of the local cluster (ignored with ``scheduler``).
    threads : threads per local worker. CasADi holds Python's global interpreter lock while
        Ipopt runs, so threads do not solve in parallel: use workers (processes) for speed.
    scheduler : address of a running Dask scheduler (``tcp://host:8786``); ``None`` starts a
        local cluster.
    timeout_s : how long to try to reach ``scheduler`` before giving up.
    profile : Dask's statistical profiler in the local cluster's workers (the dashboard's
        Profile page). Off by default: it samples every worker's stacks every 10 ms, about a
        tenth of the cluster's CPU in a Monte Carlo study (15 CPU ms per sample of 14
        instants). A running ``scheduler``'s workers keep their own configuration.
    monitor_interval_s : interval of the local cluster's event-loop health tick, system
        monitor and worker memory monitor (Dask's defaults: 20 ms, 0.5 s and 0.1 s). At the
        defaults an idle local cluster of two workers took 0.075 CPU s per second, a second
        of CPU over a 200-sample Monte Carlo study; at 1 s, 0.018. Memory limits are then
        checked once a second.
    """

    workers: int = 2
    threads: int = 1
    scheduler: str | None = None
    timeout_s: float = 10.0
    profile: bool = False
    monitor_interval_s: float = 1.0

    def __post_init__(self):
        if self.scheduler is None and self.workers < 1:
            raise ValueError(f"workers must be at least 1, got {self.workers}")
        if self.threads < 1:
            raise ValueError(f"threads must be at least 1, got {self.threads}")
        if not self.timeout_s > 0:
            raise ValueError(f"timeout_s must be positive, got {self.timeout_s}")
        if not self.monitor_interval_s > 0:
            raise ValueError(f"monitor_interval_s must be positive, got {self.monitor_interval_s}")


class SchedulerUnreachable(ConnectionError):
    """No Dask scheduler answered at the given address."""


@contextmanager
def dask_client(options: ClusterOptions | None = None):
    """A :class:`distributed.Client` for ``options``, closed (with its local cluster) on exit.

    Raises
    ------
    SchedulerUnreachable
        If ``options.scheduler`` does not answer within ``options.timeout_s``.
    """
    from distributed import Client, LocalCluster

    options = options or ClusterOptions()
    if options.scheduler is not None:
        try:
            client = Client(options.scheduler, timeout=f"{options.timeout_s}s")
        except (OSError, TimeoutError) as err:
            raise SchedulerUnreachable(
                f"cannot reach the Dask scheduler at {options.scheduler!r} within "
                f"{options.timeout_s:g} s ({err})"
            ) from None
        try:
            yield client
        finally:
            client.close()
        return
    import dask

    every = f"{1e3 * options.monitor_interval_s:g}ms"
    quiet = {
        "distributed.worker.profile.enabled": options.profile,
        "distributed.worker.memory.monitor-interval": every,
        "distributed.admin.tick.interval": every,
        "distributed.admin.system-monitor.interval": every,
    }
    with dask.config.set(quiet):  # the scheduler and nannies (in this process) read it here
        # handed to every nanny, which starts (and restarts) its worker with it; a nanny
        # lays this over its configuration one top-level key at a time, so the whole of
        # "distributed", copied (leaving the context restores the live one in place)
        cluster = LocalCluster(
            n_workers=options.workers,
            threads_per_worker=options.threads,
            processes=True,
            dashboard_address=":0",  # any free port: several clusters may run on one machine
            config={"distributed": copy.deepcopy(dask.config.get("distributed"))},
        )
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def cluster_options(args: argparse.Namespace) -> ClusterOptions:
    """The :class:`ClusterOptions` of options parsed with :func:`hipocp.cli.add_cluster`."""
    return ClusterOptions(
        workers=args.workers,
        threads=args.threads,
        scheduler=args.scheduler,
        timeout_s=args.scheduler_timeout,
    )
