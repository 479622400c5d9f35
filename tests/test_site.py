"""A site of several tunnels, failures at a rate, and the outputs by tunnel (issue 12). Fast, small networks."""

from __future__ import annotations

import math

import pytest

from acr_des import Fault, ParamError, Params, load_scenario, run_replicate, sweep
from acr_des.engine.model import Model
from acr_des.engine.records import COLUMNS

NET = {"tunnels": 3, "n_robots": 9, "duration_s": 600.0, "faults": []}
TUNNEL_TABLES = ("deposits", "contacts", "fault_track", "trajectory", "timeline", "maps")


def net(**over: object) -> Params:
    return Params().with_overrides({**NET, **over})


def test_invariants_hold_after_every_event_in_a_network_with_all_kinds_of_fault() -> None:
    p = net(
        failure_rate_per_h=6.0,
        tunnel_choice="learned",
        faults=[
            Fault(x_cm=150.0, theta_deg=90.0, tunnel=2),
            Fault(robot=1, at_s=100.0),
            Fault(at_s=50.0, x_range_cm=(50.0, 250.0), tunnel=1),
        ],
    )
    for seed in range(3):
        m = Model(p, seed)
        m.start()
        while m.env.peek() < p.duration_s:
            m.env.step()
            m.check_invariants()
        assert len(m.faults) >= 2


def test_tables_by_tunnel_add_up_to_the_summary() -> None:
    p = net(
        policy="acr",
        failure_rate_per_h=3.0,
        trajectory_dt_s=30.0,
        record_timeline=True,
        map_snapshots_s=[600.0],
        faults=[Fault(x_cm=100.0, theta_deg=90.0, tunnel=1)],
    )
    r = run_replicate(p, 4)
    t = r.tunnels
    assert list(t.columns) == list(COLUMNS["tunnels"]) and list(t.tunnel) == [0, 1, 2]
    assert t.pellets.sum() == r.summary["total_pellets"]
    assert t.trips.sum() == r.summary["trips"]
    assert t.contacts.sum() == len(r.contacts)
    assert t.faults.sum() == r.summary["n_faults"] == r.fault_track.fault.nunique()
    assert (r.deposits.groupby("tunnel").pellets.sum().reindex(t.tunnel, fill_value=0).values == t.pellets.values).all()
    assert (r.contacts.tunnel.value_counts().reindex(t.tunnel, fill_value=0).values == t.contacts.values).all()
    assert r.summary["tunnels_with_pellets"] == int((t.pellets > 0).sum())
    assert r.summary["tunnels_blocked"] == int(t.blocked_at_end.sum())
    tables = r.tables()
    for name in TUNNEL_TABLES:
        assert tables[name].tunnel.between(0, 2).all(), name
    # the fault placed in tunnel 1 is there, and its first row says so
    assert r.fault_track[r.fault_track.fault == 0].tunnel.eq(1).all()
    # one map per tunnel a robot worked in: never more tunnels than it made trips
    maps_per_robot = tables["maps"].groupby("robot").tunnel.nunique()
    assert (maps_per_robot <= r.robots.set_index("robot").trips.reindex(maps_per_robot.index)).all()


def test_a_perpendicular_body_blocks_its_tunnel_at_the_end_and_only_that_one() -> None:
    p = net(
        policy="baseline",
        faults=[Fault(x_cm=150.0, theta_deg=90.0, tunnel=2)],
        **{"fault_physics.nudge_going_to_dig": 0.0, "fault_physics.nudge_going_home": 0.0},
    )
    r = run_replicate(p, 0)
    assert list(r.tunnels.blocked_at_end) == [False, False, True]
    assert r.summary["tunnels_blocked"] == 1


def test_failures_at_a_rate_match_the_exposure() -> None:
    """Breakdowns ~ Poisson(rate x trip time); a robot that reaches home first escapes, so a little fewer."""
    rate = 2.0
    p = net(policy="baseline", failure_rate_per_h=rate, n_robots=12, tunnels=4, duration_s=900.0)
    observed = expected = 0.0
    for seed in range(10):
        r = run_replicate(p, seed)
        assert r.summary["n_faults"] == int(r.robots.failed.sum())  # no placed faults: every one is a breakdown
        observed += r.summary["n_faults"]
        expected += rate / 3600.0 * r.robots.active_s.sum()
    assert abs(observed - expected) <= 3.0 * math.sqrt(expected), (observed, expected)
    # several per run, and none without the rate
    assert run_replicate(p.with_overrides({"failure_rate_per_h": 0.0}), 0).summary["n_faults"] == 0


def test_rate_failures_combine_with_placed_and_scheduled_ones() -> None:
    p = net(failure_rate_per_h=4.0, faults=[Fault(x_cm=150.0, theta_deg=90.0, tunnel=0), Fault(robot=2, at_s=60.0)])
    r = run_replicate(p, 1)
    n_failed = int(r.robots.failed.sum())
    assert r.summary["n_faults"] == 1 + n_failed and n_failed >= 2
    assert bool(r.robots.set_index("robot").failed[2])  # the scheduled one struck (robot 2 trips early)


def test_learned_choice_marks_down_a_blocked_tunnel() -> None:
    """A perpendicular body as wide as the tunnel (no gap: no squeezing) at the entrance of tunnel 0.

    Every trip there fails, so each robot's q_0 falls by dr per trip there; trips elsewhere fail
    too (digs, reversals), but less often, so q_0 ends lowest. Uniform choice spreads trips evenly.
    """
    block = {
        "policy": "baseline",
        "tunnels": 4,
        "n_robots": 8,
        "duration_s": 1800.0,
        "robot_length_cm": 40.0,
        "faults": [Fault(x_cm=60.0, theta_deg=90.0, tunnel=0)],
        "fault_physics.nudge_going_to_dig": 0.0,
        "fault_physics.nudge_going_home": 0.0,
        "fault_physics.squeeze_no_gap": 0.0,
    }
    q_blocked, q_open = [], []
    for seed in range(4):
        m = Model(Params().with_overrides({**block, "tunnel_choice": "learned"}), seed)
        m.run()
        assert m.bores[0].pellets == 0
        for r in m.robots:
            q_blocked.append(r.q.get(0, 1.0))
            q_open += [r.q.get(k, 1.0) for k in (1, 2, 3)]
            assert all(0.0 <= v <= 1.0 for v in r.q.values())
    mean_blocked, mean_open = sum(q_blocked) / len(q_blocked), sum(q_open) / len(q_open)
    assert mean_blocked < mean_open - 0.1, (mean_blocked, mean_open)
    p = Params().with_overrides({**block, "tunnel_choice": "uniform"})
    trips = [run_replicate(p, s).tunnels.trips.to_numpy() for s in range(4)]
    share = sum(t[0] for t in trips) / sum(t.sum() for t in trips)
    assert 0.18 < share < 0.32  # about 1 / 4


def test_tunnels_as_lengths_and_bad_input() -> None:
    p = net(tunnels=[200.0, 300.0, 500.0], faults=[Fault(x_cm=400.0, theta_deg=0.0, tunnel=2)])
    r = run_replicate(p, 0)
    assert list(r.tunnels.length_cm) == [200.0, 300.0, 500.0]
    assert p.n_tunnels == 3 and p.flat()["tunnels"] == "200,300,500"
    assert Params.from_dict(p.to_dict()) == p
    for bad, field in [
        ({"tunnels": 0}, "tunnels"),
        ({"tunnels": [300.0, -1.0]}, "tunnels"),
        ({"tunnels": [300.0, 40.0]}, "tunnels"),
        ({"tunnel_choice": "greedy"}, "tunnel_choice"),
        ({"failure_rate_per_h": -1.0}, "failure_rate_per_h"),
        ({"faults": [Fault(x_cm=100.0, tunnel=3)]}, "faults.tunnel"),
        ({"tunnels": [300.0, 200.0], "faults": [Fault(x_cm=250.0, tunnel=1)]}, "faults.x_cm"),
    ]:
        with pytest.raises(ParamError, match=field):
            net(**bad)
    with pytest.raises(ParamError, match="faults.tunnel"):
        Fault(x_cm=100.0, tunnel=-1)


def test_one_tunnel_draws_nothing_from_the_new_streams() -> None:
    m = Model(load_scenario("paper"), 0)
    m.run()
    assert m.rng.site._iu == 0 and m.rng.failures._iu == 0  # noqa: SLF001


def test_network_scenario_breaks_a_few_robots_per_run() -> None:
    p = load_scenario("network")
    assert p.n_tunnels == 10 and p.n_robots == 30 and p.failure_rate_per_h > 0
    faults = [run_replicate(p, s).summary["n_faults"] for s in range(3)]
    # a few per run (about 4 expected: 0.3 per hour of trip time, 30 robots, 30 min), none in one
    # run is a legitimate draw; three runs together break some
    assert all(0 <= f <= 10 for f in faults) and sum(faults) >= 3, faults
    swarm = load_scenario("swarm")
    assert swarm.n_robots >= 10_000 and 2_500 <= swarm.n_tunnels <= 3_500


def test_a_network_sweep_runs_unchanged_on_the_process_pool(tmp_path) -> None:
    base = net(duration_s=300.0, failure_rate_per_h=2.0)
    grid = {"policy": ["baseline", "acr"], "tunnel_choice": ["uniform", "learned"]}
    seq = sweep.run(base, grid, 2, root_seed=3, scheduler="sequential", progress=False)
    procs = sweep.run(
        base, grid, 2, root_seed=3, scheduler="processes", workers=2, progress=False, out=tmp_path, tables=["tunnels"]
    )
    cols = ["total_pellets", "n_faults", "tunnels_with_pellets", "tunnels_blocked", "trips", "n_events"]
    assert seq[cols].equals(procs[cols])
    assert len(sweep.load(tmp_path, "tunnels")) == 8 * 3


def test_a_network_sweep_runs_unchanged_on_a_dask_cluster(tmp_path) -> None:
    pytest.importorskip("distributed")
    base = net(duration_s=200.0, failure_rate_per_h=2.0)
    grid = {"policy": ["baseline", "push_fixed"]}
    seq = sweep.run(base, grid, 2, root_seed=5, scheduler="sequential", progress=False)
    dask = sweep.run(
        base, grid, 2, root_seed=5, scheduler="local", workers=2, progress=False, out=tmp_path, tables=["tunnels"]
    )
    cols = ["total_pellets", "n_faults", "tunnels_with_pellets", "tunnels_blocked", "trips", "n_events"]
    assert seq[cols].equals(dask[cols])
    tunnels = sweep.load(tmp_path, "tunnels")
    assert len(tunnels) == 4 * 3
    per_run = tunnels.groupby(["row", "replicate"]).pellets.sum().to_numpy()
    assert (per_run == dask.sort_values(["row", "replicate"]).total_pellets.to_numpy()).all()
