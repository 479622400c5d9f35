"""A study's designs and sweeps: configurations x policies -> ``acr_des.sweep.run`` -> one row per replicate.

Seeds: a study's design lists configurations (its rows, policy aside); replicate ``rep`` of
configuration ``config`` runs under ``SeedSequence(root_seed, spawn_key=(config, rep))`` and every
policy of a configuration runs under the *same* seed (``sweep.run(..., seed_by=<the configuration's
columns>)``): Baseline, ACR and acr_share see the same environment noise (common random numbers,
see acr_des/core/rng.py), so policy differences can be paired.

The raw sweeps live under ``<out>/runs/<name>/`` (not committed). Without ``--resume`` a study
starts them afresh; with it, it continues what is on disk and runs only what is missing.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from acr_des import sweep
from acr_des.errors import AcrError
from acr_des.params import Params
from acr_des.study.options import fail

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


def design(
    configs: Sequence[tuple[Mapping[str, Any], Mapping[str, Any]]], policies: Iterable[str]
) -> tuple[pd.DataFrame, pd.DataFrame, list[str]]:
    """Return (sweep design, labels, seed_by) for ``configs`` times ``policies``.

    Rows run configuration by configuration, every policy of one after the other; the labels
    frame has the configuration's labels and ``config`` (its index) per row; ``seed_by`` names
    the override columns, so the sweep gives every policy of a configuration the same seeds and
    numbers the configurations as listed (``config`` is the seed group).

    Parameters
    ----------
    configs
        One (labels, parameter overrides) pair per configuration.
    policies
        The policies every configuration runs.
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


def sweep_into(
    folder: Path,
    base: Params,
    rows: pd.DataFrame,
    *,
    replicates: int,
    seed: int,
    seed_by: Sequence[str] | None,
    tables: Sequence[str] = (),
    workers: int = 1,
    scheduler: str = "processes",
    resume: bool = False,
    quiet: bool = True,
    engine: str = "runs",
) -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """Run ``rows`` x ``replicates`` through ``sweep.run`` into ``folder``; any failure exits 2 with one line.

    Parameters
    ----------
    folder
        The sweep's folder; without ``resume`` an earlier sweep there is discarded first (what it
        wrote, nothing else: a folder holding other files is refused).
    base
        The parameters every row overrides.
    rows
        The design, one row per configuration (and policy).
    replicates, seed, seed_by
        Replicates per row, the root seed and the seed-group columns (see ``sweep.run``).
    tables
        Per-replicate tables to load back (e.g. ``deposits``).
    workers, scheduler
        Where the replicates run; one worker on the process pool runs them in this process.
    resume
        Continue the sweep on disk instead of starting afresh.
    quiet
        No progress bar.
    engine
        The engine every replicate runs on (``sweep.run``'s; both give the same tables, and a
        resumed sweep may use another).

    Returns
    -------
    tuple
        (one summary row per replicate, sorted by row then replicate; the ``tables``).
    """
    if folder.is_symlink():  # a sweep would follow it out of --out (and its errors name no cause)
        target = os.readlink(folder)
        fail(f"{folder} is a symlink (to {target}): a study's sweep folder is a folder of its own: remove the link")
    try:
        if not resume:  # only what an earlier sweep wrote there: a file it did not write is refused, never deleted
            sweep.clear(folder)
        scheduler = "sequential" if workers == 1 and scheduler == "processes" else scheduler
        df = sweep.run(
            base,
            rows,
            replicates,
            root_seed=seed,
            seed_by=seed_by,
            tables=tables,
            scheduler=scheduler,
            workers=workers,
            out=folder,
            resume=resume,
            progress=not quiet,
            engine=engine,
        )
        tabs = {t: sweep.load(folder, table=t) for t in tables}
    except AcrError as e:
        fail(f"{e} (--resume needs the options of the run it continues)" if resume else str(e))
    except ImportError as e:  # the dask extra is missing
        fail(str(e))
    except OSError as e:  # a folder that cannot be written, a Dask scheduler that does not answer
        fail(f"{folder}: {e.strerror or e}" if e.filename else f"scheduler {scheduler}: {e}")
    errors = df[df.status != "ok"] if len(df) else df
    if len(errors):
        fail(f"{len(errors)} replicate(s) failed, first: {errors.error.iloc[0]}")
    return df, tabs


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
    """Run ``rows`` x replicates into ``<out>/runs/<name>`` with the study's common options.

    Parameters
    ----------
    name
        The sweep's name under ``<out>/runs``.
    base, rows, seed_by, tables
        As in :func:`sweep_into`.
    args
        The common options (``out``, ``replicates``, ``seed``, ``workers``, ``scheduler``,
        ``engine``, ``resume``, ``quiet``).
    replicates
        Replicates per row instead of ``--replicates``.

    Returns
    -------
    tuple
        As :func:`sweep_into`.
    """
    return sweep_into(
        Path(args.out) / "runs" / name,
        base,
        rows,
        replicates=args.replicates if replicates is None else replicates,
        seed=args.seed,
        seed_by=seed_by,
        tables=tables,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        quiet=args.quiet,
        engine=getattr(args, "engine", "runs"),
    )


def summaries(df: pd.DataFrame, labels: pd.DataFrame, keys: Sequence[str] = SUMMARY_KEYS) -> pd.DataFrame:
    """Return the study's runs table: labels, ``policy``, ``config``, ``rep`` and the summary ``keys``.

    Checks that the sweep seeded every row by its configuration (two configurations with the
    same parameters would share a seed group; the studies list each configuration once).

    Parameters
    ----------
    df
        The sweep's summary rows (from :func:`run`).
    labels
        The labels frame of :func:`design`.
    keys
        The summary columns to keep.
    """
    if "config" in labels and not (df.seed_group.to_numpy() == labels.config.iloc[df.row.to_numpy()].to_numpy()).all():
        fail("two configurations have the same parameters (give each value once)")
    lab = labels.drop(columns=["config"]).iloc[df.row.to_numpy()].reset_index(drop=True)
    out = lab.assign(policy=df.policy.to_numpy(), config=labels.config.iloc[df.row.to_numpy()].to_numpy())
    out["rep"] = df.replicate.to_numpy()
    for k in keys:
        out[k] = df[k].to_numpy()
    return out
