"""Where a campaign's tasks run: one ``concurrent.futures`` interface for every executor.

- ``serial``: in this process, one task at a time (:class:`SerialExecutor`);
- ``processes``: a pool of local worker processes (``concurrent.futures.ProcessPoolExecutor``,
  started with ``spawn``: each worker imports the toolkit afresh);
- ``dask``: a Dask cluster through ``distributed.Client.get_executor`` (the ``concurrent.futures``
  face of ``Client.submit``): a ``distributed.LocalCluster`` of worker processes started here, or an
  existing cluster at a scheduler address (``dask scheduler`` / ``dask worker ADDRESS`` on other hosts;
  every worker needs the toolkit installed).

:func:`open_executor` gives ``(executor, slots, description)``; the campaign submits at most a few
tasks per slot at a time and writes each row as its future completes
(:func:`controller.campaign.run.run_campaign`).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import multiprocessing
import os
from collections.abc import Callable, Iterator
from typing import Any

from plant.errors import HtauvError, ParameterError

EXECUTORS = ("serial", "processes", "dask")
"""Executor names (``--executor``)."""

DASK_CONNECT_TIMEOUT = 20.0
"""s: how long to wait for an existing Dask scheduler."""


class ExecutorError(HtauvError, RuntimeError):
    """The executor of a campaign cannot be started or lost its work (a Dask scheduler out of reach,
    a worker process that died)."""


class SerialExecutor(cf.Executor):
    """Runs each task in this process when it is submitted (a done future)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> cf.Future:
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 (handed to the caller through the future, as the pools do)
            future.set_exception(exc)
        return future


def check_executor(kind: str, workers: int | None, scheduler: str | None) -> None:
    """Refuse an unknown executor, a worker count that is not a whole number >= 1, and flags that do
    not apply to the executor (before any work)."""
    if kind not in EXECUTORS:
        raise ParameterError(f"The executor must be one of {list(EXECUTORS)}. Got {kind!r} instead.")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ParameterError(f"--workers must be a whole number >= 1. Got {workers!r} instead.")
    if scheduler is not None and kind != "dask":
        raise ParameterError(f"--scheduler applies to --executor dask. Got --executor {kind}.")
    if scheduler is not None and workers is not None:
        raise ParameterError("--workers starts a local cluster; with --scheduler the cluster's own workers run "
                             "the tasks: give one or the other")
    if kind == "serial" and workers not in (None, 1):
        raise ParameterError(f"--workers applies to --executor processes or dask. Got --executor serial with "
                             f"--workers {workers}.")


@contextlib.contextmanager
def open_executor(kind: str, workers: int | None = None, scheduler: str | None = None
                  ) -> Iterator[tuple[cf.Executor, int, str]]:
    """An executor, the number of tasks it runs at once, and a description.

    Parameters
    ----------
    kind : {"serial", "processes", "dask"}
    workers : int, optional
        Worker processes of a local pool or cluster (default: the machine's cores).
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``), with ``kind="dask"``.

    Raises
    ------
    ExecutorError
        If the scheduler cannot be reached or the cluster cannot be started.
    """
    check_executor(kind, workers, scheduler)
    n = workers or os.cpu_count() or 1
    if kind == "serial":
        yield SerialExecutor(), 1, "serial"
        return
    if kind == "processes":
        pool = cf.ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"))
        try:
            yield pool, n, f"{n} local process{'es' if n > 1 else ''}"
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        else:
            pool.shutdown(wait=True)
        return
    with _dask_client(n, scheduler) as (client, description):
        slots = sum(client.nthreads().values()) or 1
        yield client.get_executor(pure=False), slots, description


LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False}
"""Dask settings of the workers of a LocalCluster started here (workers of an existing cluster keep
their own: ``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False dask worker ADDRESS`` does the same)."""


@contextlib.contextmanager
def _dask_client(n: int, scheduler: str | None) -> Iterator[tuple[Any, str]]:
    try:
        import dask.config
        from distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - a dependency of the package
        raise ExecutorError(f"--executor dask needs the 'distributed' package ({exc})") from None
    cluster = None
    try:
        if scheduler is None:
            # the workers' statistical profiler samples every thread's stack every 10 ms, which takes
            # the interpreter from the missions; its figures serve the dashboard, which is off
            with dask.config.set(LOCAL_WORKER_CONFIG):
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                       silence_logs=logging.ERROR)
            client = Client(cluster)
            description = f"Dask LocalCluster of {n} worker process{'es' if n > 1 else ''}"
        else:
            client = Client(scheduler, timeout=DASK_CONNECT_TIMEOUT)
            description = f"Dask cluster at {scheduler} ({len(client.nthreads())} workers)"
    except (OSError, TimeoutError, ValueError, RuntimeError) as exc:
        if cluster is not None:
            cluster.close()
        where = f"the Dask scheduler at '{scheduler}'" if scheduler else "a Dask LocalCluster"
        raise ExecutorError(f"cannot reach {where}: {' '.join(str(exc).split()) or type(exc).__name__}") from None
    try:
        if not client.nthreads():
            raise ExecutorError(f"the Dask cluster at '{scheduler}' has no workers; start some with "
                                f"'dask worker {scheduler}'")
        yield client, description
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
