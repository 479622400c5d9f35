"""Figures of the scaling study (``studies/scaling.py``). Each function takes a tidy DataFrame and returns a Figure.

The study's three parts:

- :func:`crowding_vs_n` (``crowding_means.csv``): total and per-robot pellets against the number of
  active robots in one tunnel, with and without the faulty robot;
- :func:`size_vs_n` (``size_means.csv``): pellets per robot-minute against the swarm size, and its
  difference from the reference size with Welch intervals;
- :func:`failures_vs_rate` (``failures_means.csv``, ``failures_loss.csv``) and
  :func:`failures_over_time` (``failures_over_time.csv``): output, loss and share failed against the
  failure rate, and cumulative pellets over time per rate.

Nothing here runs the simulator. Use the Agg backend for files.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from acr_des.plots.palette import (
    SEQUENCE_CMAP,
    need_columns,
    ordered_levels,
    ordered_policies,
    policy_color,
    policy_label,
    policy_linestyle,
    policy_marker,
)

CROWDING_FAULTS = {"faulty robot": "with the paper's faulty robot", "no fault": "no faulty robot"}


def _n_axis(ax: plt.Axes, ns: Sequence[int]) -> None:
    """Log x axis ticked at the swarm sizes run, written as plain integers."""
    ax.set_xscale("log")
    ns = sorted(set(int(n) for n in ns))
    if len(ns) > 8:  # keep every other label readable
        ns = ns[::2] + ([ns[-1]] if ns[-1] not in ns[::2] else [])
    ax.set_xticks(ns)
    ax.set_xticklabels([str(n) for n in ns])
    ax.minorticks_off()


def _policy_legend(fig: Figure, policies: Sequence[str]) -> None:
    handles = [
        Line2D([], [], color=policy_color(p), marker=policy_marker(p), ls=policy_linestyle(p), label=policy_label(p))
        for p in policies
    ]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False, handlelength=3.5)


def _dodge(k: int, n: int, width: float) -> float:
    return width * (k - (n - 1) / 2)


def crowding_vs_n(means: pd.DataFrame) -> Figure:
    """Plot pellets at 30 min against the active robots in one tunnel.

    Total (top) and per robot (bottom), one column per fault condition, a line per policy with 95%
    intervals.

    ``means``: ``fault`` ("faulty robot" / "no fault"), ``policy``, ``n_robots``, ``mean``, ``ci``,
    ``per_robot_mean``, ``per_robot_ci``.
    """
    need_columns(
        means, ["fault", "policy", "n_robots", "mean", "ci", "per_robot_mean", "per_robot_ci"], "crowding_vs_n"
    )
    faults = ordered_levels(means.fault, CROWDING_FAULTS)
    policies = ordered_policies(means.policy)
    fig, axes = plt.subplots(2, len(faults), figsize=(5.4 * len(faults), 7.2), squeeze=False, sharex=True)
    for j, fault in enumerate(faults):
        for i, (col, ci, ylabel) in enumerate(
            (("mean", "ci", "pellets at 30 min, whole tunnel"), ("per_robot_mean", "per_robot_ci", "pellets per robot"))
        ):
            ax = axes[i][j]
            for k, pol in enumerate(policies):
                d = means[(means.fault == fault) & (means.policy == pol)].sort_values("n_robots")
                ax.errorbar(d.n_robots + _dodge(k, len(policies), 0.08), d[col], yerr=d[ci], color=policy_color(pol),
                            marker=policy_marker(pol), ls=policy_linestyle(pol), ms=4, capsize=2, lw=1.3,
                            label=policy_label(pol))  # fmt: skip
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            ax.set_xticks(sorted(int(n) for n in means.n_robots.unique()))
            if i == 0:
                ax.set_title(CROWDING_FAULTS.get(str(fault), str(fault)), fontsize=11)
            else:
                ax.set_xlabel("active robots in the tunnel")
    fig.suptitle("Crowding in one tunnel (mean, 95% interval)", fontsize=12)
    _policy_legend(fig, policies)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    return fig


def size_vs_n(means: pd.DataFrame) -> Figure:
    """Plot pellets per robot-minute against the swarm size N at 3 robots per tunnel.

    Left: the means with 95% intervals (log x). Right: the difference from the reference size with
    Welch's 95% interval (0 = the same throughput).

    ``means``: ``policy``, ``n_robots``, ``mean``, ``ci``, ``reference``, ``diff``, ``diff_lo``, ``diff_hi``
    (:func:`acr_des.analysis.levels.welch_against`).
    """
    need_columns(means, ["policy", "n_robots", "mean", "ci", "reference", "diff", "diff_lo", "diff_hi"], "size_vs_n")
    policies = ordered_policies(means.policy)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11.0, 4.6))
    for k, pol in enumerate(policies):
        d = means[means.policy == pol].sort_values("n_robots")
        dodge = 1.0 + _dodge(k, len(policies), 0.05)
        a1.errorbar(d.n_robots * dodge, d["mean"], yerr=d.ci, color=policy_color(pol), marker="o", ms=4, capsize=2)
        off = d[d.n_robots != d.reference]
        a2.errorbar(off.n_robots * dodge, off["diff"], yerr=[off["diff"] - off.diff_lo, off.diff_hi - off["diff"]],
                    color=policy_color(pol), marker="o", ms=4, capsize=2, ls="none")  # fmt: skip
    ref = int(means.reference.iloc[0])
    a2.axhline(0.0, color="0.4", lw=1)
    a1.set_ylabel("pellets per robot-minute")
    a1.set_ylim(bottom=0)
    a2.set_ylabel(f"difference from N = {ref} (pellets per robot-minute)")
    for ax in (a1, a2):
        _n_axis(ax, means.n_robots)
        ax.set_xlabel("robots N (log scale; round(N/3) tunnels)")
        ax.grid(True, alpha=0.3)
    a1.set_title("throughput per robot (mean, 95% interval)", fontsize=10)
    a2.set_title(f"against N = {ref} (Welch 95% interval)", fontsize=10)
    fig.suptitle("Swarm size at a constant 3 robots per tunnel", fontsize=12)
    _policy_legend(fig, policies)
    fig.tight_layout(rect=(0, 0.07, 1, 0.95))
    return fig


def failures_vs_rate(means: pd.DataFrame, loss: pd.DataFrame) -> Figure:
    """Plot output, loss and share failed against the failure rate.

    Pellets at 30 min (left), the ratio to no failures with Fieller's paired 95% interval (middle;
    1 = no loss) and the share of robots that failed (right).

    ``means``: ``policy``, ``failure_rate_per_h``, ``pellets_at_30min_mean`` / ``_ci`` and
    ``share_failed_mean`` / ``_ci`` (:func:`acr_des.analysis.group_means`); ``loss``: ``policy``,
    ``failure_rate_per_h``, ``ratio``, ``ratio_lo``, ``ratio_hi`` (:func:`acr_des.analysis.levels.paired_against`).
    """
    cols = ["policy", "failure_rate_per_h", "pellets_at_30min_mean", "pellets_at_30min_ci", "share_failed_mean",
            "share_failed_ci"]  # fmt: skip
    need_columns(means, cols, "failures_vs_rate")
    need_columns(loss, ["policy", "failure_rate_per_h", "ratio", "ratio_lo", "ratio_hi"], "failures_vs_rate")
    policies = ordered_policies(means.policy)
    rates = sorted(means.failure_rate_per_h.unique())
    positive = [r for r in rates if r > 0]
    linthresh = min(positive) if positive else 1.0
    fig, axes = plt.subplots(1, 3, figsize=(12.0, 4.6))  # at most 12 in: 10-pt text stays >= 9 px at 800 px
    for k, pol in enumerate(policies):
        c, m = policy_color(pol), policy_marker(pol)
        kw = {"color": c, "marker": m, "ms": 4, "capsize": 2, "label": policy_label(pol)}
        d = means[means.policy == pol].sort_values("failure_rate_per_h")
        g = loss[loss.policy == pol].sort_values("failure_rate_per_h")
        lo = (g.ratio - g.ratio_lo).clip(lower=0)
        hi = (g.ratio_hi - g.ratio).clip(lower=0)
        for ax, x, y, err in (
            (axes[0], d.failure_rate_per_h, d.pellets_at_30min_mean, d.pellets_at_30min_ci),
            (axes[1], g.failure_rate_per_h, g.ratio, [lo, hi]),
            (axes[2], d.failure_rate_per_h, d.share_failed_mean, d.share_failed_ci),
        ):
            # policies side by side, all at or right of their true rate (none left of 0): a step of
            # 4% on the log part of the axis, of 4% of the linear part at rate 0
            xs = x.to_numpy(float)
            ax.errorbar(np.where(xs > 0, xs * (1 + 0.04 * k), 0.04 * k * linthresh), y, yerr=err, **kw)
    axes[1].axhline(1.0, color="0.4", lw=1)
    axes[2].axhline(0.5, color="0.6", lw=1, ls=":")
    axes[0].set_ylabel("pellets at 30 min (mean, 95% interval)")
    axes[1].set_ylabel("pellets / pellets without failures")
    axes[2].set_ylabel("share of robots failed")
    axes[0].set_ylim(bottom=0)
    axes[2].set_ylim(0, 1)
    for ax, title in zip(axes, ("output", "loss (paired Fieller 95%)", "robots broken in the run"), strict=True):
        # the rates double from one level to the next: a symmetric-log axis spaces them evenly and keeps 0
        ax.set_xscale("symlog", linthresh=linthresh, linscale=1.0)
        ax.set_xlim(-0.1 * linthresh, max(rates) * 1.6 if positive else 1.0)
        ax.set_xlabel(f"failure rate (per hour of trip time;\nlog axis, linear below {linthresh:g})")
        ax.set_xticks(rates)
        ax.set_xticklabels([f"{r:g}" for r in rates])
        ax.minorticks_off()
        ax.set_title(title, fontsize=10)
        ax.grid(True, alpha=0.3)
    fig.suptitle("Failures at a rate", fontsize=12)
    _policy_legend(fig, policies)
    fig.tight_layout(rect=(0, 0.07, 1, 0.95))
    return fig


def failures_over_time(over: pd.DataFrame) -> Figure:
    """Plot cumulative pellets against time, one panel per policy, a line per failure rate.

    Each line is the mean, with a band of its 95% interval.

    ``over``: ``policy``, ``failure_rate_per_h``, ``minute``, ``mean``, ``ci`` (:func:`acr_des.analysis.mean_ci`).
    """
    need_columns(over, ["policy", "failure_rate_per_h", "minute", "mean", "ci"], "failures_over_time")
    policies = ordered_policies(over.policy)
    rates = sorted(over.failure_rate_per_h.unique())
    cmap = plt.get_cmap(SEQUENCE_CMAP)
    colors = {r: cmap(0.85 * i / max(len(rates) - 1, 1)) for i, r in enumerate(rates)}
    ncols = min(2, len(policies))  # a grid that reads at a README's width, not one long row
    nrows = -(-len(policies) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols + 0.8, 2.9 * nrows + 1.4), squeeze=False,
                             sharex=True, sharey=True)  # fmt: skip
    for ax in axes.flat[len(policies) :]:
        ax.set_visible(False)
    for ax, pol in zip(axes.flat, policies, strict=False):
        for r in rates:
            d = over[(over.policy == pol) & (over.failure_rate_per_h == r)].sort_values("minute")
            ax.plot(d.minute, d["mean"], color=colors[r], lw=1.4)
            ax.fill_between(d.minute, d["mean"] - d.ci.fillna(0), d["mean"] + d.ci.fillna(0), color=colors[r],
                            alpha=0.18, lw=0)  # fmt: skip
        ax.set_title(policy_label(pol), fontsize=10, color=policy_color(pol))
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (min)")
    for ax in axes[:, 0]:
        ax.set_ylabel("cumulative pellets")
    handles = [Line2D([], [], color=colors[r], lw=2, label=f"{r:g} per h") for r in rates]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False, title="failure rate",
               title_fontsize=10)  # fmt: skip
    fig.suptitle("Cumulative pellets over time per failure rate", fontsize=12)
    fig.tight_layout(rect=(0, 1.1 / fig.get_figheight(), 1, 1 - 0.45 / fig.get_figheight()))
    return fig
