"""Sensitivity: what each parameter's range of levels does to the output (one at a time), and Sobol indices."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from acr_des.analysis._columns import check_columns


def tornado_table(oat: pd.DataFrame, *, by: str = "parameter") -> pd.DataFrame:
    """Per parameter: the output at its lowest and highest level and the range over all its levels.

    Parameters
    ----------
    oat
        One row per (parameter, level) with ``by``, ``level``, ``default`` (the parameter's
        default level), ``mean`` (the output there) and ``ci`` (its 95% half-width), e.g. from
        :func:`acr_des.analysis.means.mean_ci` for one policy.

    Returns
    -------
    DataFrame, one row per parameter, largest ``span`` first (ties in order of appearance):
    ``parameter``, ``low_level``, ``low``, ``high_level``, ``high`` (level and output at either
    end), ``at_default`` (output at the default level; NaN if it was not run), ``min``, ``max``,
    ``span`` (max - min over all levels), ``ci_typical`` (median half-width) and ``low_ci``,
    ``high_ci``, ``at_default_ci`` (the 95% half-widths at either end and at the default).
    """
    check_columns(oat, [by, "level", "default", "mean", "ci"], "tornado_table")
    rows = []
    for name, g in oat.groupby(by, sort=False):
        g = g.sort_values("level")
        at_default = g.loc[g.level == g.default, "mean"]
        rows.append(
            {
                "parameter": name,
                "low_level": g.level.iloc[0],
                "low": g["mean"].iloc[0],
                "high_level": g.level.iloc[-1],
                "high": g["mean"].iloc[-1],
                "at_default": float(at_default.iloc[0]) if len(at_default) else math.nan,
                "min": g["mean"].min(),
                "max": g["mean"].max(),
                "span": g["mean"].max() - g["mean"].min(),
                "ci_typical": g.ci.median(),
                "low_ci": g.ci.iloc[0],
                "high_ci": g.ci.iloc[-1],
                "at_default_ci": float(g.loc[g.level == g.default, "ci"].iloc[0]) if len(at_default) else math.nan,
            }
        )
    return pd.DataFrame(rows).sort_values("span", ascending=False, kind="stable").reset_index(drop=True)


def _percentiles(boot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """2.5 and 97.5 % bootstrap percentiles per column, over the defined resamples; [0, 1] where none is."""
    lo, hi = np.full(boot.shape[1], 0.0), np.full(boot.shape[1], 1.0)
    for j in range(boot.shape[1]):
        x = boot[:, j][np.isfinite(boot[:, j])]
        if len(x):
            lo[j], hi[j] = np.percentile(x, [2.5, 97.5])
    return lo, hi


def sobol_stochastic(
    runs: pd.DataFrame,
    names: list[str],
    *,
    point: str = "point",
    value: str = "value",
    n_boot: int = 1000,
    seed: int = 0,
) -> tuple[pd.DataFrame, float]:
    """First-order and total Sobol indices of a stochastic model's mean output, from replicates per point.

    A stochastic model's output is ``Y = m(x) + e``: the mean response to the parameters plus
    replicate noise that no parameter explains. The indices here are those of ``m`` (the share of
    Var m(x) each parameter explains), estimated from the average of ``R`` replicates per point of
    a Saltelli design without second order, with the noise taken out (in the manner of Hart,
    Alexanderian and Gremaud 2017). The replicates of different points must run on independent
    seeds, so that the noise of two points is independent:

    * ``V_e`` = mean over the points of (within-point variance / R), the noise left in an average;
    * ``V_m`` = Var(average over A and B) - ``V_e``;
    * ``S1_i`` = mean(f_B (f_ABi - f_A)) / ``V_m`` (Saltelli 2010, f centred; independent noise adds nothing);
    * ``ST_i`` = (mean((f_A - f_ABi)^2) / 2 - ``V_e``) / ``V_m`` (Jansen; the noise would add ``V_e``).

    Intervals: percentile bootstrap (95%) over the base samples (each with its k + 2 points).
    Every index lies in [0, 1], so estimates and interval ends outside are cut to it (the raw
    estimates are kept in ``S1_raw``, ``ST_raw``); a cut interval end means the data cannot tell
    the index from that bound.

    Parameters
    ----------
    runs
        One row per replicate: ``point`` (the row of the design, in SALib's order: per base sample
        A, AB_1 ... AB_k, B) and ``value``.
    names
        The k parameters, in the design's column order.
    n_boot, seed
        Bootstrap resamples and their seed.

    Returns
    -------
    (indices, noise_share): one row per parameter (``parameter``, ``S1``, ``S1_lo``, ``S1_hi``,
    ``ST``, ``ST_lo``, ``ST_hi``, ``S1_raw``, ``ST_raw``), largest ``ST`` first; and the share of
    the averaged output's variance that is replicate noise (``V_e`` / Var).
    """
    check_columns(runs, [point, value], "sobol_stochastic")
    k = len(names)
    g = runs.groupby(point)[value]
    mean, var, reps = g.mean().sort_index(), g.var(ddof=1).sort_index(), g.size().sort_index()
    if (reps < 2).any():
        raise ValueError("sobol_stochastic: every point needs at least 2 replicates (the noise is estimated from them)")
    if len(mean) % (k + 2) or not (mean.index.to_numpy() == np.arange(len(mean))).all():
        raise ValueError(f"sobol_stochastic: points must be 0 .. N (k + 2) - 1 of a design with k = {k}")
    n = len(mean) // (k + 2)
    f = mean.to_numpy(float).reshape(n, k + 2)  # per base sample: A, AB_1 .. AB_k, B
    noise = (var / reps).to_numpy(float).reshape(n, k + 2)

    def estimate(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
        # centred on the mean of A and B: the first-order estimator's products then carry less noise
        c = f[rows] - f[rows][:, [0, k + 1]].mean()
        a, ab, b, e = c[:, 0], c[:, 1 : k + 1], c[:, k + 1], noise[rows].mean()
        total = np.var(np.concatenate([a, b]), ddof=1)
        v_m = total - e
        if not v_m > 0:  # no variance of the mean response left beside the noise: the indices are undefined
            return np.full(k, np.nan), np.full(k, np.nan), e, total
        s1 = (b[:, None] * (ab - a[:, None])).mean(axis=0) / v_m
        st = (0.5 * ((a[:, None] - ab) ** 2).mean(axis=0) - e) / v_m
        return s1, st, e, total

    s1, st, e, total = estimate(np.arange(n))
    rng = np.random.default_rng(seed)
    boot = [estimate(rng.integers(0, n, n)) for _ in range(n_boot)]
    s1_b, st_b = np.array([x[0] for x in boot]), np.array([x[1] for x in boot])
    # resamples without a defined index drop out; if none is left the data cannot tell it from 0 or 1
    lo1, hi1 = _percentiles(s1_b)
    lot, hit = _percentiles(st_b)
    out = pd.DataFrame(
        {
            "parameter": names,
            "S1": np.clip(s1, 0, 1),
            "S1_lo": np.clip(lo1, 0, 1),
            "S1_hi": np.clip(hi1, 0, 1),
            "ST": np.clip(st, 0, 1),
            "ST_lo": np.clip(lot, 0, 1),
            "ST_hi": np.clip(hit, 0, 1),
            "S1_raw": s1,
            "ST_raw": st,
        }
    )
    return out.sort_values("ST", ascending=False, kind="stable").reset_index(drop=True), float(e / total)
