"""The paper's experiment as data: what one experiment of 3 + 3 trials reports, and how far a simulated one lies.

The paper ran 3 Baseline and 3 ACR trials of 30 minutes (sec. 5-6) and reported, in numbers or
in words, the statistics of :data:`OBSERVED`. :func:`experiment_statistics` computes the same
statistics from one simulated experiment (six trials' tables), and :func:`distance` measures how
far they lie from the paper's: each difference in units of its ``scale`` (how finely the paper's
sentence pins the number), then the root of the sum of squares. The inference
(studies/infer.py, docs/calibration.md "Inference") fits parameters so that simulated
experiments land near the paper's, so the noise of 3 trials is in the fit, not averaged away.

Every sentence became a number this way (docs/calibration.md repeats it):

* "nearly twice as many pellets" at 30 minutes: the log of the ratio of mean pellets, observed
  log 1.9, scale log(2.1 / 1.9) (the headline's band, :mod:`acr_des.analysis.headline`);
* "similar excavation rates during the first 10 minutes": the early distance D of the mean
  curves (headline), observed 0, scale 0.2 (the headline's tolerance);
* "Baseline: one-way ANOVA F = 0.74; ACR: F = 0.31" with the paper's 180 s bins
  (:mod:`acr_des.analysis.stats`): each F, scale 1 (about the spread of F(2, 27) between
  trials that differ only by chance, so the paper's two values barely constrain anything);
* "pushed the faulty robot deeper" (Baseline) and "towards the home area" (ACR): the mean
  drift of the body over the 3 trials in body widths (20 cm), cut to [-1, 1], observed +1 and
  -1, scale 1 (no drift is one scale away, the opposite direction two);
* "less obstructive position in two of the three trials" (ACR; fewer lanes held at the end,
  or out of the tunnel, as studies/claims.py reads it): observed 2/3; "more obstructive final
  configurations across all trials" (Baseline): its share observed 0; "no total obstruction
  occurred" (ACR; no pellet in the last 10 minutes with the body in the tunnel): observed 0;
  each a share of 3 trials, scale 1/3 (one trial).

Layer: statistics on DataFrames; no simulator import.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats as sps

from acr_des.analysis._columns import check_columns
from acr_des.analysis.headline import EARLY_GRID_S, EARLY_TOLERANCE, RATIO_BAND, RATIO_TARGET, figures_from
from acr_des.analysis.stats import PAPER_ANOVA, PAPER_BIN_S, cumulative_pellets, pellets_per_bin

PAPER_TRIALS = 3  # trials per method (sec. 5)
POLICIES = ("baseline", "acr")
BODY_WIDTH_CM = 20.0  # "deeper", "toward home": one body width (studies/claims.py, DEEPER_MIN_CM)
OBSTRUCTED_WINDOW_S = 600.0  # "total obstruction": no pellet in the last 10 minutes, body in the tunnel
MAX_LOG_RATIO = math.log(10.0)  # a Baseline with no pellet at all counts as ten times fewer, not infinitely


@dataclass(frozen=True)
class Statistic:
    """One statistic of the paper's experiment: its observed value, its distance scale, and its sentence."""

    name: str
    observed: float
    scale: float
    sentence: str
    how: str


OBSERVED: tuple[Statistic, ...] = (
    Statistic(
        "log_ratio_30min",
        math.log(RATIO_TARGET),
        math.log(RATIO_BAND[1] / RATIO_TARGET),
        "nearly twice as many pellets as the baseline (30 min)",
        "log of mean ACR / mean Baseline pellets at 30 min; 1.9, band [1.7, 2.1]",
    ),
    Statistic(
        "early_distance",
        0.0,
        EARLY_TOLERANCE,
        "similar excavation rates during the first 10 minutes",
        "relative L1 distance D of the mean cumulative curves, 0-10 min every 30 s",
    ),
    Statistic(
        "anova_f_baseline",
        PAPER_ANOVA["baseline"][0],
        1.0,
        "Baseline: one-way ANOVA F = 0.74, P = 0.49",
        "F across the 3 trials of pellets per 180 s bin, F(2, 27); scale: spread of F between chance trials",
    ),
    Statistic(
        "anova_f_acr",
        PAPER_ANOVA["acr"][0],
        1.0,
        "ACR: one-way ANOVA F = 0.31, P = 0.74",
        "as for the Baseline",
    ),
    Statistic(
        "drift_baseline",
        1.0,
        1.0,
        "active robots unintentionally pushed the faulty robot deeper into the tunnel (Baseline)",
        "mean drift of the body (+ toward the face) in body widths (20 cm), cut to [-1, 1]",
    ),
    Statistic(
        "drift_acr",
        -1.0,
        1.0,
        "consistently pushing the faulty robot out of the tunnel towards the home area (ACR)",
        "as for the Baseline; observed -1: at least a body width toward home",
    ),
    Statistic(
        "acr_less_obstructive",
        2.0 / 3.0,
        1.0 / 3.0,
        "displaced and reoriented the faulty robot into a less obstructive position in two of the three trials",
        "share of ACR trials whose body ends holding fewer lanes than at the start, or out of the tunnel",
    ),
    Statistic(
        "baseline_less_obstructive",
        0.0,
        1.0 / 3.0,
        "the Baseline method resulted in more obstructive final configurations across all trials",
        "the same share for the Baseline: observed 0 of 3",
    ),
    Statistic(
        "acr_obstructed",
        0.0,
        1.0 / 3.0,
        "the third trial is not considered a failure, as no total obstruction occurred (ACR)",
        "share of ACR trials with no pellet in the last 10 min while the body is in the tunnel",
    ),
)
NAMES = tuple(s.name for s in OBSERVED)


def observed() -> dict[str, float]:
    """Return the paper's observed vector: statistic name -> value."""
    return {s.name: s.observed for s in OBSERVED}


def scales() -> dict[str, float]:
    """Return each statistic's distance scale."""
    return {s.name: s.scale for s in OBSERVED}


def distance(sim: Mapping[str, float], obs: Mapping[str, float]) -> float:
    """Return the scaled Euclidean distance of a simulated experiment's statistics from the observed ones.

    Parameters
    ----------
    sim, obs
        Statistic name -> value, for every name of :data:`OBSERVED` (a NaN statistic, e.g. an ANOVA
        of trials that all deposited nothing, makes the distance infinite: that experiment is refused).

    Returns
    -------
    float
        ``sqrt(sum_k ((sim_k - obs_k) / scale_k)^2)``.
    """
    total = 0.0
    for s in OBSERVED:
        d = (float(sim[s.name]) - float(obs[s.name])) / s.scale
        if not math.isfinite(d):
            return math.inf
        total += d * d
    return math.sqrt(total)


def lanes_freed(track: pd.DataFrame, by: str = "replicate") -> pd.Series:
    """Per run: the body ends holding fewer lanes than it started with (0 once out of the tunnel).

    ``track`` is the fault_track table (``by``, ``time_s``, ``lanes``) of one body per run.
    """
    t = track.sort_values([by, "time_s"], kind="stable").groupby(by).lanes
    return (t.last() < t.first()).rename("freed")


def obstructed(
    deposits: pd.DataFrame, replicates: np.ndarray, exited: np.ndarray, end_s: float, window_s: float
) -> np.ndarray:
    """Per run (in the order of ``replicates``): True when it ends in total obstruction.

    That is: no pellet deposited in ``(end_s - window_s, end_s]`` while the body is still in the
    tunnel (``exited`` False). ``deposits`` has ``replicate``, ``time_s``, ``pellets``.
    """
    late = deposits[(deposits.time_s > end_s - window_s) & (deposits.time_s <= end_s)]
    got = late.groupby("replicate").pellets.sum().reindex(replicates, fill_value=0).to_numpy(float)
    return (got <= 0) & ~np.asarray(exited, bool)


def anova_f(bins: pd.DataFrame) -> float:
    """Return the F of the one-way ANOVA of pellets per bin across trials (``trial``, ``bin``, ``pellets``).

    The F of :func:`acr_des.analysis.stats.one_way_anova` (studies/anova.py's), by scipy's
    ``f_oneway`` on the same bins: the inference reads it for every simulated experiment, and
    statsmodels' formula machinery would cost a third of a simulation. NaN for fewer than two
    trials or when every trial is constant.
    """
    groups = [g.pellets.to_numpy(float) for _, g in bins.groupby("trial")]
    if len(groups) < 2 or all(np.ptp(g) == 0 for g in groups):
        return math.nan
    return float(sps.f_oneway(*groups).statistic)


TRIAL_COLUMNS = ("policy", "trial", "pellets_at_30min", "fault_x0_cm", "fault_x_cm", "fault_exited")


def experiment_statistics(
    trials: pd.DataFrame, deposits: pd.DataFrame, track: pd.DataFrame, duration_s: float
) -> dict[str, float]:
    """Return the statistics of :data:`OBSERVED` for one experiment (a few trials of each policy).

    Parameters
    ----------
    trials
        One row per trial: ``policy`` (``baseline``, ``acr``), ``trial``, ``pellets_at_30min``,
        ``fault_x0_cm``, ``fault_x_cm`` and ``fault_exited`` (the run summary's keys).
    deposits
        One row per deposit: ``policy``, ``trial``, ``time_s``, ``pellets``.
    track
        The fault_track table of the body: ``policy``, ``trial``, ``time_s``, ``lanes``.
    duration_s
        Length of a trial (s); a whole number of the paper's 180 s bins.

    Returns
    -------
    dict
        Statistic name -> value (NaN where undefined, e.g. the F of trials that all deposited nothing).
    """
    check_columns(trials, list(TRIAL_COLUMNS), "trials")
    check_columns(track, ["policy", "trial", "time_s", "lanes"], "track")
    out: dict[str, float] = {}
    by = ("policy", "trial")
    keys = trials[list(by)]
    curves = cumulative_pellets(deposits, keys, EARLY_GRID_S, by=by)
    bins = pellets_per_bin(deposits, keys, PAPER_BIN_S, duration_s, by=by)
    per: dict[str, dict[str, np.ndarray]] = {}
    for pol in POLICIES:
        t = trials[trials.policy == pol].sort_values("trial")
        if t.empty:
            raise ValueError(f"experiment_statistics: no {pol} trial")
        c = curves[curves.policy == pol].pivot(index="trial", columns="time_s", values="pellets")
        per[pol] = {"30": t.pellets_at_30min.to_numpy(float), "early": c.loc[t.trial].to_numpy(float)}
        drift = (t.fault_x_cm - t.fault_x0_cm).to_numpy(float).mean() / BODY_WIDTH_CM
        out[f"drift_{pol}"] = float(np.clip(drift, -1.0, 1.0))
        out[f"anova_f_{pol}"] = anova_f(bins[bins.policy == pol])
        tr = track[track.policy == pol]
        freed = lanes_freed(tr, by="trial").reindex(t.trial.to_numpy(), fill_value=False).to_numpy(bool)
        out[f"{pol}_less_obstructive"] = float(freed.mean())
        dep = deposits[deposits.policy == pol].rename(columns={"trial": "replicate"})
        stuck = obstructed(dep, t.trial.to_numpy(), t.fault_exited.to_numpy(bool), duration_s, OBSTRUCTED_WINDOW_S)
        out[f"{pol}_obstructed"] = float(stuck.mean())
    fig = figures_from(per["acr"]["30"], per["baseline"]["30"], per["acr"]["early"], per["baseline"]["early"])
    a, b = per["acr"]["30"].mean(), per["baseline"]["30"].mean()
    out["log_ratio_30min"] = (
        float(np.clip(math.log(a / b), -MAX_LOG_RATIO, MAX_LOG_RATIO))
        if a > 0 and b > 0
        else (MAX_LOG_RATIO if a > 0 else -MAX_LOG_RATIO if b > 0 else 0.0)
    )
    d = fig["early_distance"]
    out["early_distance"] = 0.0 if math.isnan(d) else d  # NaN: both curves 0 for 10 min, as alike as can be
    out["ratio_10min"] = fig["ratio_10min"]
    return out
