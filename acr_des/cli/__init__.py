"""The ``acr-des`` command line: argument parsing, one-line errors and exit codes, nothing else.

The top layer: it may import every other layer of the package (params, engine, sweep,
analysis, view), and none of them imports it. Its help formatter is shared with the studies
(``acr_des.help_format``, which imports only argparse). ``commands`` holds ``run``,
``scenarios``, ``params``, ``animate`` and the parser, ``sweep`` the ``sweep`` subcommand,
``compare`` the ``compare`` subcommand, ``faults`` the ``--fault`` option, ``options`` what the
subcommands share (so none imports another).

May import: ``numpy``, ``panel``, ``acr_des.params``, ``acr_des.policies``, ``acr_des.engines``,
``acr_des.experiment``, ``acr_des.sweep``, ``acr_des.analysis``, ``acr_des.view``,
``acr_des.app``, ``acr_des.errors``, ``acr_des.seeds``, ``acr_des.jsonio``,
``acr_des.provenance``, ``acr_des.help_format``, ``acr_des.version``, ``pandas``,
``acr_des.inputs`` (and the standard library).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from acr_des.cli.commands import build_params, make_parser

__all__ = ["build_params", "main", "make_parser"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``acr-des`` command: :func:`acr_des.cli.commands.main`, loaded here.

    Loading the commands takes a few seconds (pandas, the engine); a Ctrl-C meanwhile is the
    one line and exit 130 of a Ctrl-C later, not a traceback.
    """
    try:
        from acr_des.cli import commands
    except KeyboardInterrupt:
        print("acr-des: interrupted", file=sys.stderr)
        return 130
    return commands.main(argv)


def __getattr__(name: str) -> Any:
    # the other names above, loaded on first use
    if name in __all__:
        from acr_des.cli import commands

        return getattr(commands, name)
    raise AttributeError(f"module 'acr_des.cli' has no attribute {name!r}")
