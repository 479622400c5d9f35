"""One provenance record for everything acr_des writes: a run, a sweep, a study.

Every record has the same top-level keys (:data:`KEYS`), so a reader never has to know which
command wrote it:

``kind``
    what wrote it: ``"run"``, ``"sweep"`` or ``"study:<name>"``.
``package``, ``version``, ``source``
    the package, its version and the git revision it ran from (``+dirty`` with uncommitted
    changes to the package; ``None`` outside a git checkout, e.g. from a wheel).
``created_utc``
    when the record was made, ISO 8601 in UTC.
``python``, ``libraries``
    the Python version and the versions of the libraries that decide the numbers.
``command``
    the command line as a list (``sys.argv`` unless given).
``seed``, ``seed_rule``
    the root seed and how each replicate's seed derives from it.
``engine``
    the engine that ran the replicates (``"runs"`` or ``"hops"``, see
    :data:`acr_des.engines.ENGINES`): an execution option, not a parameter (both engines give
    the same tables), so it is in no parameter hash; ``None`` when the writer did not say.
``params``
    the (base) parameters, ``Params.to_dict()``.
``details``
    whatever else the writer records (a study's design, a sweep's rows, wall times).

The JSON is strict: NaN and infinities become ``null`` (:func:`to_json`), so any JSON parser
reads it.

May import: ``acr_des.jsonio``, ``acr_des.version`` (and the standard library).
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import subprocess
import sys
from collections.abc import Mapping, Sequence
from functools import lru_cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

from acr_des import jsonio
from acr_des.version import __version__

KEYS = (
    "kind",
    "package",
    "version",
    "source",
    "created_utc",
    "python",
    "libraries",
    "command",
    "seed",
    "seed_rule",
    "engine",
    "params",
    "details",
)
LIBRARIES = ("simpy", "numpy", "pandas", "scipy", "statsmodels")
PACKAGE_DIR = Path(__file__).resolve().parent


@lru_cache(maxsize=1)
def source_revision() -> str | None:
    """Return the git commit the package runs from (``+dirty`` with uncommitted changes to it), if known.

    The version number alone does not tell two states of a working tree apart; this does.
    None when the package is not in a git checkout or git is missing.
    """
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=PACKAGE_DIR, capture_output=True, text=True, timeout=5)
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", "."],
            cwd=PACKAGE_DIR,
            capture_output=True,
            text=True,
            timeout=5,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return rev.stdout.strip()[:12] + ("+dirty" if dirty.stdout.strip() else "")


@lru_cache(maxsize=1)
def library_versions() -> dict[str, str | None]:
    """Installed versions of :data:`LIBRARIES` (None for one that is not installed)."""
    out: dict[str, str | None] = {}
    for name in LIBRARIES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def package_version() -> str:
    """Return the acr_des version number."""
    return __version__


def record(
    kind: str,
    *,
    params: Any,
    seed: Any,
    seed_rule: str,
    command: Sequence[str] | None = None,
    details: Mapping[str, Any] | None = None,
    engine: str | None = None,
) -> dict[str, Any]:
    """Return the provenance record (keys :data:`KEYS`, in that order) as plain JSON-ready values.

    ``params`` is a ``Params`` (or anything with ``to_dict()``) or a mapping; ``command`` defaults
    to ``sys.argv`` with the script's path as given; ``engine`` names the engine that ran it.
    """
    if hasattr(params, "to_dict"):
        params = params.to_dict()
    doc = {
        "kind": kind,
        "package": "acr_des",
        "version": package_version(),
        "source": source_revision(),
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "libraries": library_versions(),
        "command": list(sys.argv if command is None else command),
        "seed": seed,
        "seed_rule": seed_rule,
        "engine": engine,
        "params": params,
        "details": dict(details or {}),
    }
    return plain(doc)


def plain(v: Any) -> Any:
    """Return ``v`` as strict-JSON values (see :func:`acr_des.jsonio.plain`).

    NaN and infinities become None; NumPy values, tuples and objects with ``to_dict()`` become
    plain ones.
    """
    return jsonio.plain(v)


def to_json(v: Any, *, indent: int | None = 2) -> str:
    """Strict JSON of ``v`` (see :func:`plain`); ``json.loads`` with NaN rejected reads it back."""
    return jsonio.dumps(v, indent=indent)


def write(path: str | Path, doc: Mapping[str, Any]) -> Path:
    """Write ``doc`` as strict JSON to ``path``: a temporary file renamed into place."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(to_json(doc) + "\n")
    os.replace(tmp, path)
    return path
