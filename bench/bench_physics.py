"""CPU per simulated second of a paper replicate: the defaults against issue 17's physics, and the quiet room polls.

    python bench/bench_physics.py                 # 40 seeds x 5 rounds per policy and physics: about two minutes
    python bench/bench_physics.py --seeds 20 --rounds 3

Three runs of the same seeds in this one process, in alternation (round r: issue 17's physics,
the defaults polling every ``room_poll_s``, the defaults without the pusher's follow
(``ISSUE24_PHYSICS``), the defaults as they run, which skip the polls that would find the
same: ``Robot.skip_quiet_polls``), so a drift of the shared machine hits all
alike; each figure is the median over rounds of the CPU time (``time.process_time``) of the
seeds' replicates divided by the simulated seconds they cover, and SimPy's events per replicate.
The ratios are against issue 17 (issue 24 asked for no more than 1). Skipping changes no table
(tests/test_quiet_polls.py).
"""

from __future__ import annotations

import argparse
import statistics
import time

from acr_des import load_scenario
from acr_des.engine.model import Model
from acr_des.engine.robot import Robot
from acr_des.params import ISSUE17_FIT, ISSUE17_PHYSICS, ISSUE24_PHYSICS

# name -> (overrides, skip the quiet room polls)
PHYSICS = {
    "issue17": ({**ISSUE17_PHYSICS, **ISSUE17_FIT}, True),
    "every_poll": ({}, False),
    "no_follow": (ISSUE24_PHYSICS, True),
    "defaults": ({}, True),
}


def measure(overrides: dict[str, object], skip: bool, policy: str, seeds: range) -> tuple[float, float]:
    """(CPU s per simulated second, SimPy events per replicate) over ``seeds`` replicates of the paper scenario."""
    Robot.skip_quiet_polls = skip
    p = load_scenario("paper").with_overrides({**overrides, "policy": policy})
    events = 0
    t = time.process_time()
    for seed in seeds:
        m = Model(p, seed)
        m.run()
        events += next(m.env._eid)  # SimPy's counter of scheduled events
    Robot.skip_quiet_polls = True
    return (time.process_time() - t) / (len(seeds) * p.duration_s), events / len(seeds)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    seeds = range(args.seeds)
    print(
        "| policy | issue 17 (us CPU / sim s) | defaults, every poll | defaults, no follow | defaults "
        "| ratios to issue 17 | SimPy events per replicate (issue 17 / every poll / no follow / defaults) |"
    )
    print("|---|---|---|---|---|---|---|")
    for policy in ("baseline", "acr"):
        cpu: dict[str, list[float]] = {k: [] for k in PHYSICS}
        events: dict[str, float] = {}
        for _ in range(args.rounds):
            for name, (ov, skip) in PHYSICS.items():
                c, events[name] = measure(ov, skip, policy, seeds)
                cpu[name].append(c)
        a, b, f, c = (statistics.median(cpu[k]) for k in PHYSICS)
        e = " / ".join(f"{events[k]:.0f}" for k in PHYSICS)
        print(
            f"| {policy} | {a * 1e6:.2f} | {b * 1e6:.2f} | {f * 1e6:.2f} | {c * 1e6:.2f} "
            f"| {b / a:.2f} / {f / a:.2f} / {c / a:.2f} | {e} |"
        )


if __name__ == "__main__":
    main()
