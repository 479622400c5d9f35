"""Targeted comparisons of the two engines on settings that stress free runs (see bench/freerun_fuzz.py).

``python bench/freerun_targeted.py [GROUP]`` prints one line per case: its name, seed, the records
that differ (none: ``ok``) and the wall time of each engine.
"""

from __future__ import annotations

import importlib.util
import sys
import time
from pathlib import Path
from typing import Any

from freerun_fuzz import POLICIES, diff

from acr_des import Fault, load_scenario
from acr_des.params import LEGACY_PHYSICS

ROOT = Path(__file__).resolve().parents[1]


def _corpus_network() -> dict[str, Any]:
    """The identity corpus's network of every fault kind (tests/golden/corpus.py NETWORK)."""
    spec = importlib.util.spec_from_file_location("golden_corpus", ROOT / "tests" / "golden" / "corpus.py")
    assert spec is not None and spec.loader is not None
    corpus = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(corpus)
    return dict(corpus.NETWORK)


NETWORK = _corpus_network()


def groups() -> dict[str, list[tuple[str, str, dict[str, Any]]]]:
    """(name, scenario, overrides) per group."""
    g: dict[str, list[tuple[str, str, dict[str, Any]]]] = {}
    rec = {"record_timeline": True, "trajectory_dt_s": 1.7, "map_snapshots_s": [300.0, 900.0]}
    g["crowd"] = [
        (
            f"crowd n={n} L={L} {pol} {pc}",
            "paper",
            {
                **rec,
                "n_robots": n,
                "tunnel_length_cm": L,
                "policy": pol,
                "duration_s": 900.0,
                "fault_physics.push_contacts": pc,
                "wall_contact_rate": 0.05,
                "faults": [Fault(x_cm=80.0, theta_deg=90.0)] if L > 100 else [],
            },
        )
        for n in (40, 120)
        for L in (64.0, 120.0)
        for pol in ("acr", "push_always", "baseline")
        for pc in ("episode", "per_attempt")
    ]
    g["policies"] = [
        (f"policy {pol} {sc}", sc, {**rec, "policy": pol, "n_robots": 12, "duration_s": 1800.0})
        for pol in POLICIES
        for sc in ("paper", "midrun_failure", "no_fault")
    ]
    g["network"] = [
        (
            f"network {pol} {phys}",
            "network",
            {**NETWORK, **extra, "policy": pol, "record_timeline": True, "trajectory_dt_s": 11.0},
        )
        for pol in POLICIES
        for phys, extra in (("settled", {}), ("legacy", dict(LEGACY_PHYSICS)))
    ]
    g["squeeze"] = [
        (
            f"squeeze no_gap={s} wait={w} cap={c}",
            "paper",
            {
                **rec,
                "fault_physics.squeeze_no_gap": s,
                "wait_limit_s": w,
                "face_capacity": c,
                "n_robots": 15,
                "faults": [Fault(x_cm=150.0, theta_deg=90.0), Fault(x_cm=60.0, theta_deg=45.0)],
                "duration_s": 1800.0,
            },
        )
        for s in (0.0, 0.9, 1.0)
        for w in (None, 3.0, 120.0)
        for c in (1, 2)
    ]
    g["jitter"] = [
        (f"jitter {j} walls {wr}", "paper", {**rec, "hop_jitter": j, "n_robots": 10, "wall_contact_rate": wr})
        for j in (1e-6, 1.5e-6, 1e-4, 0.5, 0.99)
        for wr in (0.0, 0.2)
    ]
    g["long"] = [
        (f"long {pol} n={n}", "paper", {"policy": pol, "n_robots": n, "duration_s": 20000.0, "failure_rate_per_h": 0.5})
        for pol in ("acr", "baseline")
        for n in (5, 30)
    ]
    g["fails"] = [
        (
            f"fails rate={r} {pol}",
            "paper",
            {
                **rec,
                "policy": pol,
                "n_robots": 20,
                "failure_rate_per_h": r,
                "tunnels": t,
                "faults": [
                    Fault(robot=1, at_s=40.0),
                    Fault(at_s=10.0, x_range_cm=(0.0, 300.0)),
                    Fault(at_s=100.0, x_range_cm=(40.0, 80.0)),
                ],
            },
        )
        for r in (0.0, 20.0, 200.0)
        for pol in ("acr", "baseline", "oracle")
        for t in (1, 3)
    ]
    return g


def main() -> None:
    """Run the named groups (all by default)."""
    base_cache: dict[str, Any] = {}
    want = sys.argv[1:] or list(groups())
    for name in want:
        for label, sc, o in groups()[name]:
            base = base_cache.setdefault(sc, load_scenario(sc))
            p = base.with_overrides(o)
            for seed in (1, 2):
                t0 = time.perf_counter()
                d = diff(p, seed)
                print(f"{label:55s} seed {seed}: {d or 'ok'} {time.perf_counter() - t0:.1f} s", flush=True)
                steps = [p.duration_s * i / 13 for i in range(1, 13)]
                d = diff(p, seed, steps)
                print(f"{label:55s} seed {seed} stepped: {d or 'ok'}", flush=True)


if __name__ == "__main__":
    main()
