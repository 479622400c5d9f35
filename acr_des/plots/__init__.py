"""Figures: DataFrames in, matplotlib Figures out, with one palette (:mod:`acr_des.plots.palette`).

Nothing here runs the simulator. The caller saves or shows a figure; use the Agg backend for
files (``matplotlib.use("Agg")``).

Modules
-------
palette  the colour and label of every policy, the same in every figure
trials   single trials and the paper's experiment (cumulative pellets, final configuration, ...)
faults   the fault-tolerance studies (heatmaps, Kaplan-Meier, tornado, Sobol, crowding, ...)
scaling  the scaling study (crowding in one tunnel, swarm size, failures at a rate)
discrimination  the discrimination study (a value with its interval against two parameters)
"""

from __future__ import annotations

from acr_des.plots.discrimination import sensitivity_curves
from acr_des.plots.faults import crowding, heatmaps, km_curves, oat_curves, rate_traces, sobol_bars, tornado
from acr_des.plots.palette import POLICY_COLORS, POLICY_LABELS, STATE_COLORS, policy_color, policy_label
from acr_des.plots.scaling import crowding_vs_n, failures_over_time, failures_vs_rate, size_vs_n
from acr_des.plots.trials import contact_map, cumulative_pellets, fault_final, p_value_hist, space_time

__all__ = [
    "POLICY_COLORS",
    "POLICY_LABELS",
    "STATE_COLORS",
    "contact_map",
    "crowding",
    "crowding_vs_n",
    "cumulative_pellets",
    "failures_over_time",
    "failures_vs_rate",
    "fault_final",
    "heatmaps",
    "km_curves",
    "oat_curves",
    "p_value_hist",
    "policy_color",
    "policy_label",
    "rate_traces",
    "sensitivity_curves",
    "size_vs_n",
    "sobol_bars",
    "space_time",
    "tornado",
]
