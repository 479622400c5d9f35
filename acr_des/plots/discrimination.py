"""Figures of the discrimination study: values with their intervals against one parameter.

``sensitivity_curves``: a value with its interval, a line per level of another parameter;
``cost_region``: paired differences with their 95% bands, a panel per scenario.

Nothing here imports the simulator; DataFrames in, a matplotlib Figure out.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.figure import Figure

from acr_des.plots.palette import SEQUENCE_CMAP, need_columns


def sensitivity_curves(
    df: pd.DataFrame,
    *,
    x: str,
    hue: str,
    panels: Sequence[tuple[str, str, float | None]],
    xlabel: str,
    hue_label: str,
    suptitle: str | None = None,
    logx: bool = False,
) -> Figure:
    """One panel per entry of ``panels``: ``value`` with its interval [``lo``, ``hi``] against ``x``, a line per hue.

    The panels fill a grid of two columns; panels with the same y-axis label share one y-scale
    (so two AUC panels put their 0.5 line at the same height), and the one legend sits below
    the panels, off the data.

    Parameters
    ----------
    df
        Long table with columns ``panel``, ``x``, ``hue``, ``value``, ``lo`` and ``hi``.
    x, hue
        The column on the horizontal axis and the column whose levels are the lines.
    panels
        (panel name as in ``df.panel``, y-axis label, a reference level drawn dotted or None), in order.
    xlabel, hue_label
        Axis label and legend title.
    suptitle
        The figure's title.
    logx
        A logarithmic horizontal axis.
    """
    need_columns(df, ["panel", x, hue, "value", "lo", "hi"], "sensitivity_curves")
    levels = sorted(df[hue].unique())
    cmap = colormaps[SEQUENCE_CMAP]
    colours = {lv: cmap(0.85 * k / max(len(levels) - 1, 1)) for k, lv in enumerate(levels)}
    ncols = min(2, len(panels))
    nrows = -(-len(panels) // ncols)
    fig, grid = plt.subplots(nrows, ncols, figsize=(4.3 * ncols + 0.4, 3.1 * nrows + 1.0), squeeze=False,
                             layout="constrained")  # fmt: skip
    for ax in grid.flat[len(panels) :]:
        ax.set_visible(False)
    axes = grid.flat[: len(panels)]
    xs = np.sort(df[x].unique())
    span = (np.log(xs[-1]) - np.log(xs[0])) if logx and len(xs) > 1 and xs[0] > 0 else 0.0
    for ax, (name, ylabel, ref) in zip(axes, panels, strict=True):
        part = df[df.panel == name]
        for k, lv in enumerate(levels):
            g = part[part[hue] == lv].sort_values(x)
            # dodge the lines a little so the intervals do not hide each other
            shift = (k - (len(levels) - 1) / 2) * 0.015
            gx = g[x] * np.exp(shift * span) if span else g[x] + shift * (xs[-1] - xs[0] if len(xs) > 1 else 1.0)
            err = np.vstack([g.value - g.lo, g.hi - g.value])
            ax.errorbar(gx, g.value, yerr=err, marker="o", ms=3.5, capsize=2, lw=1.2, color=colours[lv],
                        label=f"{lv:g}")  # fmt: skip
        if ref is not None:
            ax.axhline(ref, color="k", ls=":", lw=1)
        if logx:
            ax.set_xscale("log")
            ax.set_xticks(xs, [f"{v:g}" for v in xs])
            ax.minorticks_off()
        ax.set_title(name, fontsize=10)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    # one y-scale per y label: the limits of all its panels, the reference line included
    for ylabel in dict.fromkeys(p[1] for p in panels):
        same = [ax for ax, p in zip(axes, panels, strict=True) if p[1] == ylabel]
        lo = min(ax.get_ylim()[0] for ax in same)
        hi = max(ax.get_ylim()[1] for ax in same)
        for ax in same:
            ax.set_ylim(lo, hi)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, title=hue_label, loc="outside lower center", ncol=len(labels), fontsize=8,
               title_fontsize=8, frameon=False)  # fmt: skip
    if suptitle:
        fig.suptitle(suptitle, fontsize=10)
    return fig


def cost_region(
    df: pd.DataFrame,
    *,
    x: str,
    panel: str,
    line: str,
    xlabel: str,
    ylabel: str,
    default_x: float | None = None,
    suptitle: str | None = None,
) -> Figure:
    """One panel per level of ``panel``: ``value`` with its band [``lo``, ``hi``] against ``x``, a line per ``line``.

    A paired difference read against zero: the zero line is drawn in every panel, and the panels
    share one y-scale, so a band clear of zero in one panel reads the same in the next.

    Parameters
    ----------
    df
        Long table with columns ``panel``, ``x``, ``line``, ``value``, ``lo`` and ``hi``.
    x, panel, line
        The horizontal axis, the column whose levels are the panels (in order of appearance) and
        the column whose levels are the lines (in order of appearance; one colour each).
    xlabel, ylabel
        Axis labels.
    default_x
        A level of ``x`` to mark with a dotted vertical line (the model's default), or None.
    suptitle
        The figure's title.
    """
    need_columns(df, [panel, x, line, "value", "lo", "hi"], "cost_region")
    panels = list(dict.fromkeys(df[panel]))
    lines = list(dict.fromkeys(df[line]))
    # a qualitative palette: the lines are different comparisons, not levels of one quantity
    colours = {lv: colormaps["tab10"](k % 10) for k, lv in enumerate(lines)}
    fig, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels) + 0.4, 4.0), squeeze=False, sharey=True,
                             layout="constrained")  # fmt: skip
    for ax, name in zip(axes.flat, panels, strict=True):
        part = df[df[panel] == name]
        for lv in lines:
            g = part[part[line] == lv].sort_values(x)
            ax.fill_between(g[x], g.lo, g.hi, color=colours[lv], alpha=0.18, lw=0)
            ax.plot(g[x], g.value, marker="o", ms=3.5, lw=1.4, color=colours[lv], label=str(lv))
        ax.axhline(0.0, color="k", lw=1)
        if default_x is not None:
            ax.axvline(default_x, color="0.4", ls=":", lw=1, label=f"default ({default_x:g})")
        ax.set_title(str(name), fontsize=10)
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
    axes.flat[0].set_ylabel(ylabel)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 5), fontsize=8, frameon=False)
    if suptitle:
        fig.suptitle(suptitle, fontsize=10)
    return fig
