"""Bounded waits (``wait_limit_s``): no robot waits in one state without bound (issue 17, item 1).

Without a bound (``wait_limit_s = None``, the rule before issue 17) a robot that reverses just
on the face side of a faulty body may wait in ``turning`` for the rest of the run (it may only
back up toward the body, and its turning room overlaps the body). With it (the default, 120 s)
it drives forward when the way back is held, and after ``wait_limit_s`` drives home in reverse;
a robot going home blocked by a body for ``wait_limit_s`` forces its way past. docs/model.md
states the rules.
"""

from __future__ import annotations

import pytest

from acr_des import load_scenario, run_replicate
from acr_des.engine.recorders import longest_stays
from acr_des.params import LEGACY_PHYSICS

WAITING = ("going_to_dig", "going_home", "turning", "pushing")
POLICIES = ("baseline", "acr", "push_always", "push_fixed")
LIMIT_S = 120.0
# A stay can chain two bounded waits: a robot going home queues behind one waiting out its
# own bound to turn (measured worst over 4 x 500 paper runs: 187 s). One more bound covers it.
MARGIN_S = LIMIT_S


def longest_wait(p, seed: int) -> tuple[float, str]:
    res = run_replicate(p.with_overrides({"record_timeline": True}), seed)
    tl = res.timeline
    best = longest_stays(zip(tl["time_s"], tl["robot"], tl["state"], strict=True), p.duration_s)
    waits = {s: v for s, v in best.items() if s in WAITING}
    state = max(waits, key=waits.__getitem__)
    return waits[state], state


def test_longest_stays_exact() -> None:
    rows = [(0.0, 0, "a"), (1.0, 1, "b"), (2.0, 0, "a"), (5.0, 0, "c"), (6.0, 1, "a"), (7.0, 0, "a")]
    assert longest_stays(rows, 10.0) == {"a": 5.0, "b": 5.0, "c": 2.0}


# the physics and calibrated values under which paper seed 12 deadlocks (before issue 17's refit)
BEFORE = {
    **LEGACY_PHYSICS,
    "fault_physics.squeeze_no_gap": 0.09,
    "fault_physics.nudge_going_to_dig": 0.102,
    "fault_physics.nudge_going_home": 0.077,
    "fault_physics.push_success": 0.686,
}


def test_turning_deadlock_without_the_bound_and_its_end_with_it() -> None:
    """Paper seed 12 (Baseline), the rules before issue 17: a robot waits in turning for ~1,769 s;
    with the bound no wait tops 240 s."""
    p = load_scenario("paper").with_overrides({**BEFORE, "policy": "baseline"})
    wait, state = longest_wait(p, 12)
    assert state == "turning" and wait > 1500.0
    wait, state = longest_wait(p.with_overrides({"wait_limit_s": LIMIT_S}), 12)
    assert wait <= p.give_up_s + MARGIN_S


def test_bound_reverses_out_after_the_limit() -> None:
    """With a short bound the deadlocked robot gives the turn up: turning lasts at most limit + a maneuver + a hop."""
    p = load_scenario("paper").with_overrides(
        {**BEFORE, "policy": "baseline", "wait_limit_s": 20.0, "record_timeline": True}
    )
    tl = run_replicate(p, 12).timeline
    best = longest_stays(zip(tl["time_s"], tl["robot"], tl["state"], strict=True), p.duration_s)
    assert best["turning"] <= 20.0 + p.maneuver_max_s + p.turn_s + 1.0


@pytest.mark.slow
@pytest.mark.parametrize("physics", ["bound_alone", "settled"])
@pytest.mark.parametrize("policy", POLICIES)
def test_no_wait_beyond_the_bound_over_500_fault_runs(policy: str, physics: str) -> None:
    """500 paper fault runs per policy, the bound alone (on the legacy physics) and with all the settled physics."""
    alone = {**LEGACY_PHYSICS} if physics == "bound_alone" else {}
    p = load_scenario("paper").with_overrides({**alone, "policy": policy, "wait_limit_s": LIMIT_S})
    worst = max(longest_wait(p, seed) for seed in range(500))
    assert worst[0] <= p.give_up_s + MARGIN_S, worst


def deadlock(
    limit: float | None, blocked_ahead: bool, escape_forward: bool = True, poll: float | None = None
) -> list[tuple[float, str, int, float]]:
    """Robot 0 (lane 0, cells 40-47, facing the face) must turn; a perpendicular body holds cells 35-39.

    Its turning room (cells 39-48, both lanes) overlaps the body; the cell behind it is the body's.
    With ``blocked_ahead`` robot 1 stands digging at cells 48-55 of lane 0.
    """
    from conftest import HandModel, quiet_params

    from acr_des import Fault
    from acr_des.core.states import State

    p = quiet_params(
        n_robots=2,
        policy="baseline",
        record_timeline=True,
        wait_limit_s=limit,
        escape_forward=escape_forward,
        room_poll_s=poll,  # none: a default maneuver between looks (the rule before issue 24)
        faults=[Fault(x_cm=150.0, theta_deg=90.0)],
    )
    h = HandModel(p)
    m = h.model
    assert m.faults[0].spans == ((35, 40), (35, 40))
    h.place(0, lo=40, lane=0, heading=1, state=State.GOING_TO_DIG)
    if blocked_ahead:
        h.place(1, lo=48, lane=0, heading=1, state=State.DIGGING)

    def turner():
        yield from m.robots[0].turn()

    h.env.process(turner())
    h.env.run(until=60.0)
    return [(r.time_s, r.state, r.heading, r.x_cm) for r in m.records.timeline if r.robot == 0][1:]


def test_exact_deadlock_without_the_escapes() -> None:
    rows = deadlock(None, blocked_ahead=False, escape_forward=False)
    assert rows == [(0.0, "turning", 1, 176.0)]  # still waiting at 60 s, never turned


def test_forward_escape_is_its_own_switch() -> None:
    """Issue 24: no bound and a bound of 1e5 s are the same model (the forward escape no longer rides on the bound)."""
    assert deadlock(None, blocked_ahead=False) == deadlock(1e5, blocked_ahead=False)
    assert deadlock(None, blocked_ahead=False) != deadlock(None, blocked_ahead=False, escape_forward=False)


def test_exact_forward_way_out_with_the_bound() -> None:
    """The way back is the body's: it drives one cell forward (a hop, 0.4 s), claims its room, turns (3 s)."""
    rows = deadlock(120.0, blocked_ahead=False)
    assert rows == [
        (0.0, "turning", 1, 176.0),
        (pytest.approx(0.0), "turning", 1, 180.0),  # moved forward a cell
        (pytest.approx(0.4), "turning", 1, 180.0),  # claims its room
        (pytest.approx(3.4), "turning", -1, 180.0),  # turned
    ]


def test_exact_reverse_out_after_the_bound() -> None:
    """Both ways held: it waits maneuvers of 2 s (t = 0, 2, 4) and at 6 s >= the 5 s bound drives off in reverse."""
    rows = deadlock(5.0, blocked_ahead=True)
    assert rows == [(0.0, "turning", 1, 176.0), (pytest.approx(6.0), "turning", -1, 176.0)]


def test_exact_reverse_out_at_the_bound_with_room_polls() -> None:
    """Issue 24: it looks for room every room_poll_s (0.5 s); the bound (5 s) falls on a look: reverse at 5 s."""
    rows = deadlock(5.0, blocked_ahead=True, poll=0.5)
    assert rows == [(0.0, "turning", 1, 176.0), (pytest.approx(5.0), "turning", -1, 176.0)]
    assert deadlock(5.0, blocked_ahead=True, poll=0.5) != deadlock(5.0, blocked_ahead=True, poll=1.5)


def blocked_going_home(limit: float | None):
    """Robot 0 goes home in lane 0 (cells 40-47) behind a perpendicular body against wall 0 (cells 35-39)
    that leaves no gap on its side, with a squeeze chance of 0 there."""
    from conftest import HandModel, quiet_params

    from acr_des import Fault
    from acr_des.core.states import State

    p = quiet_params(
        n_robots=1,
        policy="baseline",
        wait_limit_s=limit,
        faults=[Fault(x_cm=150.0, theta_deg=90.0)],
        **{"fault_physics.squeeze_no_gap": 0.0},
    )
    h = HandModel(p)
    assert h.model.faults[0].gap_cm(0) == 0.0
    h.place(0, lo=40, lane=0, heading=-1, state=State.GOING_HOME)
    h.start_leg(0)
    h.env.run(until=60.0)
    return h


def test_exact_forced_squeeze_after_the_bound() -> None:
    """Maneuvers of 2 s after contacts at 0, 2, 4, 6, 8 s; at 10 s (the bound) it squeezes 13 cells
    (5.2 s) and hops 35 cells home (14 s): home at 29.2 s. Without the bound it is still there at 60 s."""
    h = blocked_going_home(10.0)
    times = [c.time_s for c in h.model.records.contacts]
    assert times == pytest.approx([0.0, 2.0, 4.0, 6.0, 8.0])
    assert h.legs[(0, "t")] == pytest.approx(10.0 + 13 * 0.4 + 35 * 0.4)
    h = blocked_going_home(None)
    assert 0 not in h.legs and h.model.robots[0].lo == 40
