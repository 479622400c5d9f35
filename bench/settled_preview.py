"""The settled physics (issue 17) against the physics before it (LEGACY_PHYSICS), on the paper scenario.

For each scenario, ``--runs`` replicates on fresh seeds (``SeedSequence(ROOT, spawn_key=(k,))``,
a root no study or calibration uses) of Baseline, ACR and push_always, the same seeds for
every policy. Prints mean pellets at 10 and 30 min with 95% t intervals, and ACR/Baseline and
push_always/Baseline ratios of means with 95% paired-bootstrap intervals. A preview for the
refit, not a fit: the calibrated values were fitted with the old physics.

    python bench/settled_preview.py --runs 100          # --each: also each mechanism alone
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy import stats

from acr_des import load_scenario, run_replicate
from acr_des.params import LEGACY_PHYSICS

ROOT = 17_004  # fresh: issue 17, item 4
POLICIES = ("baseline", "acr", "push_always")
KEYS = ("pellets_at_10min", "pellets_at_30min")


def ci(v: np.ndarray) -> tuple[float, float, float]:
    """(mean, lo, hi): the mean with its 95% t interval."""
    half = stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / np.sqrt(len(v))
    return v.mean(), v.mean() - half, v.mean() + half


def ratio_ci(a: np.ndarray, b: np.ndarray, n_boot: int = 4000) -> tuple[float, float, float]:
    """(mean(a) / mean(b), lo, hi), a 95% paired-bootstrap interval (seeded)."""
    rng = np.random.default_rng(0)
    idx = rng.integers(0, len(a), size=(n_boot, len(a)))
    ra = a[idx].mean(axis=1) / np.maximum(b[idx].mean(axis=1), 1e-12)
    lo, hi = np.percentile(ra, [2.5, 97.5])
    return a.mean() / b.mean(), lo, hi


def main() -> None:
    """Print the comparison."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--each", action="store_true", help="also the paper scenario with each mechanism alone")
    args = ap.parse_args()
    seeds = [np.random.SeedSequence(ROOT, spawn_key=(k,)) for k in range(args.runs)]
    legacy = dict(LEGACY_PHYSICS)
    variants: list[tuple[str, dict[str, object]]] = [("paper", legacy), ("paper", {})]
    if args.each:  # each mechanism alone on top of the legacy physics
        variants += [
            ("paper", {**legacy, "wait_limit_s": 120.0}),
            ("paper", {**legacy, "fault_physics.push_contacts": "episode"}),
            ("paper", {**legacy, "fault_physics.friction": 0.5}),
        ]
    for scen, over in variants:
        base = load_scenario(scen).with_overrides(over)
        out: dict[str, dict[str, np.ndarray]] = {}
        for pol in POLICIES:
            p = base.with_overrides({"policy": pol})
            rows = [run_replicate(p, s).summary for s in seeds]
            out[pol] = {k: np.array([r[k] for r in rows], float) for k in KEYS}
        print(f"{scen} {over or ''}, {args.runs} replicates, root seed {ROOT}")
        for pol in POLICIES:
            print(
                f"  {pol:12s} "
                + "  ".join("{} {:6.2f} [{:6.2f}, {:6.2f}]".format(k[8:], *ci(out[pol][k])) for k in KEYS)
            )
        for pol in ("acr", "push_always"):
            for k in KEYS:
                r, lo, hi = ratio_ci(out[pol][k], out["baseline"][k])
                print(f"  {pol}/baseline {k[8:]}: {r:5.2f} [{lo:5.2f}, {hi:5.2f}]")


if __name__ == "__main__":
    main()
