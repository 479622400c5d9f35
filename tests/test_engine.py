"""The engine's seams: construction apart from start, one world, one config copied once."""

from __future__ import annotations

import math

import pytest

from acr_des import Fault, load_scenario, run_replicate
from acr_des.engine.model import Model
from acr_des.engine.world import RobotConfig


def test_model_builds_and_schedules_nothing_until_start() -> None:
    p = load_scenario("paper").with_overrides({"duration_s": 120.0, "trajectory_dt_s": 10.0})
    m = Model(p, 3)
    assert math.isinf(m.env.peek()) and m.env.now == 0.0  # no process, no event
    assert len(m.faults) == 1 and m.records.timeline == []  # the world is built: the body is placed
    m.start()
    assert m.env.peek() == 0.0
    with pytest.raises(RuntimeError, match="started already"):
        m.start()


def test_run_starts_a_model_that_was_not_started_and_equals_run_replicate() -> None:
    p = load_scenario("paper").with_overrides({"duration_s": 300.0})
    m = Model(p, 5)
    m.run()
    ref = run_replicate(p, 5)
    assert sum(d.pellets for d in m.records.deposits) == ref.summary["total_pellets"]
    assert len(m.records.contacts) == len(ref.contacts)


def test_robots_read_one_config_and_one_world() -> None:
    p = load_scenario("paper").with_overrides({"n_robots": 4, "faults": [Fault(robot=1, at_s=50.0)]})
    m = Model(p, 0)
    cfgs = {id(r.cfg) for r in m.robots}
    assert len(cfgs) == 1 and m.robots[0].cfg == RobotConfig.from_params(p)
    assert all(r.world is m.world for r in m.robots)
    for r in m.robots:  # the robot holds no Params and no model
        assert not hasattr(r, "p") and not hasattr(r, "model")
    with pytest.raises(AttributeError):  # frozen
        m.robots[0].cfg.give_up_s = 1.0  # type: ignore[misc]


def test_one_next_failure_time_per_robot() -> None:
    p = load_scenario("paper").with_overrides(
        {"n_robots": 3, "faults": [Fault(robot=1, at_s=50.0), Fault(at_s=80.0, x_range_cm=(100.0, 200.0))]}
    )
    m = Model(p, 0)
    assert [r.fail_at for r in m.robots] == [80.0, 50.0, 80.0]
    assert len(m.scheduled_failures) == 2
