"""analysis.artifacts on hand-built timelines: a jump or none, a standstill that state changes do not end."""

from __future__ import annotations

import pandas as pd
import pytest

from acr_des.analysis.artifacts import jumps, standstills

CELL = 4.0


def timeline(rows: list[tuple[float, int, float, int, str]]) -> pd.DataFrame:
    """A timeline table from (time_s, robot, x_cm, lane, state) rows (heading +1, tunnel 0)."""
    df = pd.DataFrame(rows, columns=["time_s", "robot", "x_cm", "lane", "state"])
    return df.assign(heading=1, tunnel=0)


def test_a_step_of_many_cells_is_a_jump_and_a_hop_is_not():
    tl = timeline(
        [
            (0.0, 0, 100.0, 0, "going_to_dig"),
            (0.4, 0, 104.0, 0, "going_to_dig"),  # one cell: a hop
            (0.8, 0, 160.0, 0, "going_to_dig"),  # 14 cells in zero time: a squeeze
            (1.2, 0, 164.0, 0, "going_to_dig"),
        ]
    )
    j = jumps(tl, CELL)
    assert j.to_dict("records") == [{"robot": 0, "t": 0.8, "from_x": 104.0, "to_x": 160.0, "cells": 14.0}]


def test_hops_lane_changes_and_turns_are_no_jumps():
    tl = timeline(
        [
            (0.0, 0, 100.0, 0, "going_to_dig"),
            (0.4, 0, 104.0, 0, "going_to_dig"),
            (1.0, 0, 104.0, 1, "going_to_dig"),  # a lane change
            (2.0, 0, 104.0, 1, "turning"),
            (3.0, 0, 100.0, 1, "going_home"),
        ]
    )
    assert jumps(tl, CELL).empty


def test_moves_at_home_and_between_robots_are_no_jumps():
    tl = timeline(
        [
            (0.0, 0, 0.0, 0, "going_to_dig"),
            (0.4, 0, 20.0, 0, "going_to_dig"),  # the body leaves the home area: x_cm starts at 0
            (5.0, 0, 0.0, 0, "going_home"),  # and comes back to it
            (0.1, 1, 200.0, 0, "going_home"),  # another robot, far away: not a step of robot 0
            (0.5, 1, 196.0, 0, "going_home"),
        ]
    )
    assert jumps(tl, CELL).empty


def test_rows_are_taken_in_time_order_per_robot():
    tl = timeline([(0.8, 0, 160.0, 0, "going_to_dig"), (0.0, 1, 40.0, 0, "going_home"), (0.4, 0, 104.0, 0, "x")])
    assert jumps(tl, CELL)[["robot", "from_x", "to_x"]].to_dict("records") == [
        {"robot": 0, "from_x": 104.0, "to_x": 160.0}
    ]


def test_a_trajectory_allows_what_its_sampling_allows():
    tr = pd.DataFrame({"time_s": [0.0, 1.0, 2.0], "robot": 0, "x_cm": [100.0, 108.0, 116.0], "state": "going_to_dig"})
    assert len(jumps(tr, CELL)) == 2
    assert jumps(tr, CELL, max_cells=3).empty


def test_state_changes_do_not_end_a_standstill():
    tl = timeline(
        [
            (0.0, 0, 96.0, 0, "going_to_dig"),
            (10.0, 0, 100.0, 0, "going_to_dig"),  # arrives at 100
            (30.0, 0, 100.0, 0, "pushing"),
            (50.0, 0, 100.0, 0, "going_to_dig"),
            (70.0, 0, 100.0, 0, "pushing"),
            (400.0, 0, 104.0, 0, "pushing"),  # the first move: 390 s in one cell
            (401.0, 0, 108.0, 0, "pushing"),
        ]
    )
    s = standstills(tl, 1800.0)
    first = s[s.x_cm == 100.0].iloc[0]
    assert (first.t0, first.t1, first.duration_s, first.x_cm, first.lane) == (10.0, 400.0, 390.0, 100.0, 0)
    assert first.states == "going_to_dig,pushing"
    # the last stay runs to the run's end
    assert s[s.x_cm == 108.0].duration_s.tolist() == [1800.0 - 401.0]


def test_a_move_a_lane_change_digging_or_home_ends_a_standstill():
    tl = timeline(
        [
            (0.0, 0, 100.0, 0, "going_to_dig"),
            (50.0, 0, 100.0, 1, "going_to_dig"),  # lane change: a new stay
            (100.0, 0, 100.0, 1, "digging"),  # digging: no stay
            (500.0, 0, 100.0, 1, "turning"),  # after digging: a new stay
            (520.0, 0, 0.0, 1, "going_home"),  # at home: no stay
            (1000.0, 0, 0.0, 1, "resting"),
        ]
    )
    s = standstills(tl, 1800.0).sort_values("t0")
    assert s[["t0", "t1", "lane"]].values.tolist() == [[0.0, 50.0, 0], [50.0, 100.0, 1], [500.0, 520.0, 1]]


def test_standstills_are_kept_from_min_s_longest_first():
    tl = timeline(
        [
            (0.0, 0, 100.0, 0, "going_to_dig"),
            (100.0, 0, 104.0, 0, "going_to_dig"),
            (400.0, 0, 108.0, 0, "going_to_dig"),
            (0.0, 1, 200.0, 0, "going_home"),
            (700.0, 1, 0.0, 0, "going_home"),
        ]
    )
    s = standstills(tl, 1800.0, min_s=200.0)
    assert s[["robot", "duration_s"]].values.tolist() == [[0, 1400.0], [1, 700.0], [0, 300.0]]
    assert standstills(tl, 1800.0, min_s=2000.0).empty


@pytest.mark.parametrize("fn", [lambda df: jumps(df, CELL), lambda df: standstills(df, 10.0)])
def test_a_table_without_its_columns_is_refused(fn):
    with pytest.raises(ValueError, match="missing column"):
        fn(pd.DataFrame({"time_s": [0.0]}))
