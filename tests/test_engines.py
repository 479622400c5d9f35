"""The free-run engine (``engine="runs"``) against the hop engine (``engine="hops"``, the reference).

Both engines must give the same sample paths: every table of a Result equal bit for bit (values,
dtypes, row order, and the text of each column, so -0.0 against 0.0 counts), and the summaries
equal key by key (NaN equal to NaN, ``wall_s`` left out). A failure names the first table (and
column and row) or summary key that differs. The identity corpus runs under both engines in
tests/test_golden_corpus.py; here: network runs with every fault kind for every policy, the
paper's tunnel for every policy, random parameters (Hypothesis), and runs stopped and resumed
(``Model.run(until=...)``) with the invariants checked and the robots' positions compared with
the hop engine's at every stop.

A stop at ``t`` (SimPy's ``run(until=t)``) shows every event before ``t`` and none at ``t`` (the
stop is an urgent event): a stopped free-run model must show the positions the hop engine shows
then. The fixed stops are at odd times no hop falls on; the random ones may fall on an event.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from acr_des import Fault, ParamError, Params, load_scenario, run_replicate
from acr_des.engine.model import ENGINES, Model
from acr_des.experiment import Result, _result
from acr_des.params import LEGACY_PHYSICS
from acr_des.params.groups import PUSH_TIMINGS
from acr_des.params.params import PASSINGS
from acr_des.policies import REGISTRY

sys.path.insert(0, str(Path(__file__).parent / "golden"))
sys.path.insert(0, str(Path(__file__).parent))
import corpus  # noqa: E402
from test_properties import policy_tables  # noqa: E402

REFERENCE, NEW = "hops", "runs"
POLICIES = sorted(REGISTRY)  # every registered policy, the oracle too
# the physics of the corpus: legacy (before issue 17), settled, and settled with a contact per push attempt
PHYSICS: dict[str, dict[str, Any]] = {
    "legacy": corpus.FIXED,
    "settled": corpus.SETTLED,
    "per_attempt": {**corpus.SETTLED, "fault_physics.push_contacts": "per_attempt"},
    "motion": corpus.MOTION,  # a squeeze as motion, a push never outrunning its pusher
}


# --- comparing two Results ------------------------------------------------------------------


def _cell(v: Any) -> str:
    return repr(v.item() if isinstance(v, np.generic) else v)


def table_difference(name: str, a: pd.DataFrame, b: pd.DataFrame) -> str | None:
    """Return where two tables first differ ('table.column row i: a != b', or a shape/dtype note), or None."""
    if list(a.columns) != list(b.columns):
        return f"{name}: columns {list(a.columns)} != {list(b.columns)}"
    for c in a.columns:
        if a[c].dtype != b[c].dtype:
            return f"{name}.{c}: dtype {a[c].dtype} != {b[c].dtype}"
    if len(a) != len(b):
        return f"{name}: {len(a)} rows != {len(b)}"
    try:
        pd.testing.assert_frame_equal(a, b, check_exact=True)
    except AssertionError as e:
        for c in a.columns:
            x, y = a[c].to_numpy(), b[c].to_numpy()
            same = (x == y) | (pd.isna(x) & pd.isna(y))
            if not same.all():
                i = int(np.flatnonzero(~same)[0])
                return f"{name}.{c} row {i}: {_cell(x[i])} != {_cell(y[i])}"
        return f"{name}: {str(e).splitlines()[0]}"  # the index, or something the columns do not show
    for c in a.columns:  # equal values, and the same text (catches -0.0 against 0.0)
        if a[c].to_csv(index=False) != b[c].to_csv(index=False):
            return f"{name}.{c}: equal values written differently (e.g. -0.0 against 0.0)"
    return None


def summary_difference(a: dict[str, Any], b: dict[str, Any]) -> str | None:
    """Return 'summary.key: a != b' for the first summary value that differs (NaN equals NaN), or None."""
    if set(a) != set(b):
        return f"summary: keys {sorted(set(a) ^ set(b))} in one only"
    for k in a:
        if k == "wall_s":
            continue
        x, y = a[k], b[k]
        both_nan = isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)
        if type(x) is not type(y) or not (both_nan or x == y) or repr(x) != repr(y):
            return f"summary.{k}: {x!r} ({type(x).__name__}) != {y!r} ({type(y).__name__})"
    return None


def result_difference(a: Result, b: Result) -> str | None:
    """Return where two Results first differ (tables in their order, then the summary), or None."""
    if a.params != b.params or a.seed != b.seed:
        return "params or seed"
    ta, tb = a.tables(), b.tables()
    for name in list(ta) + [n for n in tb if n not in ta]:
        if name not in ta or name not in tb:
            return f"{name} (table only in the {'second' if name not in ta else 'first'})"
        diff = table_difference(name, ta[name], tb[name])
        if diff is not None:
            return diff
    return summary_difference(a.summary, b.summary)


def assert_same(ref: Result, new: Result, label: str) -> None:
    """Assert two Results are identical, naming the first table (or summary key) that differs."""
    diff = result_difference(ref, new)
    assert diff is None, f"{label}: first difference ({REFERENCE} != {NEW}) in {diff}"


def compare_engines(p: Params, seed: int | np.random.SeedSequence, label: str) -> Result:
    """Run (p, seed) under both engines, assert the Results identical; return the reference's."""
    ref = run_replicate(p, seed, engine=REFERENCE)
    assert_same(ref, run_replicate(p, seed, engine=NEW), label)
    return ref


def test_the_comparison_names_what_differs() -> None:
    """The helpers can fail: values, dtypes, row order, -0.0, missing tables and summary types."""
    df = pd.DataFrame({"time_s": [0.0, 1.5, math.nan], "robot": [0, 1, 2]})
    assert table_difference("t", df, df.copy()) is None  # NaN equals NaN
    assert table_difference("t", df, df.assign(robot=[0, 2, 2])) == "t.robot row 1: 1 != 2"
    assert table_difference("t", df, df.assign(robot=df.robot.astype(float))) == "t.robot: dtype int64 != float64"
    assert table_difference("t", df, df.iloc[::-1].reset_index(drop=True)).startswith("t.time_s row 0")
    assert table_difference("t", df, df.iloc[:2]) == "t: 3 rows != 2"
    assert table_difference("t", df, df.assign(time_s=[-0.0, 1.5, math.nan])).startswith("t.time_s: equal values")
    assert table_difference("t", df, df.set_axis([0, 1, 5])) is not None
    s = {"a": 1, "b": math.nan, "wall_s": 1.0}
    assert summary_difference(s, {**s, "wall_s": 2.0}) is None
    assert summary_difference(s, {**s, "a": 1.0}) == "summary.a: 1 (int) != 1.0 (float)"
    assert summary_difference(s, {**s, "b": 0.0}) == "summary.b: nan (float) != 0.0 (float)"
    assert summary_difference(s, {**s, "c": 0}) == "summary: keys ['c'] in one only"
    p = load_scenario("paper").with_overrides({"duration_s": 300.0, "record_timeline": True})
    a, b = run_replicate(p, 0, engine=REFERENCE), run_replicate(p, 1, engine=REFERENCE)
    assert result_difference(a, a) is None
    b.seed = a.seed
    diff = result_difference(a, b)
    assert diff is not None and diff.split(".")[0].split(":")[0] in a.tables(), diff
    c = run_replicate(p, 0, engine=REFERENCE)
    c.__dict__["timeline"] = None  # the cached table, as a run that did not record it
    assert result_difference(a, c) == "timeline (table only in the first)"
    assert result_difference(a, run_replicate(p, 0, engine=REFERENCE)) is None


# --- network runs with every fault kind, and the paper's tunnel, for every policy ----------


def kinds_struck(ref: Result) -> set[str]:
    """The fault kinds of corpus.NETWORK seen in a run: 2 placed bodies, 2 scheduled failures, a rate."""
    s, out = ref.summary, set()
    if set(ref.fault_track.tunnel[ref.fault_track.time_s == 0.0]) == {0, 3}:
        out.add("placed")
    if s["faults_pending"] == 0 and bool(ref.robots.failed.iloc[2]):
        out.add("scheduled")
    if s["n_faults"] - 2 - (2 - s["faults_pending"]) > 0:
        out.add("rate")
    return out


@pytest.mark.parametrize("physics", sorted(PHYSICS))
@pytest.mark.parametrize("policy", POLICIES)
def test_network_with_every_fault_kind(policy: str, physics: str) -> None:
    """Six tunnels, bodies placed in two, a named robot failing, a stretch failing, failures at a rate.

    A further seed is compared only when the runs so far have not seen every kind strike.
    """
    p = load_scenario("network").with_overrides({**PHYSICS[physics], **corpus.NETWORK, "policy": policy})
    struck: set[str] = set()
    for seed in (3, 5, 4):
        struck |= kinds_struck(compare_engines(p, seed, f"network/{policy}/{physics}/{seed}"))
        if struck == {"placed", "scheduled", "rate"}:
            break
    assert struck == {"placed", "scheduled", "rate"}, struck


def one_tunnel(scenario: str, policy: str, physics: str, duration_s: float) -> Params:
    """The scenario's tunnel under ``physics`` with ``policy``, cut to ``duration_s``, every output on."""
    over = {**PHYSICS[physics], "policy": policy, "duration_s": duration_s, "map_snapshots_s": [300.0, duration_s]}
    return load_scenario(scenario).with_overrides(over)


@pytest.mark.parametrize("physics", sorted(PHYSICS))
@pytest.mark.parametrize("scenario", ["paper", "no_fault", "midrun_failure"])
@pytest.mark.parametrize("policy", POLICIES)
def test_one_tunnel_every_policy(policy: str, scenario: str, physics: str) -> None:
    """The paper's tunnel with the faulty body, without one, and with a robot failing mid-run."""
    compare_engines(one_tunnel(scenario, policy, physics, 900.0), 0, f"{scenario}/{policy}/{physics}/0")


# robots that join at 200 s (two) and 450 s, the last of them failing after 500 s; the map snapshot at
# 300 s falls between the arrivals, the trajectory samples (every 10 s) on them
ARRIVALS = {
    "arrivals": [{"at_s": 200.0, "robots": 2}, {"at_s": 450.0}],
    "record_timeline": True,
    "trajectory_dt_s": 10.0,
}


@pytest.mark.parametrize("policy", ["baseline", "acr", "acr_share", "push_always"])
@pytest.mark.parametrize("where", ["paper", "network"])
def test_robots_that_join(policy: str, where: str) -> None:
    """Robots joining mid-run, in the paper's tunnel and in the network: both engines, and the robots do join."""
    if where == "paper":
        p = one_tunnel("paper", policy, "settled", 900.0)
    else:
        over = {**corpus.SETTLED, "policy": policy, "duration_s": 900.0, "map_snapshots_s": [300.0]}
        p = load_scenario("network").with_overrides(over)
    n = p.n_robots
    p = p.with_overrides({**ARRIVALS, "faults": [*p.faults, Fault(robot=n + 2, at_s=500.0)]})
    ref = compare_engines(p, 2, f"arrivals/{where}/{policy}/2")
    assert ref.robots.joined_s.tolist() == [0.0] * n + [200.0, 200.0, 450.0]
    first = ref.timeline.groupby("robot").time_s.min()
    assert first.iloc[n:].tolist() == [200.0, 200.0, 450.0]
    assert (ref.robots.trips.iloc[n:] > 0).all()


@pytest.mark.slow
@pytest.mark.parametrize("physics", sorted(PHYSICS))
@pytest.mark.parametrize("scenario", ["paper", "no_fault", "midrun_failure"])
@pytest.mark.parametrize("policy", POLICIES)
def test_one_tunnel_every_policy_more_seeds(policy: str, scenario: str, physics: str) -> None:
    """The same, the scenario's whole 30 minutes, more seeds."""
    for seed in (7, 11, 12):
        compare_engines(one_tunnel(scenario, policy, physics, 1800.0), seed, f"{scenario}/{policy}/{physics}/{seed}")


@pytest.mark.slow
@pytest.mark.parametrize("physics", sorted(PHYSICS))
@pytest.mark.parametrize("policy", POLICIES)
def test_network_more_seeds(policy: str, physics: str) -> None:
    """The network with every fault kind, 30 minutes, more seeds."""
    p = load_scenario("network").with_overrides(
        {**PHYSICS[physics], **corpus.NETWORK, "policy": policy, "duration_s": 1800.0}
    )
    for seed in (4, 5, 6):
        compare_engines(p, seed, f"network/{policy}/{physics}/{seed}")


def test_a_slice_of_the_swarm() -> None:
    """Many robots in many tunnels sharing one home (the swarm scenario cut down), failing at a rate."""
    over = {"n_robots": 300, "tunnels": 90, "duration_s": 120.0, "failure_rate_per_h": 3.0}
    p = load_scenario("swarm").with_overrides({**over, "trajectory_dt_s": 20.0, "record_timeline": True})
    assert compare_engines(p, 2, "swarm slice").summary["n_faults"] > 0


def test_seed_sequences_as_sweeps_pass_them() -> None:
    """A sweep's seed is a spawned SeedSequence, not an int."""
    seed = np.random.SeedSequence(20).spawn(3)[2]
    compare_engines(one_tunnel("paper", "acr", "settled", 600.0), seed, "paper, a spawned SeedSequence")


# --- runs stopped and resumed --------------------------------------------------------------


def positions(m: Model) -> dict[str, Any]:
    """What a stopped model shows: each robot's place and state, each lattice, each faulty body."""
    robots = [
        (r.id, r.bore.index, r.x_cm(), r.lo, r.lane, r.heading, r.state, r.side, r.turn_span, sorted(r.cells()))
        for r in m.robots
    ]
    bores = [(b.index, b.diggers, [list(lane) for lane in b.tunnel.occ]) for b in m.bores]
    faults = [(f.code, f.x_cm, f.theta_deg, f.exited) for f in m.faults]
    return {"robots": robots, "bores": bores, "faults": faults}


def first_position_difference(a: dict[str, Any], b: dict[str, Any]) -> str | None:
    for k in a:
        for i, (x, y) in enumerate(zip(a[k], b[k], strict=False)):
            if x != y:
                return f"{k}[{i}]: {x} != {y}"
        if len(a[k]) != len(b[k]):
            return f"{k}: {len(a[k])} != {len(b[k])}"
    return None


def run_in_steps(p: Params, seed: int, stops: list[float], label: str) -> None:
    """Stop both engines at each of ``stops``, then run them out: the same Results, and one hop run's.

    At every stop the invariants hold and the free-run model shows the positions of the hop
    model. A run resumed at ``s`` ends at ``s + (duration_s - s)`` (SimPy schedules the stop
    as a delay), which can be one ulp off ``duration_s`` (test_resumed_run_ends_at_duration):
    the Result is then compared with the hop engine run in the same steps only.
    """
    new, ref = Model(p, seed, engine=NEW), Model(p, seed, engine=REFERENCE)
    for t in stops:
        new.run(until=t)
        ref.run(until=t)
        assert new.env.now == ref.env.now, (new.env.now, ref.env.now)
        new.check_invariants()
        ref.check_invariants()
        diff = first_position_difference(positions(ref), positions(new))
        assert diff is None, f"{label}: at the stop t = {t!r} s, first difference ({REFERENCE} != {NEW}) in {diff}"
    new.run()
    ref.run()
    new.check_invariants()
    assert_same(_result(ref, seed, 0.0), _result(new, seed, 0.0), f"{label} in {len(stops)} steps")
    if ref.env.now == p.duration_s:
        assert_same(run_replicate(p, seed, engine=REFERENCE), _result(new, seed, 0.0), f"{label} in steps, one run")


def stops_for(duration: float, seed: int) -> list[float]:
    """Stops at odd times (no hop falls on one), some of them bunched a few ms apart."""
    rng = np.random.default_rng(seed)
    spread = np.sort(rng.uniform(0.0, duration, 12))
    burst = spread[5] + np.cumsum(rng.uniform(0.001, 0.05, 40))  # inside runs of hops
    return sorted(float(t) for t in {*spread, *burst} if 0.0 < t < duration)


@pytest.mark.parametrize("engine", ENGINES)
def test_model_in_steps_equals_one_run(engine: str) -> None:
    """A Model run in steps (either engine) gives the tables of one run of the hop engine."""
    p = load_scenario("paper").with_overrides(
        {**corpus.SETTLED, "duration_s": 900.0, "map_snapshots_s": [300.0, 900.0]}
    )
    m = Model(p, 4, engine=engine)
    for t in (0.1, 29.9, 123.456789, 300.0001, 450.5, 899.99):
        m.run(until=t)
        m.check_invariants()
    m.run()
    m.check_invariants()
    assert_same(run_replicate(p, 4, engine=REFERENCE), _result(m, 4, 0.0), f"paper in steps ({engine})")


@pytest.mark.parametrize(
    ("scenario", "physics", "policy"),
    [
        ("paper", "settled", "acr"),
        ("paper", "legacy", "push_always"),
        ("midrun_failure", "per_attempt", "acr_share"),
        ("network_all_faults", "settled", "acr"),
        ("network_all_faults", "legacy", "baseline"),
    ],
)
def test_free_runs_stopped_anywhere(scenario: str, physics: str, policy: str) -> None:
    over = {**PHYSICS[physics], "policy": policy, "duration_s": 900.0, "map_snapshots_s": [450.0, 900.0]}
    if scenario == "network_all_faults":
        p = load_scenario("network").with_overrides({**over, **corpus.NETWORK})
    else:
        p = load_scenario(scenario).with_overrides(over)
    run_in_steps(p, 11, stops_for(p.duration_s, 11), f"{scenario}/{policy}/{physics}")


def test_resumed_run_ends_at_duration() -> None:
    """A run stopped once and resumed ends at duration_s, as one run does (it was one ulp off before)."""
    p = Params(duration_s=205.48439406456507, n_robots=1)
    m = Model(p, 0, engine=REFERENCE)
    m.run(until=64.72040317500752)
    m.run()
    assert m.env.now == p.duration_s, f"ended at {m.env.now!r}"


# --- random parameters ---------------------------------------------------------------------


@st.composite
def faults_for(draw: st.DrawFn, n_robots: int, lengths: list[float], duration: float) -> list[Any]:
    """Faults of every kind at random valid places: placed bodies, named robots, stretches."""
    out: list[Any] = []
    for _ in range(draw(st.integers(0, 3))):
        kind = draw(st.sampled_from(["placed", "robot", "stretch"]))
        k = draw(st.integers(0, len(lengths) - 1))
        if kind == "placed":
            x = draw(st.floats(0.1, 0.9)) * lengths[k]
            theta = draw(st.one_of(st.sampled_from([0.0, 90.0]), st.floats(0.0, 90.0)))
            out.append(Fault(x_cm=x, theta_deg=theta, lane=draw(st.integers(0, 1)), tunnel=k))
        elif kind == "robot":
            theta = draw(st.one_of(st.none(), st.floats(0.0, 90.0)))
            out.append(
                Fault(robot=draw(st.integers(0, n_robots - 1)), at_s=draw(st.floats(0.0, duration)), theta_deg=theta)
            )
        else:
            lo = draw(st.floats(0.0, 0.8)) * lengths[k]
            hi = lo + draw(st.floats(0.05, 0.5)) * lengths[k]
            out.append(Fault(at_s=draw(st.floats(0.0, duration)), x_range_cm=(lo, hi), tunnel=k))
    return out


@st.composite
def random_runs(draw: st.DrawFn) -> tuple[Params, int, list[float]]:
    """Random parameters (invalid combinations rejected), a seed, and stops (often none)."""
    n = draw(st.integers(1, 8))
    n_tunnels = draw(st.integers(1, 3))
    length = draw(st.floats(64.0, 400.0))
    lengths = draw(
        st.one_of(
            st.just([length] * n_tunnels), st.lists(st.floats(64.0, 400.0), min_size=n_tunnels, max_size=n_tunnels)
        )
    )
    duration = draw(st.floats(60.0, 600.0))
    rate = st.one_of(st.just(0.0), st.sampled_from([1e-4, 0.01, 0.5, 1.0]), st.floats(0.0, 0.1))
    over: dict[str, Any] = {
        "policy": draw(policy_tables()),
        "n_robots": n,
        "tunnels": n_tunnels if lengths == [length] * n_tunnels else lengths,
        "tunnel_length_cm": length,
        "tunnel_choice": draw(st.sampled_from(["uniform", "learned"])),
        "duration_s": duration,
        "cell_cm": draw(st.sampled_from([2.0, 4.0, 5.0, 8.0])),
        "hop_jitter": draw(st.one_of(st.just(0.0), st.sampled_from([1e-9, 1e-3, 0.01]), st.floats(0.0, 0.99))),
        "wall_contact_rate": draw(rate),
        "wall_contact_rate_face": draw(rate),
        "face_capacity": draw(st.integers(1, 2)),
        "face_zone_cm": draw(st.floats(0.0, 60.0)),
        "give_up_s": draw(st.one_of(st.floats(1.0, 300.0), st.sampled_from([5.0, 120.0]))),
        "wait_limit_s": draw(st.one_of(st.none(), st.floats(0.5, 200.0))),
        "rest_s": draw(st.floats(1.0, 60.0)),
        "turn_s": draw(st.floats(0.0, 5.0)),
        "reversal_probability": draw(st.floats(0.0, 1.0)),
        "contact_trigger": draw(st.sampled_from(["robot_sensed", "any"])),
        "failure_rate_per_h": draw(st.one_of(st.just(0.0), st.floats(0.1, 30.0))),
        "fault_physics.push_s": draw(st.floats(0.1, 5.0)),
        "fault_physics.push_contacts": draw(st.sampled_from(["per_attempt", "episode"])),
        "fault_physics.friction": draw(st.one_of(st.just(0.0), st.floats(0.0, 2.0))),
        "fault_physics.push_success": draw(st.floats(0.0, 1.0)),
        "fault_physics.squeeze_no_gap": draw(st.floats(0.0, 1.0)),
        "passing": draw(st.sampled_from(PASSINGS)),
        "fault_physics.push_timing": draw(st.sampled_from(PUSH_TIMINGS)),
        "record_timeline": draw(st.booleans()),
        "trajectory_dt_s": draw(st.one_of(st.none(), st.floats(0.5, 60.0), st.sampled_from([1.0, 30.0]))),
        "map_snapshots_s": draw(st.lists(st.one_of(st.floats(0.0, duration), st.just(duration)), max_size=3)),
    }
    if draw(st.booleans()):
        over.update(LEGACY_PHYSICS)
    try:
        over["faults"] = draw(faults_for(n, lengths, duration))
        p = Params().with_overrides(over)
        Model(p, 0)  # the placement checks the lattice makes
    except ParamError:
        assume(False)
    seed = draw(st.integers(0, 2**32 - 1))
    stops = sorted(set(draw(st.lists(st.floats(0.001, 0.999), max_size=4))))
    return p, seed, [t * duration for t in stops]


def check_random_run(case: tuple[Params, int, list[float]]) -> None:
    p, seed, stops = case
    kinds = sorted({type(f).__name__ for f in p.faults} | ({"rate"} if p.failure_rate_per_h else set()))
    event(f"faults: {'+'.join(kinds) or 'none'}")
    event(f"tunnels: {len(p.tunnels) if isinstance(p.tunnels, tuple) else p.tunnels}, stops: {bool(stops)}")
    if stops:
        run_in_steps(p, seed, stops, f"random run, seed {seed}")
    else:
        compare_engines(p, seed, f"random run, seed {seed}")


RANDOM = settings(
    derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much]
)


@settings(RANDOM, max_examples=25)
@given(random_runs())
def test_random_parameters(case: tuple[Params, int, list[float]]) -> None:
    check_random_run(case)


@pytest.mark.slow
@settings(RANDOM, max_examples=300)
@given(random_runs())
def test_random_parameters_many(case: tuple[Params, int, list[float]]) -> None:
    check_random_run(case)


# --- choosing an engine --------------------------------------------------------------------


@pytest.mark.parametrize("engine", ["x", "", "HOPS", "hop", None, 1])
def test_unknown_engine_is_a_one_line_param_error(engine: Any) -> None:
    p = Params(duration_s=10.0)
    for call in (lambda: Model(p, 0, engine=engine), lambda: run_replicate(p, 0, engine=engine)):
        with pytest.raises(ParamError) as e:
            call()
        text = str(e.value)
        assert "\n" not in text and "engine" in text and repr(engine) in text, text
        assert "'runs'" in text and "'hops'" in text, text


def test_known_engines_are_accepted() -> None:
    assert set(ENGINES) == {"runs", "hops"}
    for engine in ENGINES:
        assert Model(Params(duration_s=10.0), 0, engine=engine).engine == engine
