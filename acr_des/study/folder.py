"""A study's ``--out`` belongs to that study: it creates or resumes only its own folder.

A folder is study X's when its marker ``runs/.study`` (written when the study first claims it;
``runs/`` is not committed) or its ``provenance.json`` (kind ``study:X``, what every finished
study writes, so the committed ``data/results/<study>/`` folders need no marker) names X. A
study refuses, in one line and touching nothing, a folder of another study and a folder that
holds files but is no study's (a sweep's, a thesis's); a missing or empty folder it claims.
"""

from __future__ import annotations

import json
from pathlib import Path

MARKER = Path("runs") / ".study"
_KIND = "study:"


def owner(out: Path) -> str | None:
    """Return the study whose folder ``out`` is, None for a missing or empty folder, "" for a folder of no study."""
    if not out.is_dir() or not any(out.iterdir()):
        return None
    for path, key in ((out / MARKER, "study"), (out / "provenance.json", "kind")):
        try:
            found = json.loads(path.read_text(encoding="utf-8")).get(key)
        except (OSError, ValueError, AttributeError, RecursionError):  # missing, unreadable or not an object
            continue
        if isinstance(found, str) and key == "study":
            return found
        if isinstance(found, str) and found.startswith(_KIND):
            return found[len(_KIND) :]
    return ""


def problem(out: Path, study: str) -> str | None:
    """Return why ``out`` cannot be ``study``'s ``--out`` (one line), or None when it is missing, empty or its own."""
    found = owner(out)
    if found is None or found == study:
        return None
    if found:
        return (
            f"--out {str(out)!r} holds the results of the {found} study, not {study}'s: a study writes only into "
            "its own folder (choose another --out)"
        )
    first = sorted(e.name for e in out.iterdir())[0]
    return (
        f"--out {str(out)!r} holds files but no study's results (e.g. {first!r}): a study writes into a new or "
        f"empty folder, or its own (one with {MARKER.as_posix()} or a study provenance.json)"
    )


def mark(out: Path, study: str) -> None:
    """Create ``out`` if missing and mark it as ``study``'s (raise OSError if it cannot be); :func:`problem` first."""
    marker = out / MARKER
    marker.parent.mkdir(parents=True, exist_ok=True)
    if not marker.exists():
        marker.write_text(json.dumps({"study": study}) + "\n", encoding="utf-8")
