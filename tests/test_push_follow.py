"""A pusher drives on after a body that has moved out of reach (``fault_physics.push_follow_cm``).

Hand-built: robot 0 goes home in lane 0 (cells 40-47) and pushes (push_always) robot 1, which
holds its place with its whole drive (``robot_hold`` 1, so the push stalls and nothing else
moves it). At 8 s the test moves robot 1 a few cells on toward home, as if it had driven off:
within ``push_follow_cm`` the pusher closes the gap at its own speed, a cell per dx / v, and
goes on with the same push (one activation); beyond it, or with the follow off (0, the rule
before), the push ends and the next meeting is a new contact.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any

import pytest
from conftest import HandModel, quiet_params

from acr_des.core.states import State
from acr_des.engine.world import RobotConfig

MEET_S = 12 * 0.4  # 12 hops of dx / v = 4 cm / 10 cm/s from cell 40 to the meeting at cell 28


def stalled_push(follow_cm: float, gap_cells: int, until: float) -> HandModel:
    p = quiet_params(
        n_robots=2,
        policy="push_always",
        reversal_probability=0.0,
        record_timeline=True,
        **{"fault_physics.robot_hold": 1.0, "fault_physics.push_follow_cm": follow_cm},
    )
    h = HandModel(p)
    h.place(0, lo=40, lane=0, heading=-1, state=State.GOING_HOME)
    h.place(1, lo=20, lane=0, heading=1, state=State.DIGGING)
    h.start_leg(0)

    def drive_off() -> Generator[Any, Any, None]:
        yield h.env.timeout(8.0)
        r, t = h.model.robots[1], h.model.tunnel
        t.clear(r.lane, r.lo, r.lo + r.len, r.id)
        r.lo -= gap_cells
        t.fill(r.lane, r.lo, r.lo + r.len, r.id)

    h.env.process(drive_off())
    h.run(until)
    return h


def test_the_pusher_closes_a_gap_within_its_follow_and_the_push_goes_on() -> None:
    h = stalled_push(16.0, 2, until=12.0)
    r0 = h.model.robots[0]
    assert h.model.robots[0].state == State.PUSHING
    assert r0.lo == 28 - 2  # it drove the two cells, in contact again
    assert h.model.acr_activations == 1  # the same push: no new contact, no new decision


def test_the_follow_takes_the_time_of_driving_the_gap() -> None:
    # the pusher finds the gap at its next look (a candidate advance), then drives the two
    # cells one at a time, dx / v = 0.4 s apart: no jump, no step shorter than a hop
    h = stalled_push(16.0, 2, until=12.0)
    rows = [r for r in h.model.world.records.timeline if r.robot == 0]
    at_push = next(r for r in rows if r.state == "pushing")
    moves = [r for r in rows if r.time_s > 8.0]
    assert [at_push.x_cm - r.x_cm for r in moves] == [4.0, 8.0]
    assert all(r.state == "pushing" for r in moves)
    assert moves[1].time_s - moves[0].time_s == pytest.approx(0.4, rel=1e-9)


def test_beyond_the_follow_the_push_ends_and_the_next_meeting_is_a_new_contact() -> None:
    h = stalled_push(16.0, 10, until=30.0)  # 40 cm away: more than the 16 cm it follows
    assert h.model.acr_activations == 2


def test_with_the_follow_off_any_gap_ends_the_push() -> None:
    h = stalled_push(0.0, 2, until=30.0)
    assert h.model.acr_activations == 2
    h = stalled_push(16.0, 2, until=30.0)
    assert h.model.acr_activations == 1


def test_before_the_body_leaves_the_pusher_stands_at_it() -> None:
    h = stalled_push(16.0, 2, until=8.0 - 1e-6)
    assert h.model.robots[0].lo == 28 and h.model.acr_activations == 1


@pytest.mark.parametrize(("cell_cm", "steps"), [(4.0, 4), (2.0, 8), (1.0, 16)])
def test_the_follow_is_a_length_so_a_finer_cell_takes_more_smaller_steps(cell_cm: float, steps: int) -> None:
    p = quiet_params(**{"cell_cm": cell_cm})
    assert RobotConfig.from_params(p).follow_steps == steps
    assert steps * cell_cm == p.fault_physics.push_follow_cm
