"""The curriculum study's figure: pellets with robots added gradually against all at once, one glance.

Input: ``pellets.csv`` of ``studies/curriculum.py`` (``minute``, ``n_robots``, ``schedule``,
``policy``, ``mean``, ``ci``). One panel per policy (columns) and reading time (rows); in each,
the number of robots across and a point with its 95% interval per schedule, side by side, so a
gradual schedule above "all at once" reads as a gain at a glance.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from acr_des.plots.palette import SEQUENCE_CMAP, need_columns, ordered_levels, ordered_policies, policy_label

ALL = "all at once"


def schedule_panels(means: pd.DataFrame, *, title: str | None = None) -> Figure:
    """Draw mean pellets (95% interval) against the number of robots, a colour per schedule.

    "all at once" is black; the gradual schedules take the sequence colour map in the order given
    (``schedule`` values other than "all at once", sorted as strings after it).
    """
    need_columns(means, ["minute", "n_robots", "schedule", "policy", "mean", "ci"], "schedule_panels")
    minutes = sorted(means.minute.unique())
    policies = ordered_policies(means.policy)
    scheds = ordered_levels(means.schedule, [ALL])
    gradual = [s for s in scheds if s != ALL]
    cmap = plt.get_cmap(SEQUENCE_CMAP)
    colors = {ALL: "#000000", **{s: cmap(0.25 + 0.5 * k / max(1, len(gradual) - 1)) for k, s in enumerate(gradual)}}
    ns = sorted(means.n_robots.unique())
    fig, axes = plt.subplots(
        len(minutes), len(policies), figsize=(3.6 * len(policies), 3.0 * len(minutes) + 0.8),
        squeeze=False, sharex=True, sharey="row", layout="constrained",
    )  # fmt: skip
    width = 0.6 / max(1, len(scheds))
    for i, minute in enumerate(minutes):
        for j, pol in enumerate(policies):
            ax = axes[i, j]
            for k, s in enumerate(scheds):
                g = means[(means.minute == minute) & (means.policy == pol) & (means.schedule == s)]
                g = g.set_index("n_robots").reindex(ns)
                x = np.arange(len(ns)) + width * (k - (len(scheds) - 1) / 2)
                ax.errorbar(x, g["mean"], yerr=g["ci"], fmt="o", color=colors[s], capsize=3, label=s)
            ax.set_title(f"{policy_label(pol)}, at {minute:g} min", fontsize=10)
            ax.set_xticks(np.arange(len(ns)), [str(n) for n in ns])
            ax.set_ylim(bottom=0)
            ax.grid(axis="y", alpha=0.3)
            if j == 0:
                ax.set_ylabel("pellets (mean, 95% CI)")
            if i == len(minutes) - 1:
                ax.set_xlabel("robots in the end (N)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(scheds), frameon=False)
    fig.suptitle(title or "Robots added gradually against all at once (paper tunnel, faulty body mid-tunnel)")
    return fig
