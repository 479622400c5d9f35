"""Skipping the room polls that would find what the last one found changes no result (Robot.next_room_poll).

A robot waiting for turning room looks again every ``room_poll_s``; with no robot asleep in its
tunnel nothing it reads can change before the next event anyone has, so those polls are skipped
and the grid of poll times is kept to the bit. Every table and summary value (``n_events``
included: the skipped polls still count) must equal those of polling every ``room_poll_s``, with
both engines, and the skipping must save SimPy events (else it is not on).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from acr_des import load_scenario
from acr_des.engine.model import Model
from acr_des.engine.robot import Robot
from acr_des.experiment import _result

sys.path.insert(0, str(Path(__file__).parent))
from test_engines import assert_same  # noqa: E402

OUTPUTS = {"record_timeline": True, "trajectory_dt_s": 30.0, "map_snapshots_s": [450.0, 900.0], "duration_s": 900.0}
CASES = [  # (scenario, overrides, policy, seed): the defaults, a crowded tunnel, a site, the reference engine
    ("paper", {}, "baseline", 1),
    ("paper", {}, "acr", 2),
    ("paper", {"n_robots": 8}, "push_always", 3),
    ("no_fault", {}, "acr", 4),
    ("network", {"duration_s": 600.0, "map_snapshots_s": [600.0]}, "acr", 5),
]


def _run(p, seed: int, engine: str, skip: bool, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setattr(Robot, "skip_quiet_polls", skip)
    m = Model(p, seed, engine=engine)
    m.run()
    return _result(m, seed, 0.0), next(m.env._eid)  # SimPy's event counter: events scheduled in the run


@pytest.mark.parametrize("engine", ["runs", "hops"])
@pytest.mark.parametrize(("scenario", "over", "policy", "seed"), CASES)
def test_skipped_polls_change_no_table(scenario, over, policy, seed, engine, monkeypatch) -> None:
    p = load_scenario(scenario).with_overrides({**OUTPUTS, **over, "policy": policy})
    assert p.room_poll_s is not None
    every, n_every = _run(p, seed, engine, False, monkeypatch)
    skipped, n_skipped = _run(p, seed, engine, True, monkeypatch)
    assert_same(every, skipped, f"{scenario}/{policy}/{seed}/{engine} polling every room_poll_s")
    assert n_skipped <= n_every


def test_skipping_saves_events_in_the_paper_scenario(monkeypatch) -> None:
    p = load_scenario("paper").with_overrides({"policy": "baseline"})
    saved = [
        _run(p, seed, "runs", False, monkeypatch)[1] - _run(p, seed, "runs", True, monkeypatch)[1] for seed in range(4)
    ]
    assert sum(saved) > 0, saved
