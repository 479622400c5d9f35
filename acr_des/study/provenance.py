"""A study's provenance.json: the record of :mod:`acr_des.provenance` with the study's options."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from acr_des import provenance
from acr_des.params import Params
from acr_des.study.options import RESULTS
from acr_des.study.runs import CRN_RULE


def _shown(path: Path) -> str:
    """Return a path as the provenance shows it: relative to the repository when inside it."""
    try:
        return path.resolve().relative_to(RESULTS.parent.parent).as_posix()
    except ValueError:
        return str(path)


def command(argv: Sequence[str] | None) -> list[str]:
    """Return the study's command line as a list: the script as given, then its arguments.

    Parameters
    ----------
    argv
        The arguments ``main`` was given (None: ``sys.argv[1:]``).
    """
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
    """Write ``out/provenance.json``: kind ``study:<study>``, the options and ``details`` under ``details``.

    Parameters
    ----------
    out
        The study's output folder.
    study
        The study's name.
    args
        The parsed options (callables such as a subcommand's function are left out).
    base
        The parameters the study started from.
    details
        What else the study records.
    argv
        The arguments ``main`` was given (None: ``sys.argv[1:]``).
    seed_rule
        How a replicate's seed follows from the root seed.
    """
    options = {k: v for k, v in vars(args).items() if not callable(v)}
    options["out"] = _shown(Path(args.out))
    doc = provenance.record(
        f"study:{study}",
        params=base,
        seed=args.seed,
        seed_rule=seed_rule,
        command=command(argv),
        details={"options": options, **details},
        engine=getattr(args, "engine", None),
    )
    provenance.write(out / "provenance.json", doc)
