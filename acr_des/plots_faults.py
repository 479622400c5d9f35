"""Figures of the fault-tolerance studies: DataFrames in, matplotlib Figures out.

Nothing here imports the simulator. Every function takes the tidy tables the studies write
(columns named in each docstring) and returns a Figure; the caller saves or closes it.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.colors import Normalize, TwoSlopeNorm
from matplotlib.figure import Figure

from acr_des.plots import METHOD_LABELS as POLICY_LABELS

POLICY_COLORS = {"baseline": "tab:gray", "acr": "tab:blue", "acr_share": "tab:orange"}


def _label(policy: str) -> str:
    return POLICY_LABELS.get(policy, policy)


def heatmaps(
    df: pd.DataFrame,
    *,
    x: str,
    y: str,
    value: str,
    facet: str,
    xlabel: str,
    ylabel: str,
    cbar_label: str,
    titles: dict[str, str] | None = None,
    ratio: bool = False,
    center: float | None = None,
    fmt: str = "{:.1f}",
    suptitle: str | None = None,
) -> Figure:
    """One annotated heatmap of ``value`` over (``x``, ``y``) per level of ``facet``.

    ``df`` holds one row per (facet, x, y) cell. With ``ratio=True`` the colour scale is
    diverging and centred on 1 (a ratio of two policies); with ``center`` it is diverging and
    symmetric about that value (a signed change); otherwise sequential. All panels share it.
    """
    levels = list(dict.fromkeys(df[facet]))
    fig, axes = plt.subplots(
        1, len(levels), figsize=(4.6 * len(levels) + 0.8, 4.2), squeeze=False, layout="constrained"
    )
    vals = df[value].to_numpy(float)
    finite = vals[np.isfinite(vals)]
    norm: Normalize
    if ratio:
        span = max(abs(np.log2(finite)).max(), 0.1) if len(finite) and (finite > 0).all() else 1.0
        norm = TwoSlopeNorm(vcenter=1.0, vmin=min(2.0**-span, finite.min()), vmax=max(2.0**span, finite.max()))
        cmap = "RdBu"
    elif center is not None and len(finite):
        half = max(abs(finite - center).max(), 1e-9)
        norm = TwoSlopeNorm(vcenter=center, vmin=center - half, vmax=center + half)
        cmap = "PuOr_r"
    else:
        norm = Normalize(vmin=min(0.0, finite.min()) if len(finite) else 0, vmax=finite.max() if len(finite) else 1)
        cmap = "viridis"
    im = None
    for ax, level in zip(axes[0], levels, strict=True):
        grid = df[df[facet] == level].pivot_table(index=y, columns=x, values=value, aggfunc="mean")
        im = ax.imshow(grid.to_numpy(float), origin="lower", aspect="auto", cmap=cmap, norm=norm)
        ax.set_xticks(range(grid.shape[1]), [f"{v:g}" for v in grid.columns])
        ax.set_yticks(range(grid.shape[0]), [f"{v:g}" for v in grid.index])
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title((titles or {}).get(level, _label(str(level))))
        arr = grid.to_numpy(float)
        for i in range(arr.shape[0]):
            for j in range(arr.shape[1]):
                if np.isfinite(arr[i, j]):
                    rgba = im.cmap(im.norm(arr[i, j]))
                    dark = 0.299 * rgba[0] + 0.587 * rgba[1] + 0.114 * rgba[2] < 0.5
                    ax.text(
                        j, i, fmt.format(arr[i, j]), ha="center", va="center", fontsize=8, color="w" if dark else "k"
                    )
    assert im is not None
    fig.colorbar(im, ax=axes[0].tolist(), label=cbar_label, shrink=0.9)
    if suptitle:
        fig.suptitle(suptitle)
    return fig


def km_curves(
    km: pd.DataFrame,
    *,
    group: str = "policy",
    row: str | None = None,
    col: str | None = None,
    order: dict[str, Sequence] | None = None,
) -> Figure:
    """Kaplan-Meier step curves (share of runs not yet recovered against time since the failure).

    ``km`` has the columns of :func:`acr_des.recovery.kaplan_meier`: ``group`` plus optional
    ``row`` / ``col`` facets, ``time_s``, ``survival``, ``ci_lower``, ``ci_upper``, ``n``, ``median_s``.
    ``order`` maps a column name (group, row or col) to the order of its levels.
    """
    order = order or {}

    def levels(name: str) -> list:
        present = list(dict.fromkeys(km[name]))
        return [v for v in order.get(name, ()) if v in present] + [v for v in present if v not in order.get(name, ())]

    rows = levels(row) if row else [None]
    cols = levels(col) if col else [None]
    groups = levels(group)
    fig, axes = plt.subplots(
        len(rows), len(cols), figsize=(3.6 * len(cols) + 0.6, 2.9 * len(rows) + 0.6), squeeze=False, sharex=True,
        sharey=True, layout="constrained",
    )  # fmt: skip
    for i, rv in enumerate(rows):
        for j, cv in enumerate(cols):
            ax = axes[i, j]
            sel = km
            if row:
                sel = sel[sel[row] == rv]
            if col:
                sel = sel[sel[col] == cv]
            for g in groups:
                part = sel[sel[group] == g]
                if part.empty:
                    continue
                c = POLICY_COLORS.get(str(g))
                t = part.time_s.to_numpy(float) / 60.0
                ax.step(t, part.survival, where="post", color=c, label=f"{_label(str(g))} (n={part.n.iloc[0]})")
                ax.fill_between(t, part.ci_lower, part.ci_upper, step="post", color=c, alpha=0.15, lw=0)
            title = " | ".join(s for s in (f"{row} = {rv}" if row else "", f"{col} = {cv}" if col else "") if s)
            ax.set_title(title, fontsize=9)
            ax.set_ylim(-0.02, 1.02)
            ax.grid(alpha=0.3)
            if i == len(rows) - 1:
                ax.set_xlabel("time since failure (min)")
            if j == 0:
                ax.set_ylabel("share not yet recovered")
            ax.legend(fontsize=7, loc="upper right")
    return fig


def tornado(oat: pd.DataFrame, *, value_label: str, title: str = "One-at-a-time sensitivity") -> Figure:
    """Tornado chart of a one-at-a-time sweep: per parameter, the range of the output over its levels.

    ``oat`` has one row per parameter: ``parameter`` (label), ``min``, ``max`` (the output's range
    over all levels, sorts the bars), ``low``, ``high`` (the output at the lowest and highest level
    tried), ``low_level``, ``high_level`` (those levels) and ``at_default`` (output at the default).
    """
    from matplotlib.lines import Line2D

    d = oat.assign(span=oat["max"] - oat["min"]).sort_values("span")
    fig, ax = plt.subplots(figsize=(8, 0.55 * len(d) + 1.8), layout="constrained")
    y = np.arange(len(d))
    ax.barh(y, d["max"] - d["min"], left=d["min"], height=0.5, color="0.8")
    ax.plot(d.low, y, "o", color="tab:red", ms=7)
    ax.plot(d.high, y, "o", color="tab:green", ms=7)
    ax.plot(d.at_default, y, "|", color="k", ms=16, mew=2)
    for yi, r in zip(y, d.itertuples(index=False), strict=True):
        ax.annotate(f"{r.low_level:g}", (r.low, yi), xytext=(0, 7), textcoords="offset points", ha="center",
                    fontsize=7, color="tab:red")  # fmt: skip
        ax.annotate(f"{r.high_level:g}", (r.high, yi), xytext=(0, -12), textcoords="offset points", ha="center",
                    fontsize=7, color="tab:green")  # fmt: skip
    ax.set_yticks(y, d.parameter)
    ax.set_xlabel(value_label)
    handles = [
        Line2D([], [], color="0.8", lw=8, label="range over the levels tried"),
        Line2D([], [], color="tab:red", marker="o", ls="", label="at the lowest level (value shown)"),
        Line2D([], [], color="tab:green", marker="o", ls="", label="at the highest level (value shown)"),
        Line2D([], [], color="k", marker="|", ms=12, mew=2, ls="", label="at the default"),
    ]
    ax.legend(handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2)
    ax.margins(x=0.06)
    ax.grid(axis="x", alpha=0.3)
    ax.set_title(title, fontsize=10)
    return fig


def oat_curves(oat_runs: pd.DataFrame, *, value: str, value_label: str, labels: dict[str, str]) -> Figure:
    """Mean output (with 95% CI) against each parameter's level, one panel per parameter.

    ``oat_runs`` has ``parameter``, ``level``, ``policy``, ``mean``, ``ci`` (half-width of the 95%
    interval) and, if present, ``default`` (the default level, drawn as a dotted line).
    """
    params = list(dict.fromkeys(oat_runs.parameter))
    ncol = min(4, len(params))
    nrow = int(np.ceil(len(params) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol, 2.8 * nrow + 0.4), squeeze=False, sharey=True,
                             layout="constrained")  # fmt: skip
    for ax, name in zip(axes.flat, params, strict=False):
        part = oat_runs[oat_runs.parameter == name]
        for pol, g in part.groupby("policy", sort=False):
            g = g.sort_values("level")
            ax.errorbar(g.level, g["mean"], yerr=g.ci, marker="o", ms=3, capsize=2, color=POLICY_COLORS.get(pol),
                        label=_label(pol))  # fmt: skip
        if "default" in part.columns:
            ax.axvline(float(part.default.iloc[0]), color="k", ls=":", lw=1, label="default")
        ax.set_xlabel(labels.get(name, name))
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel(value_label)
    for ax in list(axes.flat)[len(params) :]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    return fig


def sobol_bars(indices: pd.DataFrame, *, title: str) -> Figure:
    """First-order and total Sobol indices with 95% confidence bars.

    ``indices`` has ``parameter``, ``S1``, ``S1_conf``, ``ST``, ``ST_conf`` (SALib's names).
    """
    d = indices.sort_values("ST", ascending=True)
    fig, ax = plt.subplots(figsize=(7, 0.5 * len(d) + 1.6), layout="constrained")
    y = np.arange(len(d))
    ax.barh(y + 0.2, d.ST, height=0.38, xerr=d.ST_conf, color="tab:purple", alpha=0.8, label="total order S_T")
    ax.barh(y - 0.2, d.S1, height=0.38, xerr=d.S1_conf, color="tab:cyan", alpha=0.9, label="first order S_1")
    ax.set_yticks(y, d.parameter)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel("Sobol index (share of output variance)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(axis="x", alpha=0.3)
    return fig


def crowding(means: pd.DataFrame, gains: pd.DataFrame) -> Figure:
    """Pellets at 30 min and the gain over Baseline against the number of active robots.

    ``means``: ``n_robots``, ``policy``, ``fault`` ("faulty robot" / "no fault"), ``mean``, ``ci``.
    ``gains``: ``n_robots``, ``policy``, ``fault``, ``ratio``, ``ratio_lo``, ``ratio_hi``.
    """
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 5.0), layout="constrained")
    for (pol, fault), g in means.groupby(["policy", "fault"], sort=False):
        ls = "-" if fault == "faulty robot" else "--"
        a1.errorbar(g.n_robots, g["mean"], yerr=g.ci, ls=ls, marker="o", ms=3, capsize=2,
                    color=POLICY_COLORS.get(pol), label=f"{_label(pol)}, {fault}")  # fmt: skip
    a1.set_xlabel("active robots")
    a1.set_ylabel("pellets deposited at 30 min (mean, 95% CI)")
    a1.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    a1.grid(alpha=0.3)
    for (pol, fault), g in gains.groupby(["policy", "fault"], sort=False):
        ls = "-" if fault == "faulty robot" else "--"
        c = POLICY_COLORS.get(pol)
        a2.plot(g.n_robots, g.ratio, ls=ls, marker="o", ms=3, color=c, label=f"{_label(pol)} / Baseline, {fault}")
        a2.fill_between(g.n_robots, g.ratio_lo, g.ratio_hi, color=c, alpha=0.12, lw=0)
    a2.axhline(1.0, color="k", lw=0.8)
    a2.set_xlabel("active robots")
    a2.set_ylabel("pellet ratio to Baseline at 30 min")
    a2.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    a2.grid(alpha=0.3)
    for ax in (a1, a2):
        ax.set_xticks(sorted(means.n_robots.unique()))
    return fig


def rate_traces(rates: pd.DataFrame, *, facet: str, group: str = "policy", failure_s: float | None = None) -> Figure:
    """Mean moving-window excavation rate against time, one panel per ``facet`` level.

    ``rates`` has ``facet``, ``group``, ``time_s`` and ``rate_min`` (pellets/min, already averaged).
    """
    levels: Sequence = list(dict.fromkeys(rates[facet]))
    fig, axes = plt.subplots(1, len(levels), figsize=(3.8 * len(levels) + 0.4, 3.3), squeeze=False, sharey=True,
                             layout="constrained")  # fmt: skip
    for ax, lv in zip(axes[0], levels, strict=True):
        for g, part in rates[rates[facet] == lv].groupby(group, sort=False):
            ax.plot(part.time_s / 60.0, part.rate_min, color=POLICY_COLORS.get(str(g)), label=_label(str(g)))
        if failure_s is not None:
            ax.axvline(failure_s / 60.0, color="k", ls=":", lw=1, label="failure allowed from")
        ax.set_title(f"{facet} = {lv}", fontsize=9)
        ax.set_xlabel("time (min)")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("excavation rate (pellets/min)")
    axes[0, 0].legend(fontsize=7)
    return fig
