"""Figures: DataFrames in, matplotlib Figures out, with one palette (:mod:`acr_des.plots.palette`).

Layer rule: a plots module imports NumPy, pandas, matplotlib, seaborn and other plots modules,
nothing else of acr_des (tests/test_analysis_layering.py checks it): nothing here runs the
simulator. The caller saves or shows a figure; use the Agg backend for files
(``matplotlib.use("Agg")``).

Modules
-------
palette  the colour and label of every policy, the same in every figure
trials   single trials and the paper's experiment (cumulative pellets, final configuration, its summary, ...)
faults   the fault-tolerance studies (heatmaps, Kaplan-Meier, tornado, Sobol, crowding, ...)
scaling  the scaling study (crowding in one tunnel, swarm size, failures at a rate)
discrimination  the discrimination study (a value with its interval against two parameters; a paired
                difference's band against one, a panel per scenario)
clustering  the space-time map of robot density along the tunnel
curriculum  the curriculum study (robots added gradually against all at once)

May import: ``numpy``, ``pandas``, ``matplotlib``, ``seaborn`` (and the standard library).
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from acr_des.plots.palette import POLICY_COLORS, POLICY_LABELS, STATE_COLORS, policy_color, policy_label

if TYPE_CHECKING:
    from acr_des.plots.clustering import density_map
    from acr_des.plots.curriculum import schedule_panels
    from acr_des.plots.discrimination import cost_region, sensitivity_curves
    from acr_des.plots.faults import crowding, heatmaps, km_curves, oat_curves, rate_traces, sobol_bars, tornado
    from acr_des.plots.scaling import crowding_vs_n, failures_over_time, failures_vs_rate, size_vs_n
    from acr_des.plots.trials import (
        contact_map,
        cumulative_pellets,
        fault_final,
        fault_final_summary,
        p_value_hist,
        space_time,
    )

# the figure modules load matplotlib and seaborn: imported on first use, so that the palette
# (read by the trial player and the command line) costs no plotting import
_LAZY = {
    "clustering": ("density_map",),
    "curriculum": ("schedule_panels",),
    "discrimination": ("cost_region", "sensitivity_curves"),
    "faults": ("crowding", "heatmaps", "km_curves", "oat_curves", "rate_traces", "sobol_bars", "tornado"),
    "scaling": ("crowding_vs_n", "failures_over_time", "failures_vs_rate", "size_vs_n"),
    "trials": ("contact_map", "cumulative_pellets", "fault_final", "fault_final_summary", "p_value_hist", "space_time"),
}
_WHERE = {name: module for module, names in _LAZY.items() for name in names}

__all__ = [
    "POLICY_COLORS",
    "POLICY_LABELS",
    "STATE_COLORS",
    "contact_map",
    "cost_region",
    "crowding",
    "crowding_vs_n",
    "cumulative_pellets",
    "density_map",
    "failures_over_time",
    "failures_vs_rate",
    "fault_final",
    "fault_final_summary",
    "heatmaps",
    "km_curves",
    "oat_curves",
    "p_value_hist",
    "policy_color",
    "policy_label",
    "rate_traces",
    "schedule_panels",
    "sensitivity_curves",
    "size_vs_n",
    "sobol_bars",
    "space_time",
    "tornado",
]


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(import_module(f"acr_des.plots.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'acr_des.plots' has no attribute {name!r}")
