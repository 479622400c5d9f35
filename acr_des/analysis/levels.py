"""Compare one level of a condition with a reference level.

A swarm size against another, a failure rate against none, the per-robot output of a robot count
against the best one. DataFrames in, DataFrames out.

``welch_against`` compares independent samples (different seeds at each level); ``paired_against``
compares samples paired on a column (the same seed at every level, e.g. ``rep``); ``clear_drop_after_best``
is the rule "where clogging begins" read from a table of means with 95% half-widths.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats

from acr_des.analysis._columns import check_columns
from acr_des.analysis.intervals import t_interval, welch_interval
from acr_des.analysis.paired import _key_dict, fieller_interval


def _groups(df: pd.DataFrame, by: Sequence[str]) -> list[tuple[dict[str, object], pd.DataFrame]]:
    keys = list(by)
    if not keys:
        return [({}, df)]
    return [(_key_dict(keys, gkey), g) for gkey, g in df.groupby(keys, sort=True)]


def welch_against(
    df: pd.DataFrame, by: Sequence[str], x: str, value: str, reference: object, *, level: float = 0.95
) -> pd.DataFrame:
    """Compare the mean of ``value`` at every level of ``x`` with its mean at ``x == reference``.

    Per group of ``by``; independent samples (Welch's interval on the difference of means).

    Returns
    -------
    DataFrame, one row per (group, level of ``x``) in sorted order: the ``by`` columns, ``x``, ``n``,
    ``mean``, ``ci`` (the level's own t half-width, NaN for one value), ``reference`` (the reference
    level), ``mean_ref``, ``diff`` (mean - mean_ref), ``diff_lo``, ``diff_hi`` (Welch t interval with
    Welch-Satterthwaite degrees of freedom; NaN with fewer than 2 values on either side or no spread at
    all, and at the reference level itself), ``ratio`` (mean / mean_ref, NaN if mean_ref = 0) and
    ``verdict``: "above" / "below" if the interval excludes 0 on that side, else "no detectable
    difference" ("reference" at the reference level).
    """
    check_columns(df, [*by, x, value], "welch_against")
    q = (1 + level) / 2
    rows = []
    for key, g in _groups(df, by):
        ref = g.loc[g[x] == reference, value].to_numpy(float)
        if len(ref) == 0:
            raise ValueError(f"welch_against: no rows at {x} = {reference!r} in group {key}")
        m_r, v_r = ref.mean(), ref.var(ddof=1) if len(ref) > 1 else math.nan
        for lev, h in g.groupby(x, sort=True):
            y = h[value].to_numpy(float)
            n, m = len(y), float(y.mean())
            v = y.var(ddof=1) if n > 1 else math.nan
            ci = stats.t.ppf(q, n - 1) * math.sqrt(v / n) if n > 1 else math.nan
            lo = hi = math.nan
            if lev != reference and n > 1 and len(ref) > 1 and v / n + v_r / len(ref) > 0:  # no spread: NaN
                _, lo, hi = welch_interval(y, ref, level)
            if lev == reference:
                verdict = "reference"
            else:
                verdict = "above" if lo > 0 else "below" if hi < 0 else "no detectable difference"
            rows.append(
                {
                    **key,
                    x: lev,
                    "n": n,
                    "mean": m,
                    "ci": ci,
                    "reference": reference,
                    "mean_ref": float(m_r),
                    "diff": m - float(m_r),
                    "diff_lo": lo,
                    "diff_hi": hi,
                    "ratio": m / m_r if m_r != 0 else math.nan,
                    "verdict": verdict,
                }
            )
    return pd.DataFrame(rows)


def paired_against(
    df: pd.DataFrame,
    by: Sequence[str],
    x: str,
    value: str,
    reference: object,
    *,
    pair: str = "rep",
    level: float = 0.95,
) -> pd.DataFrame:
    """Compare ``value`` at every level of ``x`` but ``reference`` with ``reference``, paired on ``pair``.

    Per group of ``by``; ``pair`` identifies the same seed at every level (e.g. ``rep``).

    Returns
    -------
    DataFrame, one row per (group, level of ``x`` other than the reference) in sorted order: the ``by``
    columns, ``x``, ``n`` (pairs present at both levels), ``mean_ref``, ``mean``, ``ratio`` (mean /
    mean_ref; NaN if mean_ref = 0), ``ratio_lo``, ``ratio_hi`` (Fieller's paired interval,
    :func:`acr_des.analysis.paired.fieller_interval`; NaN when unbounded), ``loss`` (1 - ratio),
    ``diff`` (mean paired difference level - reference), ``diff_lo``, ``diff_hi`` (its t interval;
    NaN for fewer than 2 pairs) and ``verdict``: "loss" / "gain" if the difference interval excludes 0
    on that side, else "no detectable difference".
    """
    check_columns(df, [*by, x, value, pair], "paired_against")
    rows = []
    for key, g in _groups(df, by):
        ref = g[g[x] == reference].set_index(pair)[value]
        if ref.index.has_duplicates:
            raise ValueError(f"paired_against: more than one row per {pair} at {x} = {reference!r} in {key}")
        for lev, h in g[g[x] != reference].groupby(x, sort=True):
            cur = h.set_index(pair)[value]
            if cur.index.has_duplicates:
                raise ValueError(f"paired_against: more than one row per {pair} at {x} = {lev!r} in {key}")
            both = pd.concat({"ref": ref, "cur": cur}, axis=1).dropna()
            r, c = both.ref.to_numpy(float), both.cur.to_numpy(float)
            n = len(r)
            diff, lo, hi = t_interval(c - r, level)
            lo_r, hi_r = fieller_interval(r, c, level)
            m_r, m_c = float(r.mean()) if n else math.nan, float(c.mean()) if n else math.nan
            ratio = m_c / m_r if n and m_r != 0 else math.nan
            rows.append(
                {
                    **key,
                    x: lev,
                    "n": n,
                    "mean_ref": m_r,
                    "mean": m_c,
                    "ratio": ratio,
                    "ratio_lo": lo_r,
                    "ratio_hi": hi_r,
                    "loss": 1.0 - ratio,
                    "diff": diff,
                    "diff_lo": lo,
                    "diff_hi": hi,
                    "verdict": "loss" if hi < 0 else "gain" if lo > 0 else "no detectable difference",
                }
            )
    return pd.DataFrame(rows)


def clear_drop_after_best(
    means: pd.DataFrame, by: Sequence[str], *, x: str = "n_robots", value: str = "mean", ci: str = "ci"
) -> pd.DataFrame:
    """Find the best ``x`` per group and the first larger ``x`` clearly below it.

    Per group of ``by``: the ``x`` with the highest mean, and the first larger ``x`` whose 95% interval
    lies wholly below the best one's (from there on the curve is clearly lower than at its best).

    Returns
    -------
    DataFrame, one row per group (sorted): the ``by`` columns plus ``best_n`` (the ``x`` of the highest
    mean, the first on ties), ``best_mean`` and ``clear_drop_at`` (that ``x``, or the string "none").
    """
    check_columns(means, [*by, x, value, ci], "clear_drop_after_best")
    rows = []
    for key, g in _groups(means, by):
        g = g.sort_values(x).reset_index(drop=True)
        ys, hs = g[value].to_numpy(float), g[ci].to_numpy(float)  # NaN (one replicate): never clear
        i = int(np.argmax(ys))
        drop: object = "none"
        for j in range(i + 1, len(g)):
            if ys[j] + hs[j] < ys[i] - hs[i]:
                drop = g[x].iloc[j].item() if hasattr(g[x].iloc[j], "item") else g[x].iloc[j]
                break
        best = g[x].iloc[i]
        rows.append(
            {
                **key,
                "best_n": best.item() if hasattr(best, "item") else best,
                "best_mean": float(ys[i]),
                "clear_drop_at": drop,
            }  # fmt: skip
        )
    return pd.DataFrame(rows)
