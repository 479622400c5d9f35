"""Every error type acr_des raises for bad input, in one place.

Each is a :class:`ValueError` whose message is one line naming the field, file or option and
what is allowed; the command line and the studies print it and exit with status 2.
"""

from __future__ import annotations


class AcrError(ValueError):
    """Base of the user-input errors: print the message as one line, exit 2."""


class ParamError(AcrError):
    """A parameter or scenario is invalid; the message is one line naming the field."""


class ParamTypeError(ParamError, TypeError):
    """An argument of the Python API has the wrong type (``run_replicate({})``, ``with_overrides([...])``).

    A :class:`ParamError` (so the command line and ``except ParamError`` treat it alike) and a
    :class:`TypeError`; the message is one line naming the function and the argument.
    """


class CliError(AcrError):
    """A command-line option or design file is invalid."""


class SweepError(AcrError):
    """A sweep cannot start or go on as asked (bad design, an output folder that does not match)."""


class Terminated(KeyboardInterrupt):
    """The process was asked to stop (SIGTERM) during a sweep.

    Like Ctrl-C, it unwinds the sweep so that the replicates that finished are committed first;
    the command line exits 143.
    """
