"""Paired comparisons of two policies run under the same seeds (common random numbers).

Replicate ``rep`` of one configuration runs every policy under the same seed, so the
difference between two policies is best read replicate by replicate: the paired
differences cancel the environment noise both policies share. DataFrames in, DataFrames out.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
import pandas as pd
from scipy import stats

from acr_des.analysis._columns import check_columns
from acr_des.analysis.intervals import t_interval


def _pairs(
    df: pd.DataFrame, by: Sequence[str], policy: str, reference: str, value: str, pair: str, what: str
) -> pd.DataFrame:
    """Wide table ``by`` + ``pair`` + ``ref`` + ``pol``: one row per pair present under both policies."""
    keys = list(by)
    check_columns(df, [*keys, pair, "policy", value], what)
    a = df[df.policy == reference].set_index([*keys, pair])[value]
    b = df[df.policy == policy].set_index([*keys, pair])[value]
    for name, s in ((reference, a), (policy, b)):
        if s.index.has_duplicates:
            raise ValueError(f"{what}: policy {name!r} has more than one row per ({', '.join([*keys, pair])})")
    return pd.concat({"ref": a, "pol": b}, axis=1).dropna().reset_index()


def _key_dict(keys: Sequence[str], gkey: object) -> dict[str, object]:
    return dict(zip(keys, gkey if isinstance(gkey, tuple) else (gkey,), strict=True))


def paired_gain(
    df: pd.DataFrame,
    by: Sequence[str],
    *,
    policy: str,
    reference: str = "baseline",
    value: str = "pellets_at_30min",
    pair: str = "rep",
) -> pd.DataFrame:
    """Paired comparison of ``policy`` against ``reference`` per group (same group and ``pair`` = same seed).

    Parameters
    ----------
    df
        One row per replicate with columns ``by``, ``pair``, ``policy`` and ``value``.

    Returns
    -------
    DataFrame, one row per group: the ``by`` columns plus ``policy``, ``mean_ref``,
    ``mean_policy``, ``ratio`` (mean_policy / mean_ref; NaN if mean_ref = 0), ``diff`` (mean
    paired difference policy - reference), ``diff_lo``, ``diff_hi`` (its 95% t interval on the
    differences), ``n`` (pairs), ``p_value`` (paired t-test; NaN if every difference is equal),
    and ``verdict``: "helps" / "hurts" if the 95% interval excludes 0 on that side, else
    "no detectable difference".
    """
    keys = list(by)
    both = _pairs(df, keys, policy, reference, value, pair, "paired_gain")
    rows = []
    for gkey, g in both.groupby(keys, sort=True):
        d = (g.pol - g.ref).to_numpy(float)
        n = len(d)
        mean, lo, hi = t_interval(d)
        p = stats.ttest_1samp(d, 0.0).pvalue if n > 1 and d.std(ddof=1) > 0 else math.nan
        verdict = "helps" if lo > 0 else "hurts" if hi < 0 else "no detectable difference"
        mref = float(g.ref.mean())
        row = _key_dict(keys, gkey)
        row.update(
            policy=policy,
            mean_ref=mref,
            mean_policy=float(g.pol.mean()),
            ratio=float(g.pol.mean()) / mref if mref > 0 else math.nan,
            diff=float(mean),
            diff_lo=float(lo),
            diff_hi=float(hi),
            n=n,
            p_value=float(p),
            verdict=verdict,
        )
        rows.append(row)
    return pd.DataFrame(rows)


def gains_over_baseline(
    df: pd.DataFrame, by: Sequence[str], policies: Iterable[str], *, value: str = "pellets_at_30min"
) -> pd.DataFrame:
    """:func:`paired_gain` of every policy but Baseline against Baseline, stacked (empty if none).

    Returns
    -------
    The columns of :func:`paired_gain`, one block of rows per policy in the order of ``policies``.
    """
    parts = [paired_gain(df, by, policy=p, value=value) for p in policies if p != "baseline"]
    return pd.concat(parts or [pd.DataFrame()], ignore_index=True)


def fieller_interval(ref: np.ndarray, pol: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """Fieller's interval for mean(pol) / mean(ref) from paired samples.

    It is the set of ratios R for which a paired t-test of ``pol - R * ref`` does not reject
    R at ``1 - level``: the roots of ``(m_p - R m_r)^2 = t^2 (v_p - 2 R c + R^2 v_r) / n``.
    Returns ``(nan, nan)`` when the reference mean is not clearly away from 0 (the set is
    then unbounded) or with fewer than 2 pairs.
    """
    r, p = np.asarray(ref, float), np.asarray(pol, float)
    n = len(r)
    if n < 2 or len(p) != n:
        return math.nan, math.nan
    q2 = stats.t.ppf((1 + level) / 2, n - 1) ** 2 / n
    cov = np.cov(p, r, ddof=1)
    v_p, v_r, c = float(cov[0, 0]), float(cov[1, 1]), float(cov[0, 1])
    m_p, m_r = float(p.mean()), float(r.mean())
    a = m_r**2 - q2 * v_r
    b = m_r * m_p - q2 * c
    cc = m_p**2 - q2 * v_p
    disc = b * b - a * cc
    if -1e-12 * max(b * b, abs(a * cc)) <= disc < 0:  # rounding of an exact 0 (no spread at all)
        disc = 0.0
    if a <= 0 or disc < 0:
        return math.nan, math.nan
    root = math.sqrt(disc)
    return (b - root) / a, (b + root) / a


def paired_ratio(
    df: pd.DataFrame,
    by: Sequence[str],
    *,
    policy: str,
    reference: str = "baseline",
    value: str = "total_pellets",
    pair: str = "rep",
    level: float = 0.95,
) -> pd.DataFrame:
    """Ratio of means mean(policy) / mean(reference) per group, with Fieller's paired interval.

    Unlike a bootstrap that resamples each policy on its own, the interval uses the
    covariance of the pairs (:func:`fieller_interval`), so the shared noise cancels.

    Returns
    -------
    DataFrame, one row per group: the ``by`` columns plus ``policy``, ``reference``, ``n``
    (pairs), ``mean_ref``, ``mean_policy``, ``ratio`` (NaN if mean_ref = 0), ``ci_low``,
    ``ci_high`` (NaN when the interval is unbounded) and ``ci`` (the level).
    """
    if not 0 < level < 1:
        raise ValueError(f"paired_ratio: level = {level!r} must be in (0, 1)")
    keys = list(by)
    both = _pairs(df, keys, policy, reference, value, pair, "paired_ratio")
    rows = []
    for gkey, g in both.groupby(keys, sort=True):
        ref, pol = g.ref.to_numpy(float), g.pol.to_numpy(float)
        lo, hi = fieller_interval(ref, pol, level)
        row = _key_dict(keys, gkey)
        row.update(
            policy=policy,
            reference=reference,
            n=len(g),
            mean_ref=float(ref.mean()),
            mean_policy=float(pol.mean()),
            ratio=float(pol.mean() / ref.mean()) if ref.mean() != 0 else math.nan,
            ci_low=lo,
            ci_high=hi,
            ci=level,
        )
        rows.append(row)
    return pd.DataFrame(rows)
