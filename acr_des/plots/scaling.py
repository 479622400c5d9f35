"""Figures of the scalability study. Each function takes a tidy DataFrame and returns a Figure.

The frames are the study's tables (``studies/scaling.py``): ``conditions`` has one row per
(tunnel, fault, policy, n_robots) with ``<metric>_mean`` and ``<metric>_ci`` (half-width of a
95% interval) columns; ``gain`` has one row per (tunnel, fault, n_robots) with ``ratio``,
``ci_low`` and ``ci_high`` (:func:`acr_des.analysis.paired.paired_ratio`). Nothing here runs
the simulator. Use the Agg backend for files.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from acr_des.plots.palette import need_columns, ordered_levels, ordered_policies, policy_color, policy_label

FAULT_STYLES = {True: "-", False: "--"}
FAULT_LABELS = {True: "with a faulty robot", False: "no faulty robot"}
TUNNEL_TITLES = {"fixed": "tunnel length fixed", "grown": "tunnel grown with N"}


def _tunnels(df: pd.DataFrame) -> list[str]:
    return ordered_levels(df.tunnel, TUNNEL_TITLES)


def _policies(df: pd.DataFrame) -> list[str]:
    return ordered_policies(df.policy)


def _tunnel_title(df: pd.DataFrame, tunnel: str) -> str:
    title = TUNNEL_TITLES.get(tunnel, tunnel)
    if "tunnel_length_cm" in df.columns:
        lengths = df.loc[df.tunnel == tunnel, "tunnel_length_cm"]
        lo, hi = lengths.min(), lengths.max()
        title += f" ({lo:.0f} cm)" if lo == hi else f" ({lo:.0f} to {hi:.0f} cm)"
    return title


def _n_axis(ax: plt.Axes, ns: Sequence[int]) -> None:
    """Log x axis ticked at the swarm sizes run, written as plain integers."""
    ax.set_xscale("log")
    ns = sorted(set(int(n) for n in ns))
    if len(ns) > 8:  # keep every other label readable
        ns = ns[::2] + ([ns[-1]] if ns[-1] not in ns[::2] else [])
    ax.set_xticks(ns)
    ax.set_xticklabels([str(n) for n in ns])
    ax.minorticks_off()


def _legend(fig: Figure, policies: Sequence[str], faults: Sequence[bool]) -> None:
    handles = [Line2D([], [], color=policy_color(p), marker="o", label=policy_label(p)) for p in policies]
    handles += [Line2D([], [], color="0.3", ls=FAULT_STYLES[f], label=FAULT_LABELS[f]) for f in faults]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False)


def _metric_panels(
    conditions: pd.DataFrame,
    metrics: Sequence[tuple[str, str]],
    title: str,
    *,
    logy: bool = False,
    bars: bool = True,
    log_metrics: Sequence[str] = (),
) -> Figure:
    """One row per metric, one column per tunnel; a line per (policy, fault) with 95% intervals."""
    cols = ["tunnel", "fault", "policy", "n_robots"]
    need_columns(conditions, cols + [f"{m}_{s}" for m, _ in metrics for s in ("mean", "ci")], "scaling plot")
    tunnels, policies = _tunnels(conditions), _policies(conditions)
    faults = sorted(set(conditions.fault), reverse=True)
    fig, axes = plt.subplots(
        len(metrics), len(tunnels), figsize=(5.2 * len(tunnels), 3.4 * len(metrics) + 0.8), squeeze=False, sharex=True
    )
    for j, tunnel in enumerate(tunnels):
        for i, (metric, ylabel) in enumerate(metrics):
            ax = axes[i][j]
            k = 0
            for pol in policies:
                for fault in faults:
                    dodge = 1.0 + 0.035 * (k - (len(policies) * len(faults) - 1) / 2)  # keep error bars apart
                    k += 1
                    d = conditions[
                        (conditions.tunnel == tunnel) & (conditions.policy == pol) & (conditions.fault == fault)
                    ]
                    d = d.sort_values("n_robots")
                    if d.empty:
                        continue
                    ax.errorbar(
                        d.n_robots * dodge,
                        d[f"{metric}_mean"],
                        yerr=d[f"{metric}_ci"] if bars else None,
                        color=policy_color(pol),
                        ls=FAULT_STYLES[bool(fault)],
                        marker="o",
                        ms=4,
                        capsize=2,
                        lw=1.4,
                    )
            _n_axis(ax, conditions.n_robots)
            if logy or metric in log_metrics:
                ax.set_yscale("log", nonpositive="clip")
            ax.set_ylabel(ylabel)
            ax.grid(True, which="major", alpha=0.3)
            if i == 0:
                ax.set_title(_tunnel_title(conditions, tunnel), fontsize=11)
            if i == len(metrics) - 1:
                ax.set_xlabel("active robots N (log scale)")
    fig.suptitle(title, fontsize=12)
    _legend(fig, policies, faults)
    fig.tight_layout(rect=(0, 0.07, 1, 0.97))
    return fig


def pellets_vs_n(conditions: pd.DataFrame) -> Figure:
    """Pellets per minute against N, total (top) and per robot (bottom, log scale: it falls about as
    1/N), mean and 95% interval. A mean of exactly 0 has no place on the log scale and is left out."""
    return _metric_panels(
        conditions,
        [
            ("pellets_per_min", "pellets per minute, whole swarm"),
            ("pellets_per_min_per_robot", "pellets per minute per robot"),
        ],
        "Excavation rate against swarm size",
        log_metrics=("pellets_per_min_per_robot",),
    )


def blocked_vs_n(conditions: pd.DataFrame) -> Figure:
    """Share of the robots' trip time spent handling contacts against N, mean and 95% interval.

    Trip time, not all robot-time: in a crowded swarm most robots rest at home, which would
    dilute the share of the ones that are out.
    """
    fig = _metric_panels(
        conditions, [("blocked_fraction_active", "share of trip time blocked")], "Time lost to contacts"
    )
    for ax in fig.axes:
        ax.yaxis.set_major_formatter(plt.FuncFormatter(lambda v, _: f"{100 * v:.0f}%"))
    fig.tight_layout(rect=(0, 0.07, 1, 0.97))  # again: the percent labels are wider than the numbers
    return fig


def wall_time_vs_n(conditions: pd.DataFrame) -> Figure:
    """Mean simulator wall time per replicate against N (log-log, no intervals: wall time on a shared
    machine is not a sample of one quantity), and below it the simulator's events per replicate (a
    deterministic measure of work), each with a slope-1 guide (proportional to N)."""
    fig = _metric_panels(
        conditions,
        [("wall_s", "mean wall time per replicate (s)"), ("n_events", "SimPy timeouts per replicate")],
        "Simulator cost (one core per replicate, 30 min simulated)",
        logy=True,
        bars=False,
    )
    for ax in fig.axes:
        x0, x1 = ax.get_xlim()
        y0, y1 = ax.get_ylim()
        xs = np.geomspace(x0, x1, 20)
        ref_y = np.sqrt(y0 * y1)
        ax.plot(xs, ref_y * xs / np.sqrt(x0 * x1), color="0.6", lw=1, ls=":", label="proportional to N")
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.legend(loc="upper left", fontsize=8, frameon=False)
    return fig


def gain_vs_n(gain: pd.DataFrame) -> Figure:
    """ACR's gain (mean pellets ACR / Baseline) against N with paired 95% intervals; 1 = no gain.

    ``gain`` has ``tunnel``, ``fault``, ``n_robots``, ``ratio``, ``ci_low``, ``ci_high`` and, if
    present, ``policy`` (the policy over Baseline, which sets the colour; ACR otherwise).
    """
    need_columns(gain, ["tunnel", "fault", "n_robots", "ratio", "ci_low", "ci_high"], "gain_vs_n")
    tunnels = _tunnels(gain)
    faults = sorted(set(gain.fault), reverse=True)
    fig, axes = plt.subplots(1, len(tunnels), figsize=(5.2 * len(tunnels), 4.0), squeeze=False, sharey=True)
    for j, tunnel in enumerate(tunnels):
        ax = axes[0][j]
        for k, fault in enumerate(faults):
            d = gain[(gain.tunnel == tunnel) & (gain.fault == fault)].sort_values("n_robots")
            dodge = 1.0 + 0.035 * (k - (len(faults) - 1) / 2)
            ok = d.ratio.notna()
            lo = (d.ratio - d.ci_low).clip(lower=0)
            hi = (d.ci_high - d.ratio).clip(lower=0)
            ax.errorbar(
                d.n_robots[ok] * dodge,
                d.ratio[ok],
                yerr=[lo[ok], hi[ok]],
                color=policy_color(d.policy.iloc[0] if "policy" in d and len(d) else "acr"),
                ls=FAULT_STYLES[bool(fault)],
                marker="o",
                ms=4,
                capsize=2,
                label=FAULT_LABELS[bool(fault)],
            )
        ax.axhline(1.0, color="0.4", lw=1)
        _n_axis(ax, gain.n_robots)
        ax.set_xlabel("active robots N (log scale)")
        ax.set_title(_tunnel_title(gain, tunnel), fontsize=11)
        ax.grid(True, alpha=0.3)
        ax.legend(frameon=False, fontsize=9)
    axes[0][0].set_ylabel("ACR / Baseline pellets (ratio of means)")
    fig.suptitle("ACR gain against swarm size (paired 95% Fieller intervals; 1 = no gain)", fontsize=12)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig
