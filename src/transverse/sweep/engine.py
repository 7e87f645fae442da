"""Where a sweep's tasks run: in-process, on a local Dask cluster, or on an existing one.

Dask is imported here only, when a sweep opens its engine: ``import transverse`` does not
pay for it.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Callable, Iterator, Sequence

from ..errors import SchedulerError

__all__ = ["LOCAL", "SERIAL", "Engine", "check_scheduler"]

SERIAL = "serial"
"""``scheduler=SERIAL`` runs the tasks one after the other in this process."""

LOCAL = "local"
"""``scheduler=LOCAL`` (the default) starts a :class:`distributed.LocalCluster`."""

_ADDRESS = re.compile(r"^(tcp|tls|ws|wss|ucx)://(\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.\-]+):(\d+)$")


def check_scheduler(scheduler: str | None) -> str:
    """``scheduler`` as ``"serial"``, ``"local"`` or a scheduler's address, checked for its
    form (SchedulerError naming it); None means ``"local"``."""
    if scheduler is None:
        return LOCAL
    if not isinstance(scheduler, str):
        raise SchedulerError(f"scheduler must be 'serial', 'local' or an address "
                             f"tcp://host:port, got {scheduler!r}")
    match = _ADDRESS.match(scheduler)
    if scheduler not in (SERIAL, LOCAL) and (match is None or not 0 < int(match[3]) < 65536):
        raise SchedulerError(f"scheduler {scheduler!r} is not 'serial', 'local' or an "
                             f"address tcp://host:port")
    return scheduler


class Engine:
    """A context manager that runs tasks and yields their results as they finish.

    Parameters
    ----------
    scheduler : str
        ``"serial"``, ``"local"`` (a LocalCluster of ``workers`` processes of one thread,
        on 127.0.0.1, no dashboard) or the address of a running scheduler.
    workers : int
        Worker processes of the local cluster.
    connect_timeout : float
        Seconds to wait for a scheduler at an address (SchedulerError after).
    """

    def __init__(self, scheduler: str = LOCAL, workers: int = 2,
                 connect_timeout: float = 10.0) -> None:
        self.scheduler = check_scheduler(scheduler)
        self.workers, self.connect_timeout = int(workers), float(connect_timeout)
        self.client = self.cluster = None

    @property
    def address(self) -> str:
        """Where the tasks run: "serial" or the scheduler's address."""
        return SERIAL if self.client is None else self.client.scheduler.address

    def __enter__(self) -> Engine:
        if self.scheduler == SERIAL:
            return self
        import dask
        from distributed import Client, LocalCluster

        if self.scheduler == LOCAL:
            # processes, not threads: the tasks are Python-bound (MuJoCo's loop, numpy on
            # small arrays) and would share one GIL. The workers' statistical profiler
            # (a stack sample every 10 ms) is off: no dashboard shows it, and it takes
            # CPU from the tasks.
            with dask.config.set({"distributed.worker.profile.enabled": False}):
                self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                            processes=True, host="127.0.0.1",
                                            dashboard_address=None,
                                            silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
            return self
        try:
            self.client = Client(self.scheduler, timeout=self.connect_timeout)
        except (OSError, TimeoutError) as err:
            raise SchedulerError(f"scheduler {self.scheduler} does not answer within "
                                 f"{self.connect_timeout:g} s ({type(err).__name__}: is a "
                                 f"Dask scheduler running there?)") from None
        return self

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        self.client = self.cluster = None

    def run(self, fn: Callable, tasks: Sequence) -> Iterator[tuple[int, object]]:
        """Yield ``(i, fn(tasks[i]))`` as tasks finish; a task that could not run (its
        worker died) yields its exception instead of a result."""
        if self.client is None:
            for i, task in enumerate(tasks):
                yield i, fn(task)
            return
        from distributed import as_completed

        futures = {self.client.submit(fn, task, pure=False): i
                   for i, task in enumerate(tasks)}
        for future in as_completed(futures):
            i = futures[future]
            if future.status == "error":
                yield i, future.exception()
            else:
                yield i, future.result()
            future.release()
