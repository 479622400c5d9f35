"""Sweep designs read from files: a TOML grid, TOML ``[[rows]]``, or a CSV with one row per design row.

A TOML design::

    scenario = "paper"          # built-in name or a scenario .toml path (relative to the design file)
    replicates = 20
    root_seed = 1
    seed_by = ["n_robots"]      # optional: common random numbers across the other columns
    tables = ["deposits"]       # optional: per-replicate tables to keep
    [base]                      # optional overrides of the scenario (dotted names or sub-tables)
    duration_s = 1800.0
    [grid]                      # lists; the sweep runs their Cartesian product ...
    policy = ["baseline", "acr"]
    n_robots = [3, 5, 10]
    # ... or, instead of [grid], one table per design row:
    # [[rows]]
    # n_robots = 3
    # [[rows]]
    # n_robots = 5
    # policy = "baseline"

A CSV design has parameter names (dotted for groups) as its header and one design row per
line; each cell is read as a TOML value (``3``, ``0.5``, ``true``, ``[{x_cm = 100.0}]``), a
bare word as a string, and an empty cell keeps the base's value. The scenario, replicates and
seed of a CSV design come from the command line (``--scenario``, ``--replicates``, ``--seed``).
"""

from __future__ import annotations

import csv
import io
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from acr_des.errors import ParamError
from acr_des.inputs import NotRegularFile, loads_toml, read_text
from acr_des.params import GROUPS, Params, load_scenario, scenario_names
from acr_des.params.overrides import parse_value

TOML_KEYS = {"scenario", "replicates", "root_seed", "seed_by", "base", "grid", "rows", "tables", "description"}


class DesignError(ValueError):
    """A design file cannot be used; the message is one line naming the file and the key."""


@dataclass
class Design:
    """Everything a sweep needs from a design file (after command-line overrides)."""

    base: Params
    design: dict[str, list[Any]] | pd.DataFrame
    replicates: int
    root_seed: int = 0
    tables: list[str] = field(default_factory=list)
    seed_by: list[str] | None = None
    description: str = ""
    where: str = ""  # "design <file name>", for messages
    lines: list[int] | None = None  # a CSV design: the file line of each design row

    def locate(self, e: ParamError) -> ParamError:
        """Return ``e`` ("design row i: ...") naming the file and, for a CSV, the line of row i."""
        head, sep, rest = str(e).partition(": ")
        if not sep or not head.startswith("design row ") or not head[11:].isdigit():
            return e
        i = int(head[11:])
        if self.lines is not None and i < len(self.lines):
            return ParamError(f"{self.where}: line {self.lines[i]} (design row {i}): {rest}")
        return ParamError(f"{self.where}: design row {i}: {rest}")


def resolve_scenario(text: str, relative_to: Path | None = None) -> Params:
    """Return the Params of a built-in scenario by name, or of a scenario file by a path ending in ``.toml``.

    Anything else (``../../etc/hostname``) is refused: only ``.toml`` files are read as scenarios.
    """
    if not isinstance(text, str) or not text:
        raise ParamError(f"scenario = {text!r} must be a built-in name or a .toml path")
    if text.endswith(".toml"):
        path = Path(text)
        if relative_to is not None and not path.is_absolute():
            path = relative_to / path
        return load_scenario(path)
    if "/" in text or "\\" in text or text.startswith(".") or text not in scenario_names():
        raise ParamError(
            f"scenario {text!r} is unknown: built-in {', '.join(scenario_names())}, or a path ending in .toml"
        )
    return load_scenario(text)


def _flatten(d: Mapping[str, Any], where: str = "", what: str = "") -> dict[str, Any]:
    """``{"contact_map": {"decay": 0.1}}`` -> ``{"contact_map.decay": 0.1}``; other values as they are.

    A name given both dotted and in its group's table (``"contact_map.decay" = ...`` beside
    ``[...contact_map] decay = ...``) is a one-line DesignError naming ``what`` (``[grid]``,
    ``[base]``, a row) in ``where``: one of the two would be dropped without a word.
    """
    out: dict[str, Any] = {}
    for k, v in d.items():
        items = [(f"{k}.{kk}", vv) for kk, vv in v.items()] if isinstance(v, dict) and k in GROUPS else [(k, v)]
        for name, value in items:
            if name in out:
                group = name.split(".", 1)[0]
                raise DesignError(f"{where}: {what}: {name} is given twice, dotted and in the {group} table: keep one")
            out[name] = value
    return out


def _has_nan(v: Any) -> bool:
    stack = [v]  # a stack, not recursion: tomllib reads lists nested some 450 deep
    while stack:
        x = stack.pop()
        if isinstance(x, float) and math.isnan(x):
            return True
        if isinstance(x, list | tuple):
            stack.extend(x)
        elif isinstance(x, dict):
            stack.extend(x.values())
    return False


def parse_cell(text: str) -> Any:
    """Return a CSV cell or ``--set`` value as TOML would read it; a bare word as a string; empty as None."""
    text = text.strip()
    return parse_value(text) if text else None


def _read_text(path: Path) -> str:
    try:
        return read_text(path)  # a regular file only: a named pipe would block, /dev/zero never end
    except FileNotFoundError:
        raise DesignError(f"design file {str(path)!r} does not exist") from None
    except NotRegularFile as e:
        raise DesignError(f"design {str(path)!r} is {e.kind}, not a design file (.toml or .csv)") from None
    except UnicodeDecodeError as e:
        raise DesignError(f"design {str(path)!r} is not UTF-8 text (byte {e.start})") from None
    except OSError as e:
        raise DesignError(f"design {str(path)!r} cannot be read ({e.strerror or e})") from None


def _int(name: str, v: Any, lo: int, where: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise DesignError(f"{where}: {name} = {v!r} must be an integer >= {lo}")
    return v


def _names(key: str, v: Any, where: str) -> list[str]:
    if not isinstance(v, list) or not all(isinstance(t, str) for t in v):
        raise DesignError(f'{where}: {key} must be a list of names, e.g. {key} = ["deposits"]')
    return v


def _grid(data: Any, where: str) -> dict[str, list[Any]]:
    if not isinstance(data, dict):
        raise DesignError(f"{where}: [grid] must be a table of lists")
    grid = _flatten(data, where, "[grid]")
    if not grid:
        raise DesignError(f"{where}: [grid] is empty: give at least one parameter = [values], or use [[rows]]")
    for k, v in grid.items():
        if not isinstance(v, list) or not v:
            raise DesignError(f"{where}: grid.{k} must be a non-empty list of values, got {v!r}")
        if _has_nan(v):
            raise DesignError(f"{where}: grid.{k} holds nan: give a number (leave {k} out to keep the base's)")
    return grid


def _rows_frame(
    rows: Sequence[Mapping[str, Any]], where: str, what: str, labels: Sequence[int] | None = None
) -> pd.DataFrame:
    """Return design rows as a frame; ``labels`` name each row in messages (a CSV's line numbers)."""
    if not rows:
        raise DesignError(f"{where}: {what} holds no rows")
    flat = []
    for i, r in enumerate(rows):
        label = labels[i] if labels is not None else i
        if not isinstance(r, Mapping):
            raise DesignError(f"{where}: {what} {label} must be a table of parameter values")
        r = _flatten(r, where, f"{what} {label}")
        for k, v in r.items():
            if _has_nan(v):
                raise DesignError(
                    f"{where}: {what} {label}: {k} = nan: give a number (leave it out to keep the base's)"
                )
        flat.append(r)
    cols = list(dict.fromkeys(k for r in flat for k in r))
    if not cols:  # only empty tables: each is a row of the base parameters (a frame of no columns has no rows)
        return pd.DataFrame(index=pd.RangeIndex(len(flat)))
    return pd.DataFrame({c: pd.Series([r.get(c) for r in flat], dtype=object) for c in cols})


def _csv_frame(text: str, where: str) -> tuple[pd.DataFrame, list[int]]:
    """Return a CSV design's rows and the file line each starts on (for messages)."""
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader)
    except StopIteration:
        raise DesignError(f"{where}: the CSV is empty (expected a header of parameter names)") from None
    except csv.Error as e:
        raise DesignError(f"{where}: line {reader.line_num}: not CSV ({e})") from None
    header = [h.strip() for h in header]
    if not all(header) or len(set(header)) != len(header):
        raise DesignError(f"{where}: the CSV header must name each column once, got {header}")
    rows, lines = [], []
    while True:
        start = reader.line_num + 1
        try:
            line = next(reader)
        except StopIteration:
            break
        except csv.Error as e:
            raise DesignError(f"{where}: line {start}: not CSV ({e})") from None
        if not any(c.strip() for c in line):
            continue
        if len(line) != len(header):
            raise DesignError(f"{where}: line {start} has {len(line)} cells, the header {len(header)}")
        rows.append({h: v for h, c in zip(header, line, strict=True) if (v := parse_cell(c)) is not None})
        lines.append(start)
    if not rows:
        raise DesignError(f"{where}: the CSV has a header but no design rows")
    return _rows_frame(rows, where, "line", lines), lines


def read_design(
    path: str | Path,
    *,
    scenario: str | None = None,
    replicates: int | None = None,
    root_seed: int | None = None,
    sets: Mapping[str, Any] | None = None,
) -> Design:
    """Read a design file (TOML grid, TOML [[rows]] or CSV) into a :class:`Design`.

    ``scenario``, ``replicates``, ``root_seed`` and ``sets`` (base overrides) given here win over
    the file's.
    """
    path = Path(path)
    where = f"design {path.name}"
    text = _read_text(path)
    lines: list[int] | None = None
    if path.suffix.lower() == ".csv":
        data: dict[str, Any] = {}
        frame: dict[str, list[Any]] | pd.DataFrame
        frame, lines = _csv_frame(text, where)
    else:
        try:
            data = loads_toml(text)
        except tomllib.TOMLDecodeError as e:
            raise DesignError(f"{where}: malformed TOML: {e} (a CSV design needs the .csv suffix)") from None
        unknown = sorted(set(data) - TOML_KEYS)
        if unknown:
            raise DesignError(f"{where}: unknown key {unknown[0]!r}: allowed {', '.join(sorted(TOML_KEYS))}")
        if "grid" in data and "rows" in data:
            raise DesignError(f"{where}: give either [grid] or [[rows]], not both")
        if "grid" in data:
            frame = _grid(data["grid"], where)
        elif "rows" in data:
            if not isinstance(data["rows"], list):
                raise DesignError(f"{where}: rows must be an array of tables ([[rows]])")
            frame = _rows_frame(data["rows"], where, "rows")
        else:
            raise DesignError(f"{where}: no design rows: add a [grid] table of lists or [[rows]] tables")
    reps = replicates if replicates is not None else data.get("replicates")
    if reps is None:
        raise DesignError(f"{where}: replicates is missing: set replicates = N in the file, or pass --replicates N")
    reps = _int("replicates", reps, 1, where)
    seed = _int("root_seed", root_seed if root_seed is not None else data.get("root_seed", 0), 0, where)
    tables = _names("tables", data.get("tables", []), where)
    seed_by = _names("seed_by", data["seed_by"], where) if "seed_by" in data else None
    name = scenario if scenario is not None else data.get("scenario", "paper")
    base = resolve_scenario(name, relative_to=path.parent if scenario is None else None)
    overrides = data.get("base", {})
    if not isinstance(overrides, dict):
        raise DesignError(f"{where}: [base] must be a table of parameter overrides")
    overrides = {**_flatten(overrides, where, "[base]"), **dict(sets or {})}
    if overrides:
        base = base.with_overrides(overrides)
    desc = data.get("description", "")
    return Design(base, frame, reps, seed, tables, seed_by, desc if isinstance(desc, str) else "", where, lines)
