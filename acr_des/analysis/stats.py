"""Statistics of replicate results: the paper's ANOVA and what it implies.

Every function takes long (tidy) DataFrames and returns a DataFrame whose columns are
listed in its docstring, in the manner of pingouin. Nothing here imports the simulator:
the tables come from ``Result.deposits`` / ``Result.summary`` with a policy and a trial
column added by the caller. Paired comparisons (policies run under the same seeds) are in
:mod:`acr_des.analysis.paired`.

How the paper's one-way ANOVA is read (MODEL.md section 6): the groups are the trials of
one policy, the observations the pellets deposited in each time bin. With three trials of
30 minutes, 3-minute bins give 10 observations per trial, i.e. F(2, 27), the middle of the
14 to 32 residual degrees of freedom for which both reported pairs (F = 0.74, P = 0.49 and
F = 0.31, P = 0.74) round right.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats as sps

from acr_des.analysis._columns import check_columns
from acr_des.analysis.intervals import bootstrap_ratio_draws

PAPER_BIN_S = 180.0
"""Bin width (s) that reproduces the paper's degrees of freedom: 10 bins per 30-min trial, F(2, 27)."""

PAPER_ANOVA = {"baseline": (0.74, 0.49), "acr": (0.31, 0.74)}
"""The paper's within-policy one-way ANOVA: policy -> (F, P)."""


def pellets_per_bin(
    deposits: pd.DataFrame,
    trials: pd.DataFrame,
    bin_s: float,
    duration_s: float,
    by: Sequence[str] = ("policy", "trial"),
) -> pd.DataFrame:
    """Pellets deposited per time bin and trial, zeros included.

    Parameters
    ----------
    deposits
        One row per deposit with columns ``by`` + ``time_s`` + ``pellets``.
    trials
        One row per trial with the columns ``by``: trials that deposited nothing still get bins.
    bin_s
        Bin width (s). Bins are ``[k * bin_s, (k + 1) * bin_s)``; the last one is closed at
        ``duration_s``, which must be a whole number of bins.
    duration_s
        Length of a trial (s).

    Returns
    -------
    DataFrame with columns ``by`` + ``bin`` (0-based), ``t_start_s``, ``t_end_s``, ``pellets``.
    """
    by = list(by)
    check_columns(deposits, [*by, "time_s", "pellets"], "deposits")
    check_columns(trials, by, "trials")
    if not bin_s > 0 or not math.isfinite(bin_s):
        raise ValueError(f"bin_s = {bin_s!r} must be a positive number of seconds")
    n_bins = duration_s / bin_s
    if abs(n_bins - round(n_bins)) > 1e-9 or round(n_bins) < 1:
        raise ValueError(f"bin_s = {bin_s:g} s must divide the trial duration {duration_s:g} s into whole bins")
    n_bins = int(round(n_bins))
    keys = trials[by].drop_duplicates().reset_index(drop=True)
    grid = keys.merge(pd.DataFrame({"bin": np.arange(n_bins)}), how="cross")
    d = deposits.loc[(deposits.time_s >= 0) & (deposits.time_s <= duration_s), [*by, "time_s", "pellets"]].copy()
    d["bin"] = np.minimum((d.time_s // bin_s).astype(int), n_bins - 1)
    counts = d.groupby([*by, "bin"], as_index=False)["pellets"].sum()
    out = grid.merge(counts, on=[*by, "bin"], how="left")
    out["pellets"] = out["pellets"].fillna(0).astype(int)
    out["t_start_s"] = out["bin"] * bin_s
    out["t_end_s"] = (out["bin"] + 1) * bin_s
    return out[[*by, "bin", "t_start_s", "t_end_s", "pellets"]]


def cumulative_pellets(
    deposits: pd.DataFrame, trials: pd.DataFrame, times_s: Sequence[float], by: Sequence[str] = ("policy", "trial")
) -> pd.DataFrame:
    """Cumulative pellets of every trial on a common time grid (a step function sampled).

    Parameters
    ----------
    deposits
        One row per deposit with columns ``by`` + ``time_s`` + ``pellets``.
    trials
        One row per trial with the columns ``by``.
    times_s
        Grid of times (s) at which to read the cumulative count (deposits at or before t).

    Returns
    -------
    DataFrame with columns ``by`` + ``time_s``, ``pellets`` (cumulative count at ``time_s``).
    """
    by = list(by)
    check_columns(deposits, [*by, "time_s", "pellets"], "deposits")
    check_columns(trials, by, "trials")
    grid = np.asarray(times_s, dtype=float)
    rows = []
    groups = {k: g for k, g in deposits.groupby(by)}
    for key in trials[by].drop_duplicates().itertuples(index=False, name=None):
        g = groups.get(key if len(by) > 1 else key[0])
        if g is None:
            cum = np.zeros(len(grid), dtype=int)
        else:
            g = g.sort_values("time_s")
            csum = np.concatenate([[0], np.cumsum(g.pellets.to_numpy())])
            cum = csum[np.searchsorted(g.time_s.to_numpy(), grid, side="right")]
        part = pd.DataFrame({"time_s": grid, "pellets": cum})
        for c, v in zip(by, key, strict=True):
            part.insert(len(part.columns) - 2, c, v)
        rows.append(part)
    return pd.concat(rows, ignore_index=True)[[*by, "time_s", "pellets"]]


def _safe_name(name: str) -> str:
    return f"Q('{name}')"


def one_way_anova(df: pd.DataFrame, dv: str, between: str) -> pd.DataFrame:
    """One-way ANOVA of ``dv`` across the levels of ``between`` (statsmodels ``ols`` + ``anova_lm``).

    Returns
    -------
    One-row DataFrame with columns ``source`` (= ``between``), ``k`` (groups), ``n``
    (observations), ``ddof1``, ``ddof2``, ``ss_between``, ``ss_within``, ``F``, ``p``,
    ``np2`` (partial eta squared). ``F`` and ``p`` are NaN when every group is constant.
    """
    import statsmodels.formula.api as smf
    from statsmodels.stats.anova import anova_lm

    check_columns(df, [dv, between], "one_way_anova")
    data = df[[dv, between]].dropna()
    k = data[between].nunique()
    if k < 2:
        raise ValueError(f"one_way_anova: need at least 2 groups of {between!r}, got {k}")
    model = smf.ols(f"{_safe_name(dv)} ~ C({_safe_name(between)})", data=data).fit()
    table = anova_lm(model, typ=1)
    eff, res = table.iloc[0], table.loc["Residual"]
    ss_b, ss_w = float(eff["sum_sq"]), float(res["sum_sq"])
    degenerate = ss_w <= 1e-12 * max(1.0, ss_b)
    ms_b, ms_w, n0 = ss_b / eff["df"], ss_w / res["df"], len(data) / k
    icc = (ms_b - ms_w) / (ms_b + (n0 - 1) * ms_w) if ms_b + (n0 - 1) * ms_w > 0 else math.nan
    return pd.DataFrame(
        [
            {
                "source": between,
                "k": int(k),
                "n": len(data),
                "ddof1": int(eff["df"]),
                "ddof2": int(res["df"]),
                "ss_between": ss_b,
                "ss_within": ss_w,
                "F": math.nan if degenerate else float(eff["F"]),
                "p": math.nan if degenerate else float(eff["PR(>F)"]),
                "np2": ss_b / (ss_b + ss_w) if ss_b + ss_w > 0 else math.nan,
                "icc1": float(icc),
            }
        ]
    )


def f_oneway_p(values: np.ndarray) -> np.ndarray:
    """P-values of one-way ANOVAs of many small designs at once (vectorised ``scipy.stats.f_oneway``).

    ``values`` has shape (draws, groups, observations per group), a balanced design per draw.
    Returns one p per draw; NaN where every group is constant.
    """
    v = np.asarray(values, dtype=float)
    n_draw, k, m = v.shape
    gmean = v.mean(axis=2)
    grand = gmean.mean(axis=1, keepdims=True)
    ss_b = m * ((gmean - grand) ** 2).sum(axis=1)
    ss_w = ((v - gmean[:, :, None]) ** 2).sum(axis=(1, 2))
    df1, df2 = k - 1, k * (m - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = (ss_b / df1) / (ss_w / df2)
    p = sps.f.sf(f, df1, df2)
    p[ss_w <= 1e-12] = math.nan
    return p


def anova_p_draws(
    df: pd.DataFrame,
    dv: str,
    trial: str,
    bin_col: str = "bin",
    group_size: int = 3,
    n_draws: int = 1000,
    seed: int = 0,
) -> pd.DataFrame:
    """P-values of the paper's within-policy ANOVA over many random draws of ``group_size`` trials.

    Each draw picks ``group_size`` distinct trials at random from those in ``df`` and runs the
    one-way ANOVA of ``dv`` (one observation per ``bin_col`` level) across them. Trials that
    differ only by their seed make these p-values close to uniform on [0, 1].

    Returns
    -------
    DataFrame with columns ``draw``, ``trials`` (the chosen trial labels joined by ``,``), ``p``.
    """
    check_columns(df, [dv, trial, bin_col], "anova_p_draws")
    wide = df.pivot_table(index=trial, columns=bin_col, values=dv, aggfunc="sum")
    if wide.isna().any().any():
        raise ValueError("anova_p_draws: every trial needs a value in every bin")
    if len(wide) < group_size:
        raise ValueError(f"anova_p_draws: {len(wide)} trials cannot make draws of {group_size}")
    rng = np.random.default_rng(seed)
    idx = np.array([rng.choice(len(wide), size=group_size, replace=False) for _ in range(n_draws)])
    vals = wide.to_numpy(dtype=float)[idx]
    labels = np.asarray(wide.index)
    return pd.DataFrame(
        {
            "draw": np.arange(n_draws),
            "trials": [",".join(map(str, labels[i])) for i in idx],
            "p": f_oneway_p(vals),
        }
    )


def shuffle_trials(df: pd.DataFrame, dv: str, trial: str, within: str = "bin", seed: int = 0) -> pd.DataFrame:
    """Return a null control: ``df`` with ``dv`` permuted across trials within each level of ``within``.

    It keeps each bin's distribution (the time profile) and removes anything that makes one
    trial differ from another as a whole, so an ANOVA across trials of the result tests only
    chance. Returns a copy of ``df`` (same columns) with ``dv`` shuffled.
    """
    check_columns(df, [dv, trial, within], "shuffle_trials")
    rng = np.random.default_rng(seed)
    out = df.copy()
    for _, idx in out.groupby(within).groups.items():
        out.loc[idx, dv] = rng.permutation(out.loc[idx, dv].to_numpy())
    return out


def uniformity(p: pd.Series | np.ndarray, alpha: float = 0.05) -> pd.DataFrame:
    """How close p-values are to uniform on [0, 1].

    Returns
    -------
    One-row DataFrame with columns ``n`` (finite p-values), ``n_nan``, ``mean_p`` (0.5 if
    uniform), ``frac_below_alpha`` (alpha if uniform), ``binom_p`` (two-sided binomial test of
    that fraction against alpha), ``ks_stat`` and ``ks_p`` (Kolmogorov-Smirnov against U(0, 1)).
    ``binom_p`` and ``ks_p`` assume independent p-values: draws of :func:`anova_p_draws` that
    share trials are not, and their spread is then wider than these tests allow for.
    """
    p = np.asarray(p, dtype=float)
    fin = p[np.isfinite(p)]
    if len(fin) == 0:
        raise ValueError("uniformity: no finite p-values")
    below = int((fin < alpha).sum())
    ks = sps.kstest(fin, "uniform")
    return pd.DataFrame(
        [
            {
                "n": len(fin),
                "n_nan": int(len(p) - len(fin)),
                "mean_p": float(fin.mean()),
                "frac_below_alpha": below / len(fin),
                "binom_p": float(sps.binomtest(below, len(fin), alpha).pvalue),
                "ks_stat": float(ks.statistic),
                "ks_p": float(ks.pvalue),
            }
        ]
    )


def two_way_anova(df: pd.DataFrame, dv: str, a: str, b: str) -> pd.DataFrame:
    """Two-way ANOVA with interaction, ``dv ~ C(a) * C(b)``, type II sums of squares (statsmodels).

    Returns
    -------
    DataFrame with one row per term (``a``, ``b``, ``a:b``, ``Residual``) and columns
    ``source``, ``ss``, ``ddof``, ``F``, ``p``, ``np2`` (partial eta squared; NaN for Residual).
    """
    import statsmodels.formula.api as smf
    from statsmodels.stats.anova import anova_lm

    check_columns(df, [dv, a, b], "two_way_anova")
    data = df[[dv, a, b]].dropna()
    model = smf.ols(f"{_safe_name(dv)} ~ C({_safe_name(a)}) * C({_safe_name(b)})", data=data).fit()
    table = anova_lm(model, typ=2)
    names = {f"C({_safe_name(a)})": a, f"C({_safe_name(b)})": b, f"C({_safe_name(a)}):C({_safe_name(b)})": f"{a}:{b}"}
    ss_res = float(table.loc["Residual", "sum_sq"])
    out = pd.DataFrame(
        {
            "source": [names.get(i, i) for i in table.index],
            "ss": table["sum_sq"].to_numpy(float),
            "ddof": table["df"].to_numpy(float).round().astype(int),
            "F": table["F"].to_numpy(float),
            "p": table["PR(>F)"].to_numpy(float),
        }
    )
    out["np2"] = np.where(out.source == "Residual", math.nan, out.ss / (out.ss + ss_res))
    return out


def welch_ttest(df: pd.DataFrame, dv: str, group: str, a: str, b: str) -> pd.DataFrame:
    """Welch's t-test of ``dv`` between groups ``a`` and ``b`` of column ``group``, with effect sizes.

    Returns
    -------
    One-row DataFrame with columns ``a``, ``b``, ``n_a``, ``n_b``, ``mean_a``, ``mean_b``,
    ``sd_a``, ``sd_b``, ``T`` (positive when b > a), ``dof`` (Welch-Satterthwaite), ``p``
    (two-sided), ``cohen_d`` ((mean_b - mean_a) / pooled sd) and ``hedges_g`` (d with the
    small-sample correction).
    """
    check_columns(df, [dv, group], "welch_ttest")
    xa = df.loc[df[group] == a, dv].dropna().to_numpy(float)
    xb = df.loc[df[group] == b, dv].dropna().to_numpy(float)
    if len(xa) < 2 or len(xb) < 2:
        raise ValueError(f"welch_ttest: need at least 2 values per group, got {len(xa)} ({a}) and {len(xb)} ({b})")
    t = sps.ttest_ind(xb, xa, equal_var=False)
    va, vb = xa.var(ddof=1), xb.var(ddof=1)
    na, nb = len(xa), len(xb)
    dof = (va / na + vb / nb) ** 2 / ((va / na) ** 2 / (na - 1) + (vb / nb) ** 2 / (nb - 1))
    d = cohen_d(xa, xb)
    g = d * (1 - 3 / (4 * (na + nb) - 9))
    return pd.DataFrame(
        [
            {
                "a": a,
                "b": b,
                "n_a": na,
                "n_b": nb,
                "mean_a": xa.mean(),
                "mean_b": xb.mean(),
                "sd_a": math.sqrt(va),
                "sd_b": math.sqrt(vb),
                "T": float(t.statistic),
                "dof": float(dof),
                "p": float(t.pvalue),
                "cohen_d": d,
                "hedges_g": g,
            }
        ]
    )


def cohen_d(xa: np.ndarray, xb: np.ndarray) -> float:
    """(mean(xb) - mean(xa)) divided by the pooled standard deviation."""
    na, nb = len(xa), len(xb)
    pooled = math.sqrt(((na - 1) * np.var(xa, ddof=1) + (nb - 1) * np.var(xb, ddof=1)) / (na + nb - 2))
    return float((np.mean(xb) - np.mean(xa)) / pooled) if pooled > 0 else math.nan


def bootstrap_ratio(
    df: pd.DataFrame, dv: str, group: str, num: str, den: str, n_boot: int = 2000, ci: float = 0.95, seed: int = 0
) -> pd.DataFrame:
    """Ratio of group means mean(num) / mean(den) with a percentile bootstrap interval.

    Trials are resampled with replacement within each group, independently.

    Returns
    -------
    One-row DataFrame with columns ``num``, ``den``, ``n_num``, ``n_den``, ``ratio``,
    ``ci_low``, ``ci_high``, ``ci`` (the level), ``n_boot``. Resamples whose denominator mean
    is 0 are dropped from the interval.
    """
    check_columns(df, [dv, group], "bootstrap_ratio")
    xn = df.loc[df[group] == num, dv].dropna().to_numpy(float)
    xd = df.loc[df[group] == den, dv].dropna().to_numpy(float)
    if len(xn) == 0 or len(xd) == 0:
        raise ValueError(f"bootstrap_ratio: no values for {num!r} or {den!r} in column {group!r}")
    draws = bootstrap_ratio_draws(xn, xd, np.random.default_rng(seed), n_boot, paired=False)
    ok = ~np.isnan(draws)  # NaN: the resample's denominator mean is 0
    ratios = draws[ok]
    lo, hi = np.quantile(ratios, [(1 - ci) / 2, (1 + ci) / 2]) if len(ratios) else (math.nan, math.nan)
    return pd.DataFrame(
        [
            {
                "num": num,
                "den": den,
                "n_num": len(xn),
                "n_den": len(xd),
                "ratio": xn.mean() / xd.mean() if xd.mean() > 0 else math.nan,
                "ci_low": float(lo),
                "ci_high": float(hi),
                "ci": ci,
                "n_boot": int(ok.sum()),
            }
        ]
    )


def power_table(
    effect_size: float, alphas: Sequence[float] = (0.05,), powers: Sequence[float] = (0.8, 0.95)
) -> pd.DataFrame:
    """Trials per group a two-sided two-sample t-test needs to detect ``effect_size`` (Cohen's d).

    Uses ``statsmodels.stats.power.TTestIndPower`` with equal group sizes.

    Returns
    -------
    DataFrame with one row per (alpha, power) and columns ``effect_size``, ``alpha``,
    ``power``, ``n_per_group`` (the exact solution; NaN when even 2 per group suffice) and
    ``n_needed`` (rounded up, at least 2).
    """
    from statsmodels.stats.power import TTestIndPower

    d = abs(float(effect_size))
    if not math.isfinite(d) or d == 0:
        raise ValueError(f"power_table: effect_size = {effect_size!r} must be finite and non-zero")
    solver = TTestIndPower()
    rows = []
    for alpha in alphas:
        for power in powers:
            at_two = solver.power(effect_size=d, nobs1=2, alpha=alpha, ratio=1.0, alternative="two-sided")
            if at_two >= power:
                # 2 per group, the fewest a two-sample t-test takes, already suffice: there is no exact
                # solution to report (the solver's bracket starts at 2; asked, it warns and returns NaN)
                n, needed = math.nan, 2
            else:
                n = float(solver.solve_power(effect_size=d, alpha=alpha, power=power, ratio=1.0,
                                             alternative="two-sided"))  # fmt: skip
                if not math.isfinite(n):
                    raise ValueError(f"power_table: no sample size found for effect_size = {d:g}")
                needed = max(2, math.ceil(n))
            rows.append({"effect_size": d, "alpha": alpha, "power": power, "n_per_group": n, "n_needed": needed})
    return pd.DataFrame(rows)


def achieved_power(effect_size: float, n_per_group: int, alpha: float = 0.05) -> float:
    """Power of a two-sided two-sample t-test with ``n_per_group`` trials per group at ``effect_size``."""
    from statsmodels.stats.power import TTestIndPower

    return float(TTestIndPower().power(effect_size=abs(effect_size), nobs1=n_per_group, alpha=alpha, ratio=1.0))
