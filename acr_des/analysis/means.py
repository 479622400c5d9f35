"""Group means with t intervals, and where a curve of means peaks. DataFrames in, DataFrames out."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats

from acr_des.analysis._columns import check_columns


def mean_ci(df: pd.DataFrame, by: Sequence[str], value: str, *, sort: bool = False) -> pd.DataFrame:
    """Mean of ``value`` per group of ``by`` with a 95% t interval.

    Returns
    -------
    DataFrame, one row per group: the ``by`` columns plus ``mean``, ``sd`` (ddof 1; NaN for one
    replicate), ``n`` and ``ci``, the half-width ``t(0.975, n - 1) * sd / sqrt(n)`` (NaN for one
    replicate). Groups in order of appearance unless ``sort``.
    """
    check_columns(df, [*by, value], "mean_ci")
    g = df.groupby(list(by), sort=sort)[value]
    out = g.agg(mean="mean", sd="std", n="size").reset_index()
    out["ci"] = stats.t.ppf(0.975, (out.n - 1).clip(lower=1)) * out.sd / np.sqrt(out.n)
    return out


def group_means(
    df: pd.DataFrame, by: Sequence[str], metrics: Sequence[str], *, status: str | None = "status"
) -> pd.DataFrame:
    """Mean, sd and 95% t half-width of several metrics per group of ``by``.

    Parameters
    ----------
    df
        One row per replicate with columns ``by`` and ``metrics`` (and ``status`` when given:
        only rows whose status is "ok" enter the statistics; the others are counted).

    Returns
    -------
    DataFrame, one row per group (sorted) with at least one "ok" row: the ``by`` columns, ``n``
    (rows used), ``errors`` (rows of the group whose status is not "ok"; 0 without ``status``)
    and for every metric ``m``: ``m_mean``, ``m_sd`` (ddof 1) and ``m_ci`` (half-width
    ``t(0.975, n - 1) * sd / sqrt(n)``; NaN for one row).
    """
    keys = list(by)
    check_columns(df, [*keys, *metrics, *([status] if status else [])], "group_means")
    ok = df[df[status] == "ok"] if status else df
    errors = df[df[status] != "ok"].groupby(keys).size() if status else pd.Series(dtype=int)
    rows = []
    for key, g in ok.groupby(keys, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        row: dict[str, object] = dict(zip(keys, key, strict=True))
        row["n"] = len(g)
        row["errors"] = int(errors.get(key if len(keys) > 1 else key[0], 0))
        t = stats.t.ppf(0.975, len(g) - 1) if len(g) > 1 else math.nan
        for m in metrics:
            x = g[m].to_numpy(float)
            sd = float(np.std(x, ddof=1)) if len(x) > 1 else math.nan
            row[f"{m}_mean"] = float(x.mean())
            row[f"{m}_sd"] = sd
            row[f"{m}_ci"] = t * sd / math.sqrt(len(x))
        rows.append(row)
    return pd.DataFrame(rows)


def peaks(
    means: pd.DataFrame, by: Sequence[str] = ("policy", "fault"), *, x: str = "n_robots", value: str = "mean"
) -> pd.DataFrame:
    """Return, per group of ``by``, the ``x`` with the highest mean and the first clear drop.

    The first clear drop is the first ``x`` whose 95% interval lies wholly below the previous one's
    (one step more clearly lowers the output).

    Parameters
    ----------
    means
        One row per (group, ``x``) with ``value`` and ``ci`` (95% half-width), e.g. from :func:`mean_ci`.

    Returns
    -------
    DataFrame, one row per group in order of appearance: the ``by`` columns plus ``best_n`` (the
    ``x`` of the highest mean; the first on ties), ``best_mean`` and ``first_clear_drop_at``
    (that ``x``, or the string "none").
    """
    keys = list(by)
    check_columns(means, [*keys, x, value, "ci"], "peaks")
    rows = []
    for gkey, g in means.groupby(keys, sort=False):
        g = g.sort_values(x).reset_index(drop=True)
        best = g.loc[g[value].idxmax()]
        drop: object = "none"
        for i in range(1, len(g)):
            a, b = g.iloc[i - 1], g.iloc[i]
            if b[value] + b.ci < a[value] - a.ci:  # intervals apart: a real loss
                drop = int(b[x])
                break
        row: dict[str, object] = dict(zip(keys, gkey if isinstance(gkey, tuple) else (gkey,), strict=True))
        row.update(best_n=int(best[x]), best_mean=float(best[value]), first_clear_drop_at=drop)
        rows.append(row)
    return pd.DataFrame(rows)
