"""Hostile comparison of the two engines: random parameters, every record compared exactly.

``python bench/freerun_fuzz.py SEED CASES [MAX_ROBOTS]`` runs CASES random replicates with
engine "hops" and engine "runs" (one in a run of small ``Model.run(until)`` steps with
``check_invariants`` between) and prints every case whose records differ. Records are
compared by ``repr`` (floats round-trip, so equal reprs are equal bits).
"""

from __future__ import annotations

import random
import sys
import time
from typing import Any

from acr_des import Fault, load_scenario
from acr_des.engine.model import Model
from acr_des.errors import ParamError
from acr_des.experiment import _result
from acr_des.params import Params
from acr_des.policies import REGISTRY

POLICIES = tuple(REGISTRY)  # every policy, a new one included


def fingerprint(model: Model) -> dict[str, str]:
    """Every record of a finished model as text: tables, robots, tunnels, summary (wall time left out).

    The one fingerprint of a model's records: tests/test_freerun_review.py compares the engines with it too.
    """
    res = _result(model, 0, 0.0)
    rec = model.records
    out = {name: repr(getattr(rec, name)) for name in ("deposits", "contacts", "fault_track", "trajectory", "maps")}
    out["timeline"] = repr(rec.timeline)
    out["robots"] = repr(res._robot_rows)
    out["tunnels"] = repr(res._tunnel_rows)
    out["summary"] = repr({k: v for k, v in res.summary.items() if k != "wall_s"})
    out["lattice"] = repr([b.tunnel.occ for b in model.bores])
    out["faults"] = repr([(f.x_cm, f.y_cm, f.phi_deg, f.spans, f.exited) for f in model.faults])
    return out


def run(p: Params, seed: int, engine: str, steps: list[float] | None = None, check: bool = False) -> Model:
    """Run a replicate, in the given ``Model.run(until)`` steps before the full run if any."""
    m = Model(p, seed, engine=engine)
    for t in steps or ():
        m.run(until=t)
        if check:
            m.check_invariants()
    m.run()
    if check:
        m.check_invariants()
    return m


def diff(p: Params, seed: int, steps: list[float] | None = None) -> list[str]:
    """Names of the records that differ between the hop engine (one run) and the free-run engine."""
    a = fingerprint(run(p, seed, "hops"))
    b = fingerprint(run(p, seed, "runs", steps, check=steps is not None))
    return [k for k in a if a[k] != b[k]]


def random_case(rng: random.Random, max_robots: int) -> dict[str, Any]:
    """Random overrides of the paper scenario, biased toward crowding and contacts."""
    o: dict[str, Any] = {
        "n_robots": rng.randint(1, max_robots),
        "policy": rng.choice(POLICIES),
        "duration_s": rng.choice([150.0, 400.0, 900.0]),
        "hop_jitter": rng.choice([1e-6, 2e-6, 1e-3, 0.05, 0.2, 0.5, 0.9]),
        "wall_contact_rate": rng.choice([0.0, 0.0, 0.005, 0.05, 0.3]),
        "tunnel_length_cm": rng.choice([64.0, 80.0, 100.0, 150.0, 300.0]),
        "record_timeline": rng.random() < 0.7,
        "trajectory_dt_s": rng.choice([None, 0.37, 3.0, 7.0]),
        "face_capacity": rng.randint(1, 2),
        "wait_limit_s": rng.choice([None, 5.0, 30.0, 120.0]),
        "fault_physics.push_contacts": rng.choice(["episode", "per_attempt"]),
        "fault_physics.squeeze_no_gap": rng.choice([0.0, 0.2, 0.9]),
        "fault_physics.push_success": rng.choice([0.1, 0.5, 1.0]),
        "fault_physics.friction": rng.choice([0.0, 0.5]),
        "tunnels": rng.choice([1, 1, 2, 3]),
        "failure_rate_per_h": rng.choice([0.0, 0.0, 5.0, 60.0]),
    }
    if rng.random() < 0.5:  # geometry and timing away from the paper's
        o.update(
            {
                "cell_cm": rng.choice([2.0, 4.0, 8.0, 16.0, 32.0]),
                "robot_width_cm": rng.choice([8.0, 20.0, 30.0]),
                "tunnel_width_cm": rng.choice([40.0, 60.0]),
                "speed_cm_s": rng.choice([3.0, 10.0, 40.0]),
                "face_zone_cm": rng.choice([0.0, 40.0, 100.0]),
                "maneuver_min_s": rng.choice([0.0, 0.5, 2.0]),
                "maneuver_max_s": rng.choice([0.5, 2.0, 5.0]),
                "turn_s": rng.choice([0.05, 0.7, 3.0]),  # not 0: a livelock (tests/test_freerun_review.py)
                "give_up_s": rng.choice([3.0, 20.0, 120.0]),
                "rest_s": rng.choice([1.0, 10.0, 60.0]),
                "entrance_initial": rng.choice([0.3, 0.8, 1.0]),
                "entrance_step": rng.choice([0.0, 0.1, 0.5]),
                "dig_mean_s": rng.choice([0.5, 20.0]),
                "reversal_probability": rng.choice([0.0, 0.36, 1.0]),
                "contact_trigger": rng.choice(["robot_sensed", "any"]),
                "fault_physics.push_s": rng.choice([0.3, 2.0]),
            }
        )
        if o["maneuver_max_s"] < o["maneuver_min_s"]:
            o["maneuver_max_s"] = o["maneuver_min_s"]
    if o["tunnels"] > 1 and rng.random() < 0.5:
        o["tunnel_choice"] = "learned"
    if rng.random() < 0.3:
        o["map_snapshots_s"] = sorted({rng.uniform(1, o["duration_s"]) for _ in range(2)} | {o["duration_s"]})
    fk = rng.random()
    if fk < 0.2:
        o["faults"] = []
    elif fk < 0.45:
        o["faults"] = [Fault(x_cm=rng.uniform(30, 60), theta_deg=rng.choice([0.0, 30.0, 60.0, 90.0]))]
    elif fk < 0.65:
        o["faults"] = [Fault(robot=rng.randrange(o["n_robots"]), at_s=rng.uniform(5, 100))]
    elif fk < 0.85:
        o["faults"] = [Fault(at_s=rng.uniform(5, 60), x_range_cm=(10.0, 55.0))]
    else:
        o["faults"] = [
            Fault(x_cm=40.0, theta_deg=90.0),
            Fault(robot=0, at_s=30.0),
            Fault(at_s=20.0, x_range_cm=(0.0, 50.0)),
        ]
    return o


def main() -> None:
    """Run the fuzz; print each differing case as its overrides, seed and the records that differ."""
    rng = random.Random(int(sys.argv[1]) if len(sys.argv) > 1 else 0)
    n_cases = int(sys.argv[2]) if len(sys.argv) > 2 else 50
    max_robots = int(sys.argv[3]) if len(sys.argv) > 3 else 12
    base = load_scenario("paper")
    bad = done = 0
    t0 = time.perf_counter()
    for i in range(n_cases):
        o = random_case(rng, max_robots)
        try:
            p = base.with_overrides(o)
        except ParamError:
            continue
        seed = rng.randrange(10**6)
        steps = None
        if rng.random() < 0.3:
            steps = sorted(rng.uniform(0, p.duration_s) for _ in range(rng.randint(1, 20)))
        done += 1
        if "-v" in sys.argv:
            print("case", i, seed, o, steps, flush=True)
        try:
            d = diff(p, seed, steps)
        except Exception as e:  # a crash or a broken invariant is a finding too
            d = [f"{type(e).__name__}: {e}"]
        if d:
            bad += 1
            print("DIFF", i, seed, d, o, "steps" if steps else "", steps, flush=True)
    print(f"cases {done} bad {bad} in {time.perf_counter() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    main()
