"""Input checks shared by the analysis functions."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd


def check_columns(df: pd.DataFrame, cols: Sequence[str], what: str) -> None:
    """Raise ``ValueError`` naming the function (``what``) and every column of ``cols`` missing from ``df``."""
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise ValueError(f"{what}: missing column(s) {', '.join(missing)}; have {', '.join(map(str, df.columns))}")
