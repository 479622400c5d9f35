"""Sweeps: a design of parameter rows times replicates, mapped over an executor, streamed to parquet.

A design is a grid (a dict of parameter name to list of values; its Cartesian product, last
name fastest) or any DataFrame of parameter rows (a Latin hypercube, a Sobol design, ...).
Replicate ``rep`` of design row ``row`` runs with ``SeedSequence(root_seed, spawn_key=(row, rep))``,
so every result row can be rerun alone (:func:`rerun`) and gives the same numbers.

On disk (``out``)::

    sweep.json                       manifest: version, root seed, replicates, base params, design
    summary/part-*.parquet           one row per replicate (columns: see :func:`run`)
    tables/<name>/part-*.parquet     per-replicate tables when asked (``tables=("deposits", ...)``)

Parts are written under a temporary name and renamed, so a part is on disk whole or not at
all; ``resume=True`` skips every (row, replicate) already on disk, so a sweep killed at any
moment and resumed ends with every replicate exactly once. A replicate that raises becomes a
row with ``status = "error"`` and its message; the sweep goes on.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import time
import traceback
import uuid
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from acr_des import __version__
from acr_des.executors import check_scheduler, make_executor
from acr_des.experiment import SUMMARY_DOC, run_replicate
from acr_des.params import ParamError, Params

ID_COLUMNS: dict[str, str] = {
    "row": "design row (0-based)",
    "replicate": "replicate within the row (0-based)",
    "root_seed": "the sweep's root seed; the replicate ran with SeedSequence(root_seed, spawn_key=(row, replicate))",
    "params_hash": "first 16 hex digits of the SHA-256 of the parameters' canonical JSON (params_hash())",
    "status": "ok, or error if the replicate raised",
    "error": "the exception (type: message) for an error row, else empty",
}
TABLE_NAMES = ("deposits", "contacts", "fault_track", "robots", "trajectory", "maps", "timeline", "tunnels")
MANIFEST = "sweep.json"


class SweepError(ValueError):
    """A sweep cannot start as asked (bad design, or an output folder that does not match)."""


# --- parameters, hashes, seeds ----------------------------------------------------------------


def params_hash(p: Params) -> str:
    """Hash of the canonical JSON of ``p.to_dict()`` (sorted keys, no spaces)."""
    text = json.dumps(p.to_dict(), sort_keys=True, separators=(",", ":"), default=_json_default)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def seed_for(root_seed: int, row: int, replicate: int) -> np.random.SeedSequence:
    """The seed of replicate ``replicate`` of design row ``row``."""
    return np.random.SeedSequence(root_seed, spawn_key=(row, replicate))


def _json_default(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, tuple):
        return list(v)
    if hasattr(v, "to_dict"):
        return v.to_dict()
    raise TypeError(f"{v!r} is not JSON serialisable")


def _plain(v: Any) -> Any:
    """NumPy scalars and arrays to Python values (Params checks types strictly)."""
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return [_plain(x) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def _coerce(value: Any, like: Any) -> Any:
    """A design value in the type of the base's field: 300 for a float field becomes 300.0 (so the
    hash does not depend on how the number was written), 5.0 for an integer field becomes 5."""
    value = _plain(value)
    if isinstance(like, bool) or isinstance(value, bool):
        return value
    if isinstance(like, float) and isinstance(value, int):
        return float(value)
    if isinstance(like, int) and isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def expand_design(design: Mapping[str, Sequence[Any]] | pd.DataFrame) -> pd.DataFrame:
    """The design as a DataFrame with one row per parameter combination (index 0..n-1).

    A dict is a grid: the Cartesian product of its lists, the last name varying fastest. A
    DataFrame is taken as it is (its columns are parameter names). An empty dict is one row
    of the base parameters.
    """
    if isinstance(design, pd.DataFrame):
        return design.reset_index(drop=True)
    if not isinstance(design, Mapping):
        raise SweepError(
            f"design must be a dict of parameter -> list of values or a DataFrame, got {type(design).__name__}"
        )
    names = list(design)
    for name in names:
        values = design[name]
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or len(values) == 0:
            raise SweepError(f"design[{name!r}] must be a non-empty list of values, got {values!r}")
    rows = list(itertools.product(*(design[n] for n in names)))
    df = pd.DataFrame({n: pd.Series([r[i] for r in rows], dtype=object) for i, n in enumerate(names)})
    if not names:
        df = pd.DataFrame(index=range(1))
    return df.infer_objects()


def row_params(base: Params, design_row: Mapping[str, Any]) -> Params:
    """``base`` with one design row's values applied (missing values, NaN, mean: keep the base's)."""
    flat = base.flat()
    top = base.to_dict()
    overrides = {}
    for k, v in design_row.items():
        if isinstance(v, float) and math.isnan(v):
            continue
        like = flat.get(k, top.get(k))
        overrides[k] = _coerce(v, like)
    return base.with_overrides(overrides) if overrides else base


@dataclass(frozen=True)
class _Row:
    params: Params
    hash: str
    flat: dict[str, Any]


def _rows(base: Params, design: pd.DataFrame) -> list[_Row]:
    """Build and validate every row's Params up front: a bad value fails before any work starts."""
    out = []
    for i, rec in enumerate(design.to_dict("records")):
        try:
            p = row_params(base, rec)
        except ParamError as e:
            raise ParamError(f"design row {i}: {e}") from None
        out.append(_Row(p, params_hash(p), p.flat()))
    return out


# --- the task run in workers -----------------------------------------------------------------


@dataclass(frozen=True)
class _Task:
    root_seed: int
    items: tuple[tuple[int, int, Params], ...]  # (row, replicate, params)
    tables: tuple[str, ...]


_Outcome = tuple[int, int, "dict[str, Any] | None", str, "dict[str, pd.DataFrame]"]


def _run_task(task: _Task) -> list[_Outcome]:
    """Run a batch of replicates; an exception becomes an error record, never escapes."""
    out: list[_Outcome] = []
    for row, rep, p in task.items:
        try:
            res = run_replicate(p, seed_for(task.root_seed, row, rep))
        except Exception as e:  # noqa: BLE001 - failure isolation is the point
            last = traceback.extract_tb(e.__traceback__)[-1] if e.__traceback__ else None
            where = f" at {Path(last.filename).name}:{last.lineno}" if last else ""
            out.append((row, rep, None, f"{type(e).__name__}: {e}{where}", {}))
            continue
        tabs = {}
        for name in task.tables:
            df = getattr(res, name, None)
            if df is not None:
                tabs[name] = df
        out.append((row, rep, res.summary, "", tabs))
    return out


# --- output folder -----------------------------------------------------------------------------


def _write_part(folder: Path, df: pd.DataFrame) -> Path:
    """Write ``df`` atomically: a hidden temporary file, flushed, then renamed into place."""
    folder.mkdir(parents=True, exist_ok=True)
    name = f"part-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet"
    tmp = folder / f".{name}.tmp"
    with open(tmp, "wb") as fh:
        df.to_parquet(fh, index=False)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, folder / name)
    return folder / name


def _parts(folder: Path) -> list[Path]:
    return sorted(folder.glob("part-*.parquet")) if folder.is_dir() else []


def _done(out: Path) -> set[tuple[int, int]]:
    done: set[tuple[int, int]] = set()
    for part in _parts(out / "summary"):
        ids = pd.read_parquet(part, columns=["row", "replicate"])
        done.update(zip(ids["row"].tolist(), ids["replicate"].tolist(), strict=True))
    return done


def _manifest(base: Params, design: pd.DataFrame, replicates: int, root_seed: int, rows: list[_Row]) -> dict:
    design_json = json.loads(json.dumps(design.to_dict("records"), default=_json_default))
    return {
        "package": "acr_des",
        "version": __version__,
        "root_seed": root_seed,
        "replicates": replicates,
        "seeds": "SeedSequence(root_seed, spawn_key=(row, replicate))",
        "base_params": base.to_dict(),
        "base_hash": params_hash(base),
        "design": design_json,
        "row_hashes": [r.hash for r in rows],
    }


def _check_folder(out: Path, manifest: dict, resume: bool) -> None:
    path = out / MANIFEST
    if not path.exists():
        if _parts(out / "summary"):
            raise SweepError(f"{out} holds sweep results but no {MANIFEST}: choose another folder")
        return
    if not resume:
        raise SweepError(f"{out} already holds a sweep: pass resume=True (--resume) to continue it, or another folder")
    old = json.loads(path.read_text())
    for key in ("root_seed", "replicates", "base_hash", "row_hashes"):
        if old.get(key) != manifest[key]:
            raise SweepError(f"cannot resume {out}: its {key} differs from this sweep's (same design and seed needed)")


def _clean_tmp(out: Path) -> None:
    for tmp in out.rglob(".part-*.tmp"):
        tmp.unlink(missing_ok=True)


# --- the entry points ----------------------------------------------------------------------------


def run(
    base: Params,
    design: Mapping[str, Sequence[Any]] | pd.DataFrame,
    replicates: int,
    *,
    root_seed: int = 0,
    scheduler: str = "processes",
    out: str | Path | None = None,
    resume: bool = False,
    progress: bool = True,
    tables: Sequence[str] = (),
    workers: int | None = None,
    batch_size: int | None = None,
    part_rows: int = 2000,
    part_seconds: float = 30.0,
    collect: bool = True,
) -> pd.DataFrame:
    """Run every design row ``replicates`` times and return one summary row per replicate.

    Parameters
    ----------
    base : Params
        Parameters every row starts from.
    design : dict or DataFrame
        A grid ``{name: [values]}`` (dotted names for nested groups) or a DataFrame of rows.
    replicates : int
        Replicates per design row (>= 1).
    root_seed : int
        Root of every replicate's seed: ``SeedSequence(root_seed, spawn_key=(row, replicate))``.
    scheduler : str
        ``"sequential"``, ``"processes"`` (a local pool, all cores), ``"local"`` (a Dask
        LocalCluster) or the address of a Dask scheduler (``"tcp://host:port"``).
    out : path, optional
        Folder to stream parquet parts to. Without it results are only returned.
    resume : bool
        Continue the sweep in ``out``, skipping every replicate already on disk.
    progress : bool
        Show a tqdm progress bar (replicates done, rate, time left).
    tables : names
        Per-replicate tables to keep as well (``deposits``, ``contacts``, ``fault_track``,
        ``robots``, ``trajectory``, ``maps``), each with ``row`` and ``replicate`` columns
        added; read them with ``load(out, table=name)``. Needs ``out``.
    workers : int, optional
        Worker processes for ``processes`` and ``local`` (default: all cores).
    batch_size : int, optional
        Replicates per task (default: enough tasks for about 8 per worker, at most 64 each).
    part_rows, part_seconds : int, float
        A summary part is written every ``part_rows`` replicates or ``part_seconds`` seconds.
    collect : bool
        Return the results. With ``collect=False`` (and ``out``) nothing is kept in memory and
        an empty frame is returned; read the results with :func:`load`.

    Returns
    -------
    DataFrame
        One row per replicate, sorted by ``row`` then ``replicate``, with columns ``row``,
        ``replicate``, ``root_seed``, ``params_hash``, ``status``, ``error`` (see ``ID_COLUMNS``),
        then every parameter under its dotted name (``Params.flat()``), then every summary key
        (``experiment.SUMMARY_DOC``; NaN on error rows). With ``out`` and ``resume`` it holds
        everything on disk, including replicates run before.
    """
    if isinstance(replicates, bool) or not isinstance(replicates, (int, np.integer)) or replicates < 1:
        raise SweepError(f"replicates = {replicates!r} must be an integer >= 1")
    if isinstance(root_seed, bool) or not isinstance(root_seed, (int, np.integer)) or root_seed < 0:
        raise SweepError(f"root_seed = {root_seed!r} must be an integer >= 0")
    bad = [t for t in tables if t not in TABLE_NAMES]
    if bad:
        raise SweepError(f"tables: {bad[0]!r} is unknown: allowed {', '.join(TABLE_NAMES)}")
    if tables and out is None:
        raise SweepError("tables need an output folder (out=...)")
    if not collect and out is None:
        raise SweepError("collect=False needs an output folder (out=...)")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SweepError(f"workers = {workers!r} must be an integer >= 1")
    check_scheduler(scheduler)
    replicates, root_seed = int(replicates), int(root_seed)
    frame = expand_design(design)
    rows = _rows(base, frame)
    collisions = set(base.flat()) & (set(SUMMARY_DOC) | set(ID_COLUMNS))
    if collisions:  # the core added a parameter named like a result column
        raise SweepError(f"parameter names clash with result columns: {sorted(collisions)}")

    out_dir = Path(out) if out is not None else None
    done: set[tuple[int, int]] = set()
    if out_dir is not None:
        manifest = _manifest(base, frame, replicates, root_seed, rows)
        _check_folder(out_dir, manifest, resume)
        out_dir.mkdir(parents=True, exist_ok=True)
        _clean_tmp(out_dir)
        done = _done(out_dir)
        if not (out_dir / MANIFEST).exists():
            tmp = out_dir / f".{MANIFEST}.tmp"
            tmp.write_text(json.dumps(manifest, indent=1, default=_json_default) + "\n")
            os.replace(tmp, out_dir / MANIFEST)

    n_todo = len(rows) * replicates - len(done)
    todo = ((r, k) for r in range(len(rows)) for k in range(replicates) if (r, k) not in done)
    executor = make_executor(scheduler, workers) if n_todo else None
    n_workers = executor.workers if executor else 1
    size = batch_size or max(1, min(64, math.ceil(n_todo / (8 * n_workers)))) if n_todo else 1
    tasks = _batches(todo, size, rows, root_seed, tuple(tables))

    kept: list[dict[str, Any]] = []
    buffer: list[dict[str, Any]] = []
    tbuf: dict[str, list[pd.DataFrame]] = {t: [] for t in tables}
    last_flush = time.monotonic()

    def flush() -> None:
        nonlocal buffer, last_flush
        if buffer and out_dir is not None:
            _write_part(out_dir / "summary", _frame(buffer))
            for name, dfs in tbuf.items():
                if dfs:
                    _write_part(out_dir / "tables" / name, pd.concat(dfs, ignore_index=True))
                    dfs.clear()
        buffer = []
        last_flush = time.monotonic()

    bar = _bar(n_todo, progress)
    try:
        if executor is not None:
            for results in executor.imap_unordered(_run_task, tasks):
                for row, rep, summary, error, tabs in results:
                    rec = _record(rows[row], row, rep, root_seed, summary, error)
                    buffer.append(rec)
                    if collect:
                        kept.append(rec)
                    for name, df in tabs.items():
                        tbuf[name].append(df.assign(row=row, replicate=rep))
                bar.update(len(results))
                if len(buffer) >= part_rows or time.monotonic() - last_flush >= part_seconds:
                    flush()
    finally:
        # on success, Ctrl-C or a broken pool alike: what finished reaches the disk, so --resume keeps it
        try:
            flush()
        finally:
            bar.close()
            if executor is not None:
                executor.close()

    if not collect:
        return _frame([])
    if out_dir is not None:
        return load(out_dir)
    return _sort(_frame(kept))


def _batches(
    todo: Iterator[tuple[int, int]], size: int, rows: list[_Row], root_seed: int, tables: tuple[str, ...]
) -> Iterator[_Task]:
    while True:
        chunk = list(itertools.islice(todo, size))
        if not chunk:
            return
        yield _Task(root_seed, tuple((r, k, rows[r].params) for r, k in chunk), tables)


def _record(info: _Row, row: int, rep: int, root_seed: int, summary: dict | None, error: str) -> dict[str, Any]:
    rec: dict[str, Any] = {
        "row": row,
        "replicate": rep,
        "root_seed": root_seed,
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


def _frame(records: list[dict[str, Any]]) -> pd.DataFrame:
    df = pd.DataFrame.from_records(records) if records else pd.DataFrame(columns=list(ID_COLUMNS))
    return df


def _sort(df: pd.DataFrame) -> pd.DataFrame:
    if df.empty:
        return df.reset_index(drop=True)
    return df.sort_values(["row", "replicate"], kind="stable").reset_index(drop=True)


def _bar(total: int, enabled: bool) -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=total, unit="rep", desc="sweep", disable=not enabled, smoothing=0.1)


def load(folder: str | Path, table: str | None = None) -> pd.DataFrame:
    """Everything a sweep wrote to ``folder``: the summary rows (as :func:`run` returns them), or
    with ``table`` one per-replicate table with its ``row`` and ``replicate`` columns."""
    folder = Path(folder)
    if not (folder / MANIFEST).exists():
        raise SweepError(f"{folder} holds no sweep ({MANIFEST} is missing)")
    sub = folder / "summary" if table is None else folder / "tables" / table
    if table is not None and table not in TABLE_NAMES:
        raise SweepError(f"table {table!r} is unknown: allowed {', '.join(TABLE_NAMES)}")
    parts = [pd.read_parquet(p) for p in _parts(sub)]
    parts = [p for p in parts if not p.empty]
    if not parts:
        return _frame([])
    df = pd.concat(parts, ignore_index=True) if len(parts) > 1 else parts[0]
    return _sort(df)


def manifest(folder: str | Path) -> dict[str, Any]:
    """The sweep's manifest (version, root seed, replicates, base parameters, design)."""
    return json.loads((Path(folder) / MANIFEST).read_text())


def rerun(folder: str | Path, row: int, replicate: int) -> Any:
    """Run one replicate of the sweep in ``folder`` again, alone: same parameters, same seed."""
    m = manifest(folder)
    base = Params.from_dict(m["base_params"])
    design = pd.DataFrame.from_records(m["design"]) if m["design"] else pd.DataFrame(index=range(1))
    p = row_params(base, design.iloc[row].to_dict())
    if params_hash(p) != m["row_hashes"][row]:
        raise SweepError(f"row {row}: the parameters rebuilt from {MANIFEST} do not match the recorded hash")
    return run_replicate(p, seed_for(m["root_seed"], row, replicate))
