"""The public entry points of a sweep: :func:`run`, :func:`load`, :func:`report`, :func:`rerun`.

They tie a plan (:mod:`acr_des.sweep.plan`), an output folder (:mod:`acr_des.sweep.store`) and
the streaming loop (:mod:`acr_des.sweep.runner`) together; see :mod:`acr_des.sweep`.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from acr_des.engines import ENGINES, check_engine
from acr_des.errors import ParamError, SweepError, brief
from acr_des.experiment import SUMMARY_DOC, run_replicate
from acr_des.params import Params
from acr_des.sweep.executors import check_scheduler, check_workers, make_executor
from acr_des.sweep.plan import TABLE_NAMES, _int_at_least, params_hash, row_params, seed_for, validate
from acr_des.sweep.runner import deferred_signals, stop_signals, stream
from acr_des.sweep.store import MANIFEST, _frame, _sort, committed, open_folder, read_manifest, read_summary, read_table

# --- the entry points ----------------------------------------------------------------------------


def run(
    base: Params,
    design: Mapping[str, Sequence[Any]] | pd.DataFrame,
    replicates: int,
    *,
    root_seed: int = 0,
    seed_by: Sequence[str] | None = None,
    tables: Sequence[str] = (),
    scheduler: str = "processes",
    out: str | Path | None = None,
    resume: bool = False,
    progress: bool = True,
    workers: int | None = None,
    batch_size: int | None = None,
    part_rows: int = 2000,
    part_seconds: float = 30.0,
    time_limit_s: float | None = None,
    collect: bool = True,
    engine: str = "runs",
) -> pd.DataFrame:
    """Run every design row ``replicates`` times and return one summary row per replicate.

    ``run(base, design, replicates, *, root_seed=0, seed_by=None, tables=(), scheduler="processes",
    out=None, resume=False, progress=True, workers=None, batch_size=None, part_rows=2000,
    part_seconds=30.0, time_limit_s=None, collect=True, engine="runs") -> DataFrame``

    Parameters
    ----------
    base : Params
        Parameters every row starts from.
    design : dict or DataFrame
        A grid ``{name: [values]}`` (dotted names for nested groups) or a DataFrame of rows.
        ``faults`` values may be ``Fault`` objects, lists of them, or tables (dicts).
    replicates : int
        Replicates per design row (>= 1).
    root_seed : int
        Root of every replicate's seed: ``SeedSequence(root_seed, spawn_key=(seed_group, replicate))``.
    seed_by : column names, optional
        Common random numbers. ``None`` (default): each row is its own seed group (seed group =
        row). Else the design columns that define the seed: rows with equal values in them
        share seeds, so every policy of one configuration sees the same randomness. Groups are
        numbered in order of first appearance; ``()`` puts every row in group 0.
    tables : names
        Per-replicate tables to keep as well (``deposits``, ``contacts``, ``fault_track``,
        ``robots``, ``trajectory``, ``maps``, ``timeline``), each with ``row`` and ``replicate``
        columns added, written per part beside the summary; read them with
        ``load(out, table=name)``. Needs ``out``.
    scheduler : str
        ``"sequential"``, ``"processes"`` (a local pool, all cores), ``"local"`` (a Dask
        LocalCluster) or the address of a Dask scheduler (``"tcp://host:port"``).
    out : path, optional
        Folder to stream parquet parts to (one writer at a time: a second gets a SweepError).
        Without it results are only returned.
    resume : bool
        Continue the sweep in ``out``, skipping every replicate already on disk. The design,
        seeds, tables and package version must match the folder's.
    progress : bool
        Show a tqdm progress bar (replicates done out of the total, rate, time left).
    workers : int, optional
        Worker processes for ``processes`` and ``local`` (default: all cores).
    batch_size : int, optional
        Replicates per task (default: enough tasks for about 8 per worker, at most 64 each).
    part_rows, part_seconds : int, float
        A part is committed every ``part_rows`` replicates or ``part_seconds`` seconds.
    time_limit_s : float, optional
        Wall-clock limit of one replicate; a replicate past it becomes an error row.
    collect : bool
        Return the results. With ``collect=False`` (and ``out``) nothing is kept in memory and
        an empty frame is returned; read the results with :func:`load`.
    engine : str
        How every replicate runs: ``"runs"`` (default, one event per free run) or ``"hops"`` (one
        event per cell, the reference); both give the same tables. An execution option, not part
        of the design: it is recorded in the manifest (``engine``, ``details.engines``), never in a
        parameter hash, and resume does not compare it (a resumed sweep may use another engine).

    Returns
    -------
    DataFrame
        One row per replicate, sorted by ``row`` then ``replicate``, with columns ``row``,
        ``replicate``, ``root_seed``, ``seed_group``, ``params_hash``, ``status``, ``error`` (see
        ``ID_COLUMNS``), then every parameter under its dotted name (``Params.flat()``), then
        every summary key (``experiment.SUMMARY_DOC``; NaN on error rows). With ``out`` and
        ``resume`` it holds everything on disk, including replicates run before.
    """
    out = folder_arg("out", out) if out is not None else None
    for name, flag in (("resume", resume), ("progress", progress), ("collect", collect)):
        if not isinstance(flag, (bool, np.bool_)):
            raise SweepError(f"{name} = {brief(flag)} must be True or False")
    plan = validate(
        base, design, replicates, root_seed=root_seed, seed_by=seed_by, tables=tables, time_limit_s=time_limit_s
    )
    if plan.tables and out is None:
        raise SweepError("tables need an output folder (out=...)")
    if not collect and out is None:
        raise SweepError("collect=False needs an output folder (out=...)")
    if workers is not None:
        check_workers(_int_at_least("workers", workers, 1))
    if batch_size is not None:
        _int_at_least("batch_size", batch_size, 1)
    _int_at_least("part_rows", part_rows, 1)
    if (
        isinstance(part_seconds, (bool, np.bool_))
        or not isinstance(part_seconds, (int, float, np.integer, np.floating))
        or not part_seconds > 0
    ):
        raise SweepError(f"part_seconds = {brief(part_seconds)} must be a number of seconds > 0")
    check_scheduler(scheduler)
    engine = _engine_arg(engine)

    with stop_signals():  # from here to the last worker stopped: a second Ctrl-C cannot cut the cleanup short
        folder = open_folder(out, plan, resume, engine) if out is not None else None
        try:
            kept = _stream_into(
                plan,
                folder,
                scheduler,
                workers,
                progress=progress,
                collect=collect,
                kw={"batch_size": batch_size, "part_rows": part_rows, "part_seconds": part_seconds, "engine": engine},
            )
        finally:
            if folder is not None:
                folder.close()

    if not collect:
        return _frame([])
    if out is not None:
        return load(folder.out if folder is not None else out)
    return _sort(_frame(kept))


def _stream_into(
    plan: Any, folder: Any, scheduler: str, workers: int | None, *, progress: bool, collect: bool, kw: dict
) -> list[dict[str, Any]]:
    """Start the executor, stream the plan through it into ``folder``, stop the executor; return the records."""
    for note in folder.notes if folder is not None else []:
        print(f"sweep: {note}", file=sys.stderr)
    n_todo = plan.n_total - (len(folder.done) if folder is not None else 0)
    executor = None
    try:
        with deferred_signals():  # a Ctrl-C now stops the executor once it has started
            executor = make_executor(scheduler, workers) if n_todo else None
    except BaseException as e:  # a Dask scheduler that does not answer, Ctrl-C: leave no half-made folder
        if executor is not None:  # started, then the held Ctrl-C or SIGTERM
            executor.abort()
        if folder is not None:
            folder.discard_if_new()
        if isinstance(e, OSError):
            raise SweepError(f"scheduler {scheduler}: cannot start or reach it ({e})") from None
        raise
    try:
        kept = stream(plan, executor, folder, progress=progress, collect=collect, **kw)
    except BaseException:  # Ctrl-C, SIGTERM, a broken pool: stop the workers now, do not wait for their tasks
        if executor is not None:
            executor.abort()
        raise
    if executor is not None:
        executor.close()
    return kept


def _engine_arg(engine: Any) -> str:
    """Return ``engine`` if it names an engine, else raise the one-line error of ``check_engine`` as a SweepError."""
    if not isinstance(engine, str):  # its repr may span lines (a DataFrame): name it briefly
        raise SweepError(f"engine = {brief(engine)} is not an engine: choose one of {', '.join(map(repr, ENGINES))}")
    try:
        return check_engine(engine)
    except ParamError as e:
        raise SweepError(str(e)) from None


def folder_arg(name: str, v: Any) -> Path:
    """Return ``v`` (a folder argument) as a Path; a one-line SweepError unless it is a non-empty str or path."""
    if isinstance(v, os.PathLike):
        v = os.fspath(v)
    if not isinstance(v, str):
        raise SweepError(f"{name} = {brief(v)} must be a folder path (a str or Path), got {type(v).__name__}")
    if not v.strip():
        raise SweepError(f"{name} = {brief(v)} is not a folder path: give a folder name (. for the current folder)")
    if any(ord(c) < 32 or ord(c) == 127 for c in v):  # NUL, newlines: no message could name the folder on one line
        raise SweepError(f"{name} = {brief(v)} holds a control character: give a folder name without one")
    return Path(v)


def load(folder: str | Path, table: str | None = None) -> pd.DataFrame:
    """Return everything a sweep committed to ``folder`` as one DataFrame.

    Without ``table``: the summary rows, with the columns :func:`run` returns (``row``,
    ``replicate``, the other ``ID_COLUMNS``, the parameters, the summary keys). With ``table``:
    that per-replicate table with its ``row`` and ``replicate`` columns added.

    Only committed parts count: those ``parts.json`` lists, each verified (the SHA-256 and row
    count of its files, its rows inside the design, its root seed and parameter hashes). A part
    not listed (an interrupted commit, a file from elsewhere) is left out with a one-line note on
    stderr; a listed part that fails its check, or a (row, replicate) pair in two parts, is a
    one-line SweepError (``resume=True`` sets such parts aside and runs their replicates again).
    """
    out = folder_arg("folder", folder)
    if table is not None and (not isinstance(table, str) or table not in TABLE_NAMES):
        raise SweepError(f"table {brief(table)} is unknown: allowed {', '.join(TABLE_NAMES)}")
    m = read_manifest(out)
    kept = m.get("tables")
    if table is not None and isinstance(kept, list) and table not in kept:  # else an empty frame, without a word
        raise SweepError(
            f"{out} kept no {table} table (its tables: {', '.join(kept) or 'none'}): run the sweep with "
            f"tables=[{table!r}] (a design file's tables = [...]) to keep it"
        )
    parts = committed(out, m)
    frames: list[pd.DataFrame] = []
    if table is None:
        frames = [read_summary(out, m, name, entry) for name, entry in parts]
        _check_unique(frames, [out / "summary" / name for name, _ in parts])
        stale = [f for f in frames if not set(SUMMARY_DOC) <= set(f.columns)]
        if stale:  # loaded as they are, but said: their rows hold NaN under the newer keys
            keys = dict.fromkeys(k for f in stale for k in SUMMARY_DOC if k not in f.columns)
            print(
                f"sweep: {len(stale)} part(s) of {out} were written before the summary key(s) {', '.join(keys)} "
                "existed: their rows hold NaN there (resume=True, --resume, runs them again)",
                file=sys.stderr,
            )
    else:
        for name, entry in parts:
            df = read_table(out, table, name, entry)
            if df is not None:
                frames.append(df)
    if not frames:
        return _frame([])
    frames = [f for f in frames if not f.empty] or frames[:1]  # all empty: keep the columns
    df = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    return _sort(df)


def report(folder: str | Path) -> dict[str, int]:
    """Return counts of what ``folder`` holds: ``replicates``, ``errors`` (error rows) and design ``rows``.

    The parts are verified as :func:`load` verifies them and read one at a time (the memory of
    one part, whatever the sweep's size).
    """
    out = folder_arg("folder", folder)
    m = read_manifest(out)
    n = errors = 0
    rows: set[int] = set()
    seen: dict[tuple[int, int], Path] = {}
    for name, entry in committed(out, m):
        df = read_summary(out, m, name, entry, ["row", "replicate", "status"])
        _check_unique([df], [out / "summary" / name], seen)
        n += len(df)
        errors += int((df["status"] == "error").sum())
        rows.update(df["row"].tolist())
    return {"replicates": n, "errors": errors, "rows": len(rows)}


def _check_unique(
    frames: list[pd.DataFrame], paths: list[Path], seen: dict[tuple[int, int], Path] | None = None
) -> None:
    seen = {} if seen is None else seen
    for df, path in zip(frames, paths, strict=True):
        if not {"row", "replicate"} <= set(df.columns):
            raise SweepError(f"{path}: not a sweep summary part (no row and replicate columns)")
        for pair in zip(df["row"].tolist(), df["replicate"].tolist(), strict=True):
            if pair in seen:
                raise SweepError(
                    f"{path}: (row {pair[0]}, replicate {pair[1]}) is also in {seen[pair].name}: the folder "
                    "holds duplicated replicates (resume=True moves a copied part aside)"
                )
            seen[pair] = path


def manifest(folder: str | Path) -> dict[str, Any]:
    """Return the sweep's manifest (version, root seed, replicates, seeding, base parameters, design)."""
    return read_manifest(folder_arg("folder", folder))


def rerun(folder: str | Path, row: int, replicate: int, *, engine: str = "runs") -> Any:
    """Run one replicate of the sweep in ``folder`` again, alone: same parameters, same seed.

    ``row`` and ``replicate`` must be inside the sweep (0-based; negative indices are refused);
    ``engine`` as in :func:`run` (either gives the same numbers).
    """
    engine = _engine_arg(engine)
    m = manifest(folder)
    n_rows = len(m["row_hashes"])
    for name, v, n in (("row", row, n_rows), ("replicate", replicate, m["replicates"])):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) or not 0 <= v < n:
            raise SweepError(f"{name} = {brief(v)} is not in the sweep: give an integer in 0..{n - 1}")
    records = m["design"]
    if records and (len(records) != n_rows or not all(isinstance(r, dict) for r in records)):
        raise SweepError(f"{MANIFEST}: not a sweep manifest (its design does not hold {n_rows} rows)")
    base = Params.from_dict(m["base_params"])
    p = row_params(base, records[int(row)] if records else {})
    if params_hash(p) != m["row_hashes"][row]:
        if not isinstance(m["base_params"].get("policy", {}), Mapping):  # a flat policy name: before [policy]
            raise SweepError(
                f"row {row}: {MANIFEST} predates the [policy] table (its hashes cover every policy's "
                "parameters, today's only the chosen policy's); run its design again to rerun it"
            )
        raise SweepError(f"row {row}: the parameters rebuilt from {MANIFEST} do not match the recorded hash")
    group = m.get("seed_groups", list(range(n_rows)))[row]
    return run_replicate(p, seed_for(m["root_seed"], group, int(replicate)), engine=engine)
