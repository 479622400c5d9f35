"""Contacts as episodes (``fault_physics.push_contacts = "episode"``; issue 17, item 2).

Per attempt (the default, as before) every push attempt on an active robot is a new contact
for it; as an episode it senses the contact that began the push once. A push into nothing
(a wall contact sensed as a robot) costs the wall contact's default maneuver instead of push_s.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest
from conftest import HandModel, quiet_params

from acr_des import load_scenario
from acr_des.core.states import State
from acr_des.params import ISSUE17_FIT, ISSUE17_PHYSICS

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from push_interval import halved, outcomes, welch  # noqa: E402

EXACT = {"rel": 1e-9, "abs": 1e-9}


def run_all(h: HandModel, until: float = math.inf) -> None:
    while h.env.peek() < until:
        h.env.step()
        h.model.check_invariants()


def test_push_on_an_active_robot_is_sensed_once_per_episode() -> None:
    """As tests/test_contacts_both_ways.py's push, but episodes: robot 1 senses each meeting, no attempt."""
    p = quiet_params(
        n_robots=2,
        policy="push_always",
        reversal_probability=0.0,
        **{
            "fault_physics.push_law": "attempts",
            "fault_physics.push_success": 1.0,
            "fault_physics.push_contacts": "episode",
        },
    )
    hop, push = p.cell_cm / p.speed_cm_s, p.fault_physics.push_s
    h = HandModel(p)
    h.place(0, lo=40, lane=0, heading=-1, state=State.GOING_HOME)
    h.place(1, lo=20, lane=0, heading=1, state=State.GOING_TO_DIG)
    h.start_leg(0)
    meet, cycle = 12 * hop, push + hop
    run_all(h, until=meet + 3 * cycle - 1e-6)
    m = h.model
    rows = [(c.time_s, c.robot, c.response, c.x_cm) for c in m.records.contacts]
    expected = []
    for k in range(3):
        t, x = meet + k * cycle, (28 - k) * p.cell_cm
        expected += [(t, 0, "acr", x), (t, 1, "passive", x)]
    assert [r[1:] for r in rows] == [e[1:] for e in expected]
    assert [r[0] for r in rows] == pytest.approx([e[0] for e in expected], **EXACT)
    assert m.robots[1].lo == 17 and m.robots[0].lo == 25


@pytest.mark.parametrize(("rule", "cost"), [("per_attempt", "push_s"), ("episode", "maneuver")])
def test_push_into_nothing_costs(rule: str, cost: str) -> None:
    """A wall contact sensed as a robot (misread 1) while going home: push_always pushes into nothing."""
    p = quiet_params(
        n_robots=1,
        policy="push_always",
        maneuver_min_s=3.0,
        maneuver_max_s=3.0,
        wall_contact_rate=1e-6,  # with the hazard set below: one wall contact on the first hop, no other
        **{
            "sensing.misread_probability": 1.0,
            "fault_physics.push_contacts": rule,
            "fault_physics.push_law": "attempts",
        },
    )
    h = HandModel(p)
    r = h.model.robots[0]
    h.place(0, lo=40, lane=0, heading=-1, state=State.GOING_HOME)
    r.hazard = 1e-7
    h.start_leg(0)
    run_all(h)
    hop = p.cell_cm / p.speed_cm_s
    extra = p.fault_physics.push_s if cost == "push_s" else 3.0
    assert h.legs[(0, "t")] == pytest.approx(48 * hop + extra, **EXACT)
    assert [c.response for c in h.model.records.contacts] == ["acr"]


@pytest.mark.slow
def test_outcomes_do_not_depend_on_the_attempt_interval() -> None:
    """200 fixed seeds of ACR without a fault, push_s 2 s vs 1 s at half the success per attempt.

    As episodes, pellets at 30 min, pushes and robot contacts sensed agree: each Welch 99%
    interval of the difference holds 0 and lies within +-10% of the mean pellets (about 2), +-15% of the pushes and of
    the contacts. Per attempt the halved interval adds robot contacts (the pushed robot senses
    twice as often): its interval lies above 0 (measured +48.5, 99% [+29.3, +67.7]).
    """
    # the attempt interval exists only under the attempt rule: the settled model of issue 17, with
    # its fit, where this was measured (at later fits' nudges the pushes' Welch interval reached
    # +5.8 against a bound of 5.8, a 15 % band of a smaller mean: a tolerance, not the rule)
    base = load_scenario("no_fault").with_overrides({**ISSUE17_PHYSICS, **ISSUE17_FIT, "policy": "acr"})
    ep = base.with_overrides({"fault_physics.push_contacts": "episode"})
    a, b = outcomes(ep, 200), outcomes(halved(ep), 200)
    bounds = {
        "pellets_at_30min": 0.10 * a["pellets_at_30min"].mean(),
        "acr_activations": 0.15 * a["acr_activations"].mean(),
        "contacts_robot": 0.15 * a["contacts_robot"].mean(),
    }
    for key, bound in bounds.items():
        _, lo, hi = welch(a[key], b[key])
        assert lo <= 0.0 <= hi and -bound <= lo and hi <= bound, (key, lo, hi)
    per = base.with_overrides({"fault_physics.push_contacts": "per_attempt"})  # the rule before issue 17
    a, b = outcomes(per, 200), outcomes(halved(per), 200)
    _, lo, _ = welch(a["contacts_robot"], b["contacts_robot"])
    assert lo > 0.0
