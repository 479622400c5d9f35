"""Clustering near the faulty body, measured from one replicate's timeline (claim C29's quantities).

The timeline has a row per change of a robot (``time_s``, ``robot``, ``x_cm``, ``state``, and
``tunnel`` with several tunnels); a robot is where its last row puts it until its next row, or
to the end of the run. Every measure here is a sum of robot-time over those intervals, exact
(no sampling). Robots at home (``at_home``, ``resting``, or ``x_cm`` 0) and failed robots
(``faulty``, drawn from the fault track instead) are not in the tunnel and count nowhere.

- :func:`density`: robots per metre along the tunnel in cells of ``dt_s`` x ``dx_cm``, a tidy
  frame for a space-time map (``acr_des.plots.clustering.density_map`` draws it).
- :func:`share_near_body`: the share of robot-time in the tunnel spent within one body length
  of the faulty body, per time window (the paper's Fig. 3.2: early, robots cluster there).
- :func:`first_passes`: when each robot first got past the body (centre at least one body
  length deeper than the body's, so no overlap along the axis at any angle).

The faulty body's position comes from the fault track (its rows are changes, held to the next
one); a body that has left the tunnel (``lanes`` 0) has no robot near it and none passes it.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from acr_des.analysis._columns import check_columns

AWAY_STATES = ("at_home", "resting", "faulty")  # not in the tunnel: counted nowhere


def intervals(timeline: pd.DataFrame, end_s: float, tunnel: int = 0) -> pd.DataFrame:
    """Return each robot's stays in the tunnel: ``robot``, ``x_cm``, ``start_s``, ``end_s`` (positive length only).

    A row holds from its time to the robot's next row (or ``end_s``); rows at home, resting,
    faulty, or in another tunnel are left out after they have ended the stay before them.
    """
    check_columns(timeline, ["time_s", "robot", "x_cm", "state"], "intervals")
    tl = timeline.sort_values(["robot", "time_s"], kind="stable")
    nxt = tl.groupby("robot").time_s.shift(-1).fillna(end_s).clip(upper=end_s)
    keep = ~tl.state.isin(AWAY_STATES) & (tl.x_cm > 0) & (nxt > tl.time_s)
    if "tunnel" in tl.columns:
        keep &= tl.tunnel == tunnel
    out = pd.DataFrame(
        {"robot": tl.robot, "x_cm": tl.x_cm.astype(float), "start_s": tl.time_s.astype(float), "end_s": nxt}
    )
    return out[keep.to_numpy()].reset_index(drop=True)


def _robot_seconds(starts: np.ndarray, ends: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Robot-seconds of the intervals [starts, ends) inside each [edges[k], edges[k+1]).

    F(T), the robot-time before T, is sum(T - s for s < T) - sum(T - e for e < T): two sorted
    searches, whatever the number of intervals and edges.
    """

    def before(points: np.ndarray) -> np.ndarray:
        p = np.sort(points)
        n = np.searchsorted(p, edges, side="left")
        cum = np.concatenate([[0.0], np.cumsum(p)])
        return n * edges - cum[n]

    return np.diff(before(starts) - before(ends))


def density(
    timeline: pd.DataFrame,
    *,
    end_s: float,
    length_cm: float,
    dt_s: float = 30.0,
    dx_cm: float = 10.0,
    tunnel: int = 0,
) -> pd.DataFrame:
    """Return robots per metre in each cell of a time x position grid, a tidy frame for a space-time map.

    Columns: ``t0_s``, ``t1_s`` (the time bin), ``x0_cm``, ``x1_cm`` (the stretch of tunnel),
    ``robot_s`` (robot-seconds spent with the centre in the stretch during the bin) and
    ``per_m`` (the mean number of robots there per metre: robot_s / (t1 - t0) / (x1 - x0) * 100).
    The last bins end at ``end_s`` and ``length_cm`` (they may be shorter).
    """
    if not (dt_s > 0 and dx_cm > 0 and end_s > 0 and length_cm > 0):
        raise ValueError(
            f"density: dt_s, dx_cm, end_s, length_cm must be > 0, got {dt_s}, {dx_cm}, {end_s}, {length_cm}"
        )
    iv = intervals(timeline, end_s, tunnel)
    t_edges = np.append(np.arange(0.0, end_s, dt_s), end_s)
    x_edges = np.append(np.arange(0.0, length_cm, dx_cm), length_cm)
    cell = np.clip(np.searchsorted(x_edges, iv.x_cm.to_numpy(), side="right") - 1, 0, len(x_edges) - 2)
    rows = []
    for k in range(len(x_edges) - 1):
        mine = cell == k
        rs = _robot_seconds(iv.start_s.to_numpy()[mine], iv.end_s.to_numpy()[mine], t_edges)
        rows.append(
            pd.DataFrame(
                {"t0_s": t_edges[:-1], "t1_s": t_edges[1:], "x0_cm": x_edges[k], "x1_cm": x_edges[k + 1], "robot_s": rs}
            )
        )
    out = pd.concat(rows, ignore_index=True).sort_values(["t0_s", "x0_cm"], kind="stable").reset_index(drop=True)
    out["per_m"] = out.robot_s / (out.t1_s - out.t0_s) / (out.x1_cm - out.x0_cm) * 100.0
    return out


def _body_at(fault_track: pd.DataFrame, fault: int, tunnel: int) -> tuple[np.ndarray, np.ndarray]:
    """(change times, x_cm) of one faulty body, NaN while it is out of the tunnel (lanes 0)."""
    check_columns(fault_track, ["time_s", "fault", "x_cm"], "fault_track")
    ft = fault_track[fault_track.fault == fault]
    if "tunnel" in ft.columns:
        ft = ft[ft.tunnel == tunnel]
    ft = ft.sort_values("time_s", kind="stable")
    if ft.empty:
        raise ValueError(f"fault_track: no rows for fault {fault} in tunnel {tunnel}")
    x = ft.x_cm.to_numpy(float).copy()
    if "lanes" in ft.columns:
        x[ft.lanes.to_numpy() == 0] = np.nan
    return ft.time_s.to_numpy(float), x


def _split_at_body(iv: pd.DataFrame, times: np.ndarray, xs: np.ndarray) -> pd.DataFrame:
    """Cut the intervals where the body moves; each piece gets ``fault_x_cm``, the body's x during it."""
    pieces = []
    cols = (iv.robot.to_numpy(), iv.x_cm.to_numpy(), iv.start_s.to_numpy(), iv.end_s.to_numpy())
    for robot, x, start, end in zip(*cols, strict=True):
        cuts = np.concatenate([[start], times[(times > start) & (times < end)], [end]])
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            i = int(np.searchsorted(times, a, side="right")) - 1  # the body's last change at or before a
            pieces.append((robot, x, a, b, xs[i] if i >= 0 else np.nan))
    return pd.DataFrame(pieces, columns=["robot", "x_cm", "start_s", "end_s", "fault_x_cm"])


def share_near_body(
    timeline: pd.DataFrame,
    fault_track: pd.DataFrame,
    *,
    end_s: float,
    body_cm: float,
    windows: tuple[tuple[float, float], ...] = ((0.0, 300.0), (1200.0, 1800.0)),
    fault: int = 0,
    tunnel: int = 0,
) -> pd.DataFrame:
    """Return, per time window [t0, t1), the share of robot-time in the tunnel within ``body_cm`` of the body.

    Columns: ``t0_s``, ``t1_s``, ``near_s`` (robot-seconds with |x - x_body| <= body_cm),
    ``tunnel_s`` (robot-seconds in the tunnel) and ``share`` (near_s / tunnel_s; NaN with no
    robot in the tunnel). The defaults are the first 5 minutes and minutes 20-30.
    """
    times, xs = _body_at(fault_track, fault, tunnel)
    pieces = _split_at_body(intervals(timeline, end_s, tunnel), times, xs)
    near = (pieces.x_cm - pieces.fault_x_cm).abs() <= body_cm  # NaN (body gone): never near
    rows = []
    for t0, t1 in windows:
        length = (np.minimum(pieces.end_s, t1) - np.maximum(pieces.start_s, t0)).clip(lower=0.0)
        tunnel_s, near_s = float(length.sum()), float(length[near].sum())
        rows.append((t0, t1, near_s, tunnel_s, near_s / tunnel_s if tunnel_s > 0 else np.nan))
    return pd.DataFrame(rows, columns=["t0_s", "t1_s", "near_s", "tunnel_s", "share"])


def first_passes(
    timeline: pd.DataFrame,
    fault_track: pd.DataFrame,
    *,
    end_s: float,
    body_cm: float,
    fault: int = 0,
    tunnel: int = 0,
) -> pd.DataFrame:
    """Return when each robot first got past the body: ``robot``, ``first_pass_s`` (NaN: never).

    Past means the robot's centre at least ``body_cm`` deeper than the body's centre while the
    body is in the tunnel. Every robot of the timeline gets a row; the earliest is
    ``first_pass_s.min()``.
    """
    times, xs = _body_at(fault_track, fault, tunnel)
    pieces = _split_at_body(intervals(timeline, end_s, tunnel), times, xs)
    past = pieces[pieces.x_cm - pieces.fault_x_cm >= body_cm]  # NaN (body gone): never past
    first = past.groupby("robot").start_s.min()
    robots = np.sort(timeline.robot.unique())
    return pd.DataFrame({"robot": robots, "first_pass_s": first.reindex(robots).to_numpy(float)})
