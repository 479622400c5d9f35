"""push_repeated: its respond table (exact decisions for given memory and contacts), its memory and its runs."""

from __future__ import annotations

import pytest
from conftest import sensed_contact

from acr_des import ParamError, Params, Result, load_scenario, run_replicate
from acr_des.core.states import State
from acr_des.policies import Response, make_policy
from acr_des.policies.push_repeated import PlaceMemory, PushRepeated

DIG, HOME = State.GOING_TO_DIG, State.GOING_HOME
P_R = 0.25


def policy(k: int = 2, place_radius_cm: float = 10.0, trigger: str = "robot_sensed") -> PushRepeated:
    p = Params(
        policy={"name": "push_repeated", "k": k, "place_radius_cm": place_radius_cm},
        reversal_probability=P_R,
        contact_trigger=trigger,
    )
    pol = make_policy(p)
    assert isinstance(pol, PushRepeated)
    return pol


def memory(trip: int, *positions: float) -> PlaceMemory:
    mem = PlaceMemory()
    mem.trip, mem.positions[:] = trip, positions
    return mem


@pytest.mark.parametrize(
    ("k", "mem_trip", "earlier", "state", "sensed", "x_cm", "trip", "u", "want"),
    [
        # k = 2: the first robot contact at a place maneuvers, the second within 10 cm pushes
        (2, 3, (), HOME, "robot", 100.0, 3, 0.0, "passive"),
        (2, 3, (100.0,), HOME, "robot", 110.0, 3, 0.999, "acr"),  # 10 cm away: one place (at most radius)
        (2, 3, (100.0,), HOME, "robot", 89.9, 3, 0.0, "passive"),  # 10.1 cm away: another place
        (2, 3, (100.0,), HOME, "robot", 100.0, 4, 0.0, "passive"),  # the same place on a new trip: none yet
        (2, 3, (100.0,), HOME, "wall", 100.0, 3, 0.0, "passive"),  # a wall-sensed contact does not trigger
        # k = 3: two earlier contacts at the place are needed, one elsewhere does not count
        (3, 1, (50.0, 200.0), HOME, "robot", 55.0, 1, 0.0, "passive"),
        (3, 1, (50.0, 58.0, 200.0), HOME, "robot", 55.0, 1, 0.0, "acr"),
        # k = 1: every triggering contact on the way home (push_always)
        (1, -1, (), HOME, "robot", 0.0, 1, 0.999, "acr"),
        # going to dig: reversal with P_r whatever the count; other states maneuver
        (2, 1, (100.0,), DIG, "robot", 100.0, 1, P_R - 0.001, "reversal"),
        (2, 1, (100.0,), DIG, "robot", 100.0, 1, P_R, "passive"),
        (1, 1, (100.0,), State.DIGGING, "robot", 100.0, 1, 0.0, "passive"),
        (1, 1, (100.0,), State.TURNING, "robot", 100.0, 1, 0.0, "passive"),
        (1, 1, (100.0,), State.PUSHING, "robot", 100.0, 1, 0.0, "passive"),
    ],
)
def test_respond_table(
    k: int,
    mem_trip: int,
    earlier: tuple[float, ...],
    state: State,
    sensed: str,
    x_cm: float,
    trip: int,
    u: float,
    want: str,
) -> None:
    pol = policy(k=k)
    mem = memory(mem_trip, *earlier)
    assert pol.respond(mem, sensed_contact(state, sensed, u=u, x_cm=x_cm, trip=trip)).value == want
    assert (mem.trip, mem.positions) == (mem_trip, list(earlier))  # respond only reads the memory


def test_trigger_any_counts_only_robot_sensed_contacts() -> None:
    """With contact_trigger = any a wall-sensed contact may push, but only on k robot-sensed ones before it."""
    pol = policy(k=2, trigger="any")
    wall = sensed_contact(HOME, "wall", x_cm=100.0, trip=1)
    assert pol.respond(memory(1, 100.0), wall) is Response.PASSIVE  # one robot contact: not k
    assert pol.respond(memory(1, 100.0, 95.0), wall) is Response.ACTIVE


def test_observe_remembers_robot_contacts_of_the_trip() -> None:
    pol = policy()
    mem = pol.new_memory()
    pol.observe(mem, sensed_contact(DIG, "robot", x_cm=30.0, trip=1), Response.PASSIVE)
    pol.observe(mem, sensed_contact(DIG, "wall", x_cm=40.0, trip=1), Response.PASSIVE)  # walls not kept
    pol.observe(mem, sensed_contact(HOME, "robot", x_cm=35.0, trip=1), Response.ACTIVE)
    assert (mem.trip, mem.positions) == (1, [30.0, 35.0])
    pol.observe(mem, sensed_contact(DIG, "wall", x_cm=50.0, trip=2), Response.PASSIVE)  # a new trip forgets
    assert (mem.trip, mem.positions) == (2, [])
    assert pol.new_memory().positions == []  # every robot its own memory


@pytest.mark.parametrize(
    ("table", "field"),
    [({"k": 0}, "policy.k"), ({"k": 1.5}, "policy.k"), ({"place_radius_cm": -1.0}, "policy.place_radius_cm")],
)
def test_bad_config_is_one_line_naming_the_knob(table: dict[str, float], field: str) -> None:
    with pytest.raises(ParamError) as err:
        Params(policy={"name": "push_repeated", **table})
    assert field in str(err.value) and "\n" not in str(err.value)


def test_k_one_is_push_always_and_a_huge_k_is_baseline_draw_for_draw() -> None:
    """k = 1 pushes at every triggering contact going home, k = 10^6 never: the two policies it lies between."""
    base = load_scenario("paper").with_overrides({"duration_s": 900.0})

    def run(table: object) -> Result:
        return run_replicate(base.with_overrides({"policy": table}), 4)

    one, never = run({"name": "push_repeated", "k": 1}), run({"name": "push_repeated", "k": 10**6})
    always, baseline = run("push_always"), run("baseline")
    assert (always.contacts.response == "acr").sum() > 0
    assert one.contacts.equals(always.contacts) and never.contacts.equals(baseline.contacts)


def test_default_pushes_less_than_push_always() -> None:
    """At k = 2 some going-home robot contacts are first ones at their place: fewer pushes than push_always."""
    base = load_scenario("paper").with_overrides({"duration_s": 900.0})
    rep = run_replicate(base.with_overrides({"policy": "push_repeated"}), 4).summary
    always = run_replicate(base.with_overrides({"policy": "push_always"}), 4).summary
    assert 0 < rep["acr_activations"] < always["acr_activations"]
