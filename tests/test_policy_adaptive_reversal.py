"""adaptive_reversal: its respond table (exact decisions for given memory, state and draws) and its runs."""

from __future__ import annotations

import pytest
from conftest import quiet_params, sensed_contact

from acr_des import ParamError, Params, run_replicate
from acr_des.core.states import State
from acr_des.policies import make_policy
from acr_des.policies.adaptive_reversal import AdaptiveReversal, ReversalMemory

P0 = 0.25  # base P_r; step and half-life give excesses that are exact binary fractions
DIG, HOME = State.GOING_TO_DIG, State.GOING_HOME


def policy(step: float = 0.5, half_life_s: float = 10.0, p_r: float = P0) -> AdaptiveReversal:
    p = Params(policy={"name": "adaptive_reversal", "step": step, "half_life_s": half_life_s}, reversal_probability=p_r)
    pol = make_policy(p)
    assert isinstance(pol, AdaptiveReversal)
    return pol


@pytest.mark.parametrize(
    ("excess", "t_set", "now", "state", "sensed", "u", "want"),
    [
        # a fresh robot: the base P_r = 0.25
        (0.0, 0.0, 0.0, DIG, "robot", 0.2499, "reversal"),
        (0.0, 0.0, 0.0, DIG, "robot", 0.25, "passive"),
        # excess 0.5 set at t = 0: P_r = 0.75 at once, 0.5 one half-life later, 0.375 after two
        (0.5, 0.0, 0.0, DIG, "robot", 0.7499, "reversal"),
        (0.5, 0.0, 0.0, DIG, "robot", 0.75, "passive"),
        (0.5, 0.0, 10.0, DIG, "robot", 0.4999, "reversal"),
        (0.5, 0.0, 10.0, DIG, "robot", 0.5, "passive"),
        (0.5, 0.0, 20.0, DIG, "robot", 0.3749, "reversal"),
        (0.5, 0.0, 20.0, DIG, "robot", 0.375, "passive"),
        # a contact sensed as the wall does not trigger (contact_trigger = robot_sensed)
        (0.5, 0.0, 0.0, DIG, "wall", 0.01, "passive"),
        # going home, digging, turning, pushing: the default maneuver; it never pushes
        (0.75, 0.0, 0.0, HOME, "robot", 0.0, "passive"),
        (0.75, 0.0, 0.0, State.DIGGING, "robot", 0.0, "passive"),
        (0.75, 0.0, 0.0, State.TURNING, "robot", 0.0, "passive"),
        (0.75, 0.0, 0.0, State.PUSHING, "robot", 0.0, "passive"),
    ],
)
def test_respond_table(excess: float, t_set: float, now: float, state: State, sensed: str, u: float, want: str) -> None:
    pol = policy()
    mem = ReversalMemory(excess, t_set)
    assert pol.respond(mem, sensed_contact(state, sensed, 0.9, u, t=now)).value == want
    assert (mem.excess, mem.t) == (excess, t_set)  # respond only reads the memory


def test_observe_rises_per_robot_contact_decays_otherwise_and_caps_at_one() -> None:
    from acr_des.policies import Response, Sensed

    pol = policy(step=0.5, half_life_s=10.0)
    mem = pol.new_memory()
    pol.observe(mem, sensed_contact(DIG, Sensed.WALL, t=0.0), Response.PASSIVE)
    assert (mem.excess, pol.reversal_probability_now(mem, 0.0)) == (0.0, 0.25)  # a wall contact: no rise
    pol.observe(mem, sensed_contact(DIG, Sensed.ROBOT, t=0.0), Response.PASSIVE)
    assert (mem.excess, mem.t) == (0.5, 0.0)
    pol.observe(mem, sensed_contact(DIG, Sensed.ROBOT, t=10.0), Response.PASSIVE)  # decayed to 0.25, plus 0.5
    assert (mem.excess, mem.t, pol.reversal_probability_now(mem, 10.0)) == (0.75, 10.0, 1.0)
    # P_r at most 1: the excess at most 1 - P_r0
    pol.observe(mem, sensed_contact(DIG, Sensed.ROBOT, t=10.0), Response.REVERSAL)
    assert mem.excess == 0.75 and pol.reversal_probability_now(mem, 10.0) == 1.0
    assert pol.reversal_probability_now(mem, 30.0) == 0.25 + 0.75 / 4
    other = pol.new_memory()  # every robot its own memory
    assert other.excess == 0.0 and other is not mem


def test_step_zero_is_the_baseline_draw_for_draw() -> None:
    p = quiet_params(n_robots=4, duration_s=900.0, reversal_probability=0.4)
    base = run_replicate(p.with_overrides({"policy": "baseline"}), 11)
    zero = run_replicate(p.with_overrides({"policy": "adaptive_reversal", "policy.step": 0.0}), 11)
    assert len(base.contacts) > 20
    for name, table in base.tables().items():
        assert zero.tables()[name].equals(table), name


def test_a_larger_step_gives_up_more_often() -> None:
    p = quiet_params(n_robots=6, duration_s=900.0, reversal_probability=0.2, policy="adaptive_reversal")

    def reversal_share(step: float) -> float:
        hits = 0
        n = 0
        for seed in range(4):
            c = run_replicate(p.with_overrides({"policy.step": step}), seed).contacts
            c = c[(c.state == "going_to_dig") & (c.sensed_type == "robot")]
            hits += int((c.response == "reversal").sum())
            n += len(c)
        return hits / n

    assert reversal_share(0.6) > reversal_share(0.0) + 0.1


@pytest.mark.parametrize(
    ("key", "value", "allowed"),
    [("policy.step", 1.5, "[0, 1]"), ("policy.step", -0.1, "[0, 1]"), ("policy.half_life_s", 0.0, "(0, inf)")],
)
def test_parameters_are_checked(key: str, value: float, allowed: str) -> None:
    with pytest.raises(ParamError, match=rf"{key} = .* is out of range: allowed {__import__('re').escape(allowed)}"):
        Params(policy="adaptive_reversal").with_overrides({key: value})


def test_listed_by_acr_des_params(capsys: pytest.CaptureFixture[str]) -> None:
    from acr_des.cli import main

    assert main(["params"]) == 0
    out = capsys.readouterr().out
    assert "adaptive_reversal" in out and "policy.half_life_s" in out and "policy.step" in out
