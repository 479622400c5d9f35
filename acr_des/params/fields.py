"""Field metadata: each parameter's unit, allowed range, meaning and source, and the checks that read it.

A parameter is a dataclass field made with :func:`_p` (a number with a range), :func:`_choice`
(one of a few strings) or :func:`_opaque` (a table or a list, its allowed values in words).
Validation (:func:`_check_fields`) and the documentation (:func:`field_row`, read by
``describe_fields`` and the generated table in docs/model.md) use the same metadata, so the
checks and the documentation cannot drift apart. This module imports nothing of acr_des but
:mod:`acr_des.errors`.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Iterable, Mapping
from dataclasses import field, fields
from typing import Any

import numpy as np

from acr_des.errors import ParamError, ParamTypeError, brief

# where a parameter's value comes from: the paper's text, the calibration's fit
# (docs/calibration.md), or our own judgement (a physical estimate or a modelling choice)
SOURCES = ("paper", "calibrated", "judgement")


def _p(
    default: Any,
    unit: str,
    lo: float | None,
    hi: float | None,
    doc: str,
    *,
    source: str,
    open_lo: bool = False,
    optional: bool = False,
    unitless: bool = False,
) -> Any:
    """Return a dataclass field with its unit, allowed range [lo, hi] (or (lo, hi] if open_lo), meaning, source.

    A field whose default is None, or that is ``optional``, also takes None (its meaning says what None is).
    ``unitless`` marks a count or weight outside [0, 1] that has no unit on purpose (tests/test_params.py
    reads it: every other number has a unit or is a fraction in [0, 1]).
    """
    assert source in SOURCES, source
    assert not (unitless and unit), "a unitless parameter has no unit"
    meta = {"unit": unit, "lo": lo, "hi": hi, "open_lo": open_lo, "doc": doc, "source": source}
    if optional:
        meta["optional"] = True
    if unitless:
        meta["unitless"] = True
    return field(default=default, metadata=meta)


def _choice(default: str, choices: tuple[str, ...], doc: str, *, source: str) -> Any:
    """Return a string field that must be one of ``choices``."""
    assert source in SOURCES and default in choices, (source, default)
    return field(default=default, metadata={"choices": choices, "doc": doc, "source": source})


def _opaque(doc: str, *, source: str, allowed: str = "", unit: str = "", **kw: Any) -> Any:
    """Return a field without a numeric range (tables, lists): its meaning, source, allowed values in words."""
    assert source in SOURCES, source
    meta = {"doc": doc, "source": source}
    if allowed:
        meta["allowed"] = allowed
    if unit:
        meta["unit"] = unit
    return field(metadata=meta, **kw)


def _range_text(meta: Mapping[str, Any]) -> str:
    lo, hi = meta["lo"], meta["hi"]
    left = "(" if meta["open_lo"] else "["
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf)" if hi is None else f"{hi:g}]"
    return f"{left}{lo_s}, {hi_s}"


MAX_EXACT_INT = 2**53  # larger integers lose digits as floats (and 10**400 does not fit one at all)


def _is_number(v: Any) -> bool:
    """Return True if ``v`` is a real number as Params takes it.

    That is an int or float, NumPy's included, not a bool, and an integer no larger than 2**53 in
    magnitude (checked before any conversion to float).
    """
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        return False
    return not isinstance(v, (int, np.integer)) or abs(int(v)) <= MAX_EXACT_INT


def _plain_number(v: Any) -> Any:
    """NumPy scalars as the Python int or float they hold (hashes, JSON and TOML need plain values)."""
    return v.item() if isinstance(v, (np.integer, np.floating, np.bool_)) else v


def _unit(meta: Mapping[str, Any]) -> str:
    return f" {meta['unit']}" if meta["unit"] else ""


def _check_fields(obj: Any, prefix: str = "") -> None:
    """Check every numeric field of a dataclass against the range in its metadata."""
    for f in fields(obj):
        meta = f.metadata
        if "choices" in meta:
            value = getattr(obj, f.name)
            if value not in meta["choices"]:
                allowed = ", ".join(meta["choices"])
                raise ParamError(f"{prefix}{f.name} = {brief(value)} is unknown: allowed {allowed} ({meta['doc']})")
            continue
        if "lo" not in meta:
            continue
        name, value = prefix + f.name, _plain_number(getattr(obj, f.name))
        if value is None and (f.default is None or meta.get("optional")):
            continue
        object.__setattr__(obj, f.name, value)  # np.int64(5) is stored as 5
        want_int = isinstance(f.default, int) and not isinstance(f.default, bool)
        if isinstance(f.default, bool):
            if not isinstance(value, bool):
                raise ParamError(f"{name} = {brief(value)} must be true or false ({meta['doc']})")
            continue
        ok_type = isinstance(value, int) if want_int else isinstance(value, (int, float))
        if isinstance(value, bool) or not ok_type:
            kind = "an integer" if want_int else "a number"
            raise ParamError(
                f"{name} = {brief(value)} must be {kind} in {_range_text(meta)}{_unit(meta)} ({meta['doc']})"
            )
        lo, hi = meta["lo"], meta["hi"]
        if isinstance(value, int) and abs(value) > MAX_EXACT_INT:  # before any float conversion
            raise ParamError(
                f"{name} = {brief(value)} is out of range: allowed {_range_text(meta)}{_unit(meta)} and at most "
                f"2**53 in magnitude ({meta['doc']})"
            )
        if not want_int and isinstance(value, int):  # 60 and 60.0 are one value: one hash, one JSON form
            value = float(value)
            object.__setattr__(obj, f.name, value)
        bad = not math.isfinite(value)
        bad |= lo is not None and (value <= lo if meta["open_lo"] else value < lo)
        bad |= hi is not None and value > hi
        if bad:
            raise ParamError(
                f"{name} = {value!r} is out of range: allowed {_range_text(meta)}{_unit(meta)} ({meta['doc']})"
            )


def _reject_unknown(d: Mapping[Any, Any], known: Iterable[str], prefix: str) -> None:
    """Raise a one-line ParamError for the first key of ``d`` not in ``known`` (with the closest name)."""
    known = set(known)
    for key in d:
        if not isinstance(key, str):
            raise ParamTypeError(
                f"{prefix.rstrip('.') or 'parameters'}: {brief(key)} is not a parameter name "
                "(names are strings, dotted for groups: 'contact_map.decay'; acr-des params lists them all)"
            )
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f"; did you mean {prefix}{close[0]}?" if close else ""
            raise ParamError(f"unknown parameter {brief(prefix + key)}{hint} (acr-des params lists them all)")


def field_row(f: dataclasses.Field[Any], prefix: str = "") -> tuple[str, Any, str, str, str, str]:
    """(dotted name, default, unit, allowed range, meaning, source) of one parameter field."""
    m = f.metadata
    default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc,operator]
    if "choices" in m:
        rng = " | ".join(m["choices"])
    elif "allowed" in m:
        rng = m["allowed"]
    else:
        rng = _range_text(m) if "lo" in m and m["lo"] is not None or m.get("hi") is not None else ""
    return (prefix + f.name, default, m.get("unit", ""), rng, m.get("doc", ""), m["source"])
