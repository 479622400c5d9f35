"""The output folder of a sweep: its manifest, its verified parquet parts, resume, quarantine and the lock.

One writer per folder (:mod:`acr_des.sweep.lock`). :func:`open_folder` takes the lock, checks the
folder holds this sweep (or nothing) and finds what is done; :meth:`Folder.commit` writes one
part. The layout is described in :mod:`acr_des.sweep`.

Verified parts. ``parts.json`` lists every committed part: the SHA-256 and row count of its
summary file and of each of its table files, its root seed and its rows' parameter hashes. A
part commits when ``parts.json`` is replaced by a copy that lists it (written under a temporary
name, fsynced, renamed, the folder fsynced): until then its files count for nothing, so a part
is never half committed. :func:`load` and :func:`report` read only listed parts whose bytes
match their hashes and whose rows lie in the design; resume moves anything else to
``quarantine/`` (one line each on stderr) and runs its replicates again.

Only inside the folder. A ledger names bare part files (``part-<id>.parquet``) and known
tables; anything else (an absolute path, ``../x``, ``..``) is a corrupt ledger, refused before
anything moves. ``summary/``, ``tables/`` and the table folders may be symlinks only within the
folder. :func:`clear` deletes what a sweep wrote and refuses a folder holding anything else.

Folders made before verified parts (a manifest without ``parts_file``) still load, with one
note that their parts are not verified; ``resume=True`` checks their rows against the design,
seed and parameter hashes, records their hashes (trust on first resume) and verifies them
from then on.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from acr_des import jsonio, provenance
from acr_des.errors import SweepError, brief
from acr_des.experiment import SUMMARY_DOC
from acr_des.sweep.lock import LOCK_NAME, FolderBusy, FolderLock
from acr_des.sweep.plan import ID_COLUMNS, TABLE_NAMES, Plan, params_hash
from acr_des.version import __version__

MANIFEST = "sweep.json"
PARTS = "parts.json"
QUARANTINE = "quarantine"
_OURS = {MANIFEST, PARTS, LOCK_NAME, "summary", "tables", QUARANTINE}


# --- part files --------------------------------------------------------------------------------


def _new_part_name() -> str:
    return f"part-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet"


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _write_bytes(path: Path, data: Any) -> None:
    """Write ``data`` (bytes or an Arrow buffer) atomically: a hidden temporary file, fsynced, then renamed."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


# Parquet goes through Arrow-native buffers only, never a Python file object. pandas wraps a path
# in a Python file, and Arrow then holds Python buffers that its own threads may release later:
# at interpreter exit such a release takes the GIL, the finalizing interpreter ends the thread
# with pthread_exit, the forced unwind meets Arrow's C++ frames and the process aborts
# ("terminate called without an active exception", exit 134). Native buffers need no GIL.


def _write_file(path: Path, df: pd.DataFrame) -> dict[str, Any]:
    """Write ``df`` as parquet atomically; return its ledger entry (SHA-256 of the bytes, row count)."""
    sink = pa.BufferOutputStream()
    df.to_parquet(sink, index=False)
    data = sink.getvalue()
    _write_bytes(path, data)
    return {"sha256": hashlib.sha256(data).hexdigest(), "rows": len(df)}


def _parts(folder: Path) -> list[Path]:
    return sorted(folder.glob("part-*.parquet")) if folder.is_dir() else []


def _first_line(e: BaseException) -> str:
    text = str(e).strip()
    return (text.splitlines()[0] if text else type(e).__name__)[:160]


def _read_bytes(path: Path) -> Any:
    """Return the bytes of ``path`` as an Arrow buffer (raise OSError as ``open`` would)."""
    try:
        with pa.OSFile(str(path), "rb") as f:
            return f.read_buffer()
    except pa.ArrowException as e:  # Arrow's IOError is an OSError; anything else: unreadable
        raise OSError(str(e)) from None


def _read_part(path: Path, columns: list[str] | None = None, data: Any = None) -> pd.DataFrame:
    try:
        if data is None:
            data = _read_bytes(path)
        return pd.read_parquet(pa.BufferReader(data), columns=columns)
    except Exception as e:  # noqa: BLE001 - any unreadable part gets the same one-line report
        raise SweepError(f"{path}: not a readable sweep part ({_first_line(e)})") from None


def _problem(path: Path, entry: dict[str, Any] | None) -> tuple[str | None, Any]:
    """Return (what is wrong with the file at ``path`` against its ledger entry, or None; its bytes)."""
    if not path.exists():
        return "listed in parts.json but missing", b""
    try:
        data = _read_bytes(path)
    except OSError as e:
        return f"cannot be read ({e.strerror or e})", b""
    if entry is not None and hashlib.sha256(data).hexdigest() != entry.get("sha256"):
        return "its content differs from the SHA-256 recorded in parts.json (changed after it was written)", data
    return None, data


def _rows_problem(df: pd.DataFrame, m: dict[str, Any], entry: dict[str, Any] | None) -> str | None:
    """Return what makes a summary part's rows not this sweep's (None if they are)."""
    if not {"row", "replicate"} <= set(df.columns):
        return "not a sweep summary part (no row and replicate columns)"
    if entry is not None and len(df) != entry.get("rows"):
        return f"holds {len(df)} rows, parts.json says {entry.get('rows')}"
    hashes = m["row_hashes"]
    try:
        rows = df["row"].to_numpy(dtype=np.int64)
        reps = df["replicate"].to_numpy(dtype=np.int64)
    except (TypeError, ValueError, OverflowError):
        return "its row and replicate columns are not integers"
    bad = (rows < 0) | (rows >= len(hashes))
    if bad.any():
        return f"row {rows[bad][0]} is outside the design (rows 0..{len(hashes) - 1})"
    bad = (reps < 0) | (reps >= m["replicates"])
    if bad.any():
        return f"replicate {reps[bad][0]} is outside the design (replicates 0..{m['replicates'] - 1})"
    if "root_seed" in df.columns:
        seeds = [s for s in dict.fromkeys(df["root_seed"].tolist()) if s != m["root_seed"]]
        if seeds:
            return f"root seed {seeds[0]}, not the sweep's {m['root_seed']}"
    if "params_hash" in df.columns:
        for r, h in zip(rows.tolist(), df["params_hash"].tolist(), strict=True):
            if h != hashes[r]:
                return f"row {r}: parameter hash {h}, not the manifest's {hashes[r]}"
    if "seed_group" in df.columns:  # a part from a sweep seeded otherwise (seed_by) holds other numbers
        groups = m.get("seed_groups", list(range(len(hashes))))
        for r, g in zip(rows.tolist(), df["seed_group"].tolist(), strict=True):
            if g != groups[r]:
                return f"row {r}: seed group {g}, not the manifest's {groups[r]} (seeded by other columns)"
    pairs = rows * m["replicates"] + reps
    if len(np.unique(pairs)) != len(pairs):
        return "holds a (row, replicate) pair twice"
    return None


def _table_dirs(out: Path) -> list[Path]:
    tables = out / "tables"
    return sorted(d for d in tables.iterdir() if d.is_dir()) if tables.is_dir() else []


def _manifest_dict(plan: Plan, engine: str) -> dict[str, Any]:
    # the provenance record's keys (acr_des.provenance.KEYS), then what resume and rerun read; the
    # engine is recorded (``engine``: the one that started the sweep; details.engines: every engine
    # a sweep into the folder ran with) but is no part of the plan: resume never compares it
    prov = provenance.record(
        "sweep",
        params=plan.base,
        seed=plan.root_seed,
        seed_rule="SeedSequence(root_seed, spawn_key=(seed_group, replicate))",
        engine=engine,
        details={
            "rows": len(plan.rows),
            "seed_by": list(plan.seed_by) if plan.seed_by is not None else None,
            "engines": [engine],
        },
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
        "parts_file": PARTS,
    }


_MANIFEST_NEEDS: dict[str, tuple[type, ...]] = {
    "row_hashes": (list,),
    "root_seed": (int,),
    "replicates": (int,),
    "base_params": (dict,),
    "design": (list,),
}


def read_manifest(out: Path) -> dict[str, Any]:
    """Return the manifest in ``out``, or raise a one-line SweepError naming the file when it is not one."""
    path = out / MANIFEST
    try:
        data = json.loads(path.read_text(encoding="utf-8-sig"))
    except FileNotFoundError:
        raise SweepError(f"{out} holds no sweep ({MANIFEST} is missing)") from None
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as e:
        raise SweepError(f"{path}: not a sweep manifest ({type(e).__name__}: {str(e)[:120]})") from None
    if not isinstance(data, dict) or "row_hashes" not in data:
        raise SweepError(f"{path}: not a sweep manifest (expected a JSON object with row_hashes)")
    for key, types in _MANIFEST_NEEDS.items():
        if not isinstance(data.get(key), types) or isinstance(data.get(key), bool):
            what = "missing" if key not in data else f"a {type(data[key]).__name__}"
            raise SweepError(f"{path}: not a sweep manifest ({key} is {what}, expected a {types[0].__name__})")
    return data


def _verified(m: dict[str, Any]) -> bool:
    """Return True for a folder made with verified parts (its manifest names the part list)."""
    return m.get("parts_file") == PARTS


def read_ledger(out: Path) -> dict[str, dict[str, Any]]:
    """Return ``parts.json``'s parts (name -> entry); a missing file is an empty list.

    Raise a one-line SweepError when the file is not a part list.
    """
    path = out / PARTS
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as e:
        raise SweepError(f"{path}: not a sweep part list ({type(e).__name__}: {str(e)[:120]})") from None
    parts = data.get("parts") if isinstance(data, dict) else None
    if not isinstance(parts, dict) or not all(
        isinstance(v, dict) and isinstance(v.get("summary"), dict) and isinstance(v.get("tables", {}), dict)
        for v in parts.values()
    ):
        raise SweepError(f"{path}: not a sweep part list (expected {{'parts': {{name: entry}}}})")
    for name, entry in parts.items():
        tables = [t for t in entry.get("tables", {}) if t not in TABLE_NAMES]
        bad = name if not _is_part_name(name) else (tables[0] if tables else None)
        if bad is not None:  # a path would make resume move, and load read, a file outside the folder
            what = "a part name (part-<id>.parquet)" if bad == name else f"a table ({', '.join(TABLE_NAMES)})"
            raise CorruptLedger(
                f"{path}: a corrupt part list: {brief(bad)} is not {what}; nothing was moved (remove that entry, "
                "or the file, and resume)"
            )
    return parts


class CorruptLedger(SweepError):
    """``parts.json`` names something other than a part of this folder: refused, never quarantined."""


def _is_part_name(name: str) -> bool:
    """Return True for a bare part file name (``part-<id>.parquet``): no folder, no ``..``, no control character."""
    return (
        name.startswith("part-")
        and name.endswith(".parquet")
        and Path(name).name == name
        and not any(c in name for c in "/\\\0")
    )


def _write_ledger(out: Path, parts: dict[str, dict[str, Any]]) -> None:
    """Replace ``parts.json`` atomically (temporary name, fsync, rename, fsync of the folder): the commit."""
    _write_bytes(out / PARTS, (jsonio.dumps({"format": 1, "parts": parts}, indent=None) + "\n").encode())


def check_layout(out: Path) -> None:
    """Raise a one-line SweepError when ``out`` is not laid out as a sweep's folder; touch nothing.

    Checked before anything is moved or deleted: ``summary``, ``tables`` and their children must
    be folders and ``sweep.json`` and ``parts.json`` files; a folder without ``sweep.json`` must
    be empty (a study's folder, or any other, is not a sweep's).
    """
    if not (out / MANIFEST).exists():
        others = sorted(e.name for e in out.iterdir() if e.name != LOCK_NAME) if out.is_dir() else []
        if others:
            what = "sweep results" if "summary" in others else "files"
            raise SweepError(
                f"{out} holds {what} but no {MANIFEST} (e.g. {others[0]!r}): a sweep writes into a new or empty "
                "folder, or resumes its own"
            )
        return
    for name, is_dir in ((MANIFEST, False), (PARTS, False), ("summary", True), ("tables", True), (QUARANTINE, True)):
        path = out / name
        _inside(out, path)
        if path.exists() and path.is_dir() != is_dir:
            kind = "a folder" if is_dir else "a file"
            raise SweepError(f"{path} is not {kind} as in a sweep's folder: {out} is not laid out by acr_des")
    if (out / "tables").is_dir():
        for child in (out / "tables").iterdir():
            _inside(out, child)
            if not child.name.startswith(".") and not child.is_dir():
                raise SweepError(f"{child} is not a folder as in a sweep's folder: {out} is not laid out by acr_des")


def _inside(out: Path, path: Path) -> None:
    """Raise a one-line SweepError when ``path`` (a symlink, say) resolves outside the sweep's folder ``out``."""
    if not path.is_symlink():
        return
    target = Path(os.path.realpath(path))
    if not target.is_relative_to(Path(os.path.realpath(out))):
        raise SweepError(
            f"{path} is a symlink to {target}, outside the sweep's folder: a sweep reads and writes only inside "
            "its own folder (replace the link by the folder itself)"
        )


def _note(text: str) -> None:
    print(f"sweep: {text}", file=sys.stderr)


def _unverified_note(out: Path) -> str:
    return (
        f"{out} was made before verified parts: its parts are read unchecked (resume=True, --resume, "
        "checks them and records their hashes)"
    )


def committed(out: Path, m: dict[str, Any]) -> list[tuple[str, dict[str, Any] | None]]:
    """Return the committed parts of ``out`` (name, ledger entry) in name order, reading nothing else.

    A summary part that ``parts.json`` does not list is left out, with a one-line note on stderr.
    In a folder made before verified parts every summary part counts (entry None), with a note.
    """
    check_layout(out)
    on_disk = [p.name for p in _parts(out / "summary")]
    if not _verified(m):
        if on_disk:
            _note(_unverified_note(out))
        return [(name, None) for name in on_disk]
    ledger = read_ledger(out)
    for name in on_disk:
        if name not in ledger:
            _note(
                f"summary/{name}: not listed in {PARTS} (an interrupted commit or a file from elsewhere): "
                "ignored (resume=True moves it to quarantine/)"
            )
    return sorted(ledger.items())


def _refuse(path: Path, why: str) -> SweepError:
    return SweepError(f"{path}: {why}: resume=True (--resume) moves it to quarantine/ and runs its replicates again")


def read_summary(
    out: Path, m: dict[str, Any], name: str, entry: dict[str, Any] | None, columns: list[str] | None = None
) -> pd.DataFrame:
    """Read one committed summary part, verified against its entry and the design; raise a one-line SweepError."""
    path = out / "summary" / name
    why, data = _problem(path, entry["summary"] if entry is not None else None)
    if why is not None:
        raise _refuse(path, why)
    df = _read_part(path, data=data)
    why = _rows_problem(df, m, entry["summary"] if entry is not None else None)
    if why is not None:
        raise SweepError(f"{path}: {why}") if why.startswith("not a sweep") else _refuse(path, why)
    return df[columns] if columns is not None else df


def read_table(out: Path, table: str, name: str, entry: dict[str, Any] | None) -> pd.DataFrame | None:
    """Read the table part of one committed part (None when it has none), verified against its entry."""
    path = out / "tables" / table / name
    if entry is None:
        return _read_part(path) if path.exists() else None
    tentry = entry.get("tables", {}).get(table)
    if tentry is None:
        return None
    why, data = _problem(path, tentry)
    if why is not None:
        raise _refuse(path, why)
    return _read_part(path, data=data)


_RESUME_KEYS = {
    "version": "package version",
    "root_seed": "root_seed",
    "replicates": "replicates",
    "base_hash": "base parameters",
    "row_hashes": "design rows",
    "seed_groups": "seeding (seed_by)",
    "tables": "tables",
}


def _check_resume(out: Path, new: dict[str, Any], resume: bool) -> dict[str, Any] | None:
    """Return the manifest of the sweep ``out`` holds (None if empty); raise if it holds another or no resume."""
    check_layout(out)
    if not (out / MANIFEST).exists():
        return None
    if not resume:
        raise SweepError(f"{out} already holds a sweep: pass resume=True (--resume) to continue it, or another folder")
    old = read_manifest(out)
    found = dict(old)
    old.setdefault("seed_groups", list(range(len(old["row_hashes"]))))  # manifests from before seed_by
    old.setdefault("tables", new["tables"] if not new["tables"] else [])
    for key, what in _RESUME_KEYS.items():
        if old.get(key) != new[key]:
            mine, theirs = brief(new[key]), brief(old.get(key))
            raise SweepError(
                f"cannot resume {out}: its {what} ({key} = {theirs}) differ from this sweep's ({mine}); "
                "the same design, seed, tables and package version are needed"
            )
    return found


@dataclass
class Folder:
    """An output folder held by this process: its lock, what is on disk, its part list and the part writer."""

    out: Path
    tables: tuple[str, ...]
    lock: FolderLock
    created: bool
    done: set[tuple[int, int]] = field(default_factory=set)
    notes: list[str] = field(default_factory=list)
    ledger: dict[str, dict[str, Any]] = field(default_factory=dict)

    def commit(self, records: list[dict[str, Any]], tabs: dict[str, list[pd.DataFrame]]) -> None:
        """Write one part: its tables, its summary, then ``parts.json`` listing it (the commit).

        A part whose files were written but which ``parts.json`` does not list (an interrupt or a
        failure before the rename) does not count: resume moves it to ``quarantine/`` and runs its
        replicates again.
        """
        name = _new_part_name()
        entry: dict[str, Any] = {
            "summary": None,
            "tables": {},
            "root_seed": records[0]["root_seed"] if records else None,
            "params_hashes": sorted({r["params_hash"] for r in records}),
        }
        written: list[Path] = []
        path = self.out / "summary" / name
        try:
            for tname, dfs in tabs.items():
                if dfs:
                    path = self.out / "tables" / tname / name
                    entry["tables"][tname] = _write_file(path, pd.concat(dfs, ignore_index=True))
                    written.append(path)
            path = self.out / "summary" / name
            entry["summary"] = _write_file(path, _frame(records))
            written.append(path)
            path = self.out / PARTS
            _write_ledger(self.out, {**self.ledger, name: entry})
        except OSError as e:
            for done in written:  # not listed, so they would not count; leave no clutter
                done.unlink(missing_ok=True)
            raise SweepError(
                f"{path}: cannot write this part ({e.strerror or e}); its {len(records)} replicates were not "
                "kept: resume (--resume) runs them again"
            ) from None
        self.ledger[name] = entry

    def close(self) -> None:
        """Release the folder's lock."""
        self.lock.release()

    def discard_if_new(self) -> None:
        """Undo the set-up of a folder this sweep created, when the sweep could not start."""
        if self.created:  # while still holding the lock, so no other writer sees a half-undone folder
            (self.out / MANIFEST).unlink(missing_ok=True)
            (self.out / PARTS).unlink(missing_ok=True)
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


def _quarantine_part(out: Path, name: str, why: str, notes: list[str]) -> None:
    """Move every file of part ``name`` (summary and tables) to quarantine/; one note for the part."""
    moved = []
    for path in [out / "summary" / name, *(d / name for d in _table_dirs(out))]:
        if path.exists():
            dest = out / QUARANTINE / f"{path.parent.name}-{path.name}"
            dest.parent.mkdir(exist_ok=True)
            os.replace(path, dest)
            moved.append(dest.name)
    where = f"; moved to {QUARANTINE}/ ({', '.join(moved)})" if moved else ""
    notes.append(f"summary/{name}: {why}{where}")


def _scan(out: Path, m: dict[str, Any], notes: list[str]) -> tuple[set[tuple[int, int]], dict[str, dict[str, Any]]]:
    """Return the (row, replicate) pairs committed in ``out`` and its part list, after setting aside what cannot count.

    Every listed part is verified (its files' hashes and row counts, its rows against the design,
    seed and parameter hashes); a part that fails, a part ``parts.json`` does not list and a table
    part without a listed summary go to ``quarantine/``, so their replicates run again. In a
    folder made before verified parts, each part is checked against the design and adopted
    (its hashes recorded) or quarantined; a part that only repeats pairs already held is a copy.
    A part that overlaps another only partly is an error: which copy is right? A part written
    before a summary key of today's existed is set aside too (one note for all of them), so a
    resumed sweep never mixes rows that lack a key (NaN there) with rows that have it.
    """
    for tmp in [*out.rglob(".part-*.tmp"), out / f".{PARTS}.tmp"]:
        tmp.unlink(missing_ok=True)
    adopt = not _verified(m)
    try:
        ledger = {} if adopt else read_ledger(out)
    except CorruptLedger:
        raise
    except SweepError as e:
        dest = out / QUARANTINE / PARTS
        dest.parent.mkdir(exist_ok=True)
        os.replace(out / PARTS, dest)
        notes.append(f"{str(e).split(': ', 1)[-1]}; moved to {QUARANTINE}/{PARTS}: every part runs again")
        ledger = {}
    kept: dict[str, dict[str, Any]] = {}
    done: set[tuple[int, int]] = set()
    owner: dict[tuple[int, int], str] = {}
    stale: list[str] = []  # parts that lack a summary key of today's
    stale_keys: dict[str, None] = {}
    on_disk = [p.name for p in _parts(out / "summary")]
    names = sorted(ledger) if not adopt else on_disk
    for name in names:
        entry = ledger.get(name)
        path = out / "summary" / name
        why, data = _problem(path, entry["summary"] if entry is not None else None)
        df = None
        if why is None:
            try:
                df = _read_part(path, data=data)
            except SweepError as e:
                why = str(e).split(": ", 1)[-1]
        if df is not None:
            why = _rows_problem(df, m, entry["summary"] if entry is not None else None)
        tables: dict[str, Any] = {}
        if why is None and entry is not None:
            for tname, tentry in entry.get("tables", {}).items():
                twhy, _ = _problem(out / "tables" / tname / name, tentry)
                if twhy is not None:
                    why = f"its table part tables/{tname}/{name} is {twhy.replace('its content', 'changed:')}"
                    break
            tables = entry.get("tables", {})
        elif why is None:  # adopting: record the table parts that are there and readable
            for tdir in _table_dirs(out):
                tpath = tdir / name
                if tpath.exists():
                    tdata = _read_bytes(tpath)
                    try:
                        n = len(_read_part(tpath, data=tdata))
                    except SweepError as e:
                        why = f"its table part tables/{tdir.name}/{name} is {str(e).split(': ', 1)[-1]}"
                        break
                    tables[tdir.name] = {"sha256": hashlib.sha256(tdata).hexdigest(), "rows": n}
        if why is not None:
            _quarantine_part(out, name, f"{why}; its replicates run again", notes)
            continue
        assert df is not None
        missing = [k for k in SUMMARY_DOC if k not in df.columns]
        if missing:  # written before these summary keys existed: loaded, its rows would hold NaN there
            stale.append(name)
            stale_keys.update(dict.fromkeys(missing))
            _quarantine_part(out, name, "", [])
            continue
        pairs = list(zip(df["row"].tolist(), df["replicate"].tolist(), strict=True))
        clash = [pr for pr in pairs if pr in done]
        if clash and len(clash) == len(pairs):
            _quarantine_part(out, name, f"duplicates rows already in {owner[clash[0]]}", notes)
            continue
        if clash:
            raise SweepError(
                f"{path}: (row {clash[0][0]}, replicate {clash[0][1]}) is also in {owner[clash[0]]}; "
                "remove one of the two parts"
            )
        done.update(pairs)
        owner.update(dict.fromkeys(pairs, name))
        kept[name] = entry or {
            "summary": {"sha256": hashlib.sha256(data).hexdigest(), "rows": len(df)},
            "tables": tables,
            "root_seed": m["root_seed"],
            "params_hashes": sorted(set(df["params_hash"].tolist())) if "params_hash" in df.columns else [],
        }
    for name in on_disk:
        if name not in kept and (out / "summary" / name).exists():
            why = f"not listed in {PARTS} (an interrupted commit or a file from elsewhere)"
            _quarantine_part(out, name, why, notes)
    for tdir in _table_dirs(out):
        for part in _parts(tdir):
            if part.name not in kept or tdir.name not in kept[part.name]["tables"]:
                _quarantine(out, part, "its summary part is not committed", notes)
    if stale:
        keys = ", ".join(stale_keys)
        notes.append(
            f"{len(stale)} part(s) were written before the summary key(s) {keys} existed: moved to {QUARANTINE}/; "
            "their replicates run again (so no row lacks a key)"
        )
    if adopt and kept:
        notes.append(f"{len(kept)} parts made before verified parts checked against the design and adopted")
    if kept != ledger or not (out / PARTS).exists():
        _write_ledger(out, kept)
    return done, kept


def clear(out: str | Path) -> None:
    """Delete the sweep in ``out`` (only what a sweep writes there) so a new one can start; a missing folder is fine.

    Refuse in one line, deleting nothing, when ``out`` holds anything a sweep did not write (a
    file beside the parts, a folder that is not a sweep's) or another sweep is writing to it.
    """
    out = Path(out)
    if not out.exists() and not out.is_symlink():
        return
    if out.is_symlink() or not out.is_dir():
        raise SweepError(f"{out} is not a sweep's folder (a file or a link): nothing was deleted")
    check_layout(out)
    foreign = _foreign(out)
    if foreign:
        raise SweepError(
            f"{foreign[0]} was not written by a sweep: nothing was deleted (move it away, or choose another folder)"
        )
    with FolderLock(out):  # not under a live sweep
        for name in sorted(_OURS - {LOCK_NAME}):
            path = out / name
            if path.is_symlink() or path.is_file():
                path.unlink()
            elif path.is_dir():
                shutil.rmtree(path)
    (out / LOCK_NAME).unlink(missing_ok=True)
    out.rmdir()


def _foreign(out: Path) -> list[Path]:
    """Return what in ``out`` a sweep would not have written (its layout already checked)."""

    def part(p: Path) -> bool:
        return p.is_file() and (p.name.startswith("part-") or p.name.startswith(".part-")) and not p.is_symlink()

    found = [e for e in out.iterdir() if e.name not in _OURS and not e.name.startswith(f".{PARTS}")]
    found += [p for p in _children(out / "summary") if not part(p)]
    for tdir in _children(out / "tables"):
        found += [tdir] if tdir.name not in TABLE_NAMES else [p for p in _children(tdir) if not part(p)]
    quarantined = ("summary-part-", "parts.json", *(f"{t}-part-" for t in TABLE_NAMES))
    found += [p for p in _children(out / QUARANTINE) if not p.name.startswith(quarantined)]
    return found


def _children(folder: Path) -> list[Path]:
    return sorted(folder.iterdir()) if folder.is_dir() and not folder.is_symlink() else []


def _precheck_layout(out: Path) -> None:
    """Check the layout before the lock file is made (so a foreign folder gets no ``.lock``).

    A live sweep may be setting the folder up while we look (its ``sweep.json`` still a temporary
    file), so a failed look is settled under the lock: a held lock means "in use by another
    sweep"; a free one means the folder is stable, and the check is repeated on it.
    """
    try:
        check_layout(out)
        return
    except SweepError as first:
        error = first
    had_lock_file = (out / LOCK_NAME).exists()
    try:
        lock = FolderLock(out).acquire()
    except FolderBusy as e:
        raise SweepError(str(e)) from None
    except OSError:  # a folder we cannot lock (read-only, say): the layout error is the answer
        raise error from None
    try:
        check_layout(out)
    finally:
        lock.release()
        if not had_lock_file:
            (out / LOCK_NAME).unlink(missing_ok=True)


def _with_engine(m: dict[str, Any], engine: str) -> dict[str, Any]:
    """Return manifest ``m`` with ``engine`` added to ``details.engines`` (the engines sweeps into it ran with).

    A manifest from before the engine choice ran on the hop engine, the only one there was.
    """
    found = m.get("details")
    details: dict[str, Any] = found if isinstance(found, dict) else {}
    engines = details.get("engines")
    engines = list(engines) if isinstance(engines, list) else [m.get("engine") or "hops"]
    if engine in engines:
        return m
    return m | {"details": {**details, "engines": [*engines, engine]}}


def open_folder(out: str | Path, plan: Plan, resume: bool, engine: str = "runs") -> Folder:
    """Take the folder's lock, check it holds this sweep (or nothing), and find what is done.

    ``engine`` runs this sweep's replicates: it is recorded in the manifest (a resumed sweep may
    use another; it is added to ``details.engines``) and never compared.
    """
    out = Path(out)
    if out.is_symlink():  # write where the link points (a dangling link: create its target)
        out = Path(os.path.realpath(out))
    if out.exists() and not out.is_dir():
        raise SweepError(f"{out} is a file, not a folder: choose another output folder")
    created = not out.exists()
    if not created:
        _precheck_layout(out)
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
        manifest = _manifest_dict(plan, engine)
        old = _check_resume(out, manifest, resume)
        try:
            if old is None:
                jsonio.write(out / MANIFEST, manifest)
                _write_ledger(out, {})
                return folder
            folder.done, folder.ledger = _scan(out, old, folder.notes)
            updated = _with_engine(old, engine) | {"parts_file": PARTS}  # from now on its parts are verified
            if updated != old:
                jsonio.write(out / MANIFEST, updated)
        except OSError as e:
            where = e.filename or out
            raise SweepError(f"{where}: cannot set up the sweep folder ({e.strerror or e})") from None
    except BaseException:
        folder.discard_if_new() if created else folder.close()
        raise
    return folder


def _frame(records: list[dict[str, Any]]) -> pd.DataFrame:
    df = pd.DataFrame.from_records(records) if records else pd.DataFrame(columns=list(ID_COLUMNS))
    return df


def _sort(df: pd.DataFrame) -> pd.DataFrame:
    if df.empty:
        return df.reset_index(drop=True)
    return df.sort_values(["row", "replicate"], kind="stable").reset_index(drop=True)
