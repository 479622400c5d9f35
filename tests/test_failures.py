"""Mid-run failures: a named robot, or the first robot to pass a stretch (Fault(at_s, x_range_cm))."""

from __future__ import annotations

import math

import pytest
from conftest import quiet_params

from acr_des import Fault, run_replicate

EXACT = {"rel": 1e-9, "abs": 1e-9}


def test_a_zone_failure_strikes_the_first_robot_whose_centre_enters_the_stretch() -> None:
    p = quiet_params(n_robots=1, faults=[Fault(at_s=0.0, x_range_cm=(100.0, 104.0))], duration_s=60.0)
    hop = p.cell_cm / p.speed_cm_s
    body = round(p.robot_length_cm / p.cell_cm)
    # the centre is at (lo + body / 2) * dx; it first lies in [100, 104) at lo = 21, after body + 21 hops
    lo = round(100.0 / p.cell_cm - body / 2)
    res = run_replicate(p, 0)
    first = res.fault_track.iloc[0]
    assert first.time_s == pytest.approx((body + lo) * hop, **EXACT)
    assert (first.x_cm, first.theta_deg, first.lanes) == (100.0, 0.0, 1)
    s = res.summary
    assert (s["n_faults"], s["faults_pending"]) == (1, 0)
    assert s["first_failure_s"] == pytest.approx(first.time_s, **EXACT)
    assert res.robots.failed.tolist() == [True]


def test_a_zone_failure_waits_for_its_time() -> None:
    p = quiet_params(n_robots=1, faults=[Fault(at_s=100.0, x_range_cm=(100.0, 200.0))], duration_s=600.0)
    res = run_replicate(p, 0)
    first = res.fault_track.iloc[0]
    assert first.time_s >= 100.0 and 100.0 <= first.x_cm < 200.0


def test_each_zone_fault_is_one_failure_of_a_different_robot() -> None:
    zone = Fault(at_s=50.0, x_range_cm=(50.0, 250.0))
    p = quiet_params(n_robots=3, faults=[zone, zone], duration_s=900.0)
    res = run_replicate(p, 2)
    assert res.summary["n_faults"] == 2 and res.summary["faults_pending"] == 0
    assert res.robots.failed.sum() == 2


def test_a_failure_whose_robot_never_enters_stays_pending() -> None:
    # P_e = 0 from the start: robot 0 rests at home for good, so its failure never strikes
    p = quiet_params(n_robots=1, entrance_initial=0.0, faults=[Fault(robot=0, at_s=10.0)], duration_s=300.0)
    s = run_replicate(p, 0).summary
    assert (s["n_faults"], s["faults_pending"]) == (0, 1)
    assert math.isnan(s["first_failure_s"])


def test_zone_faults_validate_their_stretch() -> None:
    from acr_des import ParamError, Params

    with pytest.raises(ParamError, match="x_range_cm"):
        Params(faults=(Fault(at_s=0.0, x_range_cm=(400.0, 500.0)),))
    assert Params(faults=[{"at_s": 5.0, "x_range_cm": [10.0, 20.0]}]).faults[0].x_range_cm == (10.0, 20.0)
