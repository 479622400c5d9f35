"""What every study shares: options, sweeps, output folder, figures, Markdown, provenance (statistics:
acr_des.analysis).

Every study runs its replicates through ``acr_des.sweep.run``, so every study can resume a killed
run (``--resume``) and run on any scheduler (``--scheduler``: processes, local, or a Dask address).
Importing this module selects matplotlib's Agg backend: studies only write files.

Seeds: a study's design lists configurations (its rows, policy aside); replicate ``rep`` of
configuration ``config`` runs under ``SeedSequence(root_seed, spawn_key=(config, rep))`` and every
policy of a configuration runs under the *same* seed (``sweep.run(..., seed_by=<the configuration's
columns>)``): Baseline, ACR and acr_share see the same environment noise (common random numbers,
see acr_des/rng.py), so policy differences can be paired.

The raw sweeps live under ``<out>/runs/<name>/`` (not committed). Without ``--resume`` a study
starts them afresh; with it, it continues what is on disk and runs only what is missing.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

import matplotlib

matplotlib.use("Agg")  # files only; before anything imports pyplot
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from acr_des import Params, load_scenario, provenance, sweep  # noqa: E402
from acr_des.errors import AcrError  # noqa: E402
from acr_des.help_format import RawDefaultsHelpFormatter  # noqa: E402
from acr_des.seeds import check_seed  # noqa: E402

RESULTS = Path(__file__).resolve().parent.parent / "data" / "results"
SUMMARY_KEYS = (
    "pellets_at_10min",
    "pellets_at_30min",
    "total_pellets",
    "fault_x0_cm",
    "fault_theta0_deg",
    "fault_x_cm",
    "fault_theta_deg",
    "fault_exited",
    "n_faults",
    "contacts_fault",
    "acr_activations",
    "blocked_fraction",
    "mean_p_e_final",
)
CRN_RULE = "SeedSequence(root_seed, spawn_key=(config, rep)); every policy of a configuration shares it"
# matplotlib writes its version into PNG metadata; without it a figure's bytes depend only on its pixels
PNG_METADATA: dict[str, str | None] = {"Software": None}


# --- errors and options ----------------------------------------------------------------------


def fail(message: str) -> NoReturn:
    """One-line error on stderr naming the study, and exit status 2 (bad input)."""
    print(f"{Path(sys.argv[0]).stem or 'study'}: error: {message}", file=sys.stderr)
    raise SystemExit(2)


class _OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (no usage block), still with exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def parser(doc: str) -> argparse.ArgumentParser:
    """An argument parser described by the study's docstring, with defaults in --help."""
    prog = Path(sys.argv[0]).stem if sys.argv and sys.argv[0].endswith(".py") else None
    return _OneLineParser(prog=prog, description=doc, formatter_class=RawDefaultsHelpFormatter)


def add_common(ap: argparse.ArgumentParser, *, study: str, replicates: int, duration: bool = True) -> None:
    """The options every study shares: one vocabulary (--replicates, --seed, --out, --workers, --quiet,
    --resume, --scheduler, and --duration where the study takes it)."""
    ap.set_defaults(study=study)
    ap.add_argument("--replicates", type=int, default=replicates, help="replicates per configuration and policy")
    ap.add_argument("--seed", type=int, default=0, help="root seed (>= 0)")
    ap.add_argument("--out", type=Path, default=None, help=f"output folder (default: data/results/{study})")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="worker processes (1: in this process)")
    ap.add_argument(
        "--scheduler", default="processes", help="processes | sequential | local (Dask LocalCluster) | tcp://host:port"
    )
    ap.add_argument("--resume", action="store_true", help="continue the sweeps in OUT/runs instead of starting afresh")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    if duration:
        help_duration = "simulated seconds per run (default: the scenario's)"
        ap.add_argument("--duration", type=float, default=None, help=help_duration)


def check_common(args: argparse.Namespace, *, min_replicates: int = 1) -> None:
    """Exit 2 with one line on a bad common option; fills in the default output folder."""
    if args.out is None:
        args.out = RESULTS / args.study
    if args.replicates < min_replicates:
        fail(f"--replicates = {args.replicates} must be >= {min_replicates}")
    if args.workers < 1:
        fail(f"--workers = {args.workers} must be >= 1")
    try:
        check_seed(args.seed, "--seed")
    except ValueError as e:
        fail(str(e))
    duration = getattr(args, "duration", None)
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        fail(f"--duration = {duration} must be a finite number of seconds > 0")
    try:
        sweep.check_scheduler(args.scheduler)
    except ValueError as e:
        fail(f"--scheduler: {e}")
    if args.out.exists() and not args.out.is_dir():
        fail(f"--out {str(args.out)!r} is a file: give a folder")


def parse(ap: argparse.ArgumentParser, argv: list[str] | None, *, study: str, replicates: int) -> argparse.Namespace:
    """Add the common options, parse ``argv`` and check them (exit 2 on bad input)."""
    add_common(ap, study=study, replicates=replicates)
    args = ap.parse_args(argv)
    check_common(args)
    return args


def parse_floats(text: str, name: str, *, lo: float = -math.inf, hi: float = math.inf) -> list[float]:
    """Comma-separated finite numbers in [lo, hi], each once, in order; exit 2 naming the option otherwise."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        fail(f"{name} = {text!r} must be a comma-separated list of numbers")
    if not values or not all(math.isfinite(v) for v in values):
        fail(f"{name} = {text!r} must hold at least one finite number")
    if any(not lo <= v <= hi for v in values):
        fail(f"{name} = {text!r}: each value must be in [{lo:g}, {hi:g}]")
    return list(dict.fromkeys(values))


def parse_ints(text: str, name: str) -> list[int]:
    values = parse_floats(text, name)
    if any(v != int(v) for v in values):
        fail(f"{name} = {text!r} must be a comma-separated list of integers")
    return [int(v) for v in values]


def parse_policies(text: str, *, with_baseline: bool = True) -> list[str]:
    """Comma-separated policy names, in order, without repeats; Baseline first when ``with_baseline``."""
    names = [p.strip() for p in text.split(",") if p.strip()]
    return list(dict.fromkeys(["baseline", *names])) if with_baseline else names


def load_base(
    args: argparse.Namespace, overrides: Mapping[str, Any] | None = None, *, scenario: str | None = None
) -> Params:
    """The ``--scenario`` (or ``scenario``) with ``overrides`` and ``--duration``; a bad name or value exits 2."""
    try:
        base = load_scenario(scenario or args.scenario)
    except AcrError as e:
        fail(str(e))
    overrides = dict(overrides or {})
    if getattr(args, "duration", None) is not None:
        overrides["duration_s"] = args.duration
    return make_params(base, overrides) if overrides else base


def make_params(base: Params, overrides: Mapping[str, Any]) -> Params:
    """``base.with_overrides`` with a bad value turned into the one-line exit-2 error."""
    try:
        return base.with_overrides(dict(overrides))
    except AcrError as e:
        fail(str(e))


# --- designs and sweeps --------------------------------------------------------------------------


def design(
    configs: Sequence[tuple[Mapping[str, Any], Mapping[str, Any]]], policies: Iterable[str]
) -> tuple[pd.DataFrame, pd.DataFrame, list[str]]:
    """(sweep design, labels, seed_by) for ``configs``, each (labels, parameter overrides), times policies.

    Rows run configuration by configuration, every policy of one after the other; the labels
    frame has the configuration's labels and ``config`` (its index) per row; ``seed_by`` names
    the override columns, so the sweep gives every policy of a configuration the same seeds and
    numbers the configurations as listed (``config`` is the seed group).
    """
    policies = list(policies)
    rows, labels = [], []
    for i, (meta, overrides) in enumerate(configs):
        for pol in policies:
            rows.append({**overrides, "policy": pol})
            labels.append({**meta, "config": i})
    frame = pd.DataFrame(rows)
    frame = frame.astype(object).where(frame.notna(), None) if len(frame) else frame
    seed_by = [c for c in frame.columns if c != "policy"]
    return frame, pd.DataFrame(labels), seed_by


def run(
    name: str,
    base: Params,
    rows: pd.DataFrame,
    args: argparse.Namespace,
    *,
    seed_by: Sequence[str] | None,
    tables: Sequence[str] = (),
    replicates: int | None = None,
) -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """Run ``rows`` x replicates through ``sweep.run`` into ``<out>/runs/<name>``.

    Returns (one summary row per replicate, sorted by row then replicate; the per-replicate
    ``tables``). Without ``--resume`` an earlier sweep of that name is discarded first. Any bad
    value, folder or scheduler ends in the one-line exit-2 error.
    """
    folder = args.out / "runs" / name
    try:
        if not args.resume and folder.exists():
            shutil.rmtree(folder)
        scheduler = "sequential" if args.workers == 1 and args.scheduler == "processes" else args.scheduler
        df = sweep.run(
            base,
            rows,
            args.replicates if replicates is None else replicates,
            root_seed=args.seed,
            seed_by=seed_by,
            tables=tables,
            scheduler=scheduler,
            workers=args.workers,
            out=folder,
            resume=args.resume,
            progress=not args.quiet,
        )
        tabs = {t: sweep.load(folder, table=t) for t in tables}
    except AcrError as e:
        fail(f"{e} (--resume needs the options of the run it continues)" if args.resume else str(e))
    except ImportError as e:  # the dask extra is missing
        fail(str(e))
    except OSError as e:  # a folder that cannot be written, a Dask scheduler that does not answer
        fail(f"{folder}: {e.strerror or e}" if e.filename else f"scheduler {args.scheduler}: {e}")
    errors = df[df.status != "ok"] if len(df) else df
    if len(errors):
        fail(f"{len(errors)} replicate(s) failed, first: {errors.error.iloc[0]}")
    return df, tabs


def summaries(df: pd.DataFrame, labels: pd.DataFrame, keys: Sequence[str] = SUMMARY_KEYS) -> pd.DataFrame:
    """The study's runs table: labels, ``policy``, ``config``, ``rep`` and the summary ``keys``.

    Checks that the sweep seeded every row by its configuration (two configurations with the
    same parameters would share a seed group; the studies list each configuration once).
    """
    if "config" in labels and not (df.seed_group.to_numpy() == labels.config.iloc[df.row.to_numpy()].to_numpy()).all():
        fail("two configurations have the same parameters (give each value once)")
    lab = labels.drop(columns=["config"]).iloc[df.row.to_numpy()].reset_index(drop=True)
    out = lab.assign(policy=df.policy.to_numpy(), config=labels.config.iloc[df.row.to_numpy()].to_numpy())
    out["rep"] = df.replicate.to_numpy()
    for k in keys:
        out[k] = df[k].to_numpy()
    return out


# --- output ----------------------------------------------------------------------------------


def save_figure(fig: Figure, path: Path, *, dpi: int = 120) -> None:
    """Write ``fig`` to ``path`` reproducibly (no software stamp in the file) and close it."""
    fig.savefig(path, dpi=dpi, metadata=PNG_METADATA)
    plt.close(fig)


def out_dir(args: argparse.Namespace) -> Path:
    """The output folder, made if missing (exit 2 if it cannot be)."""
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        fail(f"--out {str(args.out)!r}: {e.strerror or e}")
    return Path(args.out)


def _shown(path: Path) -> str:
    """A path as the provenance shows it: relative to the repository when inside it."""
    try:
        return path.resolve().relative_to(RESULTS.parent.parent).as_posix()
    except ValueError:
        return str(path)


def command(argv: Sequence[str] | None) -> list[str]:
    """The study's command line as a list: the script as given, then its arguments."""
    script = Path(sys.argv[0])
    name = f"studies/{script.name}" if script.suffix == ".py" else script.name
    return [name, *(sys.argv[1:] if argv is None else argv)]


def write_provenance(
    out: Path,
    study: str,
    args: argparse.Namespace,
    base: Params,
    details: Mapping[str, Any],
    *,
    argv: Sequence[str] | None = None,
    seed_rule: str = CRN_RULE,
) -> None:
    """provenance.json: the record of :mod:`acr_des.provenance` (kind ``study:<name>``), with the
    study's options and ``details`` under ``details``."""
    options = {k: v for k, v in vars(args).items() if not callable(v)}
    options["out"] = _shown(Path(args.out))
    doc = provenance.record(
        f"study:{study}",
        params=base,
        seed=args.seed,
        seed_rule=seed_rule,
        command=command(argv),
        details={"options": options, **details},
    )
    provenance.write(out / "provenance.json", doc)


def markdown_table(df: pd.DataFrame, floatfmt: str = ".3g") -> str:
    """A GitHub Markdown table without the optional tabulate dependency."""
    cols = list(df.columns)

    def fmt(v: Any) -> str:
        if isinstance(v, (float, np.floating)):
            return "nan" if np.isnan(v) else format(float(v), floatfmt)
        return str(v)

    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join(lines)
