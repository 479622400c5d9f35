"""Exact tiny timelines: every noise source off, times computed by hand from the parameters.

The one draw left, the digging time, is read from the replicate's own digging stream
(``Streams(seed).digging``), so these tests follow the defaults as they are calibrated.
"""

from __future__ import annotations

import math

import pytest
from conftest import quiet_params

from acr_des import Fault, run_replicate
from acr_des.core.rng import Streams
from acr_des.engine.model import Model

EXACT = {"rel": 1e-9, "abs": 1e-9}


def lattice(p) -> tuple[int, int, float]:  # type: ignore[no-untyped-def]
    """(cells in the tunnel, cells in a body, hop time) as the paper's lattice defines them."""
    return round(p.tunnel_length_cm / p.cell_cm), round(p.robot_length_cm / p.cell_cm), p.cell_cm / p.speed_cm_s


@pytest.mark.parametrize(
    ("cell_cm", "speed", "length", "body", "turn"),
    [(4.0, 10.0, 300.0, 32.0, 3.0), (5.0, 20.0, 200.0, 30.0, 0.01), (2.0, 7.5, 150.0, 32.0, 4.5)],
)
def test_lone_robot_free_trips(cell_cm: float, speed: float, length: float, body: float, turn: float) -> None:
    """A lone robot's trip: n hops in, dig, turn, n hops out; P_e stays 1 so trips follow back to back."""
    p = quiet_params(
        n_robots=1,
        policy="baseline",
        cell_cm=cell_cm,
        speed_cm_s=speed,
        tunnel_length_cm=length,
        robot_length_cm=body,
        turn_s=turn,
        face_zone_cm=min(40.0, length / 2),
        duration_s=600.0,
    )
    seed = 11
    n, _, hop = lattice(p)
    digging = Streams(seed).digging
    t, expected = 0.0, []
    while True:
        dig = digging.exponential(p.dig_mean_s)
        assert digging.uniform() < 1.0  # the success draw; success probability is 1
        t += 2 * n * hop + dig + turn
        if t > p.duration_s:
            break
        expected.append(t)
    res = run_replicate(p, seed)
    assert len(expected) >= 2
    assert res.deposits.time_s.tolist() == pytest.approx(expected, **EXACT)
    assert res.deposits.pellets.tolist() == [p.pellets_per_success] * len(expected)
    assert res.contacts.empty
    r = res.robots.iloc[0]
    assert r.successes == len(expected) and r.p_e_final == 1.0
    assert r.hops >= 2 * n * len(expected)


def test_reversal_on_first_contact() -> None:
    """Reversal probability 1: the robot turns back at the faulty body, P_e falls by dr."""
    p = quiet_params(
        n_robots=1, policy="baseline", reversal_probability=1.0, faults=[Fault(x_cm=150.0, theta_deg=90.0)]
    )
    n, _, hop = lattice(p)
    lo_f = Model(p, 0).faults[0].lo
    back = 2 * lo_f * hop + p.turn_s
    res = run_replicate(p.with_overrides({"duration_s": back + 0.5 * hop}), 3)
    c = res.contacts
    assert len(c) == 1
    row = c.iloc[0]
    assert row.time_s == pytest.approx(lo_f * hop, **EXACT)
    assert (row.state, row.true_type, row.sensed_type, row.response) == ("going_to_dig", "fault", "robot", "reversal")
    assert row.x_cm == pytest.approx(lo_f * p.cell_cm) and row.est_x_cm == row.x_cm
    assert res.deposits.empty
    assert res.robots.iloc[0].p_e_final == pytest.approx(p.entrance_initial - p.entrance_step)
    r = res.robots.iloc[0]
    assert r.hops == 2 * lo_f + (r.trips - 1)  # a second trip, if drawn, has made its first hop


def test_give_up_after_t_g() -> None:
    """No reversal, no squeeze: the robot bumps every maneuver until T_g has passed, then goes home.

    Its turning room holds the body's first cell: it backs up one cell (one hop) and turns,
    so the way home is one hop shorter and the total time is the same as turning in place."""
    p = quiet_params(
        n_robots=1,
        policy="baseline",
        reversal_probability=0.0,
        give_up_s=61.0,  # chosen off the 2 s grid of maneuvers, so no time ties with T_g
        **{"fault_physics.squeeze_no_gap": 0.0},
        faults=[Fault(x_cm=150.0, theta_deg=90.0)],
    )
    _, _, hop = lattice(p)
    lo_f = Model(p, 0).faults[0].lo
    man = p.maneuver_min_s
    k = math.floor((p.give_up_s - lo_f * hop) / man) + 1
    expected = [lo_f * hop + i * man for i in range(k)]
    gave_up = expected[-1] + man
    home = gave_up + p.turn_s + lo_f * hop
    # seed 4 enters in lane 0, where the body touches the wall (no gap to squeeze through)
    res = run_replicate(p.with_overrides({"duration_s": home + 0.5 * hop}), 4)
    assert res.contacts.time_s.tolist() == pytest.approx(expected, **EXACT)
    assert set(res.contacts.response) == {"passive"}
    assert res.robots.iloc[0].p_e_final == pytest.approx(p.entrance_initial - p.entrance_step)
    # blocked: the maneuvers, and the hop backing up for turning room
    assert res.robots.iloc[0].blocked_s == pytest.approx(k * man + hop, **EXACT)


def test_wall_contacts_after_the_hazard() -> None:
    """Wall contacts come when the unit-exponential hazard, less the rate per cell, runs out."""
    rate = 0.25
    p = quiet_params(n_robots=1, policy="baseline", wall_contact_rate=rate, wall_contact_rate_face=rate)
    n, body, hop = lattice(p)
    seed = 4
    contacts_stream = Streams(seed).contacts
    hazard = contacts_stream.exponential(1.0)  # drawn when the robot is made
    t, cells, expected = 0.0, 0, []
    while cells < n:  # the leg to the face only
        cells += 1
        t += hop
        hazard -= rate
        if hazard <= 0.0:
            hazard = contacts_stream.exponential(1.0)
            contacts_stream.uniform()  # the maneuver draw
            expected.append((t, (cells) * p.cell_cm))
            t += p.maneuver_min_s
    res = run_replicate(p.with_overrides({"duration_s": t + 1.0}), seed)  # t: at the face
    c = res.contacts
    assert len(expected) >= 2
    assert c.time_s.tolist() == pytest.approx([e[0] for e in expected], **EXACT)
    assert c.x_cm.tolist() == pytest.approx([e[1] for e in expected], **EXACT)
    assert set(c.true_type) == {"wall"} and set(c.sensed_type) == {"wall"} and set(c.response) == {"passive"}
