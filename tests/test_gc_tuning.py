"""The run's garbage-collector threshold: scaled with the robots, restored afterwards."""

from __future__ import annotations

import gc

import pytest

from acr_des import Params, run_replicate
from acr_des.engine.gc_tuning import ALLOCATIONS_PER_ROBOT, gc_threshold_for


@pytest.fixture
def thresholds():
    old = gc.get_threshold()
    yield old
    gc.set_threshold(*old)


def test_the_threshold_scales_with_robots_and_comes_back(thresholds):
    gc.set_threshold(700, 10, 10)
    with gc_threshold_for(5000):
        assert gc.get_threshold() == (ALLOCATIONS_PER_ROBOT * 5000, 10, 10)
    assert gc.get_threshold() == (700, 10, 10)
    with gc_threshold_for(3):  # never lowered
        assert gc.get_threshold() == (700, 10, 10)


def test_it_comes_back_after_an_error_and_leaves_a_disabled_collector_alone(thresholds):
    gc.set_threshold(700, 10, 10)
    with pytest.raises(RuntimeError), gc_threshold_for(5000):
        raise RuntimeError("boom")
    assert gc.get_threshold() == (700, 10, 10)
    gc.set_threshold(0, 10, 10)
    with gc_threshold_for(5000):
        assert gc.get_threshold() == (0, 10, 10)


def test_a_run_restores_the_threshold_and_its_results_do_not_depend_on_it(thresholds):
    p = Params().with_overrides({"n_robots": 30, "tunnels": 10, "duration_s": 120.0})
    gc.set_threshold(123, 4, 5)
    a = run_replicate(p, seed=3)
    assert gc.get_threshold() == (123, 4, 5)
    gc.set_threshold(0)  # collections off: refcounting alone; the tables must be the same
    b = run_replicate(p, seed=3)
    assert a.summary["n_events"] == b.summary["n_events"] > 0
    for name, df in a.tables().items():
        assert df.equals(b.tables()[name]), name
