"""oracle and acr_trips: their respond tables, acr_trips' map rule, and who may see a contact's truth."""

from __future__ import annotations

from typing import Any

import pytest
from conftest import sensed_contact

from acr_des import Params, run_replicate
from acr_des.core.states import State
from acr_des.engine import robot as engine_robot
from acr_des.params import load_scenario
from acr_des.policies import REGISTRY, Response, Sensed
from acr_des.policies.acr_trips import ACRTrips, ACRTripsConfig
from acr_des.policies.oracle import TRUE_FAULT, Oracle

P, R, A = Response.PASSIVE, Response.REVERSAL, Response.ACTIVE
ROBOT, WALL = Sensed.ROBOT, Sensed.WALL
PR = Params().reversal_probability


def _oracle() -> Oracle:
    return Oracle(Oracle.Config(), PR)


@pytest.mark.parametrize(
    ("state", "sensed", "truth", "u", "want"),
    [
        (State.GOING_HOME, ROBOT, "fault", 0.999, A),  # the true body: always pushed
        (State.GOING_HOME, ROBOT, "robot", 0.0, P),  # an active robot: never
        (State.GOING_HOME, ROBOT, "wall", 0.0, P),  # a wall misread as a robot: never
        (State.GOING_HOME, WALL, "fault", 0.0, P),  # a body misread as a wall: not a trigger (as under ACR)
        (State.GOING_TO_DIG, ROBOT, "fault", PR - 0.01, R),  # reversal as every policy
        (State.GOING_TO_DIG, ROBOT, "fault", PR + 0.01, P),
        (State.DIGGING, ROBOT, "fault", 0.0, P),
        (State.PUSHING, ROBOT, "fault", 0.0, P),
    ],
)
def test_oracle_respond_table(state: State, sensed: Sensed, truth: str, u: float, want: Response) -> None:
    pol = _oracle()
    assert pol.respond(pol.new_memory(), sensed_contact(state, sensed, u=u, truth=truth)) is want


def test_oracle_without_truth_is_an_error() -> None:
    pol = _oracle()
    with pytest.raises(ValueError, match="true type"):
        pol.respond(None, sensed_contact(State.GOING_HOME, ROBOT, 0.5, 0.1))


def test_oracle_names_the_engines_fault_type() -> None:
    assert TRUE_FAULT == engine_robot.FAULT


def test_only_oracle_is_marked_and_documented_as_not_implementable() -> None:
    assert {n for n, cls in REGISTRY.items() if cls.needs_truth} == {"oracle"}
    meaning = Params.__dataclass_fields__["policy"].metadata["doc"]
    assert "oracle: reads the true contact type" in meaning and "NOT implementable" in meaning


def test_only_policies_that_need_truth_receive_it(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every registered policy in a short paper run: respond sees truth only if its class says needs_truth."""
    base = load_scenario("paper").with_overrides({"duration_s": 300.0})
    for name, cls in REGISTRY.items():
        seen: list[Any] = []
        original = cls.respond

        def spy(self: Any, *args: Any, _orig: Any = original, _seen: list[Any] = seen, **kw: Any) -> Response:
            _seen.append(args[1].truth)  # respond(memory, contact)
            return _orig(self, *args, **kw)  # type: ignore[no-any-return]

        monkeypatch.setattr(cls, "respond", spy)
        run_replicate(base.with_overrides({"policy": name}), 3)
        monkeypatch.undo()
        assert len(seen) > 20, name
        if cls.needs_truth:
            assert set(seen) <= {"wall", "robot", "fault"} and "fault" in seen, name
        else:
            assert set(seen) == {None}, name


def test_acr_trips_admits_one_contact_per_type_place_and_trip() -> None:
    pol = ACRTrips(ACRTripsConfig(radius_cm=16.0), PR)
    mem = pol.new_memory()

    def admit(trip: int, x_cm: float, sensed: Sensed) -> bool:
        return pol.admit(mem, sensed_contact(State.GOING_HOME, sensed, x_cm=x_cm, trip=trip))

    assert admit(1, 100.0, ROBOT)
    assert not admit(1, 110.0, ROBOT)  # same trip, same type, within 16 cm
    assert not admit(1, 84.5, ROBOT)
    assert admit(1, 84.0, ROBOT)  # 16 cm away: another place
    assert admit(1, 100.0, WALL)  # the other sensed type has its own places
    assert not admit(1, 101.0, WALL)
    assert admit(2, 100.0, ROBOT)  # a new trip maps the place again
    assert admit(2, 100.0, WALL)
    assert not admit(2, 100.0, ROBOT)


def test_acr_trips_with_zero_radius_is_acr() -> None:
    """Radius 0 admits every contact: the same run as ACR, contact for contact and R_c for R_c."""
    base = load_scenario("paper").with_overrides({"duration_s": 900.0})
    acr = run_replicate(base.with_overrides({"policy": "acr"}), 11)
    trips = run_replicate(base.with_overrides({"policy": {"name": "acr_trips", "radius_cm": 0.0}}), 11)
    assert len(acr.contacts) > 50
    assert trips.contacts.equals(acr.contacts)
    assert trips.summary["pellets_at_30min"] == acr.summary["pellets_at_30min"]


def test_acr_trips_maps_fewer_contacts_than_acr() -> None:
    """At the default radius some repeated contacts are only read: R_c differs from ACR's somewhere."""
    base = load_scenario("paper").with_overrides({"duration_s": 900.0})
    trips = run_replicate(base.with_overrides({"policy": "acr_trips"}), 11)
    acr = run_replicate(base.with_overrides({"policy": "acr"}), 11)
    assert not trips.contacts.r_c.equals(acr.contacts.r_c)
