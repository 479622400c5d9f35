"""Fault specs: three small frozen types behind one constructor, Fault(...), with one-line errors."""

from __future__ import annotations

import dataclasses
import pickle
from pathlib import Path

import pytest

from acr_des import Fault, ParamError, Params, load_scenario
from acr_des.params import PlacedFault, RobotFailure, StretchFailure
from acr_des.sweep import params_hash


def test_fault_returns_the_kind_its_keywords_name() -> None:
    placed = Fault(x_cm=100.0, theta_deg=30.0)
    robot = Fault(robot=0, at_s=600.0, theta_deg=None)
    stretch = Fault(at_s=900.0, x_range_cm=(200.0, 260.0))
    assert type(placed) is PlacedFault and placed.present_at_start
    assert type(robot) is RobotFailure and not robot.present_at_start
    assert type(stretch) is StretchFailure and not stretch.present_at_start
    assert all(isinstance(f, Fault) for f in (placed, robot, stretch))
    assert (placed.x_cm, placed.theta_deg, placed.lane, placed.tunnel) == (100.0, 30.0, 0, 0)
    assert (robot.robot, robot.at_s, robot.theta_deg) == (0, 600.0, None)
    assert stretch.x_range_cm == (200.0, 260.0) and stretch.tunnel == 0
    # each kind holds only its own fields
    assert {f.name for f in dataclasses.fields(placed)} == {"x_cm", "theta_deg", "lane", "tunnel"}
    assert {f.name for f in dataclasses.fields(robot)} == {"robot", "at_s", "theta_deg"}
    assert {f.name for f in dataclasses.fields(stretch)} == {"at_s", "x_range_cm", "theta_deg", "tunnel"}


def test_positional_arguments_keep_the_order_of_before() -> None:
    assert Fault(150.0, 90.0) == PlacedFault(x_cm=150.0, theta_deg=90.0)
    assert Fault(None, None, 1, 5.0) == RobotFailure(robot=1, at_s=5.0)
    with pytest.raises(ParamError, match="given twice"):
        Fault(150.0, x_cm=1.0)


def test_frozen_and_hashable_and_picklable() -> None:
    for f in (Fault(x_cm=100.0, lane=1, tunnel=2), Fault(robot=3, at_s=1.0), Fault(at_s=2.0, x_range_cm=[1, 2])):
        with pytest.raises(dataclasses.FrozenInstanceError):
            f.theta_deg = 5.0  # type: ignore[misc]
        assert pickle.loads(pickle.dumps(f)) == f and hash(f) == hash(pickle.loads(pickle.dumps(f)))
        assert dataclasses.replace(f, theta_deg=10.0).theta_deg == 10.0


@pytest.mark.parametrize(
    ("fault", "table"),
    [
        # the tables (keys, order, values) the one type of before wrote: the parameter hashes stay
        (Fault(x_cm=1.0), {"x_cm": 1.0, "lane": 0}),
        (Fault(x_cm=80.0, theta_deg=30.0, tunnel=3), {"x_cm": 80.0, "theta_deg": 30.0, "lane": 0, "tunnel": 3}),
        (Fault(x_cm=80.0, lane=1), {"x_cm": 80.0, "lane": 1}),
        (Fault(robot=2, at_s=200.0), {"robot": 2, "at_s": 200.0, "lane": 0}),
        (Fault(robot=2, at_s=200.0, theta_deg=45.0), {"theta_deg": 45.0, "robot": 2, "at_s": 200.0, "lane": 0}),
        (
            Fault(at_s=300.0, x_range_cm=(100.0, 200.0), tunnel=1),
            {"at_s": 300.0, "lane": 0, "x_range_cm": [100.0, 200.0], "tunnel": 1},
        ),
    ],
)
def test_to_dict_is_the_table_of_before_and_round_trips(fault: Fault, table: dict) -> None:
    assert fault.to_dict() == table and list(fault.to_dict()) == list(table)
    assert Fault(**fault.to_dict()) == fault
    if isinstance(fault, PlacedFault) and fault.x_cm < 20.0:
        return  # a body that would reach into the home area: no Params holds it
    p = Params(tunnels=4, faults=[fault])
    assert Params.from_dict(p.to_dict()) == p
    assert Params.from_dict(p.to_dict()).faults[0] == fault


def test_parameter_hashes_of_scenarios_with_every_kind_are_unchanged() -> None:
    # The three fault types left these hashes as they were with one Fault type (1c2670fdd19e67a2,
    # 47b873aaefefa63c, 82cff008d8456bc7 at the branch point); the values below are those after
    # three physics parameters were added (wait_limit_s, fault_physics.push_contacts and .friction,
    # issue 17) and the four calibrated values refitted under them (b3aad6a4..., ee91a904...,
    # 50527397...); then after issue 24's physics parameters and refit (f5390c58..., ebb29361...,
    # c6d8891e...), after its room poll of 0.1 s and second refit (863526f3..., d57cd52c...,
    # c8aed465...), after issue 25 set the calibrated defaults to the posterior medians (b3a41b05...,
    # f597405d...), and after the pusher's follow (push_follow_cm) and the posterior rerun under it.
    assert params_hash(load_scenario("paper")) == "7a9b12e1c42eaf64"
    assert params_hash(load_scenario("midrun_failure")) == "6d2d939d221803e0"
    p = Params(tunnels=4, faults=[Fault(x_cm=80.0, theta_deg=30.0, tunnel=3), Fault(at_s=3.0, x_range_cm=(1, 90))])
    assert params_hash(p) == "77c058e544be1b51"


def test_toml_fault_tables_load_to_the_three_kinds(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text(
        "tunnels = 2\nn_robots = 3\n"
        "[[faults]]\nx_cm = 150.0\ntheta_deg = 90.0\n"
        "[[faults]]\nrobot = 1\nat_s = 100.0\n"
        "[[faults]]\nat_s = 50.0\nx_range_cm = [50.0, 250.0]\ntunnel = 1\n"
    )
    kinds = [type(f) for f in load_scenario(path).faults]
    assert kinds == [PlacedFault, RobotFailure, StretchFailure]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({}, "exactly one of x_cm"),
        ({"x_cm": 150.0, "robot": 0, "at_s": 1.0}, "exactly one of x_cm"),
        ({"x_cm": "a"}, r"faults\.x_cm = 'a' must be a number"),
        ({"x_cm": float("nan")}, r"faults\.x_cm = nan must be a number"),
        ({"x_cm": 10**400}, r"faults\.x_cm = 1000.*\.\.\.\(401 chars\) must be a number"),
        ({"x_cm": 1.0, "theta_deg": 91.0}, r"faults\.theta_deg = 91\.0 is out of range"),
        ({"x_cm": 1.0, "lane": 2}, r"faults\.lane = 2 must be 0 or 1"),
        ({"x_cm": 1.0, "tunnel": -1}, r"faults\.tunnel = -1 must be a tunnel's index"),
        ({"robot": 0}, r"faults\.at_s = None must be a time"),
        ({"robot": -1, "at_s": 0.0}, r"faults\.robot = -1 must be an active robot's index"),
        ({"robot": 0, "at_s": float("inf")}, r"faults\.at_s = inf must be a time"),
        ({"at_s": 1.0, "x_range_cm": (100.0, 50.0)}, r"faults\.x_range_cm = \(100\.0, 50\.0\) must be"),
        ({"at_s": 1.0, "x_range_cm": "ab"}, r"faults\.x_range_cm = 'ab' must be"),
        ({"x_cm": 1.0, "bogus": 1}, r"unknown parameter 'faults\.bogus'"),
        # keywords a kind does not take: once kept and ignored, now named
        ({"x_cm": 1.0, "at_s": 5.0}, r"faults\.at_s = 5\.0: a body present from t = 0"),
        ({"robot": 0, "at_s": 5.0, "lane": 1}, r"faults\.lane = 1: a robot that fails stays in the lane"),
        ({"robot": 0, "at_s": 5.0, "tunnel": 2}, r"faults\.tunnel = 2: a named robot fails in whichever"),
        ({"at_s": 5.0, "x_range_cm": (1, 2), "lane": 1}, r"faults\.lane = 1: a robot that fails"),
    ],
)
def test_bad_faults_are_one_line_param_errors(kwargs: dict, message: str) -> None:
    with pytest.raises(ParamError, match=message) as e:
        Fault(**kwargs)
    assert "\n" not in str(e.value)


def test_fault_tables_with_keys_that_are_not_names() -> None:
    with pytest.raises(ParamError, match="not a parameter name"):
        Params(faults=[{1: 2}])
    with pytest.raises(ParamError, match="neither a Fault nor a table"):
        Params(faults=[3])


def test_a_body_that_cannot_fit_across_the_tunnel_is_refused_and_one_that_just_fits_stands() -> None:
    with pytest.raises(ParamError) as err:
        Params(robot_length_cm=50.0, faults=[Fault(x_cm=150.0, theta_deg=90.0)])
    assert str(err.value) == (
        "faults.theta_deg = 90: the body would need 50.0 cm across a tunnel of tunnel_width_cm = 40 "
        "(allowed: angles at which it fits)"
    )
    # exactly the tunnel's width across (40 cm at 90 degrees): it fits
    assert Params(robot_length_cm=40.0, faults=[Fault(x_cm=150.0, theta_deg=90.0)]).faults
