"""Hypothesis property tests of the model's invariants, checked after every SimPy event.

Random small parameter sets, seeds and fault configurations (present at t = 0 or striking a
robot mid-run); each replicate is stepped event by event with ``env.step()`` and
``Model.check_invariants()`` plus the checks below run after every event.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from acr_des import Fault, ParamError, Params
from acr_des.core.contact_map import ContactMap, logistic
from acr_des.core.tunnel import is_fault_code
from acr_des.engine.model import Model
from acr_des.params import ContactMapParams
from acr_des.policies import REGISTRY

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
prob = st.floats(0.0, 1.0)
MAX_EVENTS = 200_000  # a few hundred simulated seconds of five robots take a few thousand


@st.composite
def policy_tables(draw: st.DrawFn) -> dict[str, object]:
    """Any registered policy, each of its own parameters drawn within its allowed range."""
    name = draw(st.sampled_from(sorted(REGISTRY)))
    table: dict[str, object] = {"name": name}
    for f in dataclasses.fields(REGISTRY[name].Config):
        lo, hi = f.metadata["lo"], f.metadata["hi"]
        table[f.name] = draw(st.floats(lo, hi if hi is not None else max(10.0, 10 * lo)))
    return table


@st.composite
def configs(draw: st.DrawFn) -> tuple[Params, int]:
    cell = draw(st.sampled_from([2.0, 4.0, 5.0, 8.0]))
    body = draw(st.sampled_from([16.0, 24.0, 32.0]))
    length = draw(st.floats(2 * body, 200.0))
    n = draw(st.integers(1, 5))
    duration = draw(st.floats(30.0, 600.0))
    man_lo = draw(st.floats(0.5, 4.0))  # zero maneuvers can freeze time: see test_zero_maneuver_*
    faults = []
    for _ in range(draw(st.integers(0, 2))):
        if draw(st.booleans()):
            faults.append(
                Fault(
                    x_cm=draw(st.floats(0.01, 0.99)) * length,
                    theta_deg=draw(st.floats(0.0, 90.0)),
                    lane=draw(st.integers(0, 1)),
                )
            )
        else:
            theta = draw(st.one_of(st.none(), st.floats(0.0, 90.0)))
            faults.append(
                Fault(robot=draw(st.integers(0, n - 1)), at_s=draw(st.floats(0.0, duration)), theta_deg=theta)
            )
    over = {
        "policy": draw(policy_tables()),
        "contact_trigger": draw(st.sampled_from(["robot_sensed", "any"])),
        "n_robots": n,
        "duration_s": duration,
        "tunnel_length_cm": length,
        "cell_cm": cell,
        "robot_length_cm": body,
        "face_zone_cm": draw(st.floats(0.0, min(60.0, length))),
        "face_capacity": draw(st.integers(1, 2)),
        "hop_jitter": draw(st.floats(0.0, 0.5)),
        "wall_contact_rate": draw(st.floats(0.0, 0.2)),
        "wall_contact_rate_face": draw(st.floats(0.0, 0.3)),
        "maneuver_min_s": man_lo,
        "maneuver_max_s": man_lo + draw(st.floats(0.0, 4.0)),
        "turn_s": draw(st.floats(0.0, 5.0)),
        "dig_mean_s": draw(st.floats(0.5, 30.0)),
        "dig_success_probability": draw(prob),
        "pellets_per_success": draw(st.integers(0, 3)),
        "give_up_s": draw(st.floats(5.0, 120.0)),
        "rest_s": draw(st.floats(1.0, 60.0)),  # rest_s = 0 can freeze time: see test_zero_rest_*
        "entrance_initial": draw(prob),
        "entrance_step": draw(prob),
        "reversal_probability": draw(prob),
        "faults": faults,
        "contact_map.decay": draw(st.floats(0.0, 2.0)),
        "contact_map.decay_interval_s": draw(st.floats(0.5, 20.0)),
        "contact_map.weight": draw(st.floats(0.1, 1e6)),
        "contact_map.w_robot": draw(prob),
        "contact_map.w_wall": draw(prob),
        "sensing.misread_probability": draw(prob),
        "sensing.position_noise_cm": draw(st.floats(0.0, 50.0)),
        "fault_physics.squeeze_no_gap": draw(prob),
        "fault_physics.nudge_going_to_dig": draw(prob),
        "fault_physics.nudge_going_home": draw(prob),
        "fault_physics.push_s": draw(st.floats(0.1, 5.0)),
        "fault_physics.push_success": draw(prob),
        "contact_map.decay_during": draw(st.sampled_from(["trips", "always"])),
        # the settled physics of issue 17 (on by default), each switched on or off
        "wait_limit_s": draw(st.one_of(st.none(), st.floats(1.0, 200.0))),
        "fault_physics.push_contacts": draw(st.sampled_from(["per_attempt", "episode"])),
        "fault_physics.friction": draw(st.one_of(st.just(0.0), st.floats(0.0, 2.0))),
    }
    try:
        p = Params().with_overrides(over)
    except ParamError:
        assume(False)
    return p, draw(st.integers(0, 2**32 - 1))


def build(p: Params, seed: int) -> Model:
    try:
        m = Model(p, seed)
    except ParamError:  # overlapping faults or a footprint past the face: rejected up front, correctly
        assume(False)
        raise
    m.start()
    return m


def check_bodies(m: Model) -> None:
    """Each active robot is one run of its length in one lane; no robot cell is a faulty body's."""
    fault_cells: set[tuple[int, int]] = set()
    for f in m.faults:
        fault_cells |= f.cells()
    n = m.tunnel.n_cells
    for r in m.robots:
        cells = r.cells()
        if r.in_tunnel:
            body = {(r.lane, c) for c in range(max(r.lo, 0), min(r.lo + r.len, n))}
            if r.turn_span is not None:  # turning: both lanes over its turning room
                a, b = r.turn_span
                want = {(ln, c) for ln in (0, 1) for c in range(max(a, 0), min(b, n))}
            elif r.side >= 0:  # changing lane: both lanes over its body
                want = body | {(r.side, c) for c, _ in ((c, 0) for _, c in body)}
            else:
                want = body
            assert body <= cells and cells == want and r.lo + r.len <= n, f"robot {r.id} at lo = {r.lo}"
        assert not cells & fault_cells, f"robot {r.id} inside a faulty body"
    for lane in (0, 1):
        for c, code in enumerate(m.tunnel.occ[lane]):
            if is_fault_code(code):
                assert (lane, c) in m.fault_by_code[code].cells()


def check_maps(m: Model, t: float) -> None:
    for r in m.robots:
        if r.map is not None and m.params.contact_map.floor_at_zero:
            c_r, c_w = r.map.dense(t)
            assert c_r.min() >= 0.0 and c_w.min() >= 0.0, f"robot {r.id}: negative map entry"


@settings(SETTINGS, max_examples=50)
@given(configs())
def test_invariants_after_every_event(cfg: tuple[Params, int]) -> None:
    p, seed = cfg
    m = build(p, seed)
    env = m.env
    last, k = env.now, 0
    m.check_invariants()
    while env.peek() <= p.duration_s:
        assert k < MAX_EVENTS, f"{k} events by t = {env.now}: time is not advancing"
        env.step()
        assert env.now >= last, "simulated time went backwards"
        last = env.now
        m.check_invariants()
        check_bodies(m)
        k += 1
        if k % 50 == 0:
            check_maps(m, env.now)
    check_maps(m, env.now)
    deposits = m.records.deposits
    assert sum(d[2] for d in deposits) <= m.pellets_dug
    times = [d[0] for d in deposits]
    assert times == sorted(times) and all(0.0 <= t <= p.duration_s for t in times)
    for row in m.records.contacts:
        r_c = row[7]
        if m.policy.uses_map:
            assert math.isfinite(r_c) and 0.0 <= r_c <= 1.0, f"R_c = {r_c}"
        else:
            assert math.isnan(r_c)
    track = [row[0] for row in m.records.fault_track]
    assert track == sorted(track)
    assert all(0.0 <= row[3] <= 90.0 for row in m.records.fault_track)


@pytest.mark.parametrize("policy", ["baseline", "acr", "push_always"])
def test_invariants_under_the_legacy_physics(policy: str) -> None:
    """The paper scenario with the legacy physics (before issue 17), 600 s, checked after every event."""
    from acr_des import load_scenario
    from acr_des.params import LEGACY_PHYSICS

    p = load_scenario("paper").with_overrides({**LEGACY_PHYSICS, "policy": policy, "duration_s": 600.0})
    m = build(p, 3)
    while m.env.peek() <= p.duration_s:
        m.env.step()
        m.check_invariants()
        check_bodies(m)


# --- the contact map on its own ------------------------------------------------------------

map_params = st.builds(
    ContactMapParams,
    weight=st.floats(0.01, 100.0),
    w_robot=prob,
    w_wall=prob,
    decay=st.floats(0.0, 3.0),
    decay_interval_s=st.floats(0.5, 20.0),
    bin_cm=st.sampled_from([2.0, 4.0, 7.5]),
    floor_at_zero=st.just(True),
)
events = st.lists(st.tuples(st.floats(0.0, 30.0), st.floats(-20.0, 320.0), st.booleans()), max_size=40)


@SETTINGS
@given(map_params, events)
def test_map_never_negative_and_equals_eager_decay(cp: ContactMapParams, evs: list) -> None:  # type: ignore[type-arg]
    """The lazy map equals Algorithm 1 and 2 applied eagerly (decay every dC, floor at 0), and stays >= 0."""
    m = ContactMap(cp, 300.0, 32.0)
    eager = np.zeros((2, m.n_bins))
    t, tick = 0.0, 0
    for dt, x, robot in evs:
        t += dt
        while tick < m.tick(t):
            eager = np.maximum(eager - cp.decay, 0.0)
            tick += 1
        m.add(t, x, robot)
        w = cp.w_robot if robot else 1.0 - cp.w_wall
        b = m.bin_of(x)
        eager[0, b] += w * cp.weight
        eager[1, b] += (1.0 - w) * cp.weight
        c_r, c_w = m.dense(t)
        assert c_r.min() >= 0.0 and c_w.min() >= 0.0
        np.testing.assert_allclose(np.vstack([c_r, c_w]), eager, rtol=1e-9, atol=1e-9 * cp.weight * (1 + len(evs)))
        r = m.r_c(t, x)
        assert 0.0 <= r <= 1.0


bounded = st.floats(-1e306, 1e306)  # a window of these sums without overflow
anything = st.floats(-1.7e308, 1.7e308) | st.sampled_from([math.inf, -math.inf, 0.0])


def r_c_of(values: list[tuple[float, float]], floor: bool, x: float) -> float:
    m = ContactMap(ContactMapParams(decay=0.0, floor_at_zero=floor), 300.0, 32.0)
    for b, (c_r, c_w) in enumerate(values):
        m.set_bin(0.0, b, c_r, c_w)
    return m.r_c(0.0, x)


@SETTINGS
@example(values=[(1e306, 1e306)] * 8, floor=True, x=16.0)
@example(values=[(-1e306, -1e306)] * 8, floor=False, x=16.0)
@given(st.lists(st.tuples(bounded, bounded), min_size=1, max_size=75), st.booleans(), st.floats(0.0, 300.0))
def test_r_c_in_unit_interval_for_large_maps(values: list, floor: bool, x: float) -> None:  # type: ignore[type-arg]
    r = r_c_of(values, floor, x)
    assert math.isfinite(r) and 0.0 <= r <= 1.0


def test_r_c_when_both_sums_overflow() -> None:
    """Both window sums are inf, the bin-wise difference is 0: no evidence either way."""
    assert r_c_of([(1e308, 1e308)] * 8, True, 16.0) == 0.5
    assert r_c_of([(1e308, 1e308)] * 8, False, 16.0) == 0.5
    assert r_c_of([(1e308, 0.9e308)] * 8, True, 16.0) == 1.0


@SETTINGS
@example(values=[(1.7e308, 0.0), (1.7e308, 0.0), (0.0, 1.7e308), (0.0, 1.7e308)], floor=True, x=4.0)
@example(values=[(math.inf, 0.0), (0.0, math.inf)], floor=True, x=0.0)
@given(st.lists(st.tuples(anything, anything), min_size=1, max_size=75), st.booleans(), st.floats(0.0, 300.0))
def test_r_c_in_unit_interval_for_any_map(values: list, floor: bool, x: float) -> None:  # type: ignore[type-arg]
    r = r_c_of(values, floor, x)
    assert math.isfinite(r) and 0.0 <= r <= 1.0


def test_r_c_with_huge_weight_from_contacts() -> None:
    """Reachable in a run: contact_map.weight = 1e308 turns two contacts into an infinite entry."""
    m = ContactMap(ContactMapParams(weight=1e308, w_robot=1.0, w_wall=1.0, decay=0.0), 300.0, 32.0)
    for _ in range(2):
        m.add(0.0, 40.0, sensed_robot=True)
        m.add(0.0, 44.0, sensed_robot=False)
    r = m.r_c(0.0, 42.0)
    assert math.isfinite(r) and 0.0 <= r <= 1.0


@SETTINGS
@given(st.floats(allow_nan=False))
def test_logistic_in_unit_interval(d: float) -> None:
    r = logistic(d)
    assert 0.0 <= r <= 1.0
    assert (r > 0.5 and d > 0.0) or (r < 0.5 and d < 0.0) or (r == 0.5 and abs(d) < 1e-15)


# --- simulated time must advance: zero durations the validation allows -----------------------


def events_until(p: Params, horizon_s: float, cap: int = 20_000) -> tuple[int, float]:
    """(events stepped, time reached) running ``p`` to ``horizon_s`` or ``cap`` events, whichever first."""
    m = Model(p, 0)
    m.start()
    k = 0
    while m.env.peek() <= horizon_s and k < cap:
        m.env.step()
        k += 1
    return k, m.env.now


def test_zero_rest_time_is_rejected_and_the_smallest_rest_advances() -> None:
    # rest_s = 0 would let a robot with P_e = 0 rest forever at one instant
    with pytest.raises(ParamError, match="rest_s"):
        Params(n_robots=1, entrance_initial=0.0, rest_s=0.0, duration_s=10.0)
    p = Params(n_robots=1, entrance_initial=0.0, rest_s=1e-3, duration_s=10.0)
    k, now = events_until(p, 10.0)
    assert k < 20_000, f"{k} events and simulated time stuck at {now} s"


def test_zero_maneuver_time_is_rejected_and_a_short_one_advances() -> None:
    # maneuver_max_s = 0 would let a blocked robot bump forever at one instant
    with pytest.raises(ParamError, match="maneuver_max_s"):
        Params(maneuver_min_s=0.0, maneuver_max_s=0.0)
    p = Params().with_overrides(
        {
            "n_robots": 1,
            "maneuver_min_s": 0.0,
            "maneuver_max_s": 0.05,
            "reversal_probability": 0.0,
            "faults": [Fault(x_cm=150.0, theta_deg=90.0)],
            "fault_physics.squeeze_no_gap": 0.0,
            "fault_physics.nudge_going_to_dig": 0.0,
            "duration_s": 100.0,
        }
    )
    k, now = events_until(p, 100.0)
    assert k < 20_000, f"{k} events and simulated time stuck at {now} s"
