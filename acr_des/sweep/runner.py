"""Running a plan: batches of replicates as picklable tasks, streamed through an executor into parts.

A task runs its replicates in a worker and turns every exception (or a replicate past its time
limit) into an error record. :func:`stream` feeds tasks to an executor, buffers the results and
commits a part every ``part_rows`` replicates or ``part_seconds`` seconds; SIGTERM unwinds like
Ctrl-C, so whatever finished is committed first.
"""

from __future__ import annotations

import itertools
import math
import signal
import threading
import time
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from acr_des.errors import SweepError, Terminated
from acr_des.experiment import SUMMARY_DOC, run_replicate
from acr_des.params import Params
from acr_des.sweep.executors import Executor, WorkerDied
from acr_des.sweep.plan import Plan, seed_for
from acr_des.sweep.store import Folder
from acr_des.sweep.timeout import ReplicateTimeout, wall_limit

# --- the task run in workers -----------------------------------------------------------------


@dataclass(frozen=True)
class _Task:
    root_seed: int
    items: tuple[tuple[int, int, int, Params], ...]  # (row, replicate, seed group, params)
    tables: tuple[str, ...]
    time_limit_s: float | None = None
    engine: str = "runs"  # an execution option (both engines give the same tables), not part of the plan


_Outcome = tuple[int, int, "dict[str, Any] | None", str, "dict[str, pd.DataFrame]"]


def _where(e: BaseException) -> str:
    last = traceback.extract_tb(e.__traceback__)[-1] if e.__traceback__ else None
    return f" at {Path(last.filename).name}:{last.lineno}" if last else ""


def _run_task(task: _Task) -> list[_Outcome]:
    """Run a batch of replicates; an exception becomes an error record, never escapes."""
    out: list[_Outcome] = []
    for row, rep, group, p in task.items:
        try:
            with wall_limit(task.time_limit_s):
                res = run_replicate(p, seed_for(task.root_seed, group, rep), engine=task.engine)
                tabs = {}
                for name in task.tables:
                    df = getattr(res, name, None)
                    if df is not None:
                        tabs[name] = df
        except ReplicateTimeout as e:
            out.append((row, rep, None, f"ReplicateTimeout: {e}", {}))
            continue
        except Exception as e:  # noqa: BLE001 - failure isolation is the point
            out.append((row, rep, None, f"{type(e).__name__}: {e}{_where(e)}", {}))
            continue
        out.append((row, rep, res.summary, "", tabs))
    return out


# --- the streaming loop ------------------------------------------------------------------------


def _batches(todo: Iterator[tuple[int, int]], size: int, plan: Plan, engine: str) -> Iterator[_Task]:
    while True:
        chunk = list(itertools.islice(todo, size))
        if not chunk:
            return
        items = tuple((r, k, plan.groups[r], plan.rows[r].params) for r, k in chunk)
        yield _Task(plan.root_seed, items, plan.tables, plan.time_limit_s, engine)


@dataclass
class _StopState:
    """The signal state of the active :func:`stop_signals` context (one per process: the main thread's)."""

    active: bool = False
    stopped: bool = False  # a signal has unwound the sweep: later ones are ignored
    deferring: bool = False  # inside deferred_signals(): a signal waits for the block's end
    pending: int | None = None  # the signal that arrived while deferring

    def reset(self, active: bool = False) -> None:
        """Start afresh: no signal seen, nothing deferred."""
        self.active, self.stopped, self.deferring, self.pending = active, False, False, None


_stop = _StopState()


def _raise_for(signum: int) -> None:
    _stop.stopped = True
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated(f"stopped by signal {signal.Signals(signum).name}")


def _on_signal(signum: int, frame: object) -> None:
    if _stop.stopped or _stop.pending is not None:
        return  # the sweep is already stopping: let it finish doing so
    if _stop.deferring:
        _stop.pending = signum
        return
    _raise_for(signum)


@contextmanager
def stop_signals() -> Iterator[None]:
    """While a sweep runs, the first SIGINT (Ctrl-C) or SIGTERM unwinds it; any later one waits for the unwinding.

    SIGINT raises KeyboardInterrupt and SIGTERM :class:`Terminated` (SIGTERM's default would drop
    the buffer), so the sweep commits what finished and stops its workers. A second or third
    signal while that cleanup runs is ignored: interrupting the cleanup (an impatient Ctrl-C
    Ctrl-C) would leave the pool's workers to be joined at exit for ever. A SIGINT that was
    ignored when the sweep began (a background job) stays ignored. Signal handlers live in the
    main thread only: elsewhere, and inside another such context, nothing changes.
    """
    if threading.current_thread() is not threading.main_thread() or _stop.active:
        yield
        return
    old_int = signal.getsignal(signal.SIGINT)
    old_term = signal.signal(signal.SIGTERM, _on_signal)
    if old_int is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, _on_signal)
    _stop.reset(active=True)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old_term)
        signal.signal(signal.SIGINT, old_int)
        _stop.reset()


@contextmanager
def deferred_signals() -> Iterator[None]:
    """Inside :func:`stop_signals`, hold a signal until the block ends, then unwind as it would have.

    For starting an executor: a Dask LocalCluster cut short while it starts is left half made,
    and closing it at exit fails with a logged traceback; started, it is stopped cleanly.
    """
    if not _stop.active or _stop.deferring:
        yield
        return
    _stop.deferring = True
    try:
        yield
    finally:
        _stop.deferring = False
    if _stop.pending is not None:
        _raise_for(_stop.pending)


@stop_signals()
def stream(
    plan: Plan,
    executor: Executor | None,
    folder: Folder | None,
    *,
    progress: bool = True,
    batch_size: int | None = None,
    part_rows: int = 2000,
    part_seconds: float = 30.0,
    collect: bool = True,
    engine: str = "runs",
) -> list[dict[str, Any]]:
    """Run every (row, replicate) not yet in ``folder`` and commit parts as they fill.

    ``engine`` is passed to every ``run_replicate`` (checked by the caller). Return the summary
    records (dicts) when ``collect``, else an empty list.
    """
    done = folder.done if folder is not None else set()
    n_todo = plan.n_total - len(done)
    todo = ((r, k) for r in range(len(plan.rows)) for k in range(plan.replicates) if (r, k) not in done)
    n_workers = executor.workers if executor else 1
    size = batch_size or max(1, min(64, math.ceil(n_todo / (8 * n_workers)))) if n_todo else 1
    tasks = _batches(todo, size, plan, engine)

    kept: list[dict[str, Any]] = []
    buffer: list[dict[str, Any]] = []
    tbuf: dict[str, list[pd.DataFrame]] = {t: [] for t in plan.tables}
    last_flush = time.monotonic()

    def flush() -> None:
        nonlocal buffer, tbuf, last_flush
        # take the buffers first: a flush that fails part way never writes the same rows again
        records, tabs = buffer, tbuf
        buffer, tbuf = [], {t: [] for t in plan.tables}
        last_flush = time.monotonic()
        if records and folder is not None:
            folder.commit(records, tabs)

    bar = _bar(plan.n_total, len(done), progress)
    flushed_ok = False
    try:
        if executor is not None and n_todo:
            for results in executor.imap_unordered(_run_task, tasks):
                for row, rep, summary, error, tabs in results:
                    rec = _record(plan, row, rep, summary, error)
                    buffer.append(rec)
                    if collect:
                        kept.append(rec)
                    for name, df in tabs.items():
                        tbuf[name].append(df.assign(row=row, replicate=rep))
                bar.update(len(results))
                if len(buffer) >= part_rows or time.monotonic() - last_flush >= part_seconds:
                    flush()
        flush()
        flushed_ok = True
    except WorkerDied as e:
        raise SweepError(f"{e}; the replicates that finished are on disk: resume (--resume) runs the rest") from None
    finally:
        # on Ctrl-C, SIGTERM or a broken pool alike: what finished reaches the disk, so --resume keeps it
        try:
            if not flushed_ok:
                flush()
        finally:
            bar.close()
    return kept


def _record(plan: Plan, row: int, rep: int, summary: dict | None, error: str) -> dict[str, Any]:
    info = plan.rows[row]
    rec: dict[str, Any] = {
        "row": row,
        "replicate": rep,
        "root_seed": plan.root_seed,
        "seed_group": plan.groups[row],
        "params_hash": info.hash,
        "status": "error" if summary is None else "ok",
        "error": error,
    }
    rec.update(info.flat)
    if summary is None:
        rec.update(dict.fromkeys(SUMMARY_DOC, math.nan))
    else:
        rec.update(summary)
    return rec


def _bar(total: int, initial: int, enabled: bool) -> Any:
    from tqdm.auto import tqdm

    class Bar(tqdm):  # type: ignore[misc, valid-type]
        monitor_interval = 0  # no monitor thread left running at interpreter exit (the bar refreshes itself)

    # tqdm's default lock includes a multiprocessing lock that forked children share: a child
    # killed while it holds it (making or closing any bar, even a disabled one) leaves every
    # later bar of the parent waiting for ever. Only this process draws sweep bars: a lock of its own.
    Bar.set_lock(threading.RLock())
    return Bar(total=total, initial=initial, unit="rep", desc="sweep", disable=not enabled, smoothing=0.1)
