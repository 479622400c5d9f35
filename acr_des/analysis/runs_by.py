"""Per-run measures of the faulty body over many replicates: when it left the tunnel, clustering near it.

The curriculum study and the claims report (C29, C30) read the same per-run numbers from a
sweep's tables; they are computed here, once. Each function takes the stacked tables of many
runs (every row labelled by ``keys``, e.g. ``("row", "replicate")`` from ``sweep.load``) and
returns one row per run.

- :func:`exit_times`: when the body first left the tunnel (``lanes`` 0), censored at the end.
- :func:`clustering_by_run`: the share of robot-time within one body length of the body in two
  windows (:func:`acr_des.analysis.clustering.share_near_body`) and when the first robot got
  past it (:func:`acr_des.analysis.clustering.first_passes`).
- :func:`track_at`: the body's median centre over runs at given times (one line over a mean map).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from acr_des.analysis._columns import check_columns
from acr_des.analysis.clustering import first_passes, share_near_body


def exit_times(fault_track: pd.DataFrame, keys: Sequence[str], *, end_s: float, fault: int = 0) -> pd.DataFrame:
    """Return per run when body ``fault`` first left the tunnel.

    Columns: the ``keys``, ``exit_s`` (the first row with ``lanes`` 0; NaN if it never left),
    ``exited`` (bool) and ``time_s`` (``exit_s``, or ``end_s`` for a run it never left: the
    censored duration a Kaplan-Meier estimate reads). Every run with a row of that body gets a row.
    """
    keys = list(keys)
    check_columns(fault_track, [*keys, "time_s", "fault", "lanes"], "exit_times")
    ft = fault_track[fault_track.fault == fault]
    runs = ft[keys].drop_duplicates().sort_values(keys, kind="stable")
    out_rows = ft[ft.lanes == 0].groupby(keys).time_s.min().rename("exit_s").reset_index()
    out = runs.merge(out_rows, on=keys, how="left").reset_index(drop=True)
    out["exited"] = out.exit_s.notna()
    out["time_s"] = out.exit_s.fillna(end_s).astype(float)
    return out


def clustering_by_run(
    timeline: pd.DataFrame,
    fault_track: pd.DataFrame,
    keys: Sequence[str],
    *,
    end_s: float,
    body_cm: float,
    early: tuple[float, float] = (0.0, 300.0),
    late: tuple[float, float] = (1200.0, 1800.0),
    fault: int = 0,
) -> pd.DataFrame:
    """Return per run the share of robot-time near the body early and late, and the first pass of it.

    Columns: the ``keys``, ``share_early``, ``share_late`` (robot-time in the tunnel within
    ``body_cm`` of the body's centre over the window, as a share of robot-time in the tunnel; NaN
    with no robot in the tunnel then), ``share_diff`` (early - late) and ``first_pass_s`` (the
    first time any robot's centre was ``body_cm`` deeper than the body's; NaN: never).
    """
    keys = list(keys)
    check_columns(timeline, keys, "clustering_by_run timeline")
    check_columns(fault_track, keys, "clustering_by_run fault_track")
    tracks = dict(iter(fault_track.groupby(keys, sort=False)))
    rows = []
    for key, tl in timeline.groupby(keys, sort=True):
        ft = tracks.get(key)
        if ft is None:  # no body in that run: nothing to be near
            continue
        shares = share_near_body(tl, ft, end_s=end_s, body_cm=body_cm, windows=(early, late), fault=fault).share
        first = first_passes(tl, ft, end_s=end_s, body_cm=body_cm, fault=fault).first_pass_s
        rows.append((*key, shares.iloc[0], shares.iloc[1], first.min()))  # a list of keys: key is a tuple
    cols = [*keys, "share_early", "share_late", "first_pass_s"]
    out = pd.DataFrame(rows, columns=cols)
    out["share_diff"] = out.share_early - out.share_late
    return out


def track_at(fault_track: pd.DataFrame, run: str, times: np.ndarray, *, fault: int = 0) -> pd.DataFrame:
    """Return body ``fault``'s median centre over runs at each of ``times``: ``time_s``, ``x_cm``, ``fault``.

    Each run's body is where its last row at or before the time puts it (rows are changes); a
    body out of the tunnel has a negative ``x_cm`` and counts as such. A run's rows are those with
    one value of the column ``run``. For drawing one body line over a map of many runs.
    """
    check_columns(fault_track, [run, "time_s", "fault", "x_cm"], "track_at")
    ft = fault_track[fault_track.fault == fault].sort_values([run, "time_s"], kind="stable")
    at = []
    for _, g in ft.groupby(run, sort=True):
        i = np.searchsorted(g.time_s.to_numpy(float), times, side="right") - 1
        at.append(np.where(i >= 0, g.x_cm.to_numpy(float)[np.clip(i, 0, None)], np.nan))
    x = np.nanmedian(np.vstack(at), axis=0) if at else np.full(len(times), np.nan)
    return pd.DataFrame({"time_s": np.asarray(times, float), "x_cm": x, "fault": fault})
