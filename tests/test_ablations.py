"""The policies as strategies: respond() tables, and that they differ in nothing else."""

from __future__ import annotations

import math

import pytest
from conftest import quiet_params, sensed_contact

from acr_des import Params, run_replicate
from acr_des.core.states import State
from acr_des.policies import REGISTRY, Policy, Response, Sensed, make_policy
from acr_des.policies.acr import ACR
from acr_des.policies.acr_trips import ACRTrips
from acr_des.policies.baseline import Baseline
from acr_des.policies.push_always import PushAlways
from acr_des.policies.push_fixed import PushFixed, PushFixedConfig

P, R, A = Response.PASSIVE, Response.REVERSAL, Response.ACTIVE
ROBOT, WALL = Sensed.ROBOT, Sensed.WALL
NAMES = tuple(REGISTRY)
PAPER_PR = Params().reversal_probability


def _pol(cls: type[Policy], **config: float) -> Policy:
    return cls(cls.Config(**config), PAPER_PR)


@pytest.mark.parametrize(
    ("policy", "r_c", "u", "home_robot"),
    [
        (_pol(Baseline), 0.9, 0.1, P),
        (_pol(ACR), 0.9, 0.1, A),
        (_pol(ACR), 0.9, 0.95, P),
        (_pol(ACR), math.nan, 0.0, P),  # NaN never exceeds a draw
        (_pol(PushAlways), math.nan, 0.999, A),
        (_pol(PushFixed, probability=0.69), math.nan, 0.68, A),
        (_pol(PushFixed, probability=0.69), math.nan, 0.70, P),
        (_pol(ACRTrips), 0.9, 0.1, A),  # acr_trips differs from ACR in its map, not in its response
        (_pol(ACRTrips), 0.9, 0.95, P),
    ],
)
def test_respond_table(policy, r_c: float, u: float, home_robot: Response) -> None:  # type: ignore[no-untyped-def]
    """Going home: push or not by policy; every other state answers as every policy does."""
    mem = policy.new_memory()

    def respond(state: State, sensed: Sensed) -> Response:
        return policy.respond(mem, sensed_contact(state, sensed, r_c, u))  # type: ignore[no-any-return]

    assert respond(State.GOING_HOME, ROBOT) == home_robot
    assert respond(State.GOING_HOME, WALL) == P  # trigger: robot-sensed contacts only
    for state in (State.DIGGING, State.TURNING, State.PUSHING):
        assert respond(state, ROBOT) == P
    rev = R if u < policy.reversal_probability else P
    assert respond(State.GOING_TO_DIG, ROBOT) == rev
    assert respond(State.GOING_TO_DIG, WALL) == P


def test_trigger_any_lets_wall_contacts_reverse_and_push() -> None:
    for name in NAMES:
        pol = make_policy(Params(policy=name, contact_trigger="any"))
        base = make_policy(Params(policy=name))
        for state in (State.GOING_TO_DIG, State.GOING_HOME):
            for u in (0.01, 0.5, 0.99):
                truth = "fault" if pol.needs_truth else None  # oracle: a body, whatever was sensed
                want = base.respond(base.new_memory(), sensed_contact(state, ROBOT, 1.0, u, truth=truth))
                assert pol.respond(pol.new_memory(), sensed_contact(state, WALL, 1.0, u, truth=truth)) == want


def test_make_policy_reads_its_parameters() -> None:
    p = Params(policy={"name": "push_fixed", "probability": 0.25}, reversal_probability=0.5)
    pol = make_policy(p)
    assert isinstance(pol, PushFixed) and pol.config == PushFixedConfig(0.25) and pol.reversal_probability == 0.5
    mapped = {n for n in NAMES if make_policy(Params(policy=n)).uses_map}
    # the policies of the paper and its ablations, pinned; a policy added later is free to keep a map or not
    assert {"acr", "acr_share", "acr_trips"} <= mapped
    assert not mapped & {"baseline", "push_always", "push_fixed", "oracle", "adaptive_reversal"}


def test_registry_is_the_classes() -> None:
    """Every policy class with a name is registered once, under its name; the base is not."""
    assert all(REGISTRY[n].name == n for n in NAMES) and "policy" not in REGISTRY
    assert {"baseline", "acr", "acr_share", "acr_trips", "oracle", "push_always", "push_fixed"} <= set(NAMES)
    with pytest.raises(TypeError, match="defined twice"):
        type("Again", (Baseline,), {"name": "baseline"})


def test_same_seed_same_environment_when_no_contact_triggers() -> None:
    """One robot, no fault, walls sensed without error: no contact can trigger a push, so every
    policy must produce the very same run from the same seed (same noise, no bonus anywhere)."""
    p = quiet_params(n_robots=1, wall_contact_rate=0.05, wall_contact_rate_face=0.1, hop_jitter=0.2)
    p = p.with_overrides({"maneuver_max_s": 5.0, "dig_success_probability": 0.7, "duration_s": 900.0})
    runs = {n: run_replicate(p.with_overrides({"policy": n}), 21) for n in NAMES}
    ref = runs["baseline"]
    assert len(ref.contacts) > 5 and len(ref.deposits) > 3
    for n, r in runs.items():
        assert r.deposits.time_s.tolist() == ref.deposits.time_s.tolist(), n
        assert r.contacts.drop(columns="r_c").equals(ref.contacts.drop(columns="r_c")), n
        assert r.summary["acr_activations"] == 0


@pytest.mark.parametrize("push_contacts", ["per_attempt", "episode"])
def test_a_push_costs_time_whatever_is_in_front(push_contacts: str) -> None:
    """Every wall contact misread as a robot on the way home: push_always pushes (nothing in
    front), Baseline maneuvers. The same contacts, the same draws. Per attempt (the rule before
    issue 17) a push into nothing costs push_s, here longer than any maneuver: push_always is
    slower. As an episode it costs the motion it made, the wall contact's maneuver: push_always
    is never faster than the Baseline (a push into nothing is not cheaper than what it replaces)."""
    p = quiet_params(
        n_robots=1,
        wall_contact_rate=0.05,
        wall_contact_rate_face=0.05,
        duration_s=600.0,
        **{
            "sensing.misread_probability": 1.0,
            "fault_physics.push_law": "attempts",  # the attempt rule (push_s) of before issue 24
            "fault_physics.push_s": 6.0,
            "fault_physics.push_contacts": push_contacts,
        },
    )
    base = run_replicate(p.with_overrides({"policy": "baseline"}), 5)
    push = run_replicate(p.with_overrides({"policy": "push_always"}), 5)
    home = push.contacts[push.contacts.state == "going_home"]
    assert len(home) > 0 and set(home.response) == {"acr"}
    first = min(len(base.deposits), len(push.deposits))
    assert first >= 1
    delays = push.deposits.time_s.iloc[:first].to_numpy() - base.deposits.time_s.iloc[:first].to_numpy()
    assert (delays > 0).all() if push_contacts == "per_attempt" else (delays >= 0).all()
