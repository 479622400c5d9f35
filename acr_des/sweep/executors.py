"""Executors behind one seam: map a picklable function over tasks, yielding results as they finish.

Three implementations share :class:`Executor`: :class:`SequentialExecutor` (tests, debugging,
pdb-friendly), :class:`ProcessExecutor` (a local process pool, all cores by default) and
:class:`DaskExecutor` (an existing cluster by address, or a ``LocalCluster`` started here).
Dask is imported only when a Dask executor is made, so everything else works without it.

Every executor keeps at most ``max_in_flight`` tasks submitted at once and pulls the next
task from the iterator only when one finishes: the parent never holds the whole task list
or every result, so its memory stays flat in the number of tasks.
"""

from __future__ import annotations

import concurrent.futures
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

from acr_des.errors import SweepError, brief


class WorkerDied(RuntimeError):
    """A worker process died mid-task, or the executor can go on no more.

    Killed by a signal or the out-of-memory killer; a Dask scheduler lost; no Dask worker for
    ``NO_WORKERS_S`` seconds.
    """


NO_WORKERS_S = 60.0  # a Dask sweep with no worker (or no scheduler) for this long stops with one line
_DASK_LOGGERS = ("distributed", "tornado", "bokeh", "asyncio")  # what a lost scheduler logs on stderr
_quiet_logs = False  # set by quiet_dask_logs(): a LocalCluster started later is silenced too


def quiet_dask_logs() -> None:
    """Keep distributed's (and Tornado's, asyncio's) log lines off stderr in this process.

    A scheduler lost mid-sweep makes distributed log a traceback of some 30 lines before the
    sweep's own one-line error; the command line and the studies call this unless ``--verbose``.
    Importing distributed sets up its stderr handlers, so this imports it first (if installed).
    """
    global _quiet_logs
    import logging

    try:
        import distributed  # noqa: F401
    except ImportError:
        return
    _quiet_logs = True
    for name in _DASK_LOGGERS:
        logger = logging.getLogger(name)
        logger.setLevel(logging.CRITICAL + 1)
        for handler in logger.handlers:  # shared by the child loggers distributed configures
            handler.setLevel(logging.CRITICAL + 1)


def _exit_with_parent(parent: int) -> None:
    """Pool-worker initializer: leave Ctrl-C to the parent, and end this worker when the parent dies.

    A worker ignores SIGINT (the terminal sends it to the whole process group): a worker that
    died of it could hold the pool's queue lock, and every other worker, and the parent joining
    them at exit, would wait for ever. The parent stops the workers itself (:meth:`ProcessExecutor.abort`).
    SIGTERM gets its default back (the fork copied the sweep's handler). On Linux the kernel
    sends SIGKILL when the parent dies (PR_SET_PDEATHSIG); elsewhere, and as a backstop, a daemon
    thread checks every half second that the parent is still ours.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before the line above took effect
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


class Executor(Protocol):
    """Runs ``fn(task)`` for every task; results come back in completion order."""

    workers: int

    def imap_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        """Yield ``fn(task)`` for every task in ``tasks``, in completion order."""

    def close(self) -> None:
        """Release the workers; the executor is not used again."""

    def abort(self) -> None:
        """Stop the workers now, dropping their tasks (after Ctrl-C or SIGTERM); bounded in time."""


ABORT_WAIT_S = 5.0  # how long abort() waits for killed workers (or a Dask cluster) to go


class SequentialExecutor:
    """Runs every task in this process, in order."""

    workers = 1

    def imap_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        """Yield ``fn(task)`` for each task in turn, in this process (so in task order)."""
        for task in tasks:
            yield fn(task)

    def close(self) -> None:
        """Do nothing: there are no workers to release."""
        pass

    def abort(self) -> None:
        """Do nothing: the interrupted task ran in this process."""
        pass


def _bounded(
    submit: Callable[[Any], Any],
    tasks: Iterable[Any],
    limit: int,
    wait_any: Callable,
    result: Callable[[Any], Any] = lambda fut: fut.result(),
) -> Iterator[Any]:
    """Keep at most ``limit`` futures pending; yield each future's result (``result(fut)``) as it completes."""
    it = iter(tasks)
    pending: set[Any] = set()
    exhausted = False
    while True:
        while not exhausted and len(pending) < limit:
            try:
                pending.add(submit(next(it)))
            except StopIteration:
                exhausted = True
        if not pending:
            return
        done, pending = wait_any(pending)
        for fut in done:
            yield result(fut)


class ProcessExecutor:
    """A local process pool (``workers`` processes, default all cores)."""

    def __init__(self, workers: int | None = None, in_flight_per_worker: int = 4) -> None:
        self.workers = workers or os.cpu_count() or 1
        self._limit = self.workers * in_flight_per_worker
        self._pool = ProcessPoolExecutor(
            max_workers=self.workers, initializer=_exit_with_parent, initargs=(os.getpid(),)
        )

    def imap_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        """Yield ``fn(task)`` from the pool as tasks complete (workers x in_flight_per_worker in flight at most).

        Raise WorkerDied if a worker process dies (the pool is then broken).
        """

        def wait_any(pending: set[Future]) -> tuple[set[Future], set[Future]]:
            done, rest = wait(pending, return_when=FIRST_COMPLETED)
            return set(done), set(rest)

        try:
            yield from _bounded(lambda t: self._pool.submit(fn, t), tasks, self._limit, wait_any)
        except BrokenProcessPool:
            raise WorkerDied("a worker process died (killed by a signal, e.g. the out-of-memory killer)") from None

    def close(self) -> None:
        """Shut the pool down: cancel the tasks not yet started and wait for the running ones."""
        try:
            self._pool.shutdown(wait=True, cancel_futures=True)
        except BrokenProcessPool:
            pass

    def abort(self) -> None:
        """Kill the workers (SIGKILL: their replicates are dropped, not committed) and reap them.

        ``shutdown(wait=True)`` would wait for the running tasks, and a worker left running is
        joined at interpreter exit: either way a second Ctrl-C could not end the sweep.
        """
        procs = list((getattr(self._pool, "_processes", None) or {}).values())
        for proc in procs:
            try:
                proc.kill()
            except (OSError, ValueError, AttributeError):  # already gone or never started
                pass
        self._pool.shutdown(wait=False, cancel_futures=True)
        end = time.monotonic() + ABORT_WAIT_S
        for proc in procs:
            proc.join(max(0.0, end - time.monotonic()))


class DaskExecutor:
    """Dask distributed: ``address`` of a running scheduler, or ``"local"`` for a LocalCluster here.

    The local cluster has one single-threaded worker process per core (the simulator is pure
    Python, so threads would only contend for the GIL).
    """

    def __init__(
        self,
        address: str = "local",
        workers: int | None = None,
        in_flight_per_worker: int = 4,
        no_workers_s: float | None = None,
    ) -> None:
        self._address = address
        self.no_workers_s = no_workers_s if no_workers_s is not None else NO_WORKERS_S
        try:
            from distributed import Client, LocalCluster
        except ImportError:  # the optional extra is missing
            raise ImportError('the Dask scheduler needs the dask extra: pip install -e ".[dask]"') from None
        self._cluster = None
        if address == "local":
            n = workers or os.cpu_count() or 1
            self._cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=51 if _quiet_logs else 40,  # 51: above CRITICAL, nothing
            )
            self._client = Client(self._cluster)
        else:
            self._client = Client(address)
        self.workers = max(1, sum(w.get("nthreads", 1) for w in self._client.scheduler_info()["workers"].values()))
        self._limit = self.workers * in_flight_per_worker

    def imap_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        """Yield ``fn(task)`` from the Dask workers as tasks complete (workers x in_flight_per_worker in flight).

        Raise WorkerDied if Dask reports a killed worker, if the scheduler is lost, or if the
        cluster has had no worker (or the client no scheduler) for ``no_workers_s`` seconds.
        """
        from distributed import wait as dwait

        limit = self.no_workers_s
        poll = min(1.0, limit / 4)
        alone_since: list[float | None] = [None]

        def wait_any(pending: set[Any]) -> tuple[set[Any], set[Any]]:
            while True:
                try:
                    done, rest = dwait(list(pending), timeout=poll, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    self._check_alive(alone_since, limit)
                    continue
                if done:
                    return set(done), set(rest)

        def result(fut: Any) -> Any:
            # a finished task whose worker then died is recomputed: its result may never come
            while True:
                try:
                    return fut.result(timeout=poll)
                except TimeoutError:
                    self._check_alive(alone_since, limit)

        # pure=False: two equal tasks are still two tasks (they never are here, but be explicit)
        try:
            submit = lambda t: self._client.submit(fn, t, pure=False)  # noqa: E731
            yield from _bounded(submit, tasks, self._limit, wait_any, result)
        except WorkerDied:
            raise
        except Exception as e:
            name = type(e).__name__
            if name == "KilledWorker":
                raise WorkerDied(f"a Dask worker died running a task ({e})") from None
            # distributed's FutureCancelledError and FuturesCancelledError are concurrent.futures.CancelledError
            lost = isinstance(e, (concurrent.futures.CancelledError, OSError))
            if lost or name in ("FuturesCancelledError", "FutureCancelledError", "CancelledError", "CommClosedError"):
                raise WorkerDied(f"the Dask scheduler {self._address} was lost ({name})") from None
            raise

    def _check_alive(self, alone_since: list[float | None], limit: float) -> None:
        """Raise WorkerDied once the scheduler or every worker has been gone for ``limit`` seconds."""
        now = time.monotonic()
        status = getattr(self._client, "status", "running")
        try:
            n = len(self._client.scheduler_info()["workers"]) if status == "running" else 0
        except Exception:  # noqa: BLE001 - a scheduler that does not answer counts as none
            n = 0
        if n:
            alone_since[0] = None
            return
        if alone_since[0] is None:
            alone_since[0] = now
        elif now - alone_since[0] >= limit:
            what = "no scheduler" if status != "running" else "no worker"
            raise WorkerDied(f"the Dask cluster {self._address} has had {what} for {limit:g} s")

    def close(self) -> None:
        """Close the client, and the LocalCluster if this executor started one (a lost scheduler: give up soon)."""
        try:
            self._client.close(timeout=10)
        except Exception:  # noqa: BLE001 - closing a client whose scheduler is gone must not hide the cause
            pass
        if self._cluster is not None:
            self._cluster.close()

    def abort(self) -> None:
        """Close the client and the LocalCluster this executor started without waiting for tasks (bounded)."""
        try:
            self._client.close(timeout=ABORT_WAIT_S)
        except Exception:  # noqa: BLE001 - stopping after Ctrl-C must not raise something else
            pass
        if self._cluster is not None:
            try:
                self._cluster.close(timeout=ABORT_WAIT_S)
            except Exception:  # noqa: BLE001 - as above
                pass


SCHEDULERS = "allowed sequential, processes, local or a Dask address tcp://host:port (tls://host:port with Dask's TLS"
SCHEDULERS += " settings)"


def check_scheduler(scheduler: str) -> None:
    """Raise SweepError (a ValueError) unless ``scheduler`` names an executor (cheap: starts nothing)."""
    if not isinstance(scheduler, str) or not (scheduler in ("sequential", "processes", "local") or "://" in scheduler):
        raise SweepError(f"scheduler = {brief(scheduler)} is unknown: {SCHEDULERS}")
    if "://" in scheduler:
        check_address(scheduler)


def check_address(address: str) -> None:
    """Raise SweepError unless ``address`` is ``tcp://host:port`` or a usable ``tls://host:port``.

    Checked before any connection: distributed's own errors for ``inproc://x``, ``tcp://h:1/extra``
    or ``tcp://`` ("not enough values to unpack", "invalid literal for int()") name neither the
    option nor what is allowed, and ``ucx://`` or ``tls://`` without certificates end in a traceback.
    """
    from urllib.parse import urlsplit

    where = f"scheduler = {brief(address, 80)}"
    parts = urlsplit(address)
    if parts.scheme not in ("tcp", "tls"):
        raise SweepError(f"{where}: the {parts.scheme or 'empty'}:// protocol is not supported; {SCHEDULERS}")
    try:
        port = parts.port
    except ValueError:  # not a number, or past 65535
        port = -1
    extra = parts.path or parts.query or parts.fragment or "@" in parts.netloc
    if not parts.hostname or port is None or not 0 < port < 65536 or extra:
        raise SweepError(f"{where}: expected {parts.scheme}://host:port with a port 1 to 65535 and nothing after it")
    if parts.scheme == "tls":
        _check_tls(where)


def _check_tls(where: str) -> None:
    """Refuse TLS without Dask's certificate settings (distributed would raise a TypeError)."""
    try:
        from distributed.security import Security
    except ImportError:  # the executor says which extra is missing
        return
    if not getattr(Security(), "tls_ca_file", None):
        raise SweepError(
            f"{where}: TLS needs Dask's certificates, and none is set: give distributed.comm.tls.ca-file and "
            "distributed.comm.tls.client.cert/key in the Dask config (or DASK_DISTRIBUTED__COMM__TLS__CA_FILE ...)"
        )


def max_workers() -> int:
    """Return the most worker processes a sweep may start here: 4 per core (more only share the same cores)."""
    return 4 * (os.cpu_count() or 1)


def check_workers(workers: int) -> int:
    """Return ``workers`` if at most :func:`max_workers`, else raise a one-line SweepError."""
    cap = max_workers()
    if workers > cap:
        raise SweepError(
            f"workers = {workers} is more than {cap} (4 x the {os.cpu_count() or 1} cores here): more processes "
            f"only share the same cores; give at most {cap}"
        )
    return workers


def make_executor(scheduler: str, workers: int | None = None) -> Executor:
    """``"sequential"``, ``"processes"`` (default pool), ``"local"`` (Dask LocalCluster) or a Dask address."""
    check_scheduler(scheduler)
    if scheduler == "sequential":
        return SequentialExecutor()
    if scheduler == "processes":
        return ProcessExecutor(workers)
    return DaskExecutor(scheduler, workers)
