"""Statistics of replicate tables: DataFrames in, DataFrames out (in the manner of pingouin).

Layer rule: an analysis module imports NumPy, pandas, SciPy, statsmodels and other
analysis modules, nothing else of acr_des, so nothing here imports the simulator
(tests/test_analysis_layering.py parses every module and enforces it): the tables come from
``Result`` / ``sweep.run`` with the labels added by the caller.

Modules
-------
intervals    the 95% intervals every study reads: t, Welch, Wilson, bootstrap ratio
stats        the paper's ANOVA, bins of pellets, Welch, bootstrap, power (independent samples)
paired       paired comparisons of policies run under the same seeds (t and Fieller intervals)
means        group means with t intervals; where a curve of means peaks
sensitivity  one-at-a-time sensitivity (the tornado table)
recovery     recovery time after a failure, Kaplan-Meier and log-rank
pushing      time loaded robots spend pushing before they deposit, by what they push
discrimination  the AUC of a score between two kinds of contact, bootstrap over replicates
clustering   robot density along the tunnel, robot-time near the faulty body, first passes of it
presence     per-robot rates over the time each robot was in the site (robots that join)
runs_by      per-run measures of the faulty body over many replicates: its exit, clustering near it
artifacts    jumps of more than a cell and standstills in a replicate's timeline (the physics audit)
paper_data   the paper's experiment (3 + 3 trials) as an observed vector, its statistics and distance

May import: ``numpy``, ``pandas``, ``scipy``, ``statsmodels`` (and the standard
library).
"""

from __future__ import annotations

from acr_des.analysis.artifacts import jumps, standstills
from acr_des.analysis.clustering import density, first_passes, share_near_body
from acr_des.analysis.discrimination import auc, discrimination
from acr_des.analysis.intervals import (
    bootstrap_ratio_draws,
    percentile_interval,
    ratio_interval,
    t_interval,
    welch_interval,
    wilson_interval,
)
from acr_des.analysis.means import group_means, mean_ci, peaks
from acr_des.analysis.paired import fieller_interval, gains_over_baseline, paired_gain, paired_ratio
from acr_des.analysis.presence import per_robot_rates
from acr_des.analysis.recovery import kaplan_meier, logrank, moving_rate, recovery_times
from acr_des.analysis.sensitivity import sobol_stochastic, tornado_table

__all__ = [
    "auc",
    "density",
    "discrimination",
    "first_passes",
    "share_near_body",
    "bootstrap_ratio_draws",
    "percentile_interval",
    "ratio_interval",
    "t_interval",
    "welch_interval",
    "wilson_interval",
    "fieller_interval",
    "gains_over_baseline",
    "jumps",
    "group_means",
    "kaplan_meier",
    "logrank",
    "mean_ci",
    "moving_rate",
    "paired_gain",
    "paired_ratio",
    "peaks",
    "per_robot_rates",
    "recovery_times",
    "sobol_stochastic",
    "standstills",
    "tornado_table",
]
