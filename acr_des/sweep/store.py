"""The output folder of a sweep: its manifest, its parquet parts, resume, quarantine and the lock.

One writer per folder (:mod:`acr_des.sweep.lock`). :func:`open_folder` takes the lock, checks
the folder holds this sweep (or nothing) and finds what is done; :meth:`Folder.commit` writes
one part. The layout is described in :mod:`acr_des.sweep`.
"""

from __future__ import annotations

import json
import os
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from acr_des import __version__, jsonio, provenance
from acr_des.errors import SweepError
from acr_des.sweep.lock import LOCK_NAME, FolderBusy, FolderLock
from acr_des.sweep.plan import ID_COLUMNS, Plan, params_hash

MANIFEST = "sweep.json"
QUARANTINE = "quarantine"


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


def _frame(records: list[dict[str, Any]]) -> pd.DataFrame:
    df = pd.DataFrame.from_records(records) if records else pd.DataFrame(columns=list(ID_COLUMNS))
    return df


def _sort(df: pd.DataFrame) -> pd.DataFrame:
    if df.empty:
        return df.reset_index(drop=True)
    return df.sort_values(["row", "replicate"], kind="stable").reset_index(drop=True)
