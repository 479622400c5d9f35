"""``acr-des sweep DESIGN.toml --out DIR``: a sweep from a TOML design file.

The design file::

    scenario = "paper"          # built-in name or a scenario TOML path (relative to the design file)
    replicates = 20
    root_seed = 1
    tables = ["deposits"]       # optional: per-replicate tables to keep
    [base]                      # optional overrides of the scenario (dotted names or sub-tables)
    duration_s = 1800.0
    [grid]                      # lists; the sweep runs their Cartesian product
    policy = ["baseline", "acr"]
    n_robots = [3, 5, 10]

``acr_des.cli`` adds the subcommand from :func:`configure` and :func:`handle`.
"""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path
from typing import Any

from acr_des.errors import CliError
from acr_des.params import Params, load_scenario

DESIGN_KEYS = {"scenario", "replicates", "root_seed", "base", "grid", "tables", "description"}


def _flatten(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"contact_map": {"decay": 0.1}}`` -> ``{"contact_map.decay": 0.1}``; other values as they are."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict) and not prefix and k in ("contact_map", "sensing", "fault_physics"):
            out.update(_flatten(v, k + "."))
        else:
            out[prefix + k] = v
    return out


def read_design(path: str | Path) -> tuple[Params, dict[str, list[Any]], int, int, list[str]]:
    """(base params, grid, replicates, root seed, tables) from a design TOML file."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise CliError(f"design file {str(path)!r} does not exist") from None
    except tomllib.TOMLDecodeError as e:
        raise CliError(f"design {path.name}: malformed TOML: {e}") from None
    unknown = sorted(set(data) - DESIGN_KEYS)
    if unknown:
        raise CliError(f"design {path.name}: unknown key {unknown[0]!r}: allowed {', '.join(sorted(DESIGN_KEYS))}")
    scenario = data.get("scenario", "paper")
    if not isinstance(scenario, str):
        raise CliError(f"design {path.name}: scenario must be a name or a path, got {scenario!r}")
    if scenario.endswith(".toml") and not Path(scenario).is_absolute():
        scenario = str(path.parent / scenario)
    replicates = data.get("replicates")
    if isinstance(replicates, bool) or not isinstance(replicates, int) or replicates < 1:
        raise CliError(f"design {path.name}: replicates = {replicates!r} must be an integer >= 1")
    root_seed = data.get("root_seed", 0)
    if isinstance(root_seed, bool) or not isinstance(root_seed, int) or root_seed < 0:
        raise CliError(f"design {path.name}: root_seed = {root_seed!r} must be an integer >= 0")
    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        raise CliError(f"design {path.name}: [grid] must be a table of lists")
    grid = _flatten(grid)
    for k, v in grid.items():
        if not isinstance(v, list) or not v:
            raise CliError(f"design {path.name}: grid.{k} must be a non-empty list of values, got {v!r}")
    tables = data.get("tables", [])
    if not isinstance(tables, list) or not all(isinstance(t, str) for t in tables):
        raise CliError(f"design {path.name}: tables must be a list of table names")
    base = load_scenario(scenario)
    overrides = data.get("base", {})
    if not isinstance(overrides, dict):
        raise CliError(f"design {path.name}: [base] must be a table of parameter overrides")
    if overrides:
        base = base.with_overrides(_flatten(overrides))
    return base, grid, replicates, root_seed, tables


def configure(sp: argparse.ArgumentParser) -> None:
    sp.description = "Run a parameter sweep from a TOML design; results stream to parquet under --out."
    sp.add_argument("design", help="design TOML: scenario, replicates, root_seed, [base], [grid]")
    sp.add_argument("--out", required=True, help="output folder (summary/part-*.parquet, sweep.json)")
    sp.add_argument("--resume", action="store_true", help="continue a sweep in --out, skipping what is on disk")
    sp.add_argument(
        "--scheduler",
        default="processes",
        help="sequential | processes (default, all cores) | local (a Dask LocalCluster) | tcp://host:port",
    )
    sp.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    sp.add_argument("--batch-size", type=int, default=None, help="replicates per task (default: automatic)")
    sp.add_argument("--part-rows", type=int, default=2000, help="write a parquet part every this many replicates")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")


def handle(a: argparse.Namespace) -> int:
    from acr_des import sweep

    for name in ("workers", "batch_size", "part_rows"):
        v = getattr(a, name)
        if v is not None and v < 1:
            raise CliError(f"--{name.replace('_', '-')} = {v} must be >= 1")
    base, grid, replicates, root_seed, tables = read_design(a.design)
    try:
        df = sweep.run(
            base,
            grid,
            replicates,
            root_seed=root_seed,
            scheduler=a.scheduler,
            out=a.out,
            resume=a.resume,
            progress=not a.quiet,
            tables=tables,
            workers=a.workers,
            batch_size=a.batch_size,
            part_rows=a.part_rows,
        )
    except ImportError as e:  # the dask extra is missing
        raise CliError(str(e)) from None
    except OSError as e:  # e.g. a Dask scheduler that does not answer
        raise CliError(f"scheduler {a.scheduler}: {e}") from None
    n_err = int((df["status"] == "error").sum()) if len(df) else 0
    print(f"{len(df)} replicates ({n_err} errors) over {df['row'].nunique() if len(df) else 0} design rows in {a.out}")
    return 0
