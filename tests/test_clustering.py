"""Clustering measures and per-robot rates on small hand-built tables whose answers are worked out exactly below."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd
import pytest

from acr_des.analysis import density, first_passes, per_robot_rates, share_near_body
from acr_des.analysis.runs_by import clustering_by_run, exit_times, track_at
from acr_des.plots import density_map

END = 100.0


def _timeline() -> pd.DataFrame:
    rows = [
        # robot 0: in at 10 s (x 50), at 150 from 30 s, back at 50 from 60 s, home at 80 s
        (0.0, 0, 0.0, "at_home"),
        (10.0, 0, 50.0, "going_to_dig"),
        (30.0, 0, 150.0, "going_to_dig"),
        (60.0, 0, 50.0, "going_home"),
        (80.0, 0, 0.0, "at_home"),
        # robot 1: at 140 from 20 s, fails there at 50 s (a body from then on: counted nowhere)
        (0.0, 1, 0.0, "at_home"),
        (20.0, 1, 140.0, "going_to_dig"),
        (50.0, 1, 140.0, "faulty"),
        # robot 2 joins at 40 s straight at 250 (a hand-built frame need not hop) and stays to the end
        (40.0, 2, 250.0, "digging"),
        # robot 3 rests at home the whole time
        (0.0, 3, 0.0, "resting"),
    ]
    tl = pd.DataFrame(rows, columns=["time_s", "robot", "x_cm", "state"])
    return tl.sample(frac=1.0, random_state=1)  # the functions must not rely on the row order


def _fault_track() -> pd.DataFrame:
    # the body at 150 from t = 0, pushed to 100 at 55 s, out of the tunnel at 90 s
    return pd.DataFrame({"time_s": [0.0, 55.0, 90.0], "fault": 0, "x_cm": [150.0, 100.0, -20.0], "lanes": [2, 2, 0]})


def test_density_is_robot_time_per_cell() -> None:
    d = density(_timeline(), end_s=END, length_cm=300.0, dt_s=50.0, dx_cm=100.0)
    # [0, 50): r0 20 s at 50; r0 20 s + r1 30 s at 100-200; r2 10 s at 250
    # [50, 100): r0 20 s at 50; r0 10 s at 150; r2 50 s at 250
    want = {
        (0.0, 0.0): 20.0, (0.0, 100.0): 50.0, (0.0, 200.0): 10.0,
        (50.0, 0.0): 20.0, (50.0, 100.0): 10.0, (50.0, 200.0): 50.0,
    }  # fmt: skip
    got = {(r.t0_s, r.x0_cm): r.robot_s for r in d.itertuples()}
    assert got == pytest.approx(want)
    # robots per metre: robot_s / 50 s / 100 cm * 100
    assert d.per_m.tolist() == pytest.approx([0.4, 1.0, 0.2, 0.4, 0.2, 1.0])
    assert d.robot_s.sum() == pytest.approx(20 + 30 + 20 + 30 + 60)  # every stay in the tunnel, once


def test_density_keeps_the_short_last_bins() -> None:
    d = density(_timeline(), end_s=END, length_cm=300.0, dt_s=40.0, dx_cm=250.0)
    assert sorted(set(zip(d.t0_s, d.t1_s, strict=True))) == [(0.0, 40.0), (40.0, 80.0), (80.0, 100.0)]
    last = d[(d.t0_s == 80.0) & (d.x0_cm == 250.0)].iloc[0]
    assert (last.x1_cm, last.robot_s) == (300.0, 20.0)
    assert last.per_m == pytest.approx(20.0 / 20.0 / 50.0 * 100.0)
    with pytest.raises(ValueError, match="dt_s"):
        density(_timeline(), end_s=END, length_cm=300.0, dt_s=0.0)


def test_share_of_robot_time_near_the_body() -> None:
    s = share_near_body(_timeline(), _fault_track(), end_s=END, body_cm=32.0, windows=((0.0, 50.0), (50.0, 100.0)))
    # [0, 50): in the tunnel 80 robot-s (r0 20 + 20, r1 30, r2 10); near the body at 150: r0 at 150 (20), r1 at 140 (30)
    # [50, 100): in the tunnel 80 (r0 10 + 20, r2 50); near: r0 at 150 until the body moves at 55 s (5)
    assert s.near_s.tolist() == [50.0, 5.0]
    assert s.tunnel_s.tolist() == [80.0, 80.0]
    assert s.share.tolist() == [50.0 / 80.0, 5.0 / 80.0]
    none = share_near_body(_timeline(), _fault_track(), end_s=END, body_cm=32.0, windows=((0.0, 5.0),))
    assert math.isnan(none.share.iloc[0]) and none.tunnel_s.iloc[0] == 0.0


def test_first_passes_of_the_body() -> None:
    f = first_passes(_timeline(), _fault_track(), end_s=END, body_cm=32.0)
    # r0 at 150 is past only once the body is at 100 (55 s); r1 never; r2 at 250 from 40 s; r3 never enters
    got = dict(zip(f.robot, f.first_pass_s, strict=True))
    assert got[0] == 55.0 and got[2] == 40.0 and math.isnan(got[1]) and math.isnan(got[3])
    assert f.first_pass_s.min() == 40.0
    # a body gone from the tunnel (90 s) is passed by nobody: robot 2 joining at 92 s instead
    late = _timeline()
    late.loc[late.robot == 2, "time_s"] = 92.0
    got = first_passes(late, _fault_track(), end_s=END, body_cm=32.0).set_index("robot").first_pass_s
    assert math.isnan(got[2]) and got[0] == 55.0


def test_density_map_draws_the_frame() -> None:
    d = density(_timeline(), end_s=END, length_cm=300.0, dt_s=50.0, dx_cm=100.0)
    fig = density_map(d, _fault_track())
    ax = fig.axes[0]
    mesh = ax.collections[0]
    # rows: stretches of tunnel from home; columns: time bins
    np.testing.assert_allclose(np.asarray(mesh.get_array()).reshape(3, 2), [[0.4, 0.4], [1.0, 0.2], [0.2, 1.0]])
    assert ax.get_xlim() == (0.0, END / 60.0) and ax.get_ylim() == (0.0, 300.0)
    assert ax.get_legend() is not None


def test_per_robot_rates_count_only_the_time_present() -> None:
    robots = pd.DataFrame(
        {"robot": [0, 1], "pellets": [6, 3], "trips": [12, 3], "active_s": [900.0, 450.0], "joined_s": [0.0, 900.0]}
    )
    r = per_robot_rates(robots, 1800.0)
    # robot 0: 1800 s present, 6 pellets -> 12 per hour; robot 1 joined at 900 s: 900 s, 3 pellets -> 12 per hour
    assert r.present_s.tolist() == [1800.0, 900.0]
    assert r.pellets_per_h.tolist() == [12.0, 12.0]
    assert r.trips_per_h.tolist() == [24.0, 12.0]
    assert r.active_share.tolist() == [0.5, 0.5]
    old = per_robot_rates(robots.drop(columns="joined_s"), 1800.0)  # a table from before arrivals
    assert old.present_s.tolist() == [1800.0, 1800.0]
    with pytest.raises(ValueError, match="joined_s"):
        per_robot_rates(robots, 900.0)


# --- the per-run measures of the curriculum study and claims C29-C30 (acr_des/analysis/runs_by.py) -------


def _two_runs() -> tuple[pd.DataFrame, pd.DataFrame]:
    """Run "a" is the frames above; in run "b" the body never moves and robot 2 never comes."""
    tl_b = _timeline()[lambda t: t.robot != 2]
    ft_b = _fault_track().iloc[:1]
    tl = pd.concat([_timeline().assign(run="a"), tl_b.assign(run="b")], ignore_index=True)
    ft = pd.concat([_fault_track().assign(run="a"), ft_b.assign(run="b")], ignore_index=True)
    return tl, ft


def test_clustering_by_run_is_share_near_body_and_first_passes_run_by_run() -> None:
    tl, ft = _two_runs()
    got = clustering_by_run(tl, ft, ["run"], end_s=END, body_cm=32.0, early=(0.0, 50.0), late=(50.0, 100.0))
    a, b = (got.set_index("run").loc[k] for k in ("a", "b"))
    assert (a.share_early, a.share_late, a.first_pass_s) == (50.0 / 80.0, 5.0 / 80.0, 40.0)  # as worked out above
    # run b: [0, 50) in the tunnel r0 20 + 20, r1 30 = 70, near the body at 150: r0 20, r1 30;
    # [50, 100): r0 10 at 150 (near) + 20 at 50; nobody ever gets 32 cm past 150
    assert (b.share_early, b.share_late) == (50.0 / 70.0, 10.0 / 30.0) and math.isnan(b.first_pass_s)
    assert got.share_diff.tolist() == pytest.approx([45.0 / 80.0, 50.0 / 70.0 - 10.0 / 30.0])


def test_exit_times_are_the_first_row_out_of_the_tunnel_censored_at_the_end() -> None:
    _, ft = _two_runs()
    ft = pd.concat([ft, ft[ft.run == "a"].assign(time_s=lambda t: t.time_s + 5.0)])  # a later row out: not first
    e = exit_times(ft, ["run"], end_s=END).set_index("run")
    assert e.exit_s["a"] == 90.0 and math.isnan(e.exit_s["b"])
    assert e.exited.tolist() == [True, False] and e.time_s.tolist() == [90.0, END]


def test_track_at_is_the_median_body_over_runs() -> None:
    _, ft = _two_runs()
    third = _fault_track().assign(run="c", x_cm=[200.0, 200.0, 200.0], lanes=2)
    t = track_at(pd.concat([ft, third]), "run", np.array([0.0, 54.0, 55.0, 95.0]))
    # at 55 s: a at 100, b at 150, c at 200; at 95 s: a out (-20), b 150, c 200
    assert t.x_cm.tolist() == [150.0, 150.0, 150.0, 150.0]
    two = track_at(ft, "run", np.array([0.0, 60.0, 95.0]))
    assert two.x_cm.tolist() == [150.0, 125.0, 65.0]
