"""The space-time map of robot density along the tunnel (the clustering of claim C29), one figure.

Input: the tidy frame of ``acr_des.analysis.clustering.density`` (``t0_s``, ``t1_s``, ``x0_cm``,
``x1_cm``, ``per_m``), and optionally the fault track to draw the body over it.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from acr_des.plots.palette import need_columns


def density_map(density: pd.DataFrame, fault_track: pd.DataFrame | None = None, *, title: str | None = None) -> Figure:
    """Draw robots per metre against time (min, across) and position along the tunnel (cm, up), one panel.

    ``fault_track`` (``time_s``, ``x_cm``, optionally ``fault``) draws each faulty body's centre
    as a black step line held to the end of the map.
    """
    need_columns(density, ["t0_s", "t1_s", "x0_cm", "x1_cm", "per_m"], "density_map")
    t_edges = np.union1d(density.t0_s, density.t1_s)
    x_edges = np.union1d(density.x0_cm, density.x1_cm)
    grid = density.pivot_table(index="x0_cm", columns="t0_s", values="per_m", aggfunc="sum")
    grid = grid.reindex(index=x_edges[:-1], columns=t_edges[:-1], fill_value=0.0)
    fig, ax = plt.subplots(figsize=(8, 3.6), layout="constrained")
    mesh = ax.pcolormesh(t_edges / 60.0, x_edges, grid.to_numpy(float), cmap="magma_r", shading="flat")
    fig.colorbar(mesh, ax=ax, label="robots per metre (mean over the bin)")
    if fault_track is not None and len(fault_track):
        need_columns(fault_track, ["time_s", "x_cm"], "density_map fault_track")
        groups = fault_track.groupby("fault") if "fault" in fault_track else [(0, fault_track)]
        for k, g in groups:
            g = g.sort_values("time_s")
            ts = np.append(g.time_s.to_numpy(float), t_edges[-1]) / 60.0
            xs = np.append(g.x_cm.to_numpy(float), g.x_cm.iloc[-1])
            ax.step(ts, xs, where="post", color="k", lw=1.5, label="faulty robot" if k == 0 else None)
        ax.legend(loc="upper right", fontsize=8, frameon=False)
    ax.set_xlim(t_edges[0] / 60.0, t_edges[-1] / 60.0)
    ax.set_ylim(x_edges[0], x_edges[-1])
    ax.set_xlabel("time (min)")
    ax.set_ylabel("position x (cm; 0 = home)")
    ax.set_title(title or "Robot density along the tunnel (robots at home not counted)")
    return fig
