"""Keep the parameter table and the policy table in ``docs/model.md`` generated from the code.

``python -m acr_des.params.docgen`` rewrites the table between the markers ``<!-- params:start -->`` and
``<!-- params:end -->`` from :func:`acr_des.params.describe_fields`, and the one between
``<!-- policies:start -->`` and ``<!-- policies:end -->`` (where the file has them) from the policy
registry, a row per class; ``--check`` only compares and exits 1 when a committed table differs
(the test suite runs the check). So adding a policy or a parameter is rerunning this, not editing prose.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import fields
from pathlib import Path

from acr_des.params import describe_fields
from acr_des.policies import REGISTRY

PROG = "python -m acr_des.params.docgen"
START, END = "<!-- params:start -->", "<!-- params:end -->"
POLICIES_START, POLICIES_END = "<!-- policies:start -->", "<!-- policies:end -->"
DEFAULT_DOC = Path(__file__).resolve().parents[2] / "docs" / "model.md"


def _cell(v: object) -> str:
    text = f"{v:g}" if isinstance(v, float) else str(v)
    return text.replace("|", "\\|")


def params_table() -> str:
    """Return the Markdown table of every parameter: name, default, unit, allowed range, source, meaning."""
    lines = ["| parameter | default | unit | allowed | source | meaning |", "|---|---|---|---|---|---|"]
    for name, default, unit, rng, doc, source in describe_fields():
        cells = (_cell(default), _cell(unit), _cell(rng), source, _cell(doc))
        lines.append(f"| `{name}` | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def policies_table() -> str:
    """Return the Markdown table of every registered policy: name, map, knobs, its class docstring's first line."""
    lines = ["| policy | map | parameters | what it does |", "|---|---|---|---|"]
    for name, cls in REGISTRY.items():
        knobs = ", ".join(f"`policy.{f.name}`" for f in fields(cls.Config)) or "none"
        what = (cls.__doc__ or "").strip().splitlines()[0].replace("``", "`")  # reST literals as Markdown
        lines.append(f"| `{name}` | {'yes' if cls.uses_map else 'no'} | {knobs} | {_cell(what)} |")
    return "\n".join(lines)


def _replace_block(text: str, start: str, end: str, table: str) -> str:
    i, j = text.find(start), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"the markers {start} ... {end} are missing")
    return text[: i + len(start)] + "\n" + table + "\n" + text[j:]


def with_table(text: str) -> str:
    """``text`` with the parameter block replaced by :func:`params_table`, the policy block (if any) too."""
    text = _replace_block(text, START, END, params_table())
    if POLICIES_START in text:
        text = _replace_block(text, POLICIES_START, POLICIES_END, policies_table())
    return text


def main(argv: Sequence[str] | None = None) -> int:
    """Rewrite the parameter table in ``doc`` (default docs/model.md), or with ``--check`` only compare.

    Return the exit code: 0 when the table is (now) current, 1 when ``--check`` finds it out of date,
    2 when the file cannot be read or lacks the markers.
    """
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    ap.add_argument("doc", nargs="?", type=Path, default=DEFAULT_DOC, help="Markdown file (default: docs/model.md)")
    ap.add_argument("--check", action="store_true", help="compare only; exit 1 if the table is out of date")
    a = ap.parse_args(argv)
    try:
        text = a.doc.read_text()
        new = with_table(text)
    except (OSError, ValueError) as e:
        print(f"docgen: error: {a.doc}: {e}", file=sys.stderr)
        return 2
    if a.check:
        if new != text:
            print(f"docgen: {a.doc} parameter or policy table is out of date: run {PROG}", file=sys.stderr)
            return 1
        return 0
    if new != text:
        a.doc.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
