"""Sweeps: a design of parameter rows times replicates, mapped over an executor, streamed to parquet.

A design is a grid (a dict of parameter name to list of values; its Cartesian product, last
name fastest) or any DataFrame of parameter rows (a Latin hypercube, a Sobol design, ...).
Values may be anything ``Params`` accepts, ``Fault`` objects (or lists or tables of them) for
``faults`` included.

Seeds: replicate ``rep`` of design row ``row`` runs with
``SeedSequence(root_seed, spawn_key=(seed_group, rep))``. By default ``seed_group`` is the
row. With ``seed_by=(columns...)`` it is the index of the row's configuration (its values in
those columns, numbered in order of first appearance), so rows that differ only elsewhere (the
policy, say) share their seeds: common random numbers. Every result row can be rerun alone
(:func:`rerun`) and gives the same numbers.

On disk (``out``)::

    .lock                            held (flock) while a sweep writes here: one writer at a time
    sweep.json                       manifest: version, root seed, replicates, seeding, tables, base, design
    summary/part-<id>.parquet        one row per replicate (columns: see :func:`run`)
    tables/<name>/part-<id>.parquet  per-replicate tables when asked (``tables=("deposits", ...)``)

A part commits as a unit: its tables are written first, each under a temporary name renamed
into place, and its summary last, under the same ``<id>``. A table part without its summary
(a flush that failed half way) is ignored by :func:`load` and removed on resume, and the
buffer of a failed flush is never written again. ``resume=True`` skips every (row, replicate)
already on disk, so a sweep killed at any moment and resumed ends with every replicate
exactly once. A replicate that raises, or runs past ``time_limit_s``, becomes a row with
``status = "error"`` and its message; the sweep goes on.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import signal
import sys
import threading
import time
import traceback
import uuid
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from acr_des import __version__, jsonio, provenance
from acr_des.errors import ParamError, SweepError, Terminated
from acr_des.executors import Executor, WorkerDied, check_scheduler, make_executor
from acr_des.experiment import SUMMARY_DOC, run_replicate
from acr_des.lock import LOCK_NAME, FolderBusy, FolderLock
from acr_des.params import Fault, Params
from acr_des.timeout import ReplicateTimeout, wall_limit

ID_COLUMNS: dict[str, str] = {
    "row": "design row (0-based)",
    "replicate": "replicate within the row (0-based)",
    "root_seed": "the sweep's root seed",
    "seed_group": "the replicate ran with SeedSequence(root_seed, spawn_key=(seed_group, replicate)); seed_group "
    "is the row, or with seed_by the index of the row's configuration",
    "params_hash": "first 16 hex digits of the SHA-256 of the parameters' canonical JSON (params_hash())",
    "status": "ok, or error if the replicate raised or ran past time_limit_s",
    "error": "the exception (type: message) for an error row, else empty",
}
TABLE_NAMES = ("deposits", "contacts", "fault_track", "robots", "trajectory", "maps", "timeline", "tunnels")
MANIFEST = "sweep.json"
QUARANTINE = "quarantine"


# --- parameters, hashes, seeds ----------------------------------------------------------------


def params_hash(p: Params) -> str:
    """Hash of the canonical JSON of ``p.to_dict()`` (sorted keys, no spaces)."""
    text = json.dumps(p.to_dict(), sort_keys=True, separators=(",", ":"), default=_json_default)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def seed_for(root_seed: int, seed_group: int, replicate: int) -> np.random.SeedSequence:
    """Return the seed of replicate ``replicate`` of seed group ``seed_group`` (the row by default)."""
    return np.random.SeedSequence(root_seed, spawn_key=(seed_group, replicate))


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
    """Return a design value in the type of the base's field ``like``.

    300 for a float field becomes 300.0 (so the hash does not depend on how the number was
    written), and 5.0 for an integer field becomes 5.
    """
    value = _plain(value)
    if isinstance(like, bool) or isinstance(value, bool):
        return value
    if isinstance(like, float) and isinstance(value, int) and abs(value) <= 2**53:
        return float(value)
    if isinstance(like, int) and isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _is_nan(v: Any) -> bool:
    return isinstance(v, (float, np.floating)) and math.isnan(v)


def expand_design(design: Mapping[str, Sequence[Any]] | pd.DataFrame) -> pd.DataFrame:
    """Return the design as a DataFrame with one row per parameter combination (index 0..n-1).

    A dict is a grid: the Cartesian product of its lists, the last name varying fastest. A
    DataFrame is taken as it is (its columns are parameter names; NaN or None in a cell keeps
    the base's value). An empty dict is one row of the base parameters. A grid value of NaN
    is an error (it would silently mean "the base's value").
    """
    if isinstance(design, pd.DataFrame):
        if design.empty and len(design.columns) == 0 and len(design.index) == 0:
            raise SweepError("design: the DataFrame has no rows (give at least one, or a dict grid)")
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
        if any(_is_nan(v) for v in values):
            raise SweepError(f"design[{name!r}] holds nan: give a number (leave the name out to keep the base's)")
    rows = list(itertools.product(*(design[n] for n in names)))
    df = pd.DataFrame({n: pd.Series([r[i] for r in rows], dtype=object) for i, n in enumerate(names)})
    if not names:
        df = pd.DataFrame(index=range(1))
    return df.infer_objects()


def _design_value(key: str, v: Any, like: Any) -> Any:
    if key == "faults" and isinstance(v, (Fault, Mapping)):
        return [v]  # one Fault (or its table) as a design value means a list of one
    return _coerce(v, like)


def row_params(base: Params, design_row: Mapping[str, Any]) -> Params:
    """Return ``base`` with one design row's values applied (missing values, None, NaN: keep the base's)."""
    flat = base.flat()
    top = base.to_dict()
    overrides = {}
    for k, v in design_row.items():
        if v is None or _is_nan(v) or v is pd.NA:
            continue
        like = flat.get(k, top.get(k))
        overrides[k] = _design_value(str(k), v, like)
    return base.with_overrides(overrides) if overrides else base


@dataclass(frozen=True)
class _Row:
    params: Params
    hash: str
    flat: dict[str, Any]


def _rows(base: Params, design: pd.DataFrame) -> list[_Row]:
    """Build and validate every row's Params up front: a bad value fails before any work starts."""
    out = []
    # to_dict("records") of a frame without columns is [] whatever its length: one {} per row instead
    records = design.to_dict("records") if len(design.columns) else [{} for _ in range(len(design))]
    for i, rec in enumerate(records):
        try:
            p = row_params(base, rec)
        except ParamError as e:
            raise ParamError(f"design row {i}: {e}") from None
        out.append(_Row(p, params_hash(p), p.flat()))
    return out


def seed_groups(design: pd.DataFrame, seed_by: Sequence[str] | None) -> list[int]:
    """Return each design row's seed group.

    Without ``seed_by`` it is the row itself; with ``seed_by`` the index of the row's values in
    those columns, numbered in order of first appearance (``seed_by=()``: every row shares one).
    """
    if seed_by is None:
        return list(range(len(design)))
    keys: dict[str, int] = {}
    out = []
    for rec in design[list(seed_by)].to_dict("records") if seed_by else [{}] * len(design):
        key = json.dumps([rec[c] for c in seed_by], default=_json_default, sort_keys=True)
        out.append(keys.setdefault(key, len(keys)))
    return out


# --- validation --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Plan:
    """A validated sweep: every row's parameters and seed group, and how to run it."""

    base: Params
    frame: pd.DataFrame
    rows: list[_Row]
    groups: list[int]
    replicates: int
    root_seed: int
    seed_by: tuple[str, ...] | None
    tables: tuple[str, ...]
    time_limit_s: float | None

    @property
    def n_total(self) -> int:
        """The replicates the sweep runs in all: design rows x replicates."""
        return len(self.rows) * self.replicates


def _int_at_least(name: str, v: Any, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
        raise SweepError(f"{name} = {v!r} must be an integer >= {lo}")
    return int(v)


def validate(
    base: Params,
    design: Mapping[str, Sequence[Any]] | pd.DataFrame,
    replicates: int,
    *,
    root_seed: int = 0,
    seed_by: Sequence[str] | None = None,
    tables: Sequence[str] = (),
    time_limit_s: float | None = None,
) -> Plan:
    """Check every argument and build every row's Params; nothing is run or written."""
    if not isinstance(base, Params):
        raise SweepError(f"base must be a Params, got {type(base).__name__}")
    replicates = _int_at_least("replicates", replicates, 1)
    root_seed = _int_at_least("root_seed", root_seed, 0)
    if isinstance(tables, str):
        tables = (tables,)
    bad = [t for t in tables if t not in TABLE_NAMES]
    if bad:
        raise SweepError(f"tables: {bad[0]!r} is unknown: allowed {', '.join(TABLE_NAMES)}")
    if time_limit_s is not None and (
        isinstance(time_limit_s, bool)
        or not isinstance(time_limit_s, (int, float, np.integer, np.floating))
        or not 0 < time_limit_s < math.inf
    ):
        raise SweepError(f"time_limit_s = {time_limit_s!r} must be a number of seconds > 0 (or None: no limit)")
    frame = expand_design(design)
    if isinstance(seed_by, str):
        seed_by = (seed_by,)
    if seed_by is not None:
        missing = [c for c in seed_by if c not in frame.columns]
        if missing:
            raise SweepError(f"seed_by: {missing[0]!r} is not a design column: allowed {', '.join(frame.columns)}")
    rows = _rows(base, frame)
    collisions = set(base.flat()) & (set(SUMMARY_DOC) | set(ID_COLUMNS))
    if collisions:  # the core added a parameter named like a result column
        raise SweepError(f"parameter names clash with result columns: {sorted(collisions)}")
    return Plan(
        base,
        frame,
        rows,
        seed_groups(frame, seed_by),
        replicates,
        root_seed,
        tuple(seed_by) if seed_by is not None else None,
        tuple(dict.fromkeys(tables)),
        float(time_limit_s) if time_limit_s is not None else None,
    )


# --- the task run in workers -----------------------------------------------------------------


@dataclass(frozen=True)
class _Task:
    root_seed: int
    items: tuple[tuple[int, int, int, Params], ...]  # (row, replicate, seed group, params)
    tables: tuple[str, ...]
    time_limit_s: float | None = None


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
                res = run_replicate(p, seed_for(task.root_seed, group, rep))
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


# --- output folder -----------------------------------------------------------------------------


def _new_part_name() -> str:
    return f"part-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet"


def _write_file(path: Path, df: pd.DataFrame) -> None:
    """Write ``df`` atomically: a hidden temporary file, flushed, then renamed into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "wb") as fh:
            df.to_parquet(fh, index=False)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _parts(folder: Path) -> list[Path]:
    return sorted(folder.glob("part-*.parquet")) if folder.is_dir() else []


def _read_part(path: Path, columns: list[str] | None = None) -> pd.DataFrame:
    try:
        return pd.read_parquet(path, columns=columns)
    except Exception as e:  # noqa: BLE001 - any unreadable part gets the same one-line report
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise SweepError(f"{path}: not a readable sweep part ({first[:160]})") from None


def _table_dirs(out: Path) -> list[Path]:
    tables = out / "tables"
    return sorted(d for d in tables.iterdir() if d.is_dir()) if tables.is_dir() else []


def _manifest_dict(plan: Plan) -> dict[str, Any]:
    # the provenance record's keys (acr_des.provenance.KEYS), then what resume and rerun read
    prov = provenance.record(
        "sweep",
        params=plan.base,
        seed=plan.root_seed,
        seed_rule="SeedSequence(root_seed, spawn_key=(seed_group, replicate))",
        details={"rows": len(plan.rows), "seed_by": list(plan.seed_by) if plan.seed_by is not None else None},
    )
    return prov | {
        "package": "acr_des",
        "version": __version__,
        "root_seed": plan.root_seed,
        "replicates": plan.replicates,
        "seeds": "SeedSequence(root_seed, spawn_key=(seed_group, replicate))",
        "seed_by": list(plan.seed_by) if plan.seed_by is not None else None,
        "seed_groups": plan.groups,
        "tables": list(plan.tables),
        "base_params": plan.base.to_dict(),
        "base_hash": params_hash(plan.base),
        "design": jsonio.plain(plan.frame.to_dict("records")),
        "row_hashes": [r.hash for r in plan.rows],
    }


def read_manifest(out: Path) -> dict[str, Any]:
    """Return the manifest in ``out``, or raise a one-line SweepError naming the file when it is not one."""
    path = out / MANIFEST
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"{out} holds no sweep ({MANIFEST} is missing)") from None
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise SweepError(f"{path}: not a sweep manifest ({type(e).__name__}: {str(e)[:120]})") from None
    if not isinstance(data, dict) or "row_hashes" not in data:
        raise SweepError(f"{path}: not a sweep manifest (expected a JSON object with row_hashes)")
    return data


_RESUME_KEYS = {
    "version": "package version",
    "root_seed": "root_seed",
    "replicates": "replicates",
    "base_hash": "base parameters",
    "row_hashes": "design rows",
    "seed_groups": "seeding (seed_by)",
    "tables": "tables",
}


def _check_resume(out: Path, new: dict[str, Any], resume: bool) -> bool:
    """Return True if ``out`` already holds this sweep (and resume is allowed); raise if it holds another."""
    if not (out / MANIFEST).exists():
        if _parts(out / "summary"):
            raise SweepError(f"{out} holds sweep results but no {MANIFEST}: choose another folder")
        return False
    if not resume:
        raise SweepError(f"{out} already holds a sweep: pass resume=True (--resume) to continue it, or another folder")
    old = read_manifest(out)
    old.setdefault("seed_groups", list(range(len(old["row_hashes"]))))  # manifests from before seed_by
    old.setdefault("tables", new["tables"] if not new["tables"] else [])
    for key, what in _RESUME_KEYS.items():
        if old.get(key) != new[key]:
            mine, theirs = _short(new[key]), _short(old.get(key))
            raise SweepError(
                f"cannot resume {out}: its {what} ({key} = {theirs}) differ from this sweep's ({mine}); "
                "the same design, seed, tables and package version are needed"
            )
    return True


def _short(v: Any) -> str:
    text = json.dumps(v, default=str)
    return text if len(text) <= 40 else text[:37] + "..."


@dataclass
class Folder:
    """An output folder held by this process: its lock, what is on disk, and the part writer."""

    out: Path
    tables: tuple[str, ...]
    lock: FolderLock
    created: bool
    done: set[tuple[int, int]] = field(default_factory=set)
    notes: list[str] = field(default_factory=list)

    def commit(self, records: list[dict[str, Any]], tabs: dict[str, list[pd.DataFrame]]) -> None:
        """Write one part: its tables first, its summary last under the same name (the commit)."""
        name = _new_part_name()
        path = self.out / "summary" / name
        try:
            for tname, dfs in tabs.items():
                if dfs:
                    path = self.out / "tables" / tname / name
                    _write_file(path, pd.concat(dfs, ignore_index=True))
            path = self.out / "summary" / name
            _write_file(path, _frame(records))
        except OSError as e:
            raise SweepError(
                f"{path}: cannot write this part ({e.strerror or e}); its {len(records)} replicates were not "
                "kept: resume (--resume) runs them again"
            ) from None

    def close(self) -> None:
        """Release the folder's lock."""
        self.lock.release()

    def discard_if_new(self) -> None:
        """Undo the set-up of a folder this sweep created, when the sweep could not start."""
        if self.created:  # while still holding the lock, so no other writer sees a half-undone folder
            (self.out / MANIFEST).unlink(missing_ok=True)
            (self.out / LOCK_NAME).unlink(missing_ok=True)
        self.lock.release()
        if self.created:
            try:
                self.out.rmdir()
            except OSError:
                pass


def _quarantine(out: Path, part: Path, why: str, notes: list[str]) -> None:
    dest = out / QUARANTINE / f"{part.parent.name}-{part.name}"
    dest.parent.mkdir(exist_ok=True)
    os.replace(part, dest)
    notes.append(f"{part.relative_to(out)}: {why}; moved to {dest.relative_to(out)}")


def _scan(out: Path, notes: list[str]) -> set[tuple[int, int]]:
    """Return the (row, replicate) pairs committed in ``out``, after setting aside what cannot count.

    Unreadable summary parts and parts whose every pair another part already holds (a copy) go
    to ``quarantine/``; table parts without their summary part (a flush that failed half way)
    are removed. A part that overlaps another only partly is an error: which copy is right?
    """
    for tmp in out.rglob(".part-*.tmp"):
        tmp.unlink(missing_ok=True)
    done: set[tuple[int, int]] = set()
    owner: dict[tuple[int, int], str] = {}
    for part in _parts(out / "summary"):
        try:
            ids = _read_part(part, ["row", "replicate"])
        except SweepError as e:
            _quarantine(out, part, str(e).split(": ", 1)[-1], notes)
            continue
        pairs = list(zip(ids["row"].tolist(), ids["replicate"].tolist(), strict=True))
        clash = [pr for pr in pairs if pr in done]
        if clash and len(clash) == len(pairs) and len(set(pairs)) == len(pairs):
            _quarantine(out, part, f"duplicates rows already in {owner[clash[0]]}", notes)
            continue
        if clash or len(set(pairs)) != len(pairs):
            first = clash[0] if clash else next(p for p in pairs if pairs.count(p) > 1)
            other = owner.get(first, part.name)
            raise SweepError(
                f"{part}: (row {first[0]}, replicate {first[1]}) is also in {other}; remove one of the two parts"
            )
        done.update(pairs)
        owner.update(dict.fromkeys(pairs, part.name))
    committed = {p.name for p in _parts(out / "summary")}
    for tdir in _table_dirs(out):
        for part in _parts(tdir):
            if part.name not in committed:
                part.unlink()
                notes.append(f"{part.relative_to(out)}: its summary part was never written; removed")
    return done


def open_folder(out: str | Path, plan: Plan, resume: bool) -> Folder:
    """Take the folder's lock, check it holds this sweep (or nothing), and find what is done."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SweepError(f"{out} is a file, not a folder: choose another output folder")
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SweepError(f"{out}: cannot create the output folder ({e.strerror or e})") from None
    try:
        lock = FolderLock(out).acquire()
    except FolderBusy as e:
        raise SweepError(str(e)) from None
    folder = Folder(out, plan.tables, lock, created)
    try:
        manifest = _manifest_dict(plan)
        _check_resume(out, manifest, resume)
        folder.done = _scan(out, folder.notes)
        if not (out / MANIFEST).exists():
            jsonio.write(out / MANIFEST, manifest)
    except BaseException:
        folder.discard_if_new() if created else folder.close()
        raise
    return folder


# --- the streaming loop ------------------------------------------------------------------------


def _batches(todo: Iterator[tuple[int, int]], size: int, plan: Plan) -> Iterator[_Task]:
    while True:
        chunk = list(itertools.islice(todo, size))
        if not chunk:
            return
        items = tuple((r, k, plan.groups[r], plan.rows[r].params) for r, k in chunk)
        yield _Task(plan.root_seed, items, plan.tables, plan.time_limit_s)


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated(f"stopped by signal {signal.Signals(signum).name}")


@contextmanager
def _sigterm_unwinds() -> Iterator[None]:
    """Turn SIGTERM (a scheduler's or `kill`'s stop) into :class:`Terminated` while a sweep runs.

    The sweep then unwinds like Ctrl-C and commits what finished; SIGTERM's default would drop the
    buffer. Signal handlers live in the main thread only: elsewhere nothing changes.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


@_sigterm_unwinds()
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
) -> list[dict[str, Any]]:
    """Run every (row, replicate) not yet in ``folder`` and commit parts as they fill.

    Return the summary records (dicts) when ``collect``, else an empty list.
    """
    done = folder.done if folder is not None else set()
    n_todo = plan.n_total - len(done)
    todo = ((r, k) for r in range(len(plan.rows)) for k in range(plan.replicates) if (r, k) not in done)
    n_workers = executor.workers if executor else 1
    size = batch_size or max(1, min(64, math.ceil(n_todo / (8 * n_workers)))) if n_todo else 1
    tasks = _batches(todo, size, plan)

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


def _frame(records: list[dict[str, Any]]) -> pd.DataFrame:
    df = pd.DataFrame.from_records(records) if records else pd.DataFrame(columns=list(ID_COLUMNS))
    return df


def _sort(df: pd.DataFrame) -> pd.DataFrame:
    if df.empty:
        return df.reset_index(drop=True)
    return df.sort_values(["row", "replicate"], kind="stable").reset_index(drop=True)


def _bar(total: int, initial: int, enabled: bool) -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, unit="rep", desc="sweep", disable=not enabled, smoothing=0.1)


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
) -> pd.DataFrame:
    """Run every design row ``replicates`` times and return one summary row per replicate.

    ``run(base, design, replicates, *, root_seed=0, seed_by=None, tables=(), scheduler="processes",
    out=None, resume=False, progress=True, workers=None, batch_size=None, part_rows=2000,
    part_seconds=30.0, time_limit_s=None, collect=True) -> DataFrame``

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

    Returns
    -------
    DataFrame
        One row per replicate, sorted by ``row`` then ``replicate``, with columns ``row``,
        ``replicate``, ``root_seed``, ``seed_group``, ``params_hash``, ``status``, ``error`` (see
        ``ID_COLUMNS``), then every parameter under its dotted name (``Params.flat()``), then
        every summary key (``experiment.SUMMARY_DOC``; NaN on error rows). With ``out`` and
        ``resume`` it holds everything on disk, including replicates run before.
    """
    plan = validate(
        base, design, replicates, root_seed=root_seed, seed_by=seed_by, tables=tables, time_limit_s=time_limit_s
    )
    if plan.tables and out is None:
        raise SweepError("tables need an output folder (out=...)")
    if not collect and out is None:
        raise SweepError("collect=False needs an output folder (out=...)")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SweepError(f"workers = {workers!r} must be an integer >= 1")
    for name, v in (("batch_size", batch_size), ("part_rows", part_rows)):
        if v is not None:
            _int_at_least(name, v, 1)
    check_scheduler(scheduler)

    folder = open_folder(out, plan, resume) if out is not None else None
    try:
        for note in folder.notes if folder is not None else []:
            print(f"sweep: {note}", file=sys.stderr)
        n_todo = plan.n_total - (len(folder.done) if folder is not None else 0)
        try:
            executor = make_executor(scheduler, workers) if n_todo else None
        except BaseException as e:  # e.g. a Dask scheduler that does not answer: leave no half-made folder
            if folder is not None:
                folder.discard_if_new()
                folder = None
            if isinstance(e, OSError):
                raise SweepError(f"scheduler {scheduler}: cannot start or reach it ({e})") from None
            raise
        try:
            kw = {"batch_size": batch_size, "part_rows": part_rows, "part_seconds": part_seconds}
            kept = stream(plan, executor, folder, progress=progress, collect=collect, **kw)  # type: ignore[arg-type]
        finally:
            if executor is not None:
                executor.close()
    finally:
        if folder is not None:
            folder.close()

    if not collect:
        return _frame([])
    if out is not None:
        return load(out)
    return _sort(_frame(kept))


def load(folder: str | Path, table: str | None = None) -> pd.DataFrame:
    """Return everything a sweep committed to ``folder`` as one DataFrame.

    Without ``table``: the summary rows, with the columns :func:`run` returns (``row``,
    ``replicate``, the other ``ID_COLUMNS``, the parameters, the summary keys). With ``table``:
    that per-replicate table with its ``row`` and ``replicate`` columns added.

    Temporary files and table parts whose summary part was never written (an interrupted
    commit) are ignored. A (row, replicate) pair in two summary parts is an error naming both.
    """
    folder = Path(folder)
    read_manifest(folder)
    if table is not None and table not in TABLE_NAMES:
        raise SweepError(f"table {table!r} is unknown: allowed {', '.join(TABLE_NAMES)}")
    summary = _parts(folder / "summary")
    if table is None:
        frames = [_read_part(p) for p in summary]
        _check_unique(frames, summary)
    else:
        committed = {p.name for p in summary}
        tparts = [p for p in _parts(folder / "tables" / table) if p.name in committed]
        frames = [_read_part(p) for p in tparts]
    if not frames:
        return _frame([])
    frames = [f for f in frames if not f.empty] or frames[:1]  # all empty: keep the columns
    df = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    return _sort(df)


def report(folder: str | Path) -> dict[str, int]:
    """Return counts of what ``folder`` holds: ``replicates``, ``errors`` (error rows) and design ``rows``.

    The parts are read column by column (the memory of one part at a time, whatever the sweep's
    size).
    """
    folder = Path(folder)
    read_manifest(folder)
    parts = _parts(folder / "summary")
    n = errors = 0
    rows: set[int] = set()
    seen: dict[tuple[int, int], Path] = {}
    for part in parts:
        df = _read_part(part, ["row", "replicate", "status"])
        _check_unique([df], [part], seen)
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
    return read_manifest(Path(folder))


def rerun(folder: str | Path, row: int, replicate: int) -> Any:
    """Run one replicate of the sweep in ``folder`` again, alone: same parameters, same seed."""
    m = manifest(folder)
    base = Params.from_dict(m["base_params"])
    design = pd.DataFrame.from_records(m["design"]) if m["design"] else pd.DataFrame(index=range(1))
    p = row_params(base, design.iloc[row].to_dict())
    if params_hash(p) != m["row_hashes"][row]:
        raise SweepError(f"row {row}: the parameters rebuilt from {MANIFEST} do not match the recorded hash")
    group = m.get("seed_groups", list(range(len(m["row_hashes"]))))[row]
    return run_replicate(p, seed_for(m["root_seed"], group, replicate))
