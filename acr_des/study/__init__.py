"""What every study in ``studies/`` shares: options, sweeps, output folder, figures, Markdown, provenance.

A study script is thin: options -> :func:`run` (``acr_des.sweep.run``) -> ``acr_des.analysis``
-> ``acr_des.plots`` -> files under ``data/results/<study>/``. Every study runs its replicates
through ``sweep.run``, so every study can resume a killed run (``--resume``) and run on any
scheduler (``--scheduler``: processes, local, or a Dask address). Importing this package
selects matplotlib's Agg backend: studies only write files.

Layering: this package may import ``acr_des.analysis``, ``acr_des.plots``, the sweep layer
(``acr_des.sweep``, ``acr_des.sweep.design``), the parameters and scenarios, ``acr_des.provenance``,
``acr_des.seeds``, ``acr_des.help_format`` and ``acr_des.errors``; never ``acr_des.cli`` (the
command line sits above it), and no study imports another study (tests/test_study_layer.py
checks both).

Modules
-------
options     the common options, their checks and the one-line exit-2 error
folder      whose --out a folder is: a study creates or resumes only its own
runs        designs (configurations x policies) and their sweeps, the runs table
outputs     the output folder, reproducible PNGs, Markdown tables, the tables a replot reads
files       final files written whole or not at all (a temporary name, then a rename)
provenance  provenance.json of a study

May import: ``numpy``, ``pandas``, ``matplotlib``, ``acr_des.analysis``, ``acr_des.plots``,
``acr_des.sweep``, ``acr_des.params``, ``acr_des.engines``, ``acr_des.provenance``,
``acr_des.seeds``, ``acr_des.help_format``, ``acr_des.errors``, ``acr_des.inputs``,
``acr_des.policies`` (and the standard library).
"""

from __future__ import annotations

from acr_des.study.files import replaced, write_table, write_text
from acr_des.study.options import (
    RESULTS,
    add_common,
    check_common,
    fail,
    load_base,
    make_params,
    overrides_from,
    parse,
    parse_floats,
    parse_ints,
    parse_policies,
    parser,
    read_overrides,
    write_overrides,
)
from acr_des.study.outputs import PNG_METADATA, add_replot, markdown_table, out_dir, read_tables, save_figure
from acr_des.study.provenance import command, write_provenance
from acr_des.study.runs import CRN_RULE, SUMMARY_KEYS, design, run, summaries, sweep_into

__all__ = [
    "CRN_RULE",
    "PNG_METADATA",
    "RESULTS",
    "SUMMARY_KEYS",
    "add_common",
    "add_replot",
    "check_common",
    "command",
    "design",
    "fail",
    "load_base",
    "make_params",
    "markdown_table",
    "out_dir",
    "overrides_from",
    "parse",
    "parse_floats",
    "parse_ints",
    "parse_policies",
    "parser",
    "read_overrides",
    "read_tables",
    "replaced",
    "run",
    "save_figure",
    "summaries",
    "sweep_into",
    "write_overrides",
    "write_provenance",
    "write_table",
    "write_text",
]
