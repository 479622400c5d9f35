"""Files written whole or not at all: a study's final tables, summaries and figures.

A write that fails halfway (a full disk, a kill) leaves the file as it was, never a truncated
one that a replot or a reader would take for a result. Imports nothing of the study package, so
every module of it may use these.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pandas as pd


@contextmanager
def replaced(path: Path) -> Iterator[Path]:
    """Yield a temporary name beside ``path``; when the block ends without an error it replaces ``path``.

    A study's final files are written this way, so a write that fails halfway (a full disk, a
    kill) leaves the file as it was, never a truncated one that a replot or a reader would take
    for a result. The name carries the process id, so two writers never share a temporary file.
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_table(df: pd.DataFrame, path: Path) -> None:
    """Write ``df`` to ``path`` whole or not at all: Parquet for ``.parquet``, else CSV, without the index."""
    with replaced(path) as tmp:
        if path.suffix == ".parquet":
            df.to_parquet(tmp, index=False)
        else:
            df.to_csv(tmp, index=False)


def write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all (a Markdown summary, a JSON fit)."""
    with replaced(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
