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

from acr_des.study.files import replaced  # noqa: E402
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
    try:
        with replaced(path) as tmp:
            fig.savefig(tmp, dpi=dpi, metadata=PNG_METADATA, format=path.suffix.lstrip(".") or "png")
    finally:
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


REPLOT_HELP = "redraw the figures from the tables already under --out (written by an earlier run); run nothing"


def add_replot(ap: argparse.ArgumentParser) -> None:
    """Add ``--replot``: the study redraws its figures from its committed tables, through the code a run uses.

    Parameters
    ----------
    ap
        The study's parser.
    """
    ap.add_argument("--replot", action="store_true", help=REPLOT_HELP)


def read_tables(out: Path, *names: str) -> list[pd.DataFrame]:
    """Return the CSV tables ``names`` (without ``.csv``) under ``out``, for a replot (exit 2 if one is missing).

    Parameters
    ----------
    out
        The study's output folder.
    names
        The tables' names.
    """
    missing = [n for n in names if not (out / f"{n}.csv").is_file()]
    if missing:
        fail(f"--replot: {', '.join(f'{n}.csv' for n in missing)} not under --out {str(out)!r}; run the study first")
    return [pd.read_csv(out / f"{n}.csv") for n in names]
