"""Exact timelines of the contact physics: every noise source off, times computed by hand.

Hop 0.4 s (4 cm at 10 cm/s), maneuvers 2 s, lane changes ``Params.lane_change_s``, pushes
``push_s``; robots placed and driven by the test (conftest.HandModel).
"""

from __future__ import annotations

import math
from collections.abc import Generator
from typing import Any

import pytest
from conftest import HandModel, quiet_params

from acr_des.core.states import State
from acr_des.engine.robot import AT_FACE, REACHED_HOME

EXACT = {"rel": 1e-9, "abs": 1e-9}


def run_all(h: HandModel, until: float = math.inf) -> None:
    m = h.model
    while h.env.peek() < until:
        h.env.step()
        m.check_invariants()


def test_head_on_contact_is_sensed_by_both_and_a_lane_change_fails() -> None:
    """Two robots meet head-on in lane 0 at t = 25 hops: both sense it (one row each), both
    maneuver, both slide into lane 1 at once. Robot 0 arrives first and runs into robot 1's
    target-lane cells: both sense that, and robot 1's lane change fails (it slides back).
    Then each goes its way in its own lane."""
    p = quiet_params(n_robots=2, policy="baseline", reversal_probability=0.0, record_timeline=True)
    hop, man, slide = p.cell_cm / p.speed_cm_s, p.maneuver_min_s, p.lane_change_s
    h = HandModel(p)
    h.place(0, lo=-8, lane=0, heading=1, state=State.GOING_TO_DIG)
    h.place(1, lo=50, lane=0, heading=-1, state=State.GOING_HOME)
    h.start_leg(0)
    h.start_leg(1)
    run_all(h)
    m = h.model
    meet = 25 * hop
    second = meet + man + slide
    rows = [(c.time_s, c.robot, c.state, c.true_type, c.response, c.x_cm) for c in m.records.contacts]
    assert rows == [
        (pytest.approx(meet, **EXACT), 0, "going_to_dig", "robot", "passive", 100.0),
        (pytest.approx(meet, **EXACT), 1, "going_home", "robot", "passive", 100.0),
        (pytest.approx(second, **EXACT), 0, "going_to_dig", "robot", "passive", 100.0),
        (pytest.approx(second, **EXACT), 1, "going_home", "robot", "passive", 100.0),
    ]
    # lane changes: both write a row at the start (old lane); only robot 0 one at the end
    tl = [(r.time_s, r.robot, r.lane) for r in m.records.timeline if meet < r.time_s <= second + 1e-9]
    assert tl == [
        (pytest.approx(meet + man, **EXACT), 0, 0),
        (pytest.approx(meet + man, **EXACT), 1, 0),
        (pytest.approx(second, **EXACT), 0, 1),
    ]
    assert [r.lane for r in m.robots] == [1, 0]
    assert (h.legs[0], h.legs[1]) == (AT_FACE, REACHED_HOME)
    go = second + man  # both maneuver once more, then hop on: robot 0 from lo 17, robot 1 from lo 25
    assert h.legs[(0, "t")] == pytest.approx(go + (75 - 8 - 17) * hop, **EXACT)
    assert h.legs[(1, "t")] == pytest.approx(go + (25 + 8) * hop, **EXACT)
    assert [r.n_contacts for r in m.robots] == [2, 2]


def test_push_moves_an_active_robot_back_a_cell_per_attempt() -> None:
    """push_always, every attempt succeeds, pushes felt per attempt (the rule before issue 17; the
    episode rule has its own timelines in tests/test_push_episodes.py): robot 0 going home meets
    robot 1 (standing, going to dig), pushes (push_s), robot 1 senses the attempt and moves back a
    cell, the way is clear, robot 0 hops after it and meets it again: one cycle per push_s + hop."""
    p = quiet_params(
        n_robots=2,
        policy="push_always",
        reversal_probability=0.0,
        record_timeline=True,
        **{
            "fault_physics.push_law": "attempts",
            "fault_physics.push_success": 1.0,
            "fault_physics.push_contacts": "per_attempt",
        },
    )
    hop, push = p.cell_cm / p.speed_cm_s, p.fault_physics.push_s
    h = HandModel(p)
    h.place(0, lo=40, lane=0, heading=-1, state=State.GOING_HOME)
    h.place(1, lo=20, lane=0, heading=1, state=State.GOING_TO_DIG)  # no process: it stands still
    h.start_leg(0)
    meet = 12 * hop  # robot 0's front reaches cell 28, robot 1's last cell is 27
    cycle = push + hop
    run_all(h, until=meet + 3 * cycle - 1e-6)
    m = h.model
    rows = [(c.time_s, c.robot, c.response, c.x_cm) for c in m.records.contacts]
    expected = []
    for k in range(3):
        t = meet + k * cycle
        x = (28 - k) * p.cell_cm
        expected += [(t, 0, "acr", x), (t, 1, "passive", x), (t + push, 1, "passive", x)]
    assert [r[1:] for r in rows] == [e[1:] for e in expected]
    assert [r[0] for r in rows] == pytest.approx([e[0] for e in expected], **EXACT)
    assert m.robots[1].lo == 17 and m.robots[0].lo == 28 - 3  # it hopped after each success
    assert m.acr_activations == 3
    pushed = [(r.time_s, r.x_cm) for r in m.records.timeline if r.robot == 1][1:]  # after the row at t = 0
    assert pushed == [(pytest.approx(meet + k * cycle + push, **EXACT), (20 - k - 1 + 4) * p.cell_cm) for k in range(3)]
    states = [r.state for r in m.records.timeline if r.robot == 0]
    assert states.count("pushing") == 3


def turn_at_face(blocker_state: State, leaves_at: float) -> tuple[HandModel, list[tuple[float, str, int, float]]]:
    """Robot 0 turns at the face in lane 0; robot 1 stands beside it in lane 1 until ``leaves_at``."""
    p = quiet_params(n_robots=2, policy="baseline", record_timeline=True)
    h = HandModel(p)
    m = h.model
    h.place(0, lo=67, lane=0, heading=1, state=State.GOING_TO_DIG)
    h.place(1, lo=67, lane=1, heading=1 if blocker_state == State.DIGGING else -1, state=blocker_state)
    r0, r1 = m.robots

    def turner() -> Generator[Any, Any, None]:
        yield from r0.turn()

    def leaver() -> Generator[Any, Any, None]:
        yield h.env.timeout(leaves_at)
        m.tunnel.clear(1, r1.lo, r1.lo + r1.len, r1.id)
        r1.lo, r1.state = -r1.len, State.AT_HOME

    h.env.process(turner())
    h.env.process(leaver())
    run_all(h)
    rows = [(r.time_s, r.state, r.heading, r.x_cm) for r in m.records.timeline if r.robot == 0]
    assert rows[0] == (0.0, "at_home", 1, 0.0)  # the model's row at t = 0, before the test placed it
    return h, rows[1:]


def test_a_turn_waits_for_a_robot_passing_by() -> None:
    """The turning room (both lanes over the swept diagonal, 10 cells) holds robot 1, which is
    on the move: robot 0 looks again every room_poll_s (0.1 s); robot 1 has gone at 0.85 s; it
    claims the room at the next look, 0.9 s, and heads home at 0.9 s + turn_s, where it stood."""
    h, rows = turn_at_face(State.GOING_HOME, leaves_at=0.85)
    p, r0 = h.model.params, h.model.robots[0]
    assert p.room_poll_s == 0.1
    x = (67 + 4) * p.cell_cm
    assert rows == [
        (0.0, "turning", 1, x),
        (pytest.approx(0.9, **EXACT), "turning", 1, x),  # claims its room
        (pytest.approx(0.9 + p.turn_s, **EXACT), "turning", -1, x),  # turned
    ]
    assert r0.lo == 67 and r0.turn_span is None and r0.blocked_s == pytest.approx(0.9, **EXACT)


def test_a_turn_backs_away_from_a_robot_digging() -> None:
    """Robot 1 digs beside it (it will stay): robot 0 backs up one cell per hop until its
    turning room is clear of robot 1 (9 cells: the room reaches one cell past its body), then
    turns there."""
    h, rows = turn_at_face(State.DIGGING, leaves_at=100.0)
    p, r0 = h.model.params, h.model.robots[0]
    hop = p.cell_cm / p.speed_cm_s
    # like a hop, a move backward takes its cell at once, then its time
    back = [(pytest.approx((k - 1) * hop, **EXACT), "turning", 1, (67 - k + 4) * p.cell_cm) for k in range(1, 10)]
    x = (58 + 4) * p.cell_cm
    assert rows == [
        (0.0, "turning", 1, (67 + 4) * p.cell_cm),
        *back,
        (pytest.approx(9 * hop, **EXACT), "turning", 1, x),  # claims its room
        (pytest.approx(9 * hop + p.turn_s, **EXACT), "turning", -1, x),
    ]
    assert r0.lo == 58 and r0.hops == 9 and r0.blocked_s == pytest.approx(9 * hop, **EXACT)
