"""Figures: DataFrames in, matplotlib Figures out, with one palette (:mod:`acr_des.plots.palette`).

Nothing here runs the simulator. The caller saves or shows a figure; use the Agg backend for
files (``matplotlib.use("Agg")``).

Modules
-------
palette  the colour and label of every policy, the same in every figure
trials   single trials and the paper's experiment (cumulative pellets, final configuration, ...)
faults   the fault-tolerance studies (heatmaps, Kaplan-Meier, tornado, Sobol, crowding, ...)
scaling  the scalability study (rates, blocking, cost and gain against swarm size)
"""

from __future__ import annotations

from acr_des.plots.faults import crowding, heatmaps, km_curves, oat_curves, rate_traces, sobol_bars, tornado
from acr_des.plots.palette import POLICY_COLORS, POLICY_LABELS, STATE_COLORS, policy_color, policy_label
from acr_des.plots.scaling import blocked_vs_n, gain_vs_n, pellets_vs_n, wall_time_vs_n
from acr_des.plots.trials import contact_map, cumulative_pellets, fault_final, p_value_hist, space_time

__all__ = [
    "POLICY_COLORS",
    "POLICY_LABELS",
    "STATE_COLORS",
    "blocked_vs_n",
    "contact_map",
    "crowding",
    "cumulative_pellets",
    "fault_final",
    "gain_vs_n",
    "heatmaps",
    "km_curves",
    "oat_curves",
    "p_value_hist",
    "pellets_vs_n",
    "policy_color",
    "policy_label",
    "rate_traces",
    "sobol_bars",
    "space_time",
    "tornado",
    "wall_time_vs_n",
]
