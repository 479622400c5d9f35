"""One --help style for the command line and the studies, and the options they share.

Every option's default is shown, except a None default (the option's own help says what it
means), a flag's False and an empty list (a repeatable option given no times).

May import: the standard library only.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence


class DefaultsHelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """argparse help that shows every option's default, except None, a flag's False and an empty list."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.default is False or action.default == []:
            return action.help
        return super()._get_help_string(action)


class RawDefaultsHelpFormatter(argparse.RawDescriptionHelpFormatter, DefaultsHelpFormatter):
    """The same, with the description printed as written (a study's docstring)."""


def add_engine_option(parser: argparse.ArgumentParser, engines: Sequence[str]) -> None:
    """Add ``--engine`` with ``engines`` (the default first): how replicates run, not what they give."""
    parser.add_argument(
        "--engine",
        default=engines[0],
        metavar="{" + ",".join(engines) + "}",
        help="runs: one event per free run of cells (fast); hops: one event per cell (the reference); "
        "same tables either way",
    )
