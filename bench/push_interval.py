"""Does the push attempt interval change outcomes? push_s halved at the same physical push rate.

Runs ``--runs`` replicates (seeds 0..) of the paper scenario under a pushing policy with
(push_s, push_success) = (2 s, p) and (1 s, p / 2): the same expected push speed, one attempt
twice as often. Prints, for each rule of ``fault_physics.push_contacts``, the means of pellets
at 30 min, of pushes (ACR activations) and of robot contacts sensed, the difference with a Welch 99% interval.

    python bench/push_interval.py --runs 200 --policy push_always
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy import stats

from acr_des import load_scenario, run_replicate
from acr_des.params import Params


def outcomes(p: Params, runs: int) -> dict[str, np.ndarray]:
    """Pellets at 30 min and pushes of ``runs`` replicates of ``p`` (seeds 0..runs-1)."""
    rows = [run_replicate(p, s).summary for s in range(runs)]
    return {
        "pellets_at_30min": np.array([r["pellets_at_30min"] for r in rows], float),
        "acr_activations": np.array([r["acr_activations"] for r in rows], float),
        "contacts_robot": np.array([r["contacts_robot"] for r in rows], float),
    }


def welch(a: np.ndarray, b: np.ndarray, level: float = 0.99) -> tuple[float, float, float]:
    """(mean(b) - mean(a), lo, hi) with Welch's ``level`` interval."""
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    se = np.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1)) if se > 0 else 1.0
    t = stats.t.ppf(0.5 + level / 2, df)
    d = b.mean() - a.mean()
    return d, d - t * se, d + t * se


def halved(p: Params) -> Params:
    """``p`` with push_s halved and push_success halved: the same expected push speed."""
    fp = p.fault_physics
    return p.with_overrides({"fault_physics.push_s": fp.push_s / 2, "fault_physics.push_success": fp.push_success / 2})


def main() -> None:
    """Print the comparison for both push_contacts rules."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--policy", default="push_always")
    ap.add_argument("--scenario", default="paper")
    args = ap.parse_args()
    for rule in ("per_attempt", "episode"):
        p = load_scenario(args.scenario).with_overrides({"policy": args.policy, "fault_physics.push_contacts": rule})
        a, b = outcomes(p, args.runs), outcomes(halved(p), args.runs)
        for k in a:
            d, lo, hi = welch(a[k], b[k])
            print(
                f"{rule:11s} {k:17s} push_s=2: {a[k].mean():7.2f}  push_s=1: {b[k].mean():7.2f}  "
                f"diff {d:+6.2f}  99% [{lo:+6.2f}, {hi:+6.2f}]"
            )


if __name__ == "__main__":
    main()
