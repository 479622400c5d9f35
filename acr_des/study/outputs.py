"""A study's files: its output folder, figures written reproducibly, Markdown tables.

Importing this module selects matplotlib's Agg backend: studies only write files.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only; before anything imports pyplot
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from acr_des.study.options import fail  # noqa: E402

# matplotlib writes its version into PNG metadata; without it a figure's bytes depend only on its pixels
PNG_METADATA: dict[str, str | None] = {"Software": None}


def save_figure(fig: Figure, path: Path, *, dpi: int = 120) -> None:
    """Write ``fig`` to ``path`` reproducibly (no software stamp in the file) and close it.

    Parameters
    ----------
    fig
        The figure.
    path
        The PNG to write.
    dpi
        Resolution.
    """
    fig.savefig(path, dpi=dpi, metadata=PNG_METADATA)
    plt.close(fig)


def out_dir(args: argparse.Namespace) -> Path:
    """Return the output folder ``args.out``, made if missing (exit 2 if it cannot be).

    Parameters
    ----------
    args
        The parsed options.
    """
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        fail(f"--out {str(args.out)!r}: {e.strerror or e}")
    return Path(args.out)


def markdown_table(df: pd.DataFrame, floatfmt: str = ".3g") -> str:
    """Return ``df`` as a GitHub Markdown table (without the optional tabulate dependency).

    Parameters
    ----------
    df
        The table.
    floatfmt
        Format of float cells (``nan`` stays ``nan``).
    """
    cols = list(df.columns)

    def fmt(v: Any) -> str:
        if isinstance(v, (float, np.floating)):
            return "nan" if np.isnan(v) else format(float(v), floatfmt)
        return str(v)

    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join(lines)
