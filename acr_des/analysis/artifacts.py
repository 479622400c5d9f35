"""Artifacts of the physics in a replicate's position tables: jumps and standstills (issue 24).

A robot's body moves cell by cell, so two consecutive positions of its own (timeline rows,
or trajectory samples closer together than a hop) never lie more than one cell apart; a
larger step is a *jump* (a pass through a body in zero time). A robot out of home that
keeps one cell and lane for long, whatever its state says meanwhile (pushing included), is
*standing still*; the model bounds that by T_g + ``wait_limit_s``.

``x_cm`` is the body's centre and 0 for every position at home (``core.tunnel.body_centre_cm``:
a body half out of the tunnel reads 0), so a move that starts or ends at ``x_cm <= 0`` is
not a jump: entering or leaving covers cells the table does not resolve.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from acr_des.analysis._columns import check_columns

# states in which standing still is the rule, not an artifact (digging: at the face;
# resting and at_home: at home; faulty: no longer an active robot)
STILL_STATES = frozenset({"digging", "resting", "at_home", "faulty"})

JUMP_COLUMNS = ["robot", "t", "from_x", "to_x", "cells"]
STANDSTILL_COLUMNS = ["robot", "t0", "t1", "duration_s", "x_cm", "lane", "states"]


def _by_robot(df: pd.DataFrame) -> pd.DataFrame:
    # stable: rows of one robot at one time keep the order they were written in
    return df.sort_values(["robot", "time_s"], kind="stable").reset_index(drop=True)


def jumps(table: pd.DataFrame, cell_cm: float, *, max_cells: float = 1.0) -> pd.DataFrame:
    """Return the steps of more than ``max_cells`` cells between consecutive rows of one robot, out of home.

    Parameters
    ----------
    table
        A timeline or trajectory table: columns ``time_s``, ``robot``, ``x_cm`` (``tunnel``
        if present: a step between two tunnels is no step).
    cell_cm
        The lattice cell (cm).
    max_cells
        The largest step allowed (1: a timeline, or a trajectory sampled faster than a hop).

    Returns
    -------
    DataFrame with ``robot``, ``t`` (time of the later row), ``from_x``, ``to_x`` (cm) and
    ``cells`` (the step in cells, signed), one row per jump.
    """
    check_columns(table, ["time_s", "robot", "x_cm"], "jumps")
    if not cell_cm > 0:
        raise ValueError(f"jumps: cell_cm = {cell_cm!r} must be > 0")
    df = _by_robot(table)
    same = df.robot.eq(df.robot.shift())
    if "tunnel" in df.columns:
        same &= df.tunnel.eq(df.tunnel.shift())
    prev = df.x_cm.shift()
    cells = (df.x_cm - prev) / cell_cm
    # a little slack for the rounding of x_cm; a real step is a whole number of cells
    hit = same & (prev > 0) & (df.x_cm > 0) & (cells.abs() > max_cells + 1e-6)
    out = pd.DataFrame(
        {"robot": df.robot[hit], "t": df.time_s[hit], "from_x": prev[hit], "to_x": df.x_cm[hit], "cells": cells[hit]}
    )
    return out.reset_index(drop=True)[JUMP_COLUMNS]


def standstills(timeline: pd.DataFrame, end_s: float, *, min_s: float = 0.0) -> pd.DataFrame:
    """Return the maximal stays of an active robot in one cell and lane, out of home and not digging.

    A state change does not end a stay (a robot that keeps pushing stands still all the
    same); a move, a lane change, coming home (``x_cm <= 0``), digging or breaking down does.
    The last stay of a robot ends at ``end_s`` (the run's end).

    Parameters
    ----------
    timeline
        The timeline table (columns ``time_s``, ``robot``, ``x_cm``, ``lane``, ``state``): a
        row whenever a robot's front cell, lane, heading or state changes.
    end_s
        The end of the run (s).
    min_s
        Keep only stays of at least this many seconds.

    Returns
    -------
    DataFrame with ``robot``, ``t0``, ``t1``, ``duration_s``, ``x_cm``, ``lane`` and
    ``states`` (the states seen, sorted and comma-separated), longest first.
    """
    check_columns(timeline, ["time_s", "robot", "x_cm", "lane", "state"], "standstills")
    df = _by_robot(timeline)
    robot, x, lane = df.robot.to_numpy(), df.x_cm.to_numpy(float), df.lane.to_numpy()
    t = df.time_s.to_numpy(float)
    last = np.r_[robot[1:] != robot[:-1], True]  # a robot's last row: its stay ends with the run
    t_next = np.where(last, float(end_s), np.r_[t[1:], 0.0])
    counts = (x > 0) & ~df.state.isin(STILL_STATES).to_numpy()
    # a new stay begins where the robot, its place or whether the row counts changes (NumPy:
    # a run has thousands of rows and a groupby per run is most of an audit's time)
    same = np.r_[False, (robot[1:] == robot[:-1]) & (x[1:] == x[:-1]) & (lane[1:] == lane[:-1]) & counts[:-1]]
    idx = np.flatnonzero(counts)
    first = idx[~same[idx]]  # counted rows that begin a stay
    stay_of = np.searchsorted(first, idx, side="right") - 1
    end_row = idx[np.r_[stay_of[1:] != stay_of[:-1], True]] if len(idx) else idx  # each stay's last row
    dur = t_next[end_row] - t[first]
    keep = dur >= min_s
    out = pd.DataFrame(
        {
            "robot": robot[first][keep],
            "t0": t[first][keep],
            "t1": t_next[end_row][keep],
            "duration_s": dur[keep],
            "x_cm": x[first][keep],
            "lane": lane[first][keep],
        }
    )
    # the states of the stays kept only: joining them for every stay would cost more than the rest
    rows = pd.DataFrame({"stay": stay_of, "state": df.state.to_numpy()[idx]})
    rows = rows[np.isin(rows.stay, np.flatnonzero(keep))].drop_duplicates()
    states = rows.sort_values("state").groupby("stay").state.agg(",".join)
    out["states"] = states.reindex(np.flatnonzero(keep)).to_numpy()
    out = out.sort_values(["duration_s", "robot", "t0"], ascending=[False, True, True], kind="stable")
    return out.reset_index(drop=True).reindex(columns=STANDSTILL_COLUMNS)
