"""CPU per simulated second of a paper replicate: issue 24's physics (the defaults) against issue 17's.

    python bench/bench_physics.py                 # 40 seeds x 5 rounds per policy and physics: about a minute
    python bench/bench_physics.py --seeds 20 --rounds 3

Both physics run in this one process, in alternation (round r: issue 17, then the defaults, on
the same seeds), so a drift of the shared machine hits both alike; each figure is the median
over rounds of the CPU time (``time.process_time``) of the seeds' replicates divided by the
simulated seconds they cover. The ratio is defaults / issue 17 (issue 24 asked for no more than 1).
"""

from __future__ import annotations

import argparse
import statistics
import time

from acr_des import load_scenario, run_replicate
from acr_des.params import ISSUE17_FIT, ISSUE17_PHYSICS

PHYSICS = {"issue17": {**ISSUE17_PHYSICS, **ISSUE17_FIT}, "defaults": {}}


def cpu_per_sim_s(overrides: dict[str, object], policy: str, seeds: range) -> float:
    """CPU seconds per simulated second over ``seeds`` replicates of the paper scenario."""
    p = load_scenario("paper").with_overrides({**overrides, "policy": policy})
    t = time.process_time()
    for seed in seeds:
        run_replicate(p, seed)
    return (time.process_time() - t) / (len(seeds) * p.duration_s)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    seeds = range(args.seeds)
    print("| policy | issue 17 (us CPU / sim s) | defaults (us CPU / sim s) | ratio |")
    print("|---|---|---|---|")
    for policy in ("baseline", "acr"):
        runs: dict[str, list[float]] = {k: [] for k in PHYSICS}
        for _ in range(args.rounds):
            for name, ov in PHYSICS.items():
                runs[name].append(cpu_per_sim_s(ov, policy, seeds))
        a, b = (statistics.median(runs[k]) for k in ("issue17", "defaults"))
        print(f"| {policy} | {a * 1e6:.2f} | {b * 1e6:.2f} | {b / a:.2f} |")


if __name__ == "__main__":
    main()
