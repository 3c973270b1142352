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

Interruptions (:mod:`plant.interrupts`): the worker processes started here ignore SIGINT from their
first instruction on (they are started with it blocked), so Ctrl-C at a terminal, which reaches the
whole process group, stops the campaign through this process alone; SIGTERM ends them as it ends any
process. When the block of :func:`open_executor` ends with an error or an interruption, the worker
processes are stopped (the pool's terminated and joined, the LocalCluster closed) before the error goes
on, and no task still running is waited for.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import multiprocessing
import os
import signal
import socket
from collections.abc import Callable, Iterator
from multiprocessing import resource_tracker
from typing import Any

from plant import interrupts
from plant.errors import HtauvError, ParameterError

EXECUTORS = ("serial", "processes", "dask")
"""Executor names (``--executor``)."""

SCHEDULER_PROBE_TIMEOUT = 3.0
"""s: how long to wait for a TCP connection to the host and port of ``--scheduler`` (checked before anything
is written)."""
DASK_CONNECT_TIMEOUT = 10.0
"""s: how long to wait for the Dask scheduler's handshake once its port answers."""
WORKER_STOP_TIMEOUT = 5.0
"""s: how long a terminated worker process may take to end before it is killed."""
CLUSTER_CLOSE_TIMEOUT = 10.0
"""s: how long the Dask client and LocalCluster may take to close."""
WORKERS_PER_CORE = 4
"""Most local worker processes (``--workers``) per core of the machine: each is a Python process with the
toolkit loaded (about 150 MB), and more than a few per core only wait for the cores and the memory (a
LocalCluster of 100000 would never finish starting)."""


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
    cores = os.cpu_count() or 1
    if workers is not None and workers > WORKERS_PER_CORE * cores:
        raise ParameterError(f"--workers must be at most {WORKERS_PER_CORE * cores} ({WORKERS_PER_CORE} per core of "
                             f"this machine's {cores}). Got {workers} instead.")
    if scheduler is not None and kind != "dask":
        raise ParameterError(f"--scheduler applies to --executor dask. Got --executor {kind}.")
    if scheduler is not None and workers is not None:
        raise ParameterError("--workers starts a local cluster; with --scheduler the cluster's own workers run "
                             "the tasks: give one or the other")
    if kind == "serial" and workers not in (None, 1):
        raise ParameterError(f"--workers applies to --executor processes or dask. Got --executor serial with "
                             f"--workers {workers}.")
    if scheduler is not None:
        _scheduler_host_port(scheduler)


_PROBED_SCHEMES = ("tcp", "tls", "ws", "wss")
"""Dask address schemes over TCP, whose host and port :func:`check_scheduler` connects to."""


def _scheduler_host_port(address: str) -> tuple[str, int] | None:
    """The host and port of a Dask scheduler address (None for a scheme not over TCP).

    Raises
    ------
    ParameterError
        For an address that is not one (no port, an unknown scheme).
    """
    from distributed.comm.addressing import get_address_host_port, parse_address

    example = "an address such as tcp://host:8786"
    if not isinstance(address, str) or not address.strip() or any(c.isspace() for c in address):
        raise ParameterError(f"--scheduler must be {example}. Got {address!r} instead.")
    try:
        scheme, _ = parse_address(address)
        if scheme not in _PROBED_SCHEMES:
            return None
        return get_address_host_port(address)
    except ValueError as exc:
        raise ParameterError(f"--scheduler must be {example}. Got {address!r} instead ({exc}).") from None


def check_scheduler(address: str) -> None:
    """Connect to the host and port of a Dask scheduler address within :data:`SCHEDULER_PROBE_TIMEOUT`
    (before anything is written, so that a wrong address is refused at once).

    Raises
    ------
    ParameterError
        For an address that is not one, a host that does not resolve, a port that refuses or does not answer.
    """
    where = _scheduler_host_port(address)
    if where is None:
        return
    try:
        with socket.create_connection(where, timeout=SCHEDULER_PROBE_TIMEOUT):
            pass
    except socket.gaierror as exc:
        raise ParameterError(f"--scheduler {address!r}: unknown host '{where[0]}' ({exc.strerror})") from None
    except TimeoutError:
        raise ParameterError(f"--scheduler {address!r}: no answer within {SCHEDULER_PROBE_TIMEOUT:g} s; is a "
                             "Dask scheduler running there ('dask scheduler')?") from None
    except OSError as exc:
        reason = (exc.strerror or type(exc).__name__).lower()
        raise ParameterError(f"--scheduler {address!r}: no Dask scheduler answers there ({reason}); start one "
                             "with 'dask scheduler'") from None


@contextlib.contextmanager
def _sigint_blocked() -> Iterator[None]:
    """SIGINT blocked in this thread inside the block: the processes (and threads) started here inherit the
    mask, so that they start with SIGINT blocked; a SIGINT that arrives meanwhile is delivered at the end.

    multiprocessing's resource tracker is started first: starting it unblocks SIGINT in the calling thread.
    """
    resource_tracker.ensure_running()
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _ignore_sigint() -> None:
    """A worker process's first call: SIGINT ignored (it arrived blocked, see :class:`_WorkerPool`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _WorkerPool(cf.ProcessPoolExecutor):
    """A process pool whose workers ignore SIGINT from their start, and are terminated on :meth:`stop`.

    The pool starts its workers from :meth:`submit`; there SIGINT is blocked (inherited by the new
    process through ``exec``) and an interruption is held until the submission is complete, so that no
    worker is left half-registered.
    """

    def __init__(self, workers: int) -> None:
        super().__init__(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                         initializer=_ignore_sigint)

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> cf.Future:
        with interrupts.deferred(), _sigint_blocked():
            return super().submit(fn, *args, **kwargs)

    def stop(self) -> None:
        """Terminate the workers (their tasks are lost) and wait until they and the pool's threads ended."""
        with interrupts.deferred():
            # the pool's own table of its processes: Python 3.11 has no public way to stop them
            # (3.14's terminate_workers does this)
            workers = list((self._processes or {}).values())
            for process in workers:
                if process.is_alive():
                    process.terminate()
            self.shutdown(wait=True, cancel_futures=True)
            for process in workers:
                process.join(WORKER_STOP_TIMEOUT)
                if process.is_alive():
                    process.kill()
                    process.join()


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
    ParameterError
        If ``scheduler`` is not an address, or no Dask scheduler answers there.
    ExecutorError
        If the cluster cannot be started or has no workers.
    """
    check_executor(kind, workers, scheduler)
    n = workers or os.cpu_count() or 1
    if kind == "serial":
        yield SerialExecutor(), 1, "serial"
        return
    if kind == "processes":
        pool = _WorkerPool(n)
        try:
            yield pool, n, f"{n} local process{'es' if n > 1 else ''}"
        except BaseException:
            pool.stop()
            raise
        else:
            pool.shutdown(wait=True)
        return
    with _environment_kept(), _dask_client(n, scheduler) as (client, description):
        slots = sum(client.nthreads().values()) or 1
        yield client.get_executor(pure=False), slots, description


@contextlib.contextmanager
def _environment_kept() -> Iterator[None]:
    """Put this process's ``os.environ`` back as it was at the end of the block.

    A LocalCluster's nannies run in this process and, before each worker process starts, set Dask's
    ``distributed.nanny.pre-spawn-environ`` in its environment (``OMP_NUM_THREADS``, ``MKL_NUM_THREADS``
    and ``OPENBLAS_NUM_THREADS`` = 1, ``MALLOC_TRIM_THRESHOLD_``, ``PYTHONHASHSEED``; Dask's documentation:
    "this leaks variables into the nanny process"), so that the workers inherit them. Left there, they
    would reach every later subprocess of the caller, whose numbers would then come from another BLAS
    thread count. They stay set while the cluster runs, since a nanny restarting a worker sets them again.
    """
    before = dict(os.environ)
    try:
        yield
    finally:
        with interrupts.held():
            for key in set(os.environ) - set(before):
                del os.environ[key]
            for key, value in before.items():
                if os.environ.get(key) != value:
                    os.environ[key] = value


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
    cluster = client = None
    try:
        if scheduler is None:
            # an interruption is held until the cluster and its client exist (then closed below), and the
            # cluster's threads and worker processes start with SIGINT blocked
            with interrupts.deferred(), _sigint_blocked():
                # the workers' statistical profiler samples every thread's stack every 10 ms, which takes
                # the interpreter from the missions; its figures serve the dashboard, which is off
                with dask.config.set(LOCAL_WORKER_CONFIG):
                    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=None, silence_logs=logging.ERROR)
                client = Client(cluster)
            description = f"Dask LocalCluster of {n} worker process{'es' if n > 1 else ''}"
        else:
            check_scheduler(scheduler)
            client = Client(scheduler, timeout=DASK_CONNECT_TIMEOUT)
            description = f"Dask cluster at {scheduler} ({len(client.nthreads())} workers)"
    except (OSError, TimeoutError, ValueError, RuntimeError) as exc:
        _close(client, cluster)
        reason = " ".join(str(exc).split()) or type(exc).__name__
        if scheduler is not None:
            raise ParameterError(f"--scheduler {scheduler!r}: cannot reach the Dask scheduler there ({reason})"
                                 ) from None
        raise ExecutorError(f"cannot start a Dask LocalCluster: {reason}") from None
    except BaseException:
        _close(client, cluster)
        raise
    try:
        if not client.nthreads():
            raise ExecutorError(f"the Dask cluster at '{scheduler}' has no workers; start some with "
                                f"'dask worker {scheduler}'")
        yield client, description
    except BaseException:
        _close(client, cluster, abort=True)
        raise
    else:
        _close(client, cluster)


def _close(client: Any, cluster: Any, *, abort: bool = False) -> None:
    """Close the client, then the LocalCluster (its nannies stop their worker processes), within
    :data:`CLUSTER_CLOSE_TIMEOUT` each; a second signal meanwhile is held.

    With ``abort`` the LocalCluster's worker processes are terminated first (their tasks are lost),
    their nannies told not to start new ones: a nanny's own close would wait 4 s for a busy worker.
    """
    with interrupts.deferred():
        loop = getattr(cluster, "loop", None)
        if abort and loop is not None:
            for nanny in list(getattr(cluster, "workers", {}).values()):
                pid = getattr(nanny, "pid", None)
                if pid and hasattr(nanny, "close_gracefully"):
                    loop.add_callback(nanny.close_gracefully)
                    with contextlib.suppress(OSError):
                        os.kill(pid, signal.SIGTERM)
        if client is not None:
            client.close(timeout=CLUSTER_CLOSE_TIMEOUT)
        if cluster is not None:
            cluster.close(timeout=CLUSTER_CLOSE_TIMEOUT)
