"""``acr-des sweep DESIGN --out DIR``: a sweep from a design file (TOML grid, TOML [[rows]] or CSV).

See :mod:`acr_des.sweep.design` for the file formats. The sweep streams to ``--out`` and keeps
nothing in memory (``collect=False``); the closing report is read back from disk.

``acr_des.cli`` adds the subcommand from :func:`configure` and :func:`handle`.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from acr_des.cli.options import engine_option
from acr_des.engines import ENGINES
from acr_des.errors import CliError, ParamError, SweepError
from acr_des.help_format import DefaultsHelpFormatter, add_engine_option
from acr_des.params.overrides import parse_sets
from acr_des.seeds import check_seed
from acr_des.sweep.executors import check_scheduler, max_workers, quiet_dask_logs

if TYPE_CHECKING:
    from acr_des.sweep.design import Design

HELP = "run a parameter sweep from a design file (TOML grid or [[rows]], or CSV), streamed to parquet"
DESCRIPTION = (
    "Run a parameter sweep from a design file (TOML grid, TOML [[rows]] or CSV); "
    "results stream to parquet under --out, one writer per folder."
)


def configure(sp: argparse.ArgumentParser) -> None:
    """Add the sweep subcommand's options to ``sp``."""
    sp.description = DESCRIPTION
    sp.formatter_class = DefaultsHelpFormatter
    sp.add_argument("design", help="design file: .toml (scenario, replicates, [base], [grid] or [[rows]]) or .csv")
    sp.add_argument("--out", default=None, help="output folder (sweep.json, summary/ and tables/ parts); required")
    sp.add_argument("--scenario", default=None, help="scenario name or .toml path (default: the design's, else paper)")
    sp.add_argument("--replicates", type=int, default=None, help="replicates per design row (default: the design's)")
    sp.add_argument("--seed", type=int, default=None, help="root seed (default: the design's root_seed, else 0)")
    sp.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a base parameter (repeatable)"
    )
    sp.add_argument("--resume", action="store_true", help="continue the sweep in --out, skipping what is on disk")
    sp.add_argument("--dry-run", action="store_true", help="print the design rows and replicate count; run nothing")
    sp.add_argument(
        "--scheduler",
        default="processes",
        help="sequential | processes (all cores) | local (a Dask LocalCluster) | tcp://host:port",
    )
    sp.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    sp.add_argument("--batch-size", type=int, default=None, help="replicates per task (default: automatic)")
    sp.add_argument("--part-rows", type=int, default=2000, help="commit a parquet part every this many replicates")
    sp.add_argument(
        "--time-limit", type=float, default=None, help="wall seconds one replicate may take before it is an error row"
    )
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.add_argument("--verbose", action="store_true", help="let Dask's own log lines through to stderr")
    add_engine_option(sp, ENGINES)


def handle(a: argparse.Namespace) -> int:
    """Run ``acr-des sweep``: check the options, read the design, then run the sweep into ``--out``.

    With ``--dry-run``, print the design rows and replicate count instead. Print one closing line
    (replicates, error rows, design rows) read back from disk; return 0.
    """
    from acr_des import sweep
    from acr_des.sweep.design import read_design  # pandas: not for --help
    from acr_des.sweep.plan import MAX_TIME_LIMIT_S

    engine_option(a)  # before the design is read: a bad --engine is not the design file's error
    for name in ("workers", "batch_size", "part_rows", "replicates"):
        v = getattr(a, name)
        if v is not None and v < 1:
            raise CliError(f"--{name.replace('_', '-')} = {v} must be >= 1")
    if a.workers is not None and a.workers > max_workers():
        raise CliError(f"--workers = {a.workers} is more than {max_workers()} (4 per core here): give at most that")
    if a.seed is not None:
        check_seed(a.seed, "--seed", CliError)
    if a.time_limit is not None and not 0 < a.time_limit <= MAX_TIME_LIMIT_S:  # nan and inf included
        raise CliError(
            f"--time-limit = {a.time_limit:g} must be a number of seconds > 0 and at most {MAX_TIME_LIMIT_S:g} "
            "(about 31 years; leave it out for no limit)"
        )
    if a.out is None and not a.dry_run:
        raise CliError("--out is required: the folder the sweep writes to")
    if a.out is not None and not a.out.strip():
        raise CliError("--out '' is not a folder: give a folder name (. for the current folder)")
    try:
        check_scheduler(a.scheduler)
    except SweepError as e:
        raise CliError(f"--scheduler: {e}") from None
    if a.scheduler not in ("sequential", "processes") and not a.verbose:
        quiet_dask_logs()
    sets = parse_sets(a.set)
    d = read_design(a.design, scenario=a.scenario, replicates=a.replicates, root_seed=a.seed, sets=sets)
    if a.dry_run:
        return _dry_run(d)
    try:
        _run(a, d)
    except ImportError as e:  # the dask extra is missing
        raise CliError(str(e)) from None
    r = sweep.report(a.out)
    print(f"{r['replicates']} replicates ({r['errors']} errors) over {r['rows']} design rows in {a.out}")
    return 0


def _run(a: argparse.Namespace, d: Design) -> None:
    from acr_des import sweep

    try:
        sweep.run(
            d.base,
            d.design,
            d.replicates,
            root_seed=d.root_seed,
            seed_by=d.seed_by,
            tables=d.tables,
            scheduler=a.scheduler,
            out=a.out,
            resume=a.resume,
            progress=not a.quiet,
            workers=a.workers,
            batch_size=a.batch_size,
            part_rows=a.part_rows,
            time_limit_s=a.time_limit,
            collect=False,
            engine=a.engine,
        )
    except ParamError as e:  # name the design file and, for a CSV, the line
        raise d.locate(e) from None


DRY_ROWS = 50  # design rows a dry run prints (and builds)


def _dry_run(d: Design) -> int:
    """Print the first design rows and the count; build and check only those rows (memory flat)."""
    from acr_des import sweep

    n_rows = sweep.count_design(d.design)
    kw = {"root_seed": d.root_seed, "seed_by": d.seed_by, "tables": d.tables}
    try:
        plan = sweep.validate(d.base, sweep.head_design(d.design, DRY_ROWS), d.replicates, **kw)  # type: ignore[arg-type]
    except ParamError as e:
        raise d.locate(e) from None
    frame = plan.frame
    if len(frame.columns):
        text = frame.to_string(index=True, max_colwidth=40)
    else:
        text = "   (one row: the base parameters)"
    print(text)
    if n_rows > len(frame):
        print(f"   ... {n_rows - len(frame)} more rows (the sweep checks every row before it runs)")
    reps = plan.replicates
    print(f"{n_rows} design rows x {reps} replicates = {n_rows * reps} replicates (dry run: nothing was run)")
    sys.stdout.flush()
    return 0
