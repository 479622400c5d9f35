"""Recovery time after a robot failure, and its survival statistics. DataFrames in, DataFrames out.

Nothing here imports the simulator: the functions take the deposit series of many runs (a long
table) and the time each run's failure struck, and return tidy tables.

Definition (the one every study and test uses)
------------------------------------------------
Let ``t_f`` be the time of the (first) failure in a run and ``T`` the end of the run.

* The **pre-failure level** is the excavation rate over the ``pre_window_s`` before the failure:
  ``r0 = P(t_f - pre_window_s, t_f] / pre_window_s``, where ``P(a, b]`` is the number of pellets
  deposited at times in ``(a, b]``.
* The **smoothed rate** after the failure is the moving-window rate ``r(s) = P(s, s + window_s] /
  window_s`` of a window that starts at ``s >= t_f`` (it holds only post-failure deposits).
* The run has **recovered** at the earliest window start ``s >= t_f`` with ``s + window_s <= T`` and
  ``r(s) >= fraction * r0``. Its **recovery time** is ``s - t_f``; 0 means the first full window
  after the failure is already back to the level (the failure cost nothing measurable).
* If no such window exists before the end, the run is **censored** at ``T - window_s - t_f`` (the
  last window start that could be observed), with ``recovered = False``.
* A run with ``r0 = 0`` (nothing deposited just before the failure) or too short to observe one
  full window after it has no defined recovery time (``defined = False``); it is kept in the
  table but left out of the survival statistics.

The earliest such ``s`` is found exactly, not on a grid: ``P(s, s + w]`` only rises when the
window's right end reaches a deposit, i.e. at ``s = t_f`` or ``s = d_i - w`` for a deposit time
``d_i``; between those points it can only fall. So only those candidates need testing.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats
from statsmodels.duration.survfunc import SurvfuncRight, survdiff

_EPS = 1e-9


def _one_recovery(
    times: np.ndarray,
    pellets: np.ndarray,
    t_f: float,
    t_end: float,
    window_s: float,
    pre_window_s: float,
    fraction: float,
) -> tuple[float, float, float, bool, bool]:
    """(pre_rate per s, target count, recovery_s, recovered, defined) for one run; arrays sorted by time."""
    pre = float(pellets[(times > t_f - pre_window_s) & (times <= t_f)].sum())
    r0 = pre / pre_window_s
    target = fraction * r0 * window_s
    last_start = t_end - window_s
    if pre <= 0.0 or last_start < t_f:
        return r0, target, np.nan, False, False
    csum = np.concatenate(([0.0], np.cumsum(pellets)))

    def count(s: float) -> float:  # pellets deposited in (s, s + window_s]
        return float(
            csum[np.searchsorted(times, s + window_s, side="right")] - csum[np.searchsorted(times, s, "right")]
        )

    candidates = [t_f] + [d - window_s for d in times if t_f < d - window_s <= last_start]
    for s in candidates:
        if count(s) >= target - _EPS:
            return r0, target, s - t_f, True, True
    return r0, target, last_start - t_f, False, True


def recovery_times(
    deposits: pd.DataFrame,
    failures: pd.DataFrame,
    *,
    window_s: float = 300.0,
    pre_window_s: float = 300.0,
    fraction: float = 0.8,
    run: str = "run",
) -> pd.DataFrame:
    """Recovery time of every run (definition in the module docstring).

    Parameters
    ----------
    deposits
        Long table, one row per deposit: ``run`` (run id), ``time_s`` (s), ``pellets``.
    failures
        One row per run: ``run``, ``failure_s`` (time of the first failure, s; NaN if none
        struck), ``end_s`` (end of the run, s). Any further columns (policy, zone, ...) are
        carried into the result.
    window_s, pre_window_s, fraction
        Smoothing window after the failure, window of the pre-failure level (both s), and the
        share of the pre-failure level that counts as recovered.

    Returns
    -------
    DataFrame, one row per run of ``failures``, with its columns plus

    ============== ===================================================================
    pre_rate_min   pre-failure excavation rate r0 (pellets/min)
    target         pellets a post-failure window must hold to count as recovered
    recovery_s     recovery time (s), or the censoring time if not recovered
    recovered      True if recovery was observed (the event), False if censored
    defined        False if r0 = 0, no failure struck, or no full window fits after it
    ============== ===================================================================
    """
    for col in ("failure_s", "end_s"):
        if col not in failures.columns:
            raise ValueError(f"failures needs a {col!r} column")
    if not 0.0 < fraction <= 1.0 or window_s <= 0 or pre_window_s <= 0:
        raise ValueError("need 0 < fraction <= 1 and positive windows")
    groups = {k: g.sort_values("time_s") for k, g in deposits.groupby(run, sort=False)}
    rows = []
    empty = np.empty(0)
    for rec in failures.itertuples(index=False):
        key, t_f, t_end = getattr(rec, run), float(rec.failure_s), float(rec.end_s)
        g = groups.get(key)
        times = g.time_s.to_numpy(float) if g is not None else empty
        pel = g.pellets.to_numpy(float) if g is not None else empty
        if np.isnan(t_f):
            rows.append((np.nan, np.nan, np.nan, False, False))
        else:
            rows.append(_one_recovery(times, pel, t_f, t_end, window_s, pre_window_s, fraction))
    out = failures.reset_index(drop=True).copy()
    res = pd.DataFrame(rows, columns=["pre_rate_s", "target", "recovery_s", "recovered", "defined"])
    out["pre_rate_min"] = res.pre_rate_s * 60.0
    out["target"] = res.target
    out["recovery_s"] = res.recovery_s
    out["recovered"] = res.recovered.astype(bool)
    out["defined"] = res.defined.astype(bool)
    return out


def moving_rate(deposits: pd.DataFrame, *, window_s: float, t_end: float, step_s: float = 30.0) -> pd.DataFrame:
    """Trailing moving-window excavation rate of each run on a time grid (for figures).

    ``deposits`` has ``run``, ``time_s``, ``pellets``. Returns ``run``, ``time_s`` (window end, s)
    and ``rate_min`` (pellets/min over ``(time_s - window_s, time_s]``).
    """
    grid = np.arange(window_s, t_end + 1e-9, step_s)
    parts = []
    for key, g in deposits.groupby("run", sort=False):
        g = g.sort_values("time_s")
        csum = np.concatenate(([0.0], np.cumsum(g.pellets.to_numpy(float))))
        t = g.time_s.to_numpy(float)
        n = csum[np.searchsorted(t, grid, "right")] - csum[np.searchsorted(t, grid - window_s, "right")]
        parts.append(pd.DataFrame({"run": key, "time_s": grid, "rate_min": n / window_s * 60.0}))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=["run", "time_s", "rate_min"])


def _km_curve(durations: np.ndarray, events: np.ndarray) -> pd.DataFrame:
    """One group's Kaplan-Meier curve on every observed time and t = 0 (statsmodels' estimate).

    statsmodels gives the survival and its Greenwood standard error at the event times only; the
    table keeps every observed time (events and censorings) and t = 0, where the curve holds its
    last step, so that the at-risk counts of censored times stay visible.
    """
    times = np.unique(np.concatenate(([0.0], durations)))
    surv, se = np.ones(len(times)), np.zeros(len(times))
    if events.any():
        sf = SurvfuncRight(durations, events.astype(float))
        step = np.searchsorted(sf.surv_times, times, side="right") - 1  # the last event time <= t
        hit = step >= 0
        surv[hit], se[hit] = sf.surv_prob[step[hit]], sf.surv_prob_se[step[hit]]
    # the pointwise 95% band on log(-log S) (the "exponential Greenwood" band): it stays inside
    # [0, 1]; where S is 1 (nothing recovered yet) or 0 the band is that point
    z = float(stats.norm.ppf(0.975))
    with np.errstate(divide="ignore", invalid="ignore"):
        half = z * (se / surv) / np.abs(np.log(surv))
    inner = (surv > 0.0) & (surv < 1.0)
    lower = np.where(inner, surv ** np.exp(half), surv)
    upper = np.where(inner, surv ** np.exp(-half), surv)
    at_risk = len(durations) - np.searchsorted(np.sort(durations), times, side="left")
    return pd.DataFrame({"time_s": times, "survival": surv, "ci_lower": lower, "ci_upper": upper, "at_risk": at_risk})


def kaplan_meier(
    df: pd.DataFrame, group: str | Sequence[str], *, duration: str = "recovery_s", event: str = "recovered"
) -> pd.DataFrame:
    """Kaplan-Meier estimate of P(not yet recovered at t) per group (statsmodels), with 95% CI.

    Rows with ``defined == False`` (when that column exists) are dropped.

    Returns
    -------
    DataFrame with the group columns plus ``time_s`` (0 and every observed time), ``survival``
    (share not yet recovered), ``ci_lower``, ``ci_upper`` (pointwise 95% exponential Greenwood
    band), ``at_risk``, ``n`` (runs in the group) and ``median_s`` (median recovery time: the
    first time the curve is at or below 0.5; inf if it stays above).
    """
    keys = [group] if isinstance(group, str) else list(group)
    d = df[df["defined"]] if "defined" in df.columns else df
    parts = []
    for gkey, g in d.groupby(keys, sort=True):
        part = _km_curve(g[duration].to_numpy(float), g[event].to_numpy(bool))
        for k, v in zip(keys, gkey if isinstance(gkey, tuple) else (gkey,), strict=True):
            part.insert(0, k, v)
        part["n"] = len(g)
        # S is a ratio of counts: a step at exactly one half must count as reached, whatever the
        # rounding of the product that gave it
        below = part.time_s[part.survival <= 0.5 + 1e-12]
        part["median_s"] = float(below.iloc[0]) if len(below) else np.inf
        parts.append(part)
    return pd.concat(parts, ignore_index=True)


def logrank(
    df: pd.DataFrame,
    group: str,
    *,
    strata: Sequence[str] = (),
    duration: str = "recovery_s",
    event: str = "recovered",
) -> pd.DataFrame:
    """Log-rank test of equal recovery-time distributions across ``group`` (statsmodels), per stratum.

    Rows with ``defined == False`` are dropped. With two groups this is the two-sample test,
    with more the k-sample one (k - 1 degrees of freedom).

    Returns
    -------
    DataFrame, one row per stratum: the strata columns plus ``groups`` (the groups compared,
    joined by " vs "), ``n`` (runs), ``events`` (recoveries observed), ``statistic`` (chi-square),
    ``df`` (degrees of freedom) and ``p_value``.
    """
    d = df[df["defined"]] if "defined" in df.columns else df
    strata = list(strata)
    rows = []
    for skey, g in d.groupby(strata, sort=True) if strata else [((), d)]:
        levels = sorted(g[group].unique())
        row = dict(zip(strata, skey if isinstance(skey, tuple) else (skey,), strict=True))
        row.update(groups=" vs ".join(map(str, levels)), n=len(g), events=int(g[event].sum()))
        if len(levels) < 2:
            row.update(statistic=np.nan, df=0, p_value=np.nan)
            rows.append(row)
            continue
        try:
            chisq, p = survdiff(g[duration].to_numpy(float), g[event].to_numpy(float), g[group].to_numpy())
        except np.linalg.LinAlgError:  # no variance to test against (e.g. no recovery observed): no test
            chisq, p = np.nan, np.nan
        row.update(statistic=float(chisq), df=len(levels) - 1, p_value=float(p))
        rows.append(row)
    return pd.DataFrame(rows)
