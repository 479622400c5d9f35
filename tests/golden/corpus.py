"""The identity corpus: replicates whose every table and summary must not change under a refactor.

``python tests/golden/corpus.py`` rewrites ``tables.json`` (only on purpose, for a deliberate
change of the model); ``--add`` computes only the cases not stored yet. Each case stores one
sha256 per table column and one per summary key, so a failing case names the table and the
first column that differs. The legacy cases pin the physics before issue 17 (LEGACY_PHYSICS);
the ``settled:`` cases pin the settled physics.

Which policies. The five of ``PINNED`` run the whole matrix, hashes kept since they were made.
Every other policy of the registry gets one case, the settled paper scenario at seed 0, read from
the registry: a new policy is in the corpus as soon as it is defined, and
tests/test_golden_corpus.py fails, naming ``--add``, until its hashes are stored (``python
tests/golden/corpus.py --add`` writes only the new entries; the stored ones stay as they are).
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from pathlib import Path
from typing import Any

from acr_des import Fault, Result, load_scenario, run_replicate
from acr_des.params import ISSUE17_PHYSICS, LEGACY_PHYSICS
from acr_des.policies import REGISTRY

HERE = Path(__file__).parent
GOLDEN = HERE / "tables.json"
PINNED = ("baseline", "acr", "acr_share", "push_always", "push_fixed")  # the whole matrix
# the calibrated fault-physics values of the day the corpus was made, written out so a change of
# default does not change what the corpus runs
FIXED: dict[str, Any] = {
    "fault_physics.squeeze_no_gap": 0.2,
    "fault_physics.nudge_going_to_dig": 0.2,
    "fault_physics.nudge_going_home": 0.1,
    "fault_physics.push_success": 0.1,
    "trajectory_dt_s": 30.0,
    "record_timeline": True,
    "map_snapshots_s": [600.0, 1800.0],
    **LEGACY_PHYSICS,  # the physics the hashes were computed with (before issue 17)
}
# the settled physics of issue 17 written out (the defaults since its refit), for the cases named
# "settled:<scenario>"
SETTLED: dict[str, Any] = {
    **{k: v for k, v in FIXED.items() if k not in LEGACY_PHYSICS},
    **ISSUE17_PHYSICS,  # its rules as they were (issue 24's switches set to the rules they replaced)
}
# issue 24's physics written out (the defaults since then, before its refit), for the cases named
# "forces:<scenario>"; "gaps:<scenario>" adds passing only through free lanes
FORCES: dict[str, Any] = {
    **{k: v for k, v in FIXED.items() if k not in LEGACY_PHYSICS},
    "wait_limit_s": 120.0,
    "fault_physics.push_contacts": "episode",
    "fault_physics.friction": 0.5,
    "escape_forward": True,
    "escape_reverse_out": True,
    "fault_physics.push_law": "force",
    "fault_physics.body_resistance": 0.9,
    "fault_physics.robot_hold": None,
    "passing": "squeeze",
    "wait_clock": "position",
    "escape_backoff": True,
    "room_poll_s": 0.5,
    "fault_physics.push_follow_cm": 0.0,  # a push ended at the first look that found its body out of reach
    "fault_physics.push_timing": "poisson",  # a pushed body's advances at exponential times
}
GAPS: dict[str, Any] = {**FORCES, "passing": "gaps", "tunnel_width_cm": 44.0}
# "follow:<scenario>": issue 24's physics with the pusher's follow (the defaults since stop 34)
FOLLOW: dict[str, Any] = {**FORCES, "fault_physics.push_follow_cm": 16.0}
# "motion:<scenario>": with no jump, NO_JUMP_PHYSICS (a squeeze is motion, a push never outruns its pusher)
MOTION: dict[str, Any] = {**FOLLOW, "passing": "compliant", "fault_physics.push_timing": "stalls"}
PHYSICS: dict[str, dict[str, Any]] = {
    "settled": SETTLED,
    "forces": FORCES,
    "gaps": GAPS,
    "follow": FOLLOW,
    "motion": MOTION,
}
# a site with every kind of fault: placed bodies in two tunnels, a named robot failing, a failure
# in a stretch, and failures at a rate
NETWORK: dict[str, Any] = {
    "tunnels": 6,
    "n_robots": 18,
    "duration_s": 900.0,
    "failure_rate_per_h": 1.0,
    "map_snapshots_s": [450.0, 900.0],
    "faults": [
        Fault(x_cm=150.0, theta_deg=90.0, tunnel=0),
        Fault(x_cm=80.0, theta_deg=30.0, tunnel=3),
        Fault(robot=2, at_s=200.0),
        Fault(at_s=300.0, x_range_cm=(100.0, 200.0), tunnel=1),
    ],
}


def cases() -> list[tuple[str, str, int]]:
    """Return every (scenario, policy, seed) of the corpus; scenario ``network*`` is the site above."""
    out = [(s, pol, seed) for s in ("paper", "no_fault", "midrun_failure") for pol in PINNED for seed in (0, 7)]
    out += [("network_all_faults", pol, seed) for pol in PINNED for seed in (3,)]
    out += [("network", pol, 5) for pol in ("baseline", "acr")]
    out += [(f"settled:{s}", pol, 0) for s in ("paper", "midrun_failure", "network_all_faults") for pol in PINNED]
    out += [("settled:paper", pol, 0) for pol in REGISTRY if pol not in PINNED]  # every other policy, one case
    out += [
        (f"forces:{s}", pol, 0) for s in ("paper", "no_fault", "midrun_failure", "network_all_faults") for pol in PINNED
    ]
    out += [("forces:paper", pol, 0) for pol in REGISTRY if pol not in PINNED]
    out += [("gaps:paper", pol, 0) for pol in PINNED]
    out += [(f"follow:{s}", pol, 0) for s in ("paper", "no_fault") for pol in PINNED]
    out += [(f"motion:{s}", pol, 0) for s in ("paper", "no_fault") for pol in PINNED]
    return out


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def fingerprint(scenario: str, policy: str, seed: int, engine: str = "hops") -> dict[str, dict[str, str]]:
    """Return {table: {column: hash}} and {"summary": {key: hash}} of one replicate.

    ``engine`` is the engine that runs it (run_replicate's ``engine``); the stored hashes are
    written with the reference, ``"hops"``, and both engines must reproduce them.
    """
    fixed = FIXED
    physics, _, rest = scenario.partition(":")
    if rest:
        scenario, fixed = rest, PHYSICS[physics]
    if scenario == "network_all_faults":
        p = load_scenario("network").with_overrides({**fixed, **NETWORK, "policy": policy})
    else:
        p = load_scenario(scenario).with_overrides({**fixed, "policy": policy})
    return result_hashes(run_replicate(p, seed, engine=engine))


def result_hashes(r: Result) -> dict[str, dict[str, str]]:
    """Return {table: {column: hash}} and {"summary": {key: hash}} of one Result (its wall time left out).

    The one hash of a result's tables: the corpus stores it, tests/test_determinism.py compares
    runs with it.
    """
    out: dict[str, dict[str, str]] = {}
    for name, df in sorted(r.tables().items()):
        cols = {"__rows__": str(len(df))}
        for c in df.columns:
            cols[str(c)] = _digest(df[c].to_csv(index=False))
        out[name] = cols
    summ = {}
    for k, v in sorted(r.summary.items()):
        if k == "wall_s":
            continue
        summ[k] = _digest("nan" if isinstance(v, float) and math.isnan(v) else repr(v))
    out["summary"] = summ
    return out


def key(case: tuple[str, str, int]) -> str:
    """Return the JSON key of a case."""
    return "/".join(map(str, case))


if __name__ == "__main__":
    old = json.loads(GOLDEN.read_text()) if GOLDEN.exists() else {}
    if "--add" in sys.argv:  # compute only the cases not stored yet, keep the stored ones as they are
        data = {key(c): old[key(c)] if key(c) in old else fingerprint(*c) for c in cases()}
    else:
        data = {key(c): fingerprint(*c) for c in cases()}
    GOLDEN.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    print(f"wrote {len(data)} cases to {GOLDEN}")
    sys.exit(0)
