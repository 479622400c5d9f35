"""Every table and summary of the identity corpus (tests/golden/corpus.py), column by column.

A refactor changes no result: each case's per-column hashes must equal the stored ones, under
both engines (``engine="hops"``, the reference the hashes were written with, and the free-run
engine ``"runs"``). A failure names the case, the engine, the table and the first column that
differs.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from acr_des.engine.model import ENGINES

sys.path.insert(0, str(Path(__file__).parent / "golden"))
import corpus  # noqa: E402

STORED = json.loads(corpus.GOLDEN.read_text())


def first_difference(got: dict[str, dict[str, str]], want: dict[str, dict[str, str]]) -> str | None:
    """Return 'table.column' of the first difference, or None when equal."""
    for table in sorted(set(got) | set(want)):
        if table not in got or table not in want:
            return f"{table} (table {'missing' if table not in got else 'new'})"
        g, w = got[table], want[table]
        for col in list(w) + [c for c in g if c not in w]:
            if g.get(col) != w.get(col):
                return f"{table}.{col}"
    return None


def test_first_difference_names_table_and_column() -> None:
    want = {"deposits": {"__rows__": "3", "time_s": "a", "robot": "b"}}
    assert first_difference({"deposits": {"__rows__": "3", "time_s": "a", "robot": "c"}}, want) == "deposits.robot"
    assert first_difference(want, want) is None
    assert first_difference({}, want) == "deposits (table missing)"


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("case", corpus.cases(), ids=corpus.key)
def test_corpus_case_unchanged(case: tuple[str, str, int], engine: str) -> None:
    if corpus.key(case) not in STORED:  # a new policy: its case exists, its hashes not yet
        pytest.fail(f"{corpus.key(case)}: no stored hashes; run python tests/golden/corpus.py --add")
    diff = first_difference(corpus.fingerprint(*case, engine=engine), STORED[corpus.key(case)])
    assert diff is None, f"{corpus.key(case)} (engine {engine!r}): first difference in {diff}"
