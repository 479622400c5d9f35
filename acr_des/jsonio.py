"""Strict JSON in and out: NaN and infinity become ``null``, NumPy values become Python ones.

``json.dumps`` writes ``NaN`` and ``Infinity`` by default, which strict parsers (and JavaScript's
``JSON.parse``) reject. Every JSON file and line the package writes goes through :func:`dumps`.

May import: ``numpy`` (and the standard library).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np


def plain(v: Any) -> Any:
    """Return ``v`` as plain JSON values, recursively.

    NaN and infinite floats become None; NumPy scalars and arrays, mappings (keys as strings),
    tuples and sets, paths and objects with a ``to_dict`` method become the matching Python
    numbers, lists, dicts and strings.
    """
    if isinstance(v, float | np.floating):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, bool | np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.ndarray):
        return [plain(x) for x in v.tolist()]
    if isinstance(v, Mapping):
        return {str(k): plain(x) for k, x in v.items()}
    if isinstance(v, list | tuple | set | frozenset):
        return [plain(x) for x in v]
    if hasattr(v, "to_dict") and not isinstance(v, type):
        return plain(v.to_dict())
    if isinstance(v, Path):
        return str(v)
    return v


def dumps(obj: Any, **kwargs: Any) -> str:
    """``json.dumps`` that never writes NaN or Infinity (they become null) and knows NumPy values."""
    return json.dumps(plain(obj), allow_nan=False, **kwargs)


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON")


def loads_strict(text: str) -> Any:
    """``json.loads`` that rejects NaN, Infinity and -Infinity, as a strict parser does."""
    return json.loads(text, parse_constant=_reject_constant)


def write(path: Path, obj: Any, indent: int | None = 1) -> None:
    """Write ``obj`` as strict JSON to ``path`` atomically (a temporary name, then a rename)."""
    import os

    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(dumps(obj, indent=indent) + "\n")
    os.replace(tmp, path)
