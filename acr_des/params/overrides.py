"""Parameter overrides written as text: ``--set key=value`` of the command line and the studies.

A value reads as TOML would read it (numbers, booleans, lists, tables), else as a string, the
same as in a scenario file; design files, ``--set`` and ``--fault`` share the rule.
"""

from __future__ import annotations

import tomllib
from collections.abc import Sequence
from typing import Any

from acr_des.errors import ParamError
from acr_des.inputs import loads_toml


def parse_value(text: str) -> Any:
    """Return a --set value as TOML would read it (numbers, booleans, lists, tables), else as a string."""
    try:
        return loads_toml(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:  # nested too deeply too: kept as text, refused by the field's check
        return text


def parse_sets(items: Sequence[str]) -> dict[str, Any]:
    """``["key=value", ...]`` (``--set``) as a dict of parameter overrides."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ParamError(f"--set {item!r}: expected key=value, e.g. --set reversal_probability=0.5")
        out[key.strip()] = parse_value(value.strip())
    return out
