"""Pushes by force balance (issue 24): what moves a pushed body follows from the forces, the same law for every body.

Hand-built timelines: robot 0 goes home in lane 0 (cells 40-47) and pushes (push_always) what
is in front. The faulty body moves at (1 - body_resistance) of the speed; an active robot that
drives against the push stalls it (both pay, until one yields); one that drives nothing
resists with ``robot_hold``; one that drives the same way is not pushed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import HandModel, quiet_params

from acr_des import Fault
from acr_des.core.states import State
from acr_des.engine import physics

EXACT = {"rel": 1e-12, "abs": 1e-9}


def pusher_meets(other_state: State, hold: float | None, until: float = 200.0, seed: int = 0) -> HandModel:
    """Robot 0 going home meets robot 1 standing at cells 20-27 of lane 0 in ``other_state`` (no process of its own)."""
    p = quiet_params(
        n_robots=2,
        policy="push_always",
        reversal_probability=0.0,
        record_timeline=True,
        **{"fault_physics.robot_hold": hold, "fault_physics.push_law": "force"},
    )
    h = HandModel(p, seed)
    h.place(0, lo=40, lane=0, heading=-1, state=State.GOING_HOME)
    h.place(1, lo=20, lane=0, heading=1, state=other_state)
    h.start_leg(0)
    h.run(until)
    return h


def test_a_robot_driving_against_the_push_stalls_it_until_t_g() -> None:
    """Robot 1 drives toward the pusher (going to dig, not in a maneuver): equal drives, no motion.

    Robot 0 pushes from the meeting (12 hops) until T_g, then makes its default maneuver; robot
    1 never moves, whatever robot_hold says (it is driving, not holding).
    """
    for hold in (0.0, 1.0):
        h = pusher_meets(State.GOING_TO_DIG, hold, until=12 * 0.4 + 120.0 - 1e-6)
        m = h.model
        assert m.robots[1].lo == 20 and m.robots[0].lo == 28
        assert m.robots[0].state == State.PUSHING
        assert m.acr_activations == 1


def test_a_robot_that_holds_with_its_whole_drive_is_not_moved() -> None:
    h = pusher_meets(State.DIGGING, 1.0, until=100.0)
    assert h.model.robots[1].lo == 20


def test_a_robot_that_drives_nothing_is_moved_at_the_share_its_hold_leaves() -> None:
    """robot_hold 0: robot 1 (digging, driving nothing) rolls back at the pusher's unloaded rate.

    Each advance is a cell at an exponential time of mean dx / v (0.4 s) while the push lasts;
    the pusher then hops after it and meets it again. Over 200 s robot 1 is pushed back to home.
    robot_hold 0.5 moves it, slower; 1 not at all.
    """
    moved = {
        hold: sum(20 - pusher_meets(State.DIGGING, hold, 12.0, seed).model.robots[1].lo for seed in range(10))
        for hold in (0.0, 0.5, 1.0)
    }
    # 12 hops to the meeting (4.8 s), then 7.2 s of pushing: about 7.2 / (0.4 + 0.4) = 9 cells a
    # run at hold 0, 7.2 / (0.8 + 0.4) = 6 at hold 0.5 (each advance, then the pusher's hop after it)
    assert moved[0.0] > moved[0.5] > moved[1.0] == 0, moved
    assert 60 <= moved[0.0] <= 120 and 35 <= moved[0.5] <= 85, moved
    h = pusher_meets(State.DIGGING, 0.0, until=60.0)
    assert h.model.robots[1].lo == -8  # pushed out of the tunnel into home (its body wholly off the lattice)


def test_a_robot_in_a_default_maneuver_yields() -> None:
    p = quiet_params(n_robots=2, **{"fault_physics.robot_hold": 0.25})
    h = HandModel(p)
    other = h.model.robots[1]
    h.place(1, lo=20, lane=0, heading=1, state=State.GOING_TO_DIG)
    assert physics.yields_to_push(other, -1) == 0.0  # driving: its whole drive against the push
    other.maneuvering = True
    assert physics.yields_to_push(other, -1) == pytest.approx(0.75)
    other.maneuvering = False
    other.state = State.GOING_HOME  # driving the same way: it moves on by itself, nothing to push
    assert physics.yields_to_push(other, -1) == 0.0
    # robot_hold none: the law that moves the faulty body
    q = quiet_params(n_robots=2, **{"fault_physics.robot_hold": None, "fault_physics.body_resistance": 0.8})
    r = HandModel(q).model.robots[1]
    r.state = State.DIGGING
    assert physics.yields_to_push(r, -1) == pytest.approx(0.2)


def test_the_body_moves_at_the_force_law_speed_and_not_at_all_at_full_resistance() -> None:
    p = quiet_params(
        n_robots=1,
        policy="push_always",
        faults=[Fault(x_cm=100.0, theta_deg=0.0)],
        **{"fault_physics.body_resistance": 1.0, "fault_physics.push_law": "force"},
    )
    h = HandModel(p)
    f = h.model.faults[0]
    x0 = f.x_cm
    h.place(0, lo=f.span(0)[1] + 5, lane=0, heading=-1, state=State.GOING_HOME)
    h.start_leg(0)
    h.run(100.0)
    assert f.x_cm == x0  # rho_f = 1: the drive cannot move it; the pusher gives up after T_g
    # rho_f = 0.5: each push advance is exponential with mean dx / (v (1 - rho)); the body's
    # mean speed under a push over 40 seeds, against v (1 - rho) = 5 cm/s (a central push on a
    # parallel body moves its centre a whole cell per advance)
    speeds = []
    for seed in range(40):
        q = p.with_overrides({"fault_physics.body_resistance": 0.5})
        h = HandModel(q, seed)
        f = h.model.faults[0]
        x0 = f.x_cm
        h.place(0, lo=f.span(0)[1] + 5, lane=0, heading=-1, state=State.GOING_HOME)
        h.start_leg(0)
        t_meet = 5 * q.cell_cm / q.speed_cm_s
        h.run(t_meet + 6.0)
        speeds.append((x0 - f.x_cm) / 6.0)
    mean, se = float(np.mean(speeds)), float(np.std(speeds, ddof=1) / math.sqrt(len(speeds)))
    # the pusher also hops after the body between advances (dx / v each): the speed is below
    # the pure push rate, v / (1/(1-rho) + 1) = 3.33 cm/s per cell cycle of advance + hop
    expected = q.speed_cm_s / (1.0 / 0.5 + 1.0)
    assert abs(mean - expected) < 4 * se + 0.2, (mean, se, expected)
