"""Figures of single trials and of the paper's experiment: DataFrames in, matplotlib Figures out.

Nothing here runs the simulator: the frames come from ``Result`` tables with a ``policy``
(and where needed ``trial``) column added by the caller. The caller saves or shows the
figure; use the Agg backend for files (``matplotlib.use("Agg")``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.figure import Figure

from acr_des.plots._layout import cluster_points, place_labels
from acr_des.plots.palette import need_columns, ordered_policies, policy_color, policy_label


def _policies(df: pd.DataFrame) -> list[str]:
    return ordered_policies(df.policy)


def _palette(policies: Sequence[str]) -> dict[str, str]:
    return {policy_label(m): policy_color(m) for m in policies}


def cumulative_pellets(cum: pd.DataFrame, *, title: str | None = None) -> Figure:
    """Mean cumulative pellets over time per policy with a shaded +-1 standard deviation (paper Fig. 3.1).

    ``cum`` has columns ``policy``, ``trial``, ``time_s``, ``pellets`` (cumulative count), as
    returned by :func:`acr_des.analysis.stats.cumulative_pellets`.
    """
    need_columns(cum, ["policy", "trial", "time_s", "pellets"], "cumulative_pellets")
    policies = _policies(cum)
    d = cum.assign(time_min=cum.time_s / 60.0, Policy=cum.policy.map(policy_label))
    n = d.groupby("policy").trial.nunique()
    fig, ax = plt.subplots(figsize=(7, 4.2), layout="constrained")
    sns.lineplot(
        data=d,
        x="time_min",
        y="pellets",
        hue="Policy",
        hue_order=[policy_label(m) for m in policies],
        style="Policy",
        palette=_palette(policies),
        errorbar="sd",
        ax=ax,
    )
    handles, labels = ax.get_legend_handles_labels()
    labels = [f"{lab} (mean ± sd, n = {n[m]})" for lab, m in zip(labels, policies, strict=True)]
    ax.legend(handles, labels, loc="upper left", frameon=False)
    ax.set_xlabel("time (min)")
    ax.set_ylabel("cumulative pellets deposited (clumps)")
    ax.set_xlim(0, d.time_min.max())
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.set_title(title or "Excavation performance with a faulty robot")
    return fig


def fault_final(final: pd.DataFrame, *, tunnel_length_cm: float | None = None, title: str | None = None) -> Figure:
    """Plot the faulty robot's final position and angle in every trial, a panel per policy (paper Fig. 3.2).

    ``final`` has one row per trial with columns ``policy``, ``trial``, ``x0_cm``, ``theta0_deg``
    (where it started), ``x_cm``, ``theta_deg`` (where it ended) and optionally ``exited``
    (pushed out of the tunnel: drawn at x = 0 with an open marker). An arrow joins start and end.
    """
    need_columns(final, ["policy", "trial", "x0_cm", "theta0_deg", "x_cm", "theta_deg"], "fault_final")
    policies = _policies(final)
    length = tunnel_length_cm or float(max(final.x0_cm.max(), final.x_cm.max()) * 1.1)
    ncols = min(3, len(policies))  # a grid that reads at a README's width, not one long row
    nrows = -(-len(policies) // ncols)
    fig, grid = plt.subplots(nrows, ncols, figsize=(3.3 * ncols + 0.6, 3.1 * nrows + 0.8), sharey=True, squeeze=False,
                             layout="constrained")  # fmt: skip
    for ax in grid.flat[len(policies) :]:
        ax.set_visible(False)
    axes = grid.flat[: len(policies)]
    colors = _palette(policies)
    for ax, m in zip(axes, policies, strict=True):
        d = final[final.policy == m].sort_values("trial")
        ax.axhspan(60, 90, color="0.85", zorder=0, label="near perpendicular (60-90 deg)")
        alpha = 0.6 if len(d) <= 10 else 0.2
        exited = d["exited"].astype(bool) if "exited" in d else pd.Series(False, index=d.index)
        x_end = np.where(exited, 0.0, d.x_cm)
        for (_, r), xe in zip(d.iterrows(), x_end, strict=True):
            ax.annotate(
                "",
                xy=(xe, r.theta_deg),
                xytext=(r.x0_cm, r.theta0_deg),
                arrowprops={"arrowstyle": "->", "color": colors[policy_label(m)], "alpha": alpha, "lw": 1},
            )
        ax.scatter(d.x0_cm, d.theta0_deg, marker="*", s=160, color="k", zorder=3, label="start")
        ax.scatter(
            x_end[~exited.to_numpy()],
            d.theta_deg[~exited],
            s=45,
            color=colors[policy_label(m)],
            edgecolor="k",
            zorder=4,
            label="end of trial",
        )
        if exited.any():
            ax.scatter(
                x_end[exited.to_numpy()],
                d.theta_deg[exited],
                s=60,
                facecolor="none",
                edgecolor=colors[policy_label(m)],
                zorder=4,
                label="pushed out of the tunnel",
            )
        ax.set_xlim(-0.04 * length, length * 1.02)
        ax.set_ylim(-5, 95)
        ax.set_yticks([0, 15, 30, 45, 60, 75, 90])
        ax.set_xlabel(f"position x (cm; 0 = home, {length:g} = face)")
        ax.set_title(f"{policy_label(m)} ({len(d)} trials)", fontsize=10)
        ax.grid(alpha=0.3)
    for ax in grid[:, 0]:
        ax.set_ylabel("angle (deg; 0 = parallel)")
    handles: dict[str, Any] = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    fig.legend(list(handles.values()), list(handles), loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(title or "Final configuration of the faulty robot")
    _label_trials(fig, axes, final, policies)
    return fig


def fault_final_summary(
    final: pd.DataFrame, *, tunnel_length_cm: float | None = None, title: str | None = None
) -> Figure:
    """Where the faulty robot ended and how it lay, over many trials: a strip per policy.

    ``final`` has the columns of :func:`fault_final`. With a hundred trials per policy the arrows
    of :func:`fault_final` cover each other; here each trial is one point (jittered across its
    row), the final position on the left and the final angle on the right; a grey bar spans the
    middle half (quartiles), a black tick marks the median. Trials whose faulty robot was pushed
    out of the tunnel have no position in it: they are counted in the row's label instead of
    being piled at x = 0.
    """
    need_columns(final, ["policy", "trial", "x0_cm", "theta0_deg", "x_cm", "theta_deg"], "fault_final_summary")
    policies = _policies(final)
    length = tunnel_length_cm or float(max(final.x0_cm.max(), final.x_cm.max()) * 1.1)
    fig, axes = plt.subplots(1, 2, figsize=(9.5, 0.62 * len(policies) + 1.9), sharey=True, layout="constrained")
    exited = final["exited"].astype(bool) if "exited" in final else pd.Series(False, index=final.index)
    rng = np.random.default_rng(0)  # the jitter only spreads the points; fixed, so the figure is reproducible
    rows = np.arange(len(policies))[::-1]  # the palette's first policy on top
    labels = []
    for row, m in zip(rows, policies, strict=True):
        sel = final.policy == m
        inside = final[sel & ~exited]
        n_out, n = int((sel & exited).sum()), int(sel.sum())
        labels.append(f"{policy_label(m)}\n{n_out} of {n} pushed out" if n_out else f"{policy_label(m)}\n({n} trials)")
        for ax, col in zip(axes, ("x_cm", "theta_deg"), strict=True):
            v = inside[col].to_numpy(float)
            if not len(v):
                continue
            q1, med, q3 = np.percentile(v, [25, 50, 75])
            ax.plot([q1, q3], [row, row], color="0.55", lw=9, solid_capstyle="butt", alpha=0.5, zorder=2)
            ax.plot([med], [row], marker="|", ms=16, mew=2.5, color="k", zorder=4)
            ax.scatter(v, row + rng.uniform(-0.22, 0.22, len(v)), s=12, color=policy_color(m), alpha=0.6, lw=0,
                       zorder=3)  # fmt: skip
    starts = final[["x0_cm", "theta0_deg"]].drop_duplicates()
    if len(starts) == 1:  # one start for every trial: a line, named in the legend
        for ax, v in zip(axes, starts.iloc[0], strict=True):
            ax.axvline(float(v), color="k", ls="--", lw=1, label="where it started")
    axes[1].axvspan(60, 90, color="0.88", zorder=0, label="near perpendicular (60-90 deg)")
    axes[0].set_xlim(0, length)
    axes[0].set_xlabel(f"final position x (cm; 0 = home, {length:g} = face)")
    axes[1].set_xlim(-3, 93)
    axes[1].set_xticks([0, 15, 30, 45, 60, 75, 90])
    axes[1].set_xlabel("final angle (deg; 0 = parallel)")
    axes[0].set_yticks(rows, labels)
    for ax in axes:
        ax.grid(axis="x", alpha=0.3)
    handles: dict[str, Any] = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    handles["one trial"] = plt.Line2D([], [], marker="o", ls="", color="0.4", ms=4)
    handles["middle half of the trials, median"] = plt.Line2D([], [], color="0.55", lw=6, alpha=0.5, marker="|", ms=12,
                                                              mew=2.5, mec="k")  # fmt: skip
    fig.legend(list(handles.values()), list(handles), loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(title or "Final configuration of the faulty robot, trials still in the tunnel", fontsize=11)
    return fig


def _label_trials(fig: Figure, axes: np.ndarray, final: pd.DataFrame, policies: Sequence[str]) -> None:
    """Name the trials at their end points, one label per cluster of ends closer than a marker.

    Ends often coincide (pushed out, or parallel against the wall); each label is placed clear of
    the others.
    """
    fig.canvas.draw()  # the final layout fixes the data-to-pixel scale the clusters are measured in
    for ax, m in zip(axes, policies, strict=True):
        d = final[final.policy == m].sort_values("trial")
        if len(d) > 10:
            continue  # too many to name; the markers say enough
        exited = d["exited"].astype(bool).to_numpy() if "exited" in d else np.zeros(len(d), bool)
        ends = np.column_stack([np.where(exited, 0.0, d.x_cm), d.theta_deg])
        groups = cluster_points(ax.transData.transform(ends), radius=6.0 * fig.dpi / 72.0)
        trials = d.trial.to_numpy()
        texts = [("trial " if len(g) == 1 else "trials ") + ", ".join(str(trials[i]) for i in g) for g in groups]
        place_labels(ax, [tuple(ends[g[0]]) for g in groups], texts, fontsize=8)


def space_time(trajectory: pd.DataFrame, fault_track: pd.DataFrame, *, duration_s: float | None = None) -> Figure:
    """Position of every robot against time in one trial of each policy, with the faulty robot (paper Fig. 4.1).

    ``trajectory`` has columns ``policy``, ``time_s``, ``robot``, ``x_cm`` (and optionally
    ``state``: resting samples are left out, the robot being at home). ``fault_track`` has
    columns ``policy``, ``time_s``, ``x_cm`` (and optionally ``fault``; changes only: it is
    drawn as a step function held to the end).
    """
    need_columns(trajectory, ["policy", "time_s", "robot", "x_cm"], "space_time trajectory")
    need_columns(fault_track, ["policy", "time_s", "x_cm"], "space_time fault_track")
    policies = _policies(trajectory)
    t_end = duration_s or float(trajectory.time_s.max())
    size = (8, 2.8 * len(policies) + 0.5)
    fig, axes = plt.subplots(len(policies), 1, figsize=size, sharex=True, layout="constrained")
    axes = np.atleast_1d(axes)
    robot_colors = sns.color_palette("deep", int(trajectory.robot.max()) + 1)
    for ax, m in zip(axes, policies, strict=True):
        d = trajectory[trajectory.policy == m]
        for rid, g in d.groupby("robot"):
            g = g.sort_values("time_s")
            x = g.x_cm.to_numpy(float).copy()
            if "state" in g:
                x[(g.state == "resting").to_numpy()] = np.nan
            ax.plot(g.time_s / 60.0, x, lw=0.7, color=robot_colors[int(rid)], label=f"robot {rid}")
        f = fault_track[fault_track.policy == m]
        for k, g in f.groupby("fault") if "fault" in f else [(0, f)]:
            g = g.sort_values("time_s")
            ts = np.append(g.time_s.to_numpy(float), t_end) / 60.0
            xs = np.append(g.x_cm.to_numpy(float), g.x_cm.iloc[-1])
            ax.step(ts, xs, where="post", color="k", lw=2.5, label="faulty robot" if k == 0 else None)
        ax.set_ylabel("position x (cm; 0 = home)")
        ax.set_title(policy_label(m))
        ax.set_xlim(0, t_end / 60.0)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (min)")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=6, fontsize=8, frameon=False)
    fig.suptitle("Space-time trajectories (resting at home not drawn)")
    return fig


def contact_map(maps: pd.DataFrame, fault_x: pd.DataFrame | None = None, *, title: str | None = None) -> Figure:
    """One robot's contact map along the tunnel at several times: the two rows and R_c.

    ``maps`` has columns ``time_s``, ``x_cm``, ``c_r``, ``c_w``, ``r_c`` for one robot (as in
    ``Result.maps`` filtered to one robot). ``fault_x`` optionally has columns ``time_s``,
    ``x_cm``: the faulty robot's centre at each snapshot time, marked by a dashed line.
    """
    need_columns(maps, ["time_s", "x_cm", "c_r", "c_w", "r_c"], "contact_map")
    times = sorted(maps.time_s.unique())
    colors = dict(zip(times, sns.color_palette("viridis", len(times)), strict=True))
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.2), sharex=True, layout="constrained")
    rows = [
        ("c_r", "robot-robot row M(c_r, x)\n(weighted contacts)"),
        ("c_w", "robot-wall row M(c_w, x)\n(weighted contacts)"),
        ("r_c", "R_c (probability of an\nactive push there)"),
    ]
    for ax, (col, ylabel) in zip(axes, rows, strict=True):
        for t in times:
            g = maps[maps.time_s == t].sort_values("x_cm")
            ax.plot(g.x_cm, g[col], color=colors[t], lw=1.6, label=f"t = {t / 60:g} min")
            if fault_x is not None:
                for xf in fault_x.loc[np.isclose(fault_x.time_s, t), "x_cm"]:
                    ax.axvline(xf, color=colors[t], ls="--", lw=1)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[2].axhline(0.5, color="0.5", lw=0.8, ls=":")
    axes[2].set_ylim(0, 1)
    axes[2].set_xlabel("position along the tunnel x (cm; 0 = home)")
    axes[0].set_xlim(0, float(maps.x_cm.max() + maps.x_cm.min()))
    handles, labels = axes[0].get_legend_handles_labels()
    if fault_x is not None:
        handles.append(plt.Line2D([], [], color="0.3", ls="--", lw=1))
        labels.append("faulty robot's centre")
    axes[0].legend(handles, labels, loc="upper right", fontsize=8)
    fig.suptitle(title or "Contact map of one robot")
    return fig


def p_value_hist(draws: pd.DataFrame, *, bins: int = 20, alpha: float = 0.05) -> Figure:
    """Histograms of within-policy ANOVA p-values over random 3-trial draws, against the uniform density.

    ``draws`` has columns ``policy`` and ``p`` (as from :func:`acr_des.analysis.stats.anova_p_draws`
    with a policy column added) and optionally ``kind`` (e.g. simulated trials vs a shuffled
    control), drawn as overlaid step histograms.
    """
    need_columns(draws, ["policy", "p"], "p_value_hist")
    policies = _policies(draws)
    d = draws if "kind" in draws else draws.assign(kind="draws")
    kinds = list(dict.fromkeys(d.kind))
    fig, axes = plt.subplots(1, len(policies), figsize=(4.6 * len(policies), 3.9), sharey=True, layout="constrained")
    axes = np.atleast_1d(axes)
    colors = _palette(policies)
    edges = np.linspace(0, 1, bins + 1)
    for ax, m in zip(axes, policies, strict=True):
        for i, kind in enumerate(kinds):
            p = d.loc[(d.policy == m) & (d.kind == kind), "p"].dropna()
            share = 100 * (p < alpha).mean()
            style = (
                {"color": colors[policy_label(m)], "alpha": 0.55} if i == 0 else {"color": "0.25", "histtype": "step"}
            )
            ax.hist(p, bins=edges, density=True, lw=1.5, label=f"{kind}: {share:.1f}% < {alpha:g}", **style)
        ax.axhline(1.0, color="k", ls="--", lw=1, label="uniform (no trial effect)")
        ax.axvline(alpha, color="firebrick", lw=1, label=f"alpha = {alpha:g}")
        ax.set_xlim(0, 1)
        ax.set_xlabel("p-value of the one-way ANOVA across 3 trials")
        ax.set_title(f"{policy_label(m)} ({len(p)} random 3-trial draws)")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7.5)
    axes[0].set_ylabel("density")
    return fig
