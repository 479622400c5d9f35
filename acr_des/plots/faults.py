"""Figures of the fault-tolerance studies: DataFrames in, matplotlib Figures out.

Nothing here imports the simulator. Every function takes the tidy tables the studies write
(columns named in each docstring) and returns a Figure; the caller saves or closes it.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.colors import Normalize, TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.patches import Rectangle

from acr_des.plots._layout import wrap_to_width
from acr_des.plots.palette import (
    DIVERGING_CMAP,
    SEQUENCE_CMAP,
    need_columns,
    ordered_policies,
    policy_color,
    policy_label,
)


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
    n: str | None = "n",
    interval: tuple[str, str] | None = None,
    null: float = 0.0,
    interval_of: str | None = None,
    blank: str | None = None,
    ncols: int = 3,
) -> Figure:
    """One annotated heatmap of ``value`` over (``x``, ``y``) per level of ``facet``, on a grid.

    ``df`` holds one row per (facet, x, y) cell. With ``ratio=True`` the colour scale is
    diverging and centred on 1 (a ratio of two policies); with ``center`` it is diverging and
    symmetric about that value (a signed change); otherwise sequential. All panels share it.

    The panels fill a grid of ``ncols`` columns (so that a family of six reads at a README's
    width, about 800 px), with shared axis labels on the outer panels. When the column ``n``
    exists, the footnote gives the replicates per cell once if every cell has the same number,
    and each cell shows its own otherwise. ``blank`` says, in the footnote, why a cell without a
    value is left blank (e.g. a ratio 0/0). With ``interval = (lo, hi)`` (columns of a 95%
    interval), the cells whose interval excludes ``null`` are framed in black and their value
    starred: e.g. the interval of a paired difference against 0 for a ratio heatmap.
    ``interval_of`` names what the interval is of, for the footnote; it is required when the
    interval is not of the value drawn on that value's scale (a ratio heatmap whose interval is
    of a difference, ``null`` = 0).
    """
    if interval and interval_of is None and ratio and null != 1.0:
        raise ValueError(
            "heatmaps: a ratio heatmap marked by an interval against 0 must say what it is of (interval_of)"
        )
    levels = list(dict.fromkeys(df[facet]))
    ncols = max(1, min(ncols, len(levels)))
    nrows = -(-len(levels) // ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(3.1 * ncols + 1.0, 2.75 * nrows + 1.0), squeeze=False, sharex=True, sharey=True,
        layout="constrained",
    )  # fmt: skip
    vals = df[value].to_numpy(float)
    finite = vals[np.isfinite(vals)]
    norm: Normalize
    if ratio:
        span = max(abs(np.log2(finite)).max(), 0.1) if len(finite) and (finite > 0).all() else 1.0
        norm = TwoSlopeNorm(vcenter=1.0, vmin=min(2.0**-span, finite.min()), vmax=max(2.0**span, finite.max()))
        cmap = DIVERGING_CMAP
    elif center is not None and len(finite):
        half = max(abs(finite - center).max(), 1e-9)
        norm = TwoSlopeNorm(vcenter=center, vmin=center - half, vmax=center + half)
        cmap = "PuOr_r"
    else:
        norm = Normalize(vmin=min(0.0, finite.min()) if len(finite) else 0, vmax=finite.max() if len(finite) else 1)
        cmap = SEQUENCE_CMAP
    has_n = n is not None and n in df.columns
    counts_all = df[n].dropna().unique() if has_n else []
    n_once = has_n and len(counts_all) == 1  # one number for every cell: said once, in the footnote
    cell = df.assign(
        _n=df[n] if has_n else np.nan,
        _sig=((df[interval[0]] > null) | (df[interval[1]] < null)).astype(float) if interval else 0.0,
    )
    im = None
    any_blank = False
    for k, ax in enumerate(axes.flat):
        if k >= len(levels):
            ax.set_visible(False)
            continue
        level = levels[k]
        part = cell[cell[facet] == level]
        grid = part.pivot_table(index=y, columns=x, values=value, aggfunc="mean", dropna=False)
        counts = part.pivot_table(index=y, columns=x, values="_n", aggfunc="sum").reindex_like(grid)
        sig = part.pivot_table(index=y, columns=x, values="_sig", aggfunc="max").reindex_like(grid)
        im = ax.imshow(grid.to_numpy(float), origin="lower", aspect="auto", cmap=cmap, norm=norm)
        ax.set_xticks(range(grid.shape[1]), [f"{v:g}" for v in grid.columns])
        ax.set_yticks(range(grid.shape[0]), [f"{v:g}" for v in grid.index])
        ax.set_title((titles or {}).get(level, policy_label(str(level))), fontsize=10)
        arr, cnt, mark = grid.to_numpy(float), counts.to_numpy(float), sig.to_numpy(float) > 0
        any_blank |= bool((~np.isfinite(arr)).any())
        for i in range(arr.shape[0]):
            for j in range(arr.shape[1]):
                if not np.isfinite(arr[i, j]):
                    continue
                rgba = im.cmap(im.norm(arr[i, j]))
                dark = 0.299 * rgba[0] + 0.587 * rgba[1] + 0.114 * rgba[2] < 0.5
                text = fmt.format(arr[i, j]) + ("*" if mark[i, j] else "")
                if has_n and not n_once and np.isfinite(cnt[i, j]):
                    text += f"\nn={cnt[i, j]:.0f}"
                ax.text(j, i, text, ha="center", va="center", fontsize=8, color="w" if dark else "k", linespacing=1.1)
                if mark[i, j]:
                    ax.add_patch(Rectangle((j - 0.46, i - 0.46), 0.92, 0.92, fill=False, ec="k", lw=1.6))
    assert im is not None
    # one x label per column of the bottom row, one y label per row of the first column
    for ax in axes.flat:
        spec = ax.get_subplotspec()
        if ax.get_visible() and spec is not None and (spec.is_last_row() or not _below_visible(axes, ax)):
            ax.set_xlabel(xlabel)
            ax.tick_params(labelbottom=True)
    for ax in axes[:, 0]:
        ax.set_ylabel(ylabel)
    fig.colorbar(im, ax=axes.ravel().tolist(), label=cbar_label, shrink=0.8)
    notes = []
    if n_once:
        notes.append(f"n = {counts_all[0]:g} replicates per cell")
    elif has_n:
        notes.append("n = replicates per cell")
    if blank and any_blank:
        notes.append(f"blank: {blank}")
    if interval:
        of = interval_of or ("the ratio" if ratio else "the value")
        note = f"* and framed: the 95% interval of {of} excludes {null:g}"
        if ratio and null == 0.0:
            note += " (so the ratio differs from 1)"
        notes.append(note)
    if notes:
        text = wrap_to_width("; ".join(notes), 0.95 * fig.get_figwidth(), 8)
        fig.text(0.5, 0.005, text, ha="center", va="bottom", fontsize=8)
        engine = fig.get_layout_engine()
        if isinstance(engine, ConstrainedLayoutEngine):
            low = 0.02 + 0.025 * (text.count("\n") + 1) * 4.0 / fig.get_figheight()
            engine.set(rect=(0, low, 1, 1 - low))  # (left, bottom, width, height): room for the note below
    if suptitle:
        fig.suptitle(suptitle, fontsize=11)
    return fig


def _below_visible(axes: np.ndarray, ax: Axes) -> bool:
    """Whether the panel under ``ax`` in the grid ``axes`` is drawn (a short last row leaves gaps)."""
    spec = ax.get_subplotspec()
    assert spec is not None  # a panel of plt.subplots
    row, col = spec.rowspan.start, spec.colspan.start
    return row + 1 < axes.shape[0] and axes[row + 1, col].get_visible()


KM_START_NOTE = (
    "A curve drops at t = 0 by the share of runs recovered at once: their first full window after the "
    "failure was already back at the recovery threshold (recovery time 0)."
)


def km_curves(
    km: pd.DataFrame,
    *,
    group: str = "policy",
    row: str | None = None,
    col: str | None = None,
    order: dict[str, Sequence] | None = None,
    facet_names: dict[str, str] | None = None,
    n_note: str = "n = runs behind each curve, in the legend's order",
) -> Figure:
    """Kaplan-Meier step curves (share of runs not yet recovered against time since the failure).

    ``km`` has the columns of :func:`acr_des.analysis.recovery.kaplan_meier`: ``group`` plus optional
    ``row`` / ``col`` facets, ``time_s``, ``survival``, ``ci_lower``, ``ci_upper``, ``n``, ``median_s``.
    ``order`` maps a column name (group, row or col) to the order of its levels; ``facet_names``
    maps the row or col column to a format of a panel's title part (``"{} robots fail"``: the
    level in words; default ``"<column> = {}"``). ``n_note`` says what the panel titles' n are,
    below the legend.
    """
    names = {**{c: f"{c} = {{}}" for c in (row, col) if c}, **(facet_names or {})}
    order = order or {}

    def levels(name: str) -> list:
        present = list(dict.fromkeys(km[name]))
        return [v for v in order.get(name, ()) if v in present] + [v for v in present if v not in order.get(name, ())]

    rows = levels(row) if row else [None]
    cols = levels(col) if col else [None]
    groups = levels(group) if group in order else ordered_policies(km[group])
    fig, axes = plt.subplots(
        len(rows), len(cols), figsize=(3.0 * len(cols) + 0.6, 2.5 * len(rows) + 1.3), squeeze=False, sharex=True,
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
            ns = []
            for g in groups:
                part = sel[sel[group] == g]
                if part.empty:
                    continue
                c = policy_color(str(g))
                t = part.time_s.to_numpy(float) / 60.0
                surv, lo, hi = (part[k].to_numpy(float) for k in ("survival", "ci_lower", "ci_upper"))
                if len(t) and t[0] == 0.0 and surv[0] < 1.0:  # runs recovered at once: the drop at t = 0, drawn
                    t, surv = np.r_[0.0, t], np.r_[1.0, surv]
                    lo, hi = np.r_[1.0, lo], np.r_[1.0, hi]
                ax.step(t, surv, where="post", color=c, label=policy_label(str(g)))
                ax.fill_between(t, lo, hi, step="post", color=c, alpha=0.15, lw=0)
                ns.append(int(part.n.iloc[0]))
            facets = [s for s in (names[row].format(rv) if row else "", names[col].format(cv) if col else "") if s]
            if ns:  # the runs behind each curve, in the legend's order
                facets.append("n = " + ("/".join(map(str, ns)) if len(set(ns)) > 1 else f"{ns[0]} each"))
            ax.set_title(", ".join(facets), fontsize=9)
            ax.set_ylim(-0.02, 1.02)
            ax.grid(alpha=0.3)
            if i == len(rows) - 1:
                ax.set_xlabel("time since failure (min)")
            if j == 0:
                ax.set_ylabel("share not yet recovered")
    # one legend for every panel, outside the axes: in a panel it would sit on the curves
    handles: dict[str, Artist] = {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    starts = km[km.time_s == 0.0].survival
    # a curve that starts below 1 says why, in the legend's title (laid out with the legend, off the panels)
    notes = [n_note] + ([KM_START_NOTE] if (starts < 1.0).any() else [])
    note = wrap_to_width(". ".join(s.rstrip(".") for s in notes) + ".", 0.95 * fig.get_figwidth(), 8)
    fig.legend(list(handles.values()), list(handles), loc="outside lower center", ncol=len(handles), fontsize=8,
               frameon=False, title=note, title_fontsize=8)  # fmt: skip
    return fig


def tornado(oat: pd.DataFrame, *, value_label: str, title: str = "One-at-a-time sensitivity") -> Figure:
    """Tornado chart of a one-at-a-time sweep: per parameter, the range of the output over its levels.

    ``oat`` has one row per parameter: ``parameter`` (label), ``min``, ``max`` (the output's range
    over all levels, sorts the bars), ``low``, ``high`` (the output at the lowest and highest level
    tried), ``low_level``, ``high_level`` (those levels) and ``at_default`` (output at the default);
    optionally ``low_ci``, ``high_ci``, ``at_default_ci`` (95% half-widths of those three means),
    drawn as interval bars, so a bar shorter than its end points' intervals reads as noise.
    """
    from matplotlib.lines import Line2D

    d = oat.assign(span=oat["max"] - oat["min"]).sort_values("span")
    fig, ax = plt.subplots(figsize=(8, 0.62 * len(d) + 1.8), layout="constrained")
    y = np.arange(len(d))
    ax.barh(y, d["max"] - d["min"], left=d["min"], height=0.5, color="0.8")
    has_ci = all(c in d.columns for c in ("low_ci", "high_ci", "at_default_ci"))
    if has_ci:  # the 95% interval of each mean, slightly off the bar so the three never hide each other
        ax.errorbar(d.low, y + 0.14, xerr=d.low_ci, fmt="none", ecolor="tab:red", elinewidth=1.4, capsize=3)
        ax.errorbar(d.high, y - 0.14, xerr=d.high_ci, fmt="none", ecolor="tab:green", elinewidth=1.4, capsize=3)
        ax.errorbar(d.at_default, y, xerr=d.at_default_ci, fmt="none", ecolor="k", elinewidth=1.0, capsize=3)
    ax.plot(d.low, y, "o", color="tab:red", ms=7)
    ax.plot(d.high, y, "o", color="tab:green", ms=7)
    ax.plot(d.at_default, y, "|", color="k", ms=16, mew=2)
    # the levels tried go with the parameter's name: written beside the points they sat on the whiskers
    names = [f"{r.parameter}\nlowest {r.low_level:g}, highest {r.high_level:g}" for r in d.itertuples(index=False)]
    ax.set_yticks(y, names)
    ax.set_xlabel(value_label)
    handles = [
        Line2D([], [], color="0.8", lw=8, label="range over the levels tried"),
        Line2D([], [], color="tab:red", marker="o", ls="", label="at the lowest level"),
        Line2D([], [], color="tab:green", marker="o", ls="", label="at the highest level"),
        Line2D([], [], color="k", marker="|", ms=12, mew=2, ls="", label="at the default"),
    ]
    if has_ci:
        handles.append(Line2D([], [], color="0.3", marker="|", ms=8, lw=1.4, label="95% interval of each mean"))
    fig.legend(handles=handles, fontsize=8, loc="outside lower center", ncol=2 if not has_ci else 3)
    # bars are sticky at their left end, so margins would not widen the view: set it, with room
    # on both sides for the end points and their level labels
    ends = d[["min", "max", "low", "high", "at_default"]].to_numpy(float)
    lo, hi = np.nanmin(ends), np.nanmax(ends)
    if has_ci:
        lo = min(lo, np.nanmin(d[["low", "high", "at_default"]].to_numpy(float) - d[["low_ci", "high_ci",
                 "at_default_ci"]].to_numpy(float)))  # fmt: skip
        hi = max(hi, np.nanmax(d[["low", "high", "at_default"]].to_numpy(float) + d[["low_ci", "high_ci",
                 "at_default_ci"]].to_numpy(float)))  # fmt: skip
    pad = 0.08 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.1
    ax.set_xlim(lo - pad, hi + pad)
    ax.set_ylim(-0.75, len(d) - 0.25)
    ax.grid(axis="x", alpha=0.3)
    fig.suptitle(wrap_to_width(title, 0.95 * fig.get_figwidth(), 10), fontsize=10)
    return fig


def oat_curves(oat_runs: pd.DataFrame, *, value: str, value_label: str, labels: dict[str, str]) -> Figure:
    """Mean output (with 95% CI) against each parameter's level, one panel per parameter.

    ``oat_runs`` has ``parameter``, ``level``, ``policy``, ``mean``, ``ci`` (half-width of the 95%
    interval) and, if present, ``default`` (the default level, drawn as a dotted line).
    """
    params = list(dict.fromkeys(oat_runs.parameter))
    ncol = min(3, len(params))  # at most three across: the text stays readable at a README's width
    nrow = int(np.ceil(len(params) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.2 * ncol, 2.6 * nrow + 0.9), squeeze=False, sharey=True,
                             layout="constrained")  # fmt: skip
    for ax, name in zip(axes.flat, params, strict=False):
        part = oat_runs[oat_runs.parameter == name]
        for pol, g in part.groupby("policy", sort=False):
            g = g.sort_values("level")
            ax.errorbar(g.level, g["mean"], yerr=g.ci, marker="o", ms=3, capsize=2, color=policy_color(pol),
                        label=policy_label(pol))  # fmt: skip
        if "default" in part.columns:
            ax.axvline(float(part.default.iloc[0]), color="k", ls=":", lw=1, label="default")
        ax.set_xlabel(labels.get(name, name))
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel(value_label)
    for ax in list(axes.flat)[len(params) :]:
        ax.set_visible(False)
    handles, names = axes.flat[0].get_legend_handles_labels()  # one legend, below the panels: off the data
    fig.legend(handles, names, loc="outside lower center", ncol=len(names), fontsize=9, frameon=False)
    return fig


def sobol_bars(indices: pd.DataFrame, *, title: str, note: str | None = None) -> Figure:
    """First-order and total Sobol indices with their 95% intervals, on the [0, 1] scale every index lies on.

    ``indices`` has ``parameter``, ``S1``, ``S1_lo``, ``S1_hi``, ``ST``, ``ST_lo``, ``ST_hi``
    (:func:`acr_des.analysis.sobol_stochastic`). ``title`` is one line; ``note`` (how the indices
    were estimated) goes below the axes, wrapped to the figure's width.
    """
    need_columns(indices, ["parameter", "S1", "S1_lo", "S1_hi", "ST", "ST_lo", "ST_hi"], "sobol_bars")
    d = indices.sort_values("ST", ascending=True)
    fig, ax = plt.subplots(figsize=(8, 0.5 * len(d) + 2.2), layout="constrained")
    y = np.arange(len(d))
    for off, col, color, label in ((0.2, "ST", "tab:purple", "total order S_T"), (-0.2, "S1", "tab:cyan",
                                                                                   "first order S_1")):  # fmt: skip
        err = np.vstack([d[col] - d[f"{col}_lo"], d[f"{col}_hi"] - d[col]]).clip(min=0)
        ax.barh(y + off, d[col], height=0.38, xerr=err, color=color, alpha=0.85, label=label,
                error_kw={"capsize": 2, "lw": 1})  # fmt: skip
    ax.set_yticks(y, d.parameter)
    ax.set_xlim(0, 1.0)
    ax.set_xlabel("Sobol index (share of the variance of the mean output)")
    ax.set_title(title, fontsize=10)
    ax.grid(axis="x", alpha=0.3)
    # the note goes with the legend, below the axes (laid out together, so neither covers the other)
    fig.legend(loc="outside lower center", ncol=2, fontsize=8, frameon=False, title_fontsize=8,
               title=wrap_to_width(note, 0.95 * fig.get_figwidth(), 8) if note else None)  # fmt: skip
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
                    color=policy_color(pol), label=f"{policy_label(pol)}, {fault}")  # fmt: skip
    a1.set_xlabel("active robots")
    a1.set_ylabel("pellets deposited at 30 min (mean, 95% CI)")
    a1.grid(alpha=0.3)
    for (pol, fault), g in gains.groupby(["policy", "fault"], sort=False):
        ls = "-" if fault == "faulty robot" else "--"
        c = policy_color(pol)
        a2.plot(g.n_robots, g.ratio, ls=ls, marker="o", ms=3, color=c, label=f"{policy_label(pol)} / Baseline, {fault}")
        a2.fill_between(g.n_robots, g.ratio_lo, g.ratio_hi, color=c, alpha=0.12, lw=0)
    a2.axhline(1.0, color="k", lw=0.8)
    a2.set_xlabel("active robots")
    a2.set_ylabel("pellet ratio to Baseline at 30 min")
    a2.grid(alpha=0.3)
    for ax in (a1, a2):
        ax.set_xticks(sorted(means.n_robots.unique()))
    # one legend: a colour per policy, a line style per fault condition, with lines long enough
    # to show the dashes
    from matplotlib.lines import Line2D

    faults = list(dict.fromkeys(means.fault))
    handles = [
        Line2D([], [], color=policy_color(p), lw=2.5, label=policy_label(p)) for p in ordered_policies(means.policy)
    ]
    handles += [
        Line2D([], [], color="0.25", lw=1.8, ls="-" if f == "faulty robot" else "--", marker="o", ms=3, label=str(f))
        for f in faults
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8, handlelength=4.0,
               frameon=False)  # fmt: skip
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
            ax.plot(part.time_s / 60.0, part.rate_min, color=policy_color(str(g)), label=policy_label(str(g)))
        if failure_s is not None:
            ax.axvline(failure_s / 60.0, color="k", ls=":", lw=1, label="failure allowed from")
        ax.set_title(f"{facet} = {lv}", fontsize=9)
        ax.set_xlabel("time (min)")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("excavation rate (pellets/min)")
    handles, names = axes[0, 0].get_legend_handles_labels()  # one legend, below the panels: off the curves
    fig.legend(handles, names, loc="outside lower center", ncol=len(names), fontsize=9, frameon=False)
    return fig
