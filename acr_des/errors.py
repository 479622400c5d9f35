"""Every error type acr_des raises for bad input, in one place.

Each is a :class:`ValueError` whose message is one line naming the field, file or option and
what is allowed; the command line and the studies print it and exit with status 2.
"""

from __future__ import annotations

from typing import Any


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


def brief(v: Any, limit: int = 60) -> str:
    """Return ``repr(v)`` cut to about ``limit`` characters on one line, for a one-line error message.

    The one short repr of the package: every message that quotes a value the user gave uses it,
    so a 400-digit integer or a long table cannot flood a line.

    A repr that fails (an integer past Python's 4300-digit limit, a broken ``__repr__``) is named
    by its type instead.
    """
    try:
        text = repr(v)
    except Exception:  # noqa: BLE001 - whatever the value, the message stays one line
        return f"<a {type(v).__name__} too long to print>"
    text = " ".join(text.split())
    return text if len(text) <= limit else f"{text[: limit - 12]}...({len(text)} chars)"
