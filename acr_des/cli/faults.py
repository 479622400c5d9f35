"""``--fault x_cm=30,theta_deg=90``: a faulty robot placed from the command line.

One ``--fault`` is one :class:`acr_des.Fault`, written as comma-separated ``field=value``
pairs with the same fields and meanings (``x_cm``, ``theta_deg``, ``robot``, ``at_s``,
``lane``, ``x_range_cm`` as ``lo:hi``, ``tunnel``). Repeat it for several; the ones given
replace the scenario's faults, and ``--fault none`` removes them all. The Fault type checks
the values, so a bad one fails with its one-line message.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from acr_des.errors import CliError
from acr_des.params import Fault
from acr_des.params.faults import CONVENTIONS, FAULT_KEYS
from acr_des.params.overrides import parse_value

EXAMPLE = "--fault x_cm=30,theta_deg=90"
__all__ = ["CONVENTIONS", "EXAMPLE", "fault_fields", "fault_overrides", "parse_fault"]


def fault_fields() -> list[str]:
    """Return the fields a ``--fault`` may set: those of :class:`acr_des.Fault`, in its order."""
    return list(FAULT_KEYS)


def parse_fault(text: str) -> dict[str, Any]:
    """Return one ``--fault`` value as the dict of a Fault (what a scenario file's ``[[faults]]`` holds)."""
    allowed = fault_fields()
    out: dict[str, Any] = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key or not value:
            raise CliError(f"--fault {text!r}: expected field=value pairs separated by commas, e.g. {EXAMPLE}")
        if key not in allowed:
            raise CliError(f"--fault {text!r}: unknown field {key!r}; allowed: {', '.join(allowed)}")
        if key in out:
            raise CliError(f"--fault {text!r}: {key} given twice")
        if key == "x_range_cm":
            lo, colon, hi = value.partition(":")
            if not colon:
                raise CliError(f"--fault {text!r}: x_range_cm is lo:hi in cm, e.g. x_range_cm=100:200")
            out[key] = [parse_value(lo.strip()), parse_value(hi.strip())]
        else:
            out[key] = parse_value(value)
    try:
        Fault(**out)  # the Fault's own checks, with its one-line message
    except (TypeError, ValueError) as e:
        raise CliError(f"--fault {text!r}: {e}") from None
    return out


def fault_overrides(items: Sequence[str]) -> dict[str, Any]:
    """``--fault`` values as a parameter override: ``{"faults": [...]}``, or ``{}`` when none was given."""
    if not items:
        return {}
    if [s.strip().lower() for s in items] == ["none"]:
        return {"faults": []}
    if any(s.strip().lower() == "none" for s in items):
        raise CliError("--fault none: removes every fault, so it cannot be combined with another --fault")
    return {"faults": [parse_fault(s) for s in items]}
