"""What the subcommands share: the parameters from --scenario, --policy, --set and --fault; --engine.

``commands``, ``compare`` and ``sweep`` import it, and it imports none of them, so the
subcommands need no import of each other.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import TYPE_CHECKING

from acr_des.cli.faults import CONVENTIONS as FAULT_CONVENTIONS
from acr_des.cli.faults import EXAMPLE as FAULT_EXAMPLE
from acr_des.cli.faults import fault_overrides
from acr_des.engines import check_engine
from acr_des.errors import CliError
from acr_des.params.overrides import parse_sets

if TYPE_CHECKING:
    from acr_des.params import Params


def build_params(scenario: str, policy: str | None, sets: Sequence[str], faults: Sequence[str] = ()) -> Params:
    """Return the scenario's Params with ``policy`` (when given), ``--set KEY=VALUE`` and ``--fault`` applied.

    ``--fault`` (see :mod:`acr_des.cli.faults`) replaces the scenario's faults; a ``--set faults=...``
    given too is refused, as the two would say different things.
    """
    from acr_des.sweep.design import resolve_scenario  # pandas: not for --help

    p = resolve_scenario(scenario)
    overrides = parse_sets(sets)
    placed = fault_overrides(faults)
    if placed and "faults" in overrides:
        raise CliError("--fault and --set faults=...: give the faults one way")
    overrides.update(placed)
    if policy is not None:
        overrides["policy"] = policy
    return p.with_overrides(overrides) if overrides else p


def engine_option(a: argparse.Namespace) -> str:
    """Return ``--engine`` checked (a one-line ParamError naming ``--engine`` otherwise)."""
    return check_engine(a.engine, "--engine")


def add_fault_option(sp: argparse.ArgumentParser) -> None:
    """Add the repeatable ``--fault FIELD=VALUE,...`` option (a faulty robot, as :class:`acr_des.Fault`)."""
    sp.add_argument(
        "--fault",
        action="append",
        default=[],
        metavar="FIELD=VALUE,...",
        help=f"a faulty robot, fields as acr_des.Fault (e.g. {FAULT_EXAMPLE}; {FAULT_CONVENTIONS}); "
        "repeatable; replaces the scenario's faults; 'none' for no fault",
    )
