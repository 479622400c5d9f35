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
    parts.json                       the committed parts: SHA-256 and row count of each file, root seed,
                                     parameter hashes (the commit record; see acr_des.sweep.store)
    summary/part-<id>.parquet        one row per replicate (columns: see :func:`run`)
    tables/<name>/part-<id>.parquet  per-replicate tables when asked (``tables=("deposits", ...)``)
    quarantine/                      parts resume set aside (unlisted, changed, outside the design)

A part commits as a unit: its tables and its summary are written (each under a temporary name,
fsynced, renamed into place), then ``parts.json`` is replaced by a copy that lists them; until
that rename the part does not count. :func:`load` and :func:`report` read only listed parts
whose bytes match their hashes; ``resume=True`` moves anything else to ``quarantine/`` and
skips every (row, replicate) a verified part holds, so a sweep killed at any moment and
resumed ends with every replicate exactly once. A part being written when the sweep is
stopped is dropped and run again on resume. A replicate that raises, or runs past
``time_limit_s``, becomes a row with ``status = "error"`` and its message; the sweep goes on.

The package, in the order imports flow (nothing here imports the command line or a study)::

    plan.py       designs expanded into rows, each row's Params, hash and seed group; validate()
    design.py     design files (TOML grid, TOML [[rows]], CSV) read into a plan's inputs
    lock.py       one writer per folder (flock)
    store.py      the output folder: manifest, parts, resume, quarantine
    executors.py  sequential, process pool, Dask behind one seam
    timeout.py    a wall-clock limit on one replicate
    runner.py     tasks run in workers, the streaming loop, SIGTERM
    api.py        run, load, report, rerun, manifest

May import: ``numpy``, ``pandas``, ``pyarrow``, ``tqdm``, ``distributed``, ``acr_des.errors``,
``acr_des.params``, ``acr_des.engines``, ``acr_des.experiment``, ``acr_des.seeds``,
``acr_des.jsonio``, ``acr_des.provenance``, ``acr_des.version``, ``acr_des.inputs`` (and the standard library).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from acr_des.errors import SweepError, Terminated

if TYPE_CHECKING:
    from acr_des.sweep.api import load, manifest, report, rerun, run
    from acr_des.sweep.executors import check_scheduler, make_executor
    from acr_des.sweep.plan import (
        ID_COLUMNS,
        MAX_DESIGN_ROWS,
        TABLE_NAMES,
        Plan,
        count_design,
        expand_design,
        head_design,
        params_hash,
        row_params,
        seed_for,
        seed_groups,
        validate,
    )
    from acr_des.sweep.runner import stream
    from acr_des.sweep.store import MANIFEST, QUARANTINE, Folder, clear, open_folder, read_manifest

# Each name's module, imported on first use: the command line's --help and ``sweep.design``
# (which the command line and the studies read) load no simulator and no pandas through here.
_HOME = {
    **dict.fromkeys(("load", "manifest", "report", "rerun", "run"), "api"),
    **dict.fromkeys(("check_scheduler", "make_executor"), "executors"),
    **dict.fromkeys(
        (
            "ID_COLUMNS",
            "MAX_DESIGN_ROWS",
            "TABLE_NAMES",
            "Plan",
            "count_design",
            "expand_design",
            "head_design",
            "params_hash",
            "row_params",
            "seed_for",
            "seed_groups",
            "validate",
        ),
        "plan",
    ),
    "stream": "runner",
    **dict.fromkeys(("MANIFEST", "QUARANTINE", "Folder", "clear", "open_folder", "read_manifest"), "store"),
}


_MODULES = ("api", "design", "executors", "lock", "plan", "runner", "store", "timeout")


def __getattr__(name: str) -> Any:
    if name in _MODULES:  # ``sweep.runner`` works as it did when this file imported every module
        return importlib.import_module(f"acr_des.sweep.{name}")
    if name not in _HOME:
        raise AttributeError(f"module 'acr_des.sweep' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"acr_des.sweep.{_HOME[name]}"), name)
    globals()[name] = value  # later uses skip this function
    return value


__all__ = [
    "ID_COLUMNS",
    "MANIFEST",
    "MAX_DESIGN_ROWS",
    "QUARANTINE",
    "TABLE_NAMES",
    "Folder",
    "Plan",
    "SweepError",
    "Terminated",
    "check_scheduler",
    "clear",
    "count_design",
    "expand_design",
    "head_design",
    "load",
    "make_executor",
    "manifest",
    "open_folder",
    "params_hash",
    "read_manifest",
    "report",
    "rerun",
    "row_params",
    "run",
    "seed_for",
    "seed_groups",
    "stream",
    "validate",
]
