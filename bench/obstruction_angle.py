"""Which angle of the faulty body obstructs most? Baseline pellets at 30 min over angles.

Runs ``--runs`` replicates (seeds 0..) of the paper scenario with the body at mid-tunnel at
angles 0, 15, .., 90 degrees, under ``--policy`` (Baseline by default), and prints the mean
pellets at 30 min with a 95% t interval per angle, the angle of the lowest mean, and each
angle's paired difference from it (the same seeds: common random numbers).

    python bench/obstruction_angle.py --runs 100 --set fault_physics.friction=0.5
    python bench/obstruction_angle.py --runs 100 --legacy   # the physics before issue 17
"""

from __future__ import annotations

import argparse
import ast

import numpy as np
from scipy import stats

from acr_des import Fault, load_scenario, run_replicate
from acr_des.params import LEGACY_PHYSICS

ANGLES = (0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0)


def main() -> None:
    """Print one line per angle."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--legacy", action="store_true", help="the physics before issue 17 (LEGACY_PHYSICS)")
    ap.add_argument("--policy", default="baseline")
    ap.add_argument("--set", action="append", default=[], help="override NAME=VALUE (a Python literal)")
    args = ap.parse_args()
    over: dict[str, object] = {"policy": args.policy, **(LEGACY_PHYSICS if args.legacy else {})}
    for item in args.set:
        k, _, v = item.partition("=")
        over[k] = ast.literal_eval(v)
    base = load_scenario(args.scenario).with_overrides(over)
    x = base.faults[0].x_cm
    means, values = {}, {}
    print(f"scenario {args.scenario} {over}, {args.runs} runs per angle")
    for theta in ANGLES:
        p = base.with_overrides({"faults": [Fault(x_cm=x, theta_deg=theta)]})
        v = np.array([run_replicate(p, s).summary["pellets_at_30min"] for s in range(args.runs)], float)
        half = stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / np.sqrt(len(v))
        means[theta], values[theta] = v.mean(), v
        m = v.mean()
        print(f"theta {theta:4.0f}  pellets_at_30min {m:6.2f}  95% [{m - half:6.2f}, {m + half:6.2f}]")
    worst = min(means, key=means.__getitem__)
    print(f"most obstructive: {worst:g} deg; paired differences from it (same seeds), 95% t intervals:")
    for theta in ANGLES:
        d = values[theta] - values[worst]
        half = stats.t.ppf(0.975, len(d) - 1) * d.std(ddof=1) / np.sqrt(len(d)) if d.any() else 0.0
        print(f"  {theta:4.0f} - {worst:g}: {d.mean():+6.2f} [{d.mean() - half:+6.2f}, {d.mean() + half:+6.2f}]")


if __name__ == "__main__":
    main()
