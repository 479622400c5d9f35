"""CPU and SimPy events of a paper replicate with the quiet room polls skipped against polling every room_poll_s.

    python bench/bench_room_polls.py               # 40 seeds x 5 rounds per policy: about a minute
    python bench/bench_room_polls.py --seeds 20 --rounds 3

The two run in this one process, in alternation (round r: every poll, then skipped, on the same
seeds), so a drift of the shared machine hits both alike. CPU is the median over rounds of
``time.process_time`` per simulated second; events are SimPy's (scheduled per replicate). The
tables are the same either way (tests/test_quiet_polls.py).
"""

from __future__ import annotations

import argparse
import statistics
import time

from acr_des import load_scenario
from acr_des.engine.model import Model
from acr_des.engine.robot import Robot


def measure(policy: str, seeds: range, skip: bool) -> tuple[float, float]:
    """(CPU seconds per simulated second, SimPy events per replicate) over ``seeds``."""
    Robot.skip_quiet_polls = skip
    p = load_scenario("paper").with_overrides({"policy": policy})
    events = 0
    t = time.process_time()
    for seed in seeds:
        m = Model(p, seed)
        m.run()
        events += next(m.env._eid)
    return (time.process_time() - t) / (len(seeds) * p.duration_s), events / len(seeds)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    seeds = range(args.seeds)
    print("| policy | every poll (us CPU / sim s) | skipped | CPU ratio | events per replicate, every / skipped |")
    print("|---|---|---|---|---|")
    for policy in ("baseline", "acr"):
        cpu: dict[bool, list[float]] = {False: [], True: []}
        ev: dict[bool, float] = {}
        for _ in range(args.rounds):
            for skip in (False, True):
                c, ev[skip] = measure(policy, seeds, skip)
                cpu[skip].append(c)
        every, skipped = statistics.median(cpu[False]), statistics.median(cpu[True])
        print(
            f"| {policy} | {every * 1e6:.1f} | {skipped * 1e6:.1f} | {skipped / every:.3f} "
            f"| {ev[False]:.0f} / {ev[True]:.0f} ({ev[True] / ev[False]:.3f}) |"
        )
    Robot.skip_quiet_polls = True


if __name__ == "__main__":
    main()
