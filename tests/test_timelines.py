"""Exact tiny timelines: every noise source off, times computed by hand from the parameters.

The one draw left, the digging time, is read from the replicate's own digging stream
(``Streams(seed).digging``), so these tests follow the defaults as they are calibrated.
"""

from __future__ import annotations

import math

import pytest
from conftest import HandModel, quiet_params

from acr_des import Fault, run_replicate
from acr_des.model import Model
from acr_des.rng import Streams
from acr_des.robot import AT_FACE, REACHED_HOME, State

EXACT = {"rel": 1e-9, "abs": 1e-9}


def lattice(p) -> tuple[int, int, float]:  # type: ignore[no-untyped-def]
    """(cells in the tunnel, cells in a body, hop time) as the paper's lattice defines them."""
    return round(p.tunnel_length_cm / p.cell_cm), round(p.robot_length_cm / p.cell_cm), p.cell_cm / p.speed_cm_s


@pytest.mark.parametrize(
    ("cell_cm", "speed", "length", "body", "turn"),
    [(4.0, 10.0, 300.0, 32.0, 3.0), (5.0, 20.0, 200.0, 30.0, 0.0), (2.0, 7.5, 150.0, 32.0, 4.5)],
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
    """No reversal, no squeeze: the robot bumps every maneuver until T_g has passed, then goes home."""
    p = quiet_params(
        n_robots=1,
        policy="baseline",
        reversal_probability=0.0,
        give_up_s=61.0,  # chosen off the 2 s grid of maneuvers, so no time ties with T_g
        **{"fault_physics.squeeze_perpendicular": 0.0, "fault_physics.squeeze_at_threshold": 0.0},
        faults=[Fault(x_cm=150.0, theta_deg=90.0)],
    )
    _, _, hop = lattice(p)
    lo_f = Model(p, 0).faults[0].lo
    man = p.maneuver_min_s
    k = math.floor((p.give_up_s - lo_f * hop) / man) + 1
    expected = [lo_f * hop + i * man for i in range(k)]
    gave_up = expected[-1] + man
    home = gave_up + p.turn_s + lo_f * hop
    res = run_replicate(p.with_overrides({"duration_s": home + 0.5 * hop}), 0)
    assert res.contacts.time_s.tolist() == pytest.approx(expected, **EXACT)
    assert set(res.contacts.response) == {"passive"}
    assert res.robots.iloc[0].p_e_final == pytest.approx(p.entrance_initial - p.entrance_step)
    assert res.robots.iloc[0].blocked_s == pytest.approx(k * man, **EXACT)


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


@pytest.mark.parametrize("gap", [50, 51])
def test_head_on_meeting(gap: int) -> None:
    """Two robots in one lane, one in, one out: they meet after gap/2 hops, one changes lane, both go on."""
    p = quiet_params(n_robots=2, policy="baseline", reversal_probability=0.0)
    n, body, hop = lattice(p)
    h = HandModel(p)
    h.place(0, lo=-body, lane=0, heading=1, state=State.GOING_TO_DIG)
    h.place(1, lo=gap, lane=0, heading=-1, state=State.GOING_HOME)
    h.start_leg(0)
    h.start_leg(1)
    m = h.model
    while h.env.peek() < math.inf:
        h.env.step()
        m.check_invariants()
    meet = gap // 2
    c = m.records.contacts
    times = sorted(row[0] for row in c)
    if gap % 2 == 0:  # both find the other in the next cell at the same moment
        assert times == pytest.approx([meet * hop, meet * hop], **EXACT)
        assert {row[5] for row in c} == {meet * p.cell_cm}
    else:  # both reach for the middle cell; robot 0 (scheduled first) takes it
        assert times == pytest.approx([meet * hop, (meet + 1) * hop], **EXACT)
    assert {(row[1], row[2], row[3], row[8]) for row in c} == {
        (0, "going_to_dig", "robot", "passive"),
        (1, "going_home", "robot", "passive"),
    }
    assert h.legs[0] == AT_FACE and h.legs[1] == REACHED_HOME
    r0, r1 = m.robots
    assert r0.lane != r1.lane  # exactly one of them changed lane
    # each robot's leg: its own hops plus one maneuver
    assert h.legs[(1, "t")] == pytest.approx((gap + body) * hop + p.maneuver_min_s, **EXACT)
    assert h.legs[(0, "t")] == pytest.approx(n * hop + p.maneuver_min_s, **EXACT)


def push_setup(policy: str) -> tuple:  # type: ignore[type-arg]
    """A lone robot squeezes past a perpendicular body, digs, and meets it again on the way home."""
    p = quiet_params(
        n_robots=1,
        policy=policy,
        reversal_probability=0.0,
        faults=[Fault(x_cm=150.0, theta_deg=90.0)],
        **{
            "fault_physics.squeeze_perpendicular": 1.0,
            "fault_physics.squeeze_at_threshold": 1.0,
            "fault_physics.push_success": 1.0,
            "fault_physics.push_rotation_deg": 0.0,
            "contact_map.weight": 1000.0,  # one sensed robot contact makes R_c = 1
            "contact_map.w_robot": 1.0,
        },
    )
    m = Model(p, 0)
    f = m.faults[0]
    return p, f.lo, f.hi


@pytest.mark.parametrize("policy", ["acr", "baseline"])
def test_push_moves_the_faulty_robot_one_cell(policy: str) -> None:
    """Going home, ACR pushes the body one cell per push_s and hops after it, out of the tunnel.

    Baseline (same seed, same draws) squeezes past instead and the body never moves.
    """
    p, lo_f, hi_f = push_setup(policy)
    n, body, hop = lattice(p)
    assert (lo_f, hi_f) == (35, 40)  # 20 cm wide, centred on 150 cm, 4 cm cells
    seed = 8
    dig = Streams(seed).digging.exponential(p.dig_mean_s)
    man, push = p.maneuver_min_s, p.fault_physics.push_s
    x0 = 150.0
    t1 = lo_f * hop
    squeeze = (hi_f - lo_f + body) * hop  # squeezing past covers the body's cells and its own at speed
    t2 = t1 + man + squeeze + (n - body - hi_f) * hop + dig + p.turn_s + (n - body - hi_f) * hop
    pushes = math.floor(x0 / p.cell_cm) + 1  # the push that takes x below 0 takes it out
    if policy == "acr":
        # contact, push_s, one cell; again: contact k at t2 + k (push_s + hop), the robot's front at cell hi_f - k
        deposit = t2 + (pushes - 1) * (push + hop) + push + (hi_f - (pushes - 1) + body) * hop
    else:
        deposit = t2 + man + squeeze + lo_f * hop  # squeezed to lo = lo_f - body, then lo_f hops home
    res = run_replicate(p.with_overrides({"duration_s": deposit + 0.5 * hop}), seed)
    c, track = res.contacts, res.fault_track
    assert c.time_s.iloc[:2].tolist() == pytest.approx([t1, t2], **EXACT)
    assert c.state.iloc[:2].tolist() == ["going_to_dig", "going_home"]
    assert c.x_cm.iloc[:2].tolist() == pytest.approx([lo_f * p.cell_cm, hi_f * p.cell_cm])
    assert res.deposits.time_s.tolist() == pytest.approx([deposit], **EXACT)
    if policy == "acr":
        k = list(range(pushes))
        assert c.response.tolist() == ["passive"] + ["acr"] * pushes and (c.r_c.iloc[1:] == 1.0).all()
        assert c.time_s.iloc[1:].tolist() == pytest.approx([t2 + i * (push + hop) for i in k], **EXACT)
        assert c.x_cm.iloc[1:].tolist() == pytest.approx([(hi_f - i) * p.cell_cm for i in k], **EXACT)
        assert res.summary["acr_activations"] == pushes
        # the first push: exactly one cell toward home, at t2 + push_s, angle unchanged
        assert track.time_s.iloc[1] == pytest.approx(t2 + push, **EXACT)
        assert (track.x_cm.iloc[1], track.theta_deg.iloc[1], track.lanes.iloc[1]) == (x0 - p.cell_cm, 90.0, 2)
        assert track.time_s.iloc[1:].tolist() == pytest.approx([t2 + push + i * (push + hop) for i in k], **EXACT)
        assert track.x_cm.tolist() == pytest.approx([x0 - i * p.cell_cm for i in range(pushes + 1)], **EXACT)
        assert track.lanes.tolist() == [2] * pushes + [0]
        assert res.summary["fault_exited"] is True
    else:
        assert c.response.tolist() == ["passive", "passive"] and c.r_c.isna().all()
        assert res.summary["acr_activations"] == 0
        assert len(track) == 1 and res.summary["fault_x_cm"] == x0 and res.summary["fault_exited"] is False


def test_a_faulty_robot_in_the_face_zone_is_a_contact_then_a_slower_dig() -> None:
    """Blocked by a body inside the face zone, a robot senses the contact first (map, reversal
    draw, nudge, record), then digs beside it, dig_beside_slowdown times slower."""
    p = quiet_params(n_robots=1, policy="acr", reversal_probability=0.0, faults=[Fault(x_cm=280.0, theta_deg=90.0)])
    n, body, hop = lattice(p)
    m = Model(p, 0)
    lo_f = m.faults[0].lo
    assert lo_f >= m.face_cell  # the body is inside the face zone
    seed = 3
    dig = Streams(seed).digging.exponential(p.dig_mean_s)
    t1 = lo_f * hop
    slow = p.fault_physics.dig_beside_slowdown
    deposit = t1 + p.maneuver_min_s + slow * dig + p.turn_s + lo_f * hop
    res = run_replicate(p.with_overrides({"duration_s": deposit + 0.5 * hop}), seed)
    c = res.contacts
    assert (c.time_s.iloc[0], c.state.iloc[0], c.true_type.iloc[0]) == (
        pytest.approx(t1, **EXACT),
        "going_to_dig",
        "fault",
    )
    assert not math.isnan(c.r_c.iloc[0])  # the contact entered the map
    assert res.deposits.time_s.tolist() == pytest.approx([deposit], **EXACT)
