"""A small shared runner for the studies: options, runs and output files (statistics: acr_des.analysis).

Used by the fault-tolerance studies (fault_position, recovery, sensing, crowding) throughout, and
by anova and scaling for the pieces they share (the process pool, the one-line exit-2 error,
figure saving). Importing it selects matplotlib's Agg backend: studies only write files.

Seeds: replicate ``rep`` of configuration ``config`` (a row of the study's design, policy aside)
runs under ``SeedSequence(root_seed, spawn_key=(config, rep))``, and every policy of that
configuration runs under the *same* seed: Baseline, ACR and acr_share see the same environment
noise (common random numbers, see acr_des/rng.py), so policy differences can be paired.

Runs go through a local ``ProcessPoolExecutor`` (:func:`map_tasks`); ``acr_des.sweep.run`` gives
the same seeds for ``(row, rep)`` and could serve :func:`run_summaries` (one call per policy with
the same design keeps the seeds paired). Recovery runs keep each replicate's deposit series
(see :func:`run_failure_replicate`); their failures at a chosen place are the core's
``Fault(at_s=..., x_range_cm=(lo, hi))``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only; before anything imports pyplot
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from tqdm import tqdm  # noqa: E402

from acr_des import Fault, Params, __version__, load_scenario, run_replicate  # noqa: E402
from acr_des.experiment import source_revision  # noqa: E402
from acr_des.params import ParamError  # noqa: E402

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


def fail(message: str) -> None:
    """One-line error on stderr and exit status 2 (bad input)."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(2)


def parser(doc: str) -> argparse.ArgumentParser:
    """An argument parser described by the first line of the study's docstring."""
    return argparse.ArgumentParser(description=doc.split("\n")[0])


def parse(ap: argparse.ArgumentParser, argv: list[str] | None, *, reps: int) -> argparse.Namespace:
    """Add the common options (:func:`common_args`), parse ``argv`` and check them (exit 2 on bad input)."""
    args = common_args(ap, reps=reps).parse_args(argv)
    check_common(args)
    return args


def common_args(parser: argparse.ArgumentParser, *, reps: int) -> argparse.ArgumentParser:
    parser.add_argument("--reps", type=int, default=reps, help=f"replicates per configuration (default {reps})")
    parser.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="worker processes (1: in process)")
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds per run (default: scenario)")
    parser.add_argument("--out", type=Path, default=None, help="output directory (default data/results/<study>)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def check_common(args: argparse.Namespace) -> None:
    if args.reps < 1:
        fail(f"--reps = {args.reps} must be >= 1")
    if args.workers < 1:
        fail(f"--workers = {args.workers} must be >= 1")
    if args.seed < 0:
        fail(f"--seed = {args.seed} must be >= 0")
    if args.duration is not None and not args.duration > 0:
        fail(f"--duration = {args.duration} must be > 0 s")


def parse_floats(text: str, name: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        fail(f"{name} = {text!r} must be a comma-separated list of numbers")
    if not values or not all(math.isfinite(v) for v in values):
        fail(f"{name} = {text!r} must hold at least one finite number")
    return values


def parse_ints(text: str, name: str) -> list[int]:
    values = parse_floats(text, name)
    if any(v != int(v) for v in values):
        fail(f"{name} = {text!r} must be a comma-separated list of integers")
    return [int(v) for v in values]


def parse_policies(text: str, *, with_baseline: bool = True) -> list[str]:
    """Comma-separated policy names, in order, without repeats; Baseline first when ``with_baseline``."""
    names = [p.strip() for p in text.split(",") if p.strip()]
    return list(dict.fromkeys(["baseline", *names])) if with_baseline else names


def load_base(args: argparse.Namespace, overrides: Mapping[str, Any] | None = None) -> Params:
    """The ``--scenario`` with ``overrides`` and ``--duration`` applied; a bad name or value exits 2."""
    try:
        base = load_scenario(args.scenario)
    except ParamError as e:
        fail(str(e))
    overrides = dict(overrides or {})
    if args.duration is not None:
        overrides["duration_s"] = args.duration
    return make_params(base, overrides) if overrides else base


def make_params(base: Params, overrides: Mapping[str, Any]) -> Params:
    """``base.with_overrides`` with a bad value turned into the one-line exit-2 error."""
    try:
        return base.with_overrides(dict(overrides))
    except ParamError as e:
        fail(str(e))
    raise AssertionError  # unreachable


def seed_for(root: int, config: int, rep: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(root, spawn_key=(config, rep))


# --- runs -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Task:
    """One replicate to run: full params, its seed, and the labels to carry into its row."""

    params: Params
    config: int
    rep: int
    root_seed: int
    meta: dict[str, Any] = field(default_factory=dict)
    failure: dict[str, Any] | None = None  # {"at_s", "zone_cm": (lo, hi), "k"}: a zone-gated failure


def _summary_row(task: Task) -> dict[str, Any]:
    res = run_replicate(task.params, seed_for(task.root_seed, task.config, task.rep))
    row = {**task.meta, "policy": task.params.policy, "config": task.config, "rep": task.rep}
    row.update({k: res.summary[k] for k in SUMMARY_KEYS})
    return row


def map_tasks(fn: Callable[[Any], Any], tasks: Sequence[Any], workers: int, progress: bool, desc: str) -> list[Any]:
    """``[fn(t) for t in tasks]`` in order, in this process (``workers`` = 1) or a process pool, with a
    tqdm bar. ``fn`` and the tasks must be picklable; the results do not depend on ``workers``."""
    bar = tqdm(total=len(tasks), desc=desc, disable=not progress, unit="run", smoothing=0.1)
    out: list[Any] = []
    try:
        if workers <= 1:
            for t in tasks:
                out.append(fn(t))
                bar.update()
        else:
            chunk = max(1, min(32, len(tasks) // (workers * 8)))
            with ProcessPoolExecutor(max_workers=workers) as ex:
                for r in ex.map(fn, tasks, chunksize=chunk):
                    out.append(r)
                    bar.update()
    finally:
        bar.close()
    return out


def build_tasks(
    base: Params,
    configs: Sequence[tuple[dict[str, Any], dict[str, Any]]],
    policies: Iterable[str],
    reps: int,
    root_seed: int,
) -> list[Task]:
    """configs: (labels, overrides) per configuration; every policy x replicate of each."""
    tasks = []
    for i, (meta, overrides) in enumerate(configs):
        for pol in policies:
            p = make_params(base, {**overrides, "policy": pol})
            tasks.extend(Task(p, i, r, root_seed, dict(meta)) for r in range(reps))
    return tasks


def run_summaries(tasks: Sequence[Task], *, workers: int, progress: bool = True, desc: str = "runs") -> pd.DataFrame:
    """One row per task: its labels, policy, config, rep and the summary keys in SUMMARY_KEYS.

    Uses the local pool; this is the one function to point at ``acr_des.sweep.run`` (one call
    per policy with the same design keeps the seeds paired).
    """
    return pd.DataFrame(map_tasks(_summary_row, tasks, workers, progress, desc))


# --- zone-gated mid-run failures --------------------------------------------------------------


def run_failure_replicate(task: Task) -> dict[str, Any]:
    """One replicate in which up to ``k`` active robots fail at or after ``at_s``, each at the first
    hop it makes with its centre inside ``zone_cm = (lo, hi)``: k core ``Fault(at_s, x_range_cm)``.
    """
    f = task.failure or {}
    at_s, (z_lo, z_hi), k = float(f["at_s"]), f["zone_cm"], int(f["k"])
    zone = Fault(at_s=at_s, x_range_cm=(float(z_lo), float(z_hi)))
    params = task.params.with_overrides({"faults": [*task.params.faults, *([zone] * k)]})
    res = run_replicate(params, seed_for(task.root_seed, task.config, task.rep))
    s = res.summary
    n_start = sum(1 for x in task.params.faults if x.present_at_start)
    track = res.fault_track[res.fault_track.fault >= n_start]
    first = track.groupby("fault").first()
    last = track.groupby("fault").last()
    deposits = res.deposits
    row = {**task.meta, "policy": task.params.policy, "config": task.config, "rep": task.rep}
    row.update(
        pellets_at_10min=s["pellets_at_10min"],
        pellets_at_30min=s["pellets_at_30min"],
        total_pellets=s["total_pellets"],
        acr_activations=s["acr_activations"],
        n_failed=len(first),
        failure_s=float(first.time_s.min()) if len(first) else math.nan,
        last_failure_s=float(first.time_s.max()) if len(first) else math.nan,
        failure_x_cm=float(first.sort_values("time_s").x_cm.iloc[0]) if len(first) else math.nan,
        failed_exited=int((last.lanes == 0).sum()),
        end_s=task.params.duration_s,
        deposit_times=deposits.time_s.tolist(),
        deposit_pellets=deposits.pellets.tolist(),
    )
    return row


def run_failures(tasks: Sequence[Task], *, workers: int, progress: bool = True) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(runs, deposits): one row per run (labels, failure times, place, end) and the long deposit table."""
    rows = map_tasks(run_failure_replicate, tasks, workers, progress, "failure runs")
    runs = pd.DataFrame(rows)
    runs.insert(0, "run", np.arange(len(runs)))
    deposits = pd.DataFrame(
        {
            "run": np.repeat(runs.run.to_numpy(), runs.deposit_times.map(len).to_numpy()),
            "time_s": np.concatenate([np.asarray(t, float) for t in runs.deposit_times] or [np.empty(0)]),
            "pellets": np.concatenate([np.asarray(t, float) for t in runs.deposit_pellets] or [np.empty(0)]),
        }
    )
    return runs.drop(columns=["deposit_times", "deposit_pellets"]), deposits


# --- output ----------------------------------------------------------------------------------


def save_figure(fig: Figure, path: Path, *, dpi: int = 120) -> None:
    """Write ``fig`` to ``path`` and close it."""
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def out_dir(args: argparse.Namespace, study: str) -> Path:
    out = args.out or RESULTS / study
    out.mkdir(parents=True, exist_ok=True)
    return out


def write_provenance(out: Path, study: str, args: argparse.Namespace, base: Params, extra: Mapping[str, Any]) -> None:
    """provenance.json: package version, root seed, the seed rule, base parameters and the design."""
    doc = {
        "study": study,
        "package": "acr_des",
        "version": __version__,
        "source": source_revision(),
        "root_seed": args.seed,
        "seed_rule": "numpy SeedSequence(root_seed, spawn_key=(config, rep)); all policies of a config share it",
        "reps": args.reps,
        "base_params": base.to_dict(),
        "command": " ".join(["python", *[Path(sys.argv[0]).name, *sys.argv[1:]]]),
        **extra,
    }
    (out / "provenance.json").write_text(json.dumps(doc, indent=2, default=str) + "\n")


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
