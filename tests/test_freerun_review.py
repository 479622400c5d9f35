"""A hostile review of the free-run engine (issue 20): both engines, every record, exactly.

Each case runs engine "hops" (one event per cell, the reference) and engine "runs" (free runs)
and compares every record by ``repr`` (floats round-trip, so equal text is equal bits): the
tables, the robots and tunnels rows, the summary, the final lattice and the faulty bodies. The
free-run side also runs in many ``Model.run(until)`` steps with ``check_invariants`` between.
The cases are the settings that stress free runs most: crowded short tunnels, high wall-contact
rates, pushes counted per attempt, every policy, a site with every fault kind, squeezes, bounded
waits, small trajectory steps, hop_jitter at the free-run threshold. ``bench/freerun_fuzz.py``
draws random ones.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest

from acr_des import Fault, load_scenario
from acr_des.engine.model import Model
from acr_des.errors import ParamError
from acr_des.params import Params
from acr_des.policies import REGISTRY

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from freerun_fuzz import fingerprint  # noqa: E402  (the one fingerprint of a model's records; bench draws random cases)

POLICIES = tuple(REGISTRY)  # every policy, a new one included
RECORDS = {"record_timeline": True, "trajectory_dt_s": 1.7, "map_snapshots_s": [200.0, 600.0]}


def run(p: Params, seed: int, engine: str, steps: int = 0) -> Model:
    """Run a replicate; with ``steps``, first in that many equal ``Model.run(until)`` steps, checked between."""
    m = Model(p, seed, engine=engine)
    for i in range(1, steps):
        m.run(until=p.duration_s * i / steps)
        m.check_invariants()
    m.run()
    m.check_invariants()
    return m


def assert_same(p: Params, seed: int, steps: int = 0) -> None:
    a = fingerprint(run(p, seed, "hops"))
    b = fingerprint(run(p, seed, "runs", steps))
    assert [k for k in a if a[k] != b[k]] == []


def paper(**over: Any) -> Params:
    return load_scenario("paper").with_overrides(over)


CASES: dict[str, dict[str, Any]] = {
    # 40 robots in the shortest tunnel: every run is cut short by a body
    "crowd_short_per_attempt": {
        **RECORDS,
        "n_robots": 40,
        "tunnel_length_cm": 64.0,
        "faults": [],
        "policy": "push_always",
        "fault_physics.push_contacts": "per_attempt",
        "wall_contact_rate": 0.05,
        "duration_s": 600.0,
    },
    "crowd_fault_episode": {
        **RECORDS,
        "n_robots": 30,
        "tunnel_length_cm": 120.0,
        "faults": [Fault(x_cm=80.0, theta_deg=90.0)],
        "policy": "acr",
        "wall_contact_rate": 0.3,
        "duration_s": 600.0,
    },
    # squeezes and bounded waits, a one-robot face
    "squeeze_bounded": {
        **RECORDS,
        "n_robots": 15,
        "fault_physics.squeeze_no_gap": 0.9,
        "wait_limit_s": 3.0,
        "face_capacity": 1,
        "faults": [Fault(x_cm=150.0, theta_deg=90.0), Fault(x_cm=60.0, theta_deg=45.0)],
        "duration_s": 900.0,
    },
    # failures of every kind at a high rate, in a site of three tunnels
    "failures_site": {
        **RECORDS,
        "n_robots": 20,
        "tunnels": 3,
        "failure_rate_per_h": 200.0,
        "faults": [
            Fault(robot=1, at_s=40.0),
            Fault(at_s=10.0, x_range_cm=(0.0, 300.0)),
            Fault(at_s=100.0, x_range_cm=(40.0, 80.0)),
        ],
        "duration_s": 600.0,
    },
    # the smallest jitter that still allows free runs, and the largest
    "jitter_threshold": {**RECORDS, "hop_jitter": 1e-6, "n_robots": 10, "wall_contact_rate": 0.2, "duration_s": 900.0},
    "jitter_large": {**RECORDS, "hop_jitter": 0.99, "n_robots": 10, "duration_s": 900.0},
    # coarse cells (a one-cell body), fast robots, short give-up: the clock checks end runs
    "coarse_cells": {
        **RECORDS,
        "cell_cm": 32.0,
        "n_robots": 12,
        "speed_cm_s": 40.0,
        "give_up_s": 3.0,
        "policy": "push_fixed",
        "duration_s": 600.0,
    },
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_engines_agree_on_hard_settings(name: str) -> None:
    p = paper(**CASES[name])
    assert_same(p, 1)
    assert_same(p, 2, steps=17)


@pytest.mark.parametrize("policy", POLICIES)
def test_engines_agree_for_every_policy(policy: str) -> None:
    p = paper(**RECORDS, policy=policy, n_robots=12, duration_s=900.0, wall_contact_rate=0.05)
    assert_same(p, 3, steps=11)


def test_engines_agree_on_a_network_with_every_fault_kind() -> None:
    over: dict[str, Any] = {
        "tunnels": 6,
        "n_robots": 18,
        "duration_s": 900.0,
        "failure_rate_per_h": 1.0,
        "map_snapshots_s": [450.0, 900.0],
        "record_timeline": True,
        "trajectory_dt_s": 11.0,
        "faults": [
            Fault(x_cm=150.0, theta_deg=90.0, tunnel=0),
            Fault(x_cm=80.0, theta_deg=30.0, tunnel=3),
            Fault(robot=2, at_s=200.0),
            Fault(at_s=300.0, x_range_cm=(100.0, 200.0), tunnel=1),
        ],
    }
    for policy in ("acr", "push_always"):
        assert_same(load_scenario("network").with_overrides({**over, "policy": policy}), 5, steps=7)


def test_the_trajectory_sampler_reads_sleepers_without_waking_them() -> None:
    # a sampler that woke every robot each trajectory_dt_s would cut every run to that length and
    # leave each cut run's event in SimPy's queue: many more events than the hop engine's queue
    free = {"faults": [], "tunnel_length_cm": 3000.0, "wall_contact_rate": 0.0, "wall_contact_rate_face": 0.0}
    p = paper(**free, n_robots=6, trajectory_dt_s=0.25, duration_s=120.0)
    m = Model(p, 4, engine="runs")
    m.run(until=100.0)
    pending = len(m.env._queue)
    assert pending < 3 * p.n_robots, f"{pending} events pending for {p.n_robots} robots"
    m.run()
    assert fingerprint(m) == fingerprint(run(p, 4, "hops"))


# --- found by this review: a robot pushed along while in a hop -----------------------------

# one-cell bodies pushed without a new contact per attempt (push_contacts = "episode"): a robot
# going to dig is pushed back home mid-hop by one going home, which then takes the cell it left
PUSHED_MID_HOP: dict[str, Any] = {
    "n_robots": 17,
    "policy": "push_always",
    "duration_s": 60.0,
    "tunnels": 3,
    "failure_rate_per_h": 60.0,
    "cell_cm": 32.0,
    "tunnel_width_cm": 60.0,
    "speed_cm_s": 40.0,
    "face_capacity": 1,
    "wait_limit_s": None,
    "wall_contact_rate": 0.0,
    "fault_physics.push_contacts": "episode",
    "fault_physics.squeeze_no_gap": 0.0,
    "fault_physics.push_success": 1.0,
    "fault_physics.friction": 0.0,
    "fault_physics.push_s": 0.3,
    "maneuver_min_s": 0.0,
    "maneuver_max_s": 2.0,
    "give_up_s": 3.0,
    "rest_s": 10.0,
    "entrance_step": 0.0,
    "reversal_probability": 1.0,
    "contact_trigger": "any",
    "record_timeline": True,
    "trajectory_dt_s": 3.0,
    "faults": [],
}


@pytest.mark.parametrize("engine", ["hops", "runs"])
def test_a_robot_pushed_during_a_hop_goes_on_from_its_body(engine: str) -> None:
    # its hop loop went on from the cell it held before the push: it jumped back a cell and
    # freed a cell of the robot that had pushed it (the lattice then lost a body's cell)
    p = paper(**PUSHED_MID_HOP)
    m = Model(p, 784497, engine=engine)
    m.start()

    def check() -> Any:
        while True:
            yield m.env.timeout(0.0913)
            m.check_invariants()

    m.env.process(check())
    m.run()
    assert fingerprint(m) == fingerprint(run(p, 784497, "hops"))


# --- found by this review: a trip of no time ----------------------------------------------


def test_a_zero_turn_time_is_refused_in_one_line() -> None:
    # a robot entering meets a body at the tunnel's first cell, reverses, turns at home in
    # turn_s = 0 and is home again: a trip of no time, then the next (P_e stays 1), forever at
    # t = 0 in both engines. turn_s is now one of the steps params/limits.py bounds
    over = {"reversal_probability": 1.0, "entrance_step": 0.0, "contact_trigger": "any", "faults": []}
    with pytest.raises(ParamError, match=r"^turn_s = 0 s is too short") as e:
        paper(**over, n_robots=3, turn_s=0.0, duration_s=60.0)
    assert "\n" not in str(e.value)


def test_a_short_turn_time_lets_simulated_time_advance() -> None:
    # the same trips with the shortest turn_s allowed for this run: time moves on
    over = {"reversal_probability": 1.0, "entrance_step": 0.0, "contact_trigger": "any", "faults": []}
    p = paper(**over, n_robots=3, turn_s=1e-3, duration_s=60.0)
    m = Model(p, 0)
    m.start()
    k = 0
    while m.env.peek() <= p.duration_s and k < 20_000:
        m.env.step()
        k += 1
    assert k < 20_000, f"{k} events and simulated time stuck at {m.env.now} s"


def test_the_simpy_internals_free_runs_rely_on_are_there() -> None:
    # engine/freerun.py schedules at absolute times on SimPy's queue and moves a process's
    # callback between events; pyproject pins simpy < 5 for it, and this names what broke
    import simpy

    env = simpy.Environment()
    assert isinstance(env._queue, list) and isinstance(next(env._eid), int)

    def proc():
        yield env.timeout(1.0)

    p = env.process(proc())
    env.step()  # the process starts and waits on its timeout
    assert p._resume in p._target.callbacks
