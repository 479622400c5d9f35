"""How well a score tells two kinds of contact apart: the AUC (Mann-Whitney), with a bootstrap over replicates.

The question is the contact map's: is R_c higher at contacts with the faulty body than at
contacts with active robots? The AUC is the probability that a random body contact scores
above a random active-robot contact (ties count one half): U / (n_pos n_neg), U the
Mann-Whitney statistic of the positives. 0.5 is no discrimination, 1 perfect, below 0.5 the
wrong way round. Contacts of one replicate are not independent (one map makes them), so the
interval resamples whole replicates (percentile bootstrap, no DeLong): the pooled AUC of a
resample is computed exactly from a matrix of per-replicate-pair counts, so a draw costs
O(replicates^2), not a re-ranking of every contact. Beside the pooled AUC, the within-replicate
AUC compares only pairs from the same replicate (sum of the per-replicate U over the sum of
the per-replicate n_pos n_neg): it is what a robot's decisions face inside one run, free of
differences between runs (a run with many body contacts and low R_c everywhere, say).
DataFrames in, DataFrames out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from acr_des.analysis._columns import check_columns
from acr_des.analysis.intervals import percentile_interval

COLUMNS = (
    "n_pos",
    "n_neg",
    "n_units",
    "mean_pos",
    "mean_neg",
    "auc",
    "auc_lo",
    "auc_hi",
    "auc_within",
    "auc_within_lo",
    "auc_within_hi",
)


def auc(positives: ArrayLike, negatives: ArrayLike) -> float:
    """Return the AUC of ``positives`` against ``negatives``: U / (n_pos n_neg), ties counted one half.

    Parameters
    ----------
    positives, negatives
        Scores of the two groups (finite numbers).

    Returns
    -------
    float
        The probability that a random positive scores above a random negative (plus half the
        probability of a tie); NaN if either group is empty.
    """
    pos, neg = np.asarray(positives, float).ravel(), np.sort(np.asarray(negatives, float).ravel())
    if not (np.isfinite(pos).all() and np.isfinite(neg).all()):
        raise ValueError("auc: scores must be finite (drop NaN scores first)")
    if len(pos) == 0 or len(neg) == 0:
        return math.nan
    return _u(pos, neg) / (len(pos) * len(neg))


def _u(pos: np.ndarray, sorted_neg: np.ndarray) -> float:
    """Mann-Whitney U of ``pos`` over ``sorted_neg``: pairs with pos > neg, plus half the ties."""
    below = np.searchsorted(sorted_neg, pos, side="left")
    at_or_below = np.searchsorted(sorted_neg, pos, side="right")
    return float(below.sum() + 0.5 * (at_or_below - below).sum())


def _pair_counts(pos: Sequence[np.ndarray], neg: Sequence[np.ndarray]) -> np.ndarray:
    """U[a, b]: the Mann-Whitney U of unit a's positives over unit b's negatives."""
    n = len(pos)
    u = np.zeros((n, n))
    for b in range(n):
        sneg = np.sort(neg[b])
        if len(sneg):
            for a in range(n):
                if len(pos[a]):
                    u[a, b] = _u(pos[a], sneg)
    return u


def _ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """Return num / den per draw; NaN where a draw has no pair (den = 0)."""
    out = np.full(len(num), np.nan)
    ok = den > 0
    out[ok] = num[ok] / den[ok]
    return out


def discrimination(
    df: pd.DataFrame,
    by: Sequence[str] = (),
    *,
    score: str = "r_c",
    label: str = "true_type",
    positive: str = "fault",
    negative: str = "robot",
    unit: str = "replicate",
    n_boot: int = 2000,
    seed: int = 0,
    level: float = 0.95,
) -> pd.DataFrame:
    """Return the pooled AUC of ``score`` at ``positive`` rows against ``negative`` rows, per group of ``by``.

    Rows whose ``label`` is neither class are ignored; a row of either class with a NaN
    score is an error (a policy without a map has nothing to discriminate with).

    Parameters
    ----------
    df
        One row per scored item (e.g. the contacts table, already filtered to the contacts
        of interest), with columns ``by``, ``unit``, ``label`` and ``score``.
    by
        Group columns (e.g. policy and a parameter level); one output row per group.
    score, label, positive, negative
        The score column and the class column with its two values.
    unit
        The resampling unit of the bootstrap (a replicate): units are drawn with replacement
        within a group, and the AUC of the pooled resample is one draw.
    n_boot, seed, level
        Bootstrap draws, the generator's seed and the interval's coverage.

    Returns
    -------
    pandas.DataFrame
        ``by`` plus ``n_pos``, ``n_neg`` (rows of each class), ``n_units``, ``mean_pos``,
        ``mean_neg`` (mean score per class), ``auc`` (pooled over every unit of the group) and
        ``auc_lo``, ``auc_hi`` (percentile bootstrap interval over units; NaN with one unit),
        ``auc_within`` (pairs from the same unit only) and its ``auc_within_lo``, ``auc_within_hi``.
    """
    keys = list(by)
    check_columns(df, [*keys, unit, label, score], "discrimination")
    if n_boot < 1:
        raise ValueError(f"discrimination: n_boot = {n_boot} must be >= 1")
    sel = df[df[label].isin([positive, negative])]
    if sel[score].isna().any():
        raise ValueError(f"discrimination: {int(sel[score].isna().sum())} row(s) of {positive!r}/{negative!r} "
                         f"have no {score} (NaN): drop them or the policy has no score")  # fmt: skip
    rng = np.random.default_rng(seed)
    rows = []
    groups = sel.groupby(keys, sort=True) if keys else [((), sel)]
    for gkey, g in groups:
        units = sorted(g[unit].unique())
        is_pos = (g[label] == positive).to_numpy()
        vals, u_of = g[score].to_numpy(float), g[unit].to_numpy()
        pos = [vals[is_pos & (u_of == k)] for k in units]
        neg = [vals[~is_pos & (u_of == k)] for k in units]
        n_pos, n_neg = np.array([len(x) for x in pos], float), np.array([len(x) for x in neg], float)
        u = _pair_counts(pos, neg)
        tot = n_pos.sum() * n_neg.sum()
        point = float(u.sum() / tot) if tot else math.nan
        diag, pairs_within = np.diag(u), n_pos * n_neg
        within = float(diag.sum() / pairs_within.sum()) if pairs_within.sum() else math.nan
        lo = hi = w_lo = w_hi = math.nan
        if len(units) > 1 and tot:
            w = rng.multinomial(len(units), np.full(len(units), 1.0 / len(units)), size=n_boot).astype(float)
            lo, hi = percentile_interval(_ratio(np.einsum("ka,ab,kb->k", w, u, w), (w @ n_pos) * (w @ n_neg)), level)
            w_lo, w_hi = percentile_interval(_ratio(w @ diag, w @ pairs_within), level)
        key = gkey if isinstance(gkey, tuple) else (gkey,)
        rows.append(
            {
                **dict(zip(keys, key, strict=True)),
                "n_pos": int(n_pos.sum()),
                "n_neg": int(n_neg.sum()),
                "n_units": len(units),
                "mean_pos": float(vals[is_pos].mean()) if is_pos.any() else math.nan,
                "mean_neg": float(vals[~is_pos].mean()) if (~is_pos).any() else math.nan,
                "auc": point,
                "auc_lo": lo,
                "auc_hi": hi,
                "auc_within": within,
                "auc_within_lo": w_lo,
                "auc_within_hi": w_hi,
            }
        )
    return pd.DataFrame(rows, columns=[*keys, *COLUMNS])
