"""The plan of a sweep: a design expanded into rows, each row's Params, hash and seed group, all validated.

Nothing here runs or writes anything. :func:`validate` checks every argument of a sweep and
builds every row's :class:`~acr_des.params.Params` up front, so a bad value fails before any
work starts. Seeds: replicate ``rep`` of seed group ``g`` runs with
``SeedSequence(root_seed, spawn_key=(g, rep))`` (:func:`seed_for`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from acr_des.errors import ParamError, SweepError, brief
from acr_des.experiment import SUMMARY_DOC
from acr_des.params import Fault, Params
from acr_des.seeds import check_seed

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


MAX_DESIGN_ROWS = 10_000_000  # rows a design may have; a bigger one is split into several sweeps


def _check_names(names: Sequence[Any]) -> None:
    seen: set[str] = set()
    for name in names:
        if not isinstance(name, str):
            raise SweepError(
                f"design: column names must be parameter names (str), got {brief(name)} ({type(name).__name__})"
            )
        if name in seen:
            raise SweepError(f"design: the column {name!r} appears twice: give each parameter once")
        seen.add(name)


def _grid_values(design: Mapping[Any, Any]) -> dict[str, Sequence[Any]]:
    """Check a grid (names, non-empty lists without NaN) and return it; build nothing."""
    names = list(design)
    _check_names(names)
    for name in names:
        values = design[name]
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or len(values) == 0:
            raise SweepError(f"design[{name!r}] must be a non-empty list of values, got {brief(values)}")
        if any(_is_nan(v) for v in values):
            raise SweepError(f"design[{name!r}] holds nan: give a number (leave the name out to keep the base's)")
    return {n: design[n] for n in names}


def count_design(design: Mapping[str, Sequence[Any]] | pd.DataFrame) -> int:
    """Return the number of rows of a design without building it (a grid: the product of its lengths).

    Raise SweepError when the design is malformed or has more than ``MAX_DESIGN_ROWS`` rows,
    saying how to split it.
    """
    if isinstance(design, pd.DataFrame):
        _check_names(list(design.columns))
        n = len(design)
        if n > MAX_DESIGN_ROWS:
            raise SweepError(
                f"design: {n:,} rows exceeds the limit of {MAX_DESIGN_ROWS:,}: split the frame into several "
                "sweeps (each into its own output folder)"
            )
        return n
    if not isinstance(design, Mapping):
        raise SweepError(
            f"design must be a dict of parameter -> list of values or a DataFrame, got {type(design).__name__}"
        )
    grid = _grid_values(design)
    n = math.prod(len(v) for v in grid.values())
    if n > MAX_DESIGN_ROWS:
        widest = max(grid, key=lambda k: len(grid[k]))
        sizes = " x ".join(str(len(v)) for v in grid.values())
        raise SweepError(
            f"design: the grid has {sizes} = {n:.3g} rows, more than the limit of {MAX_DESIGN_ROWS:,}: split it "
            f"into several sweeps, e.g. one per value of {widest!r} (each into its own output folder)"
        )
    return n


def _column(values: Sequence[Any]) -> np.ndarray:
    arr = np.empty(len(values), dtype=object)
    for i, v in enumerate(values):  # item by item: a list value stays one cell
        arr[i] = v
    return arr


def head_design(design: Mapping[str, Sequence[Any]] | pd.DataFrame, n: int) -> pd.DataFrame:
    """Return the first ``n`` rows of a design, building only those (memory flat in the design's size)."""
    count_design(design)
    if isinstance(design, pd.DataFrame):
        return expand_design(design.iloc[:n])
    grid = _grid_values(design)
    names = list(grid)
    if not names:
        return pd.DataFrame(index=range(1))
    rows = list(itertools.islice(itertools.product(*grid.values()), n))
    df = pd.DataFrame({k: pd.Series([r[i] for r in rows], dtype=object) for i, k in enumerate(names)})
    return df.infer_objects()


def expand_design(design: Mapping[str, Sequence[Any]] | pd.DataFrame) -> pd.DataFrame:
    """Return the design as a DataFrame with one row per parameter combination (index 0..n-1).

    A dict is a grid: the Cartesian product of its lists, the last name varying fastest. A
    DataFrame is taken as it is (its columns are parameter names, each once; NaN or None in a
    cell keeps the base's value). An empty dict is one row of the base parameters. A grid value
    of NaN is an error (it would silently mean "the base's value"). The design is counted first
    (:func:`count_design`): more than ``MAX_DESIGN_ROWS`` rows is an error.
    """
    n = count_design(design)
    if isinstance(design, pd.DataFrame):
        if design.empty and len(design.columns) == 0 and len(design.index) == 0:
            raise SweepError("design: the DataFrame has no rows (give at least one, or a dict grid)")
        return design.reset_index(drop=True)
    grid = _grid_values(design)
    if not grid:
        return pd.DataFrame(index=range(1))
    # each column of the product as repeat-then-tile of its values (the last name fastest), not n tuples
    cols: dict[str, pd.Series] = {}
    inner = n
    for name, values in grid.items():
        inner //= len(values)
        col = np.tile(np.repeat(_column(values), inner), n // (inner * len(values)))
        cols[name] = pd.Series(col, dtype=object)
    return pd.DataFrame(cols).infer_objects()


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
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) or v < lo:
        raise SweepError(f"{name} = {brief(v)} must be an integer >= {lo}")
    return int(v)


def _names(name: str, v: Any) -> tuple[str, ...]:
    """Return a str, or a list or tuple of str, as a tuple of names; else raise a one-line SweepError."""
    if isinstance(v, str):
        return (v,)
    if not isinstance(v, (list, tuple)) or not all(isinstance(x, str) for x in v):
        example = '("deposits",)' if name == "tables" else '("n_robots",)'
        raise SweepError(f"{name} = {brief(v)} must be a list of names (str), e.g. {name}={example}")
    return tuple(v)


# the longest wall-clock limit the timers take (setitimer and threading stop near 9.2e9 s, whose
# error would turn every replicate into an error row): about 31 years, so no real limit is refused
MAX_TIME_LIMIT_S = 1e9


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
    root_seed = check_seed(root_seed, "root_seed", SweepError)
    tables = _names("tables", tables)
    bad = [t for t in tables if t not in TABLE_NAMES]
    if bad:
        raise SweepError(f"tables: {bad[0]!r} is unknown: allowed {', '.join(TABLE_NAMES)}")
    if time_limit_s is not None and (
        isinstance(time_limit_s, bool)
        or not isinstance(time_limit_s, (int, float, np.integer, np.floating))
        or not 0 < time_limit_s <= MAX_TIME_LIMIT_S
    ):
        raise SweepError(
            f"time_limit_s = {brief(time_limit_s)} must be a number of seconds > 0 and at most "
            f"{MAX_TIME_LIMIT_S:g} (about 31 years; or None: no limit)"
        )
    if seed_by is not None:
        seed_by = _names("seed_by", seed_by)
    frame = expand_design(design)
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
