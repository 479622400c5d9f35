"""Benchmark one replicate against the engine's limit, and its scaling in the number of robots.

Everything is measured in this one process run, side by side, so ratios survive a noisy
shared machine; each figure is the median of several repeats.

    python bench/bench_replicate.py            # about a minute
    python bench/bench_replicate.py --profile  # also where a paper replicate's time goes
    python bench/bench_replicate.py --compare-with OLD_CHECKOUT   # cost per cell-move against
        # another source tree (e.g. `git worktree add --detach /tmp/old <commit>`), measured in
        # alternation in subprocesses on the same seeds
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import statistics
import subprocess
import sys
import time

import numpy as np
import simpy

from acr_des import Fault, __version__, load_scenario, run_replicate


def bare_simpy(n_robots: int, moves_per_robot: int, hop_s: float) -> float:
    """Wall time of the engine alone: each robot a process doing one timeout per cell-move."""

    def mover(env: simpy.Environment, n: int):
        for _ in range(n):
            yield env.timeout(hop_s)

    env = simpy.Environment()
    for _ in range(n_robots):
        env.process(mover(env, moves_per_robot))
    t0 = time.perf_counter()
    env.run()
    return time.perf_counter() - t0


_PER_MOVE = """
import sys, time
from acr_des import load_scenario, run_replicate
p = load_scenario("paper")
for pol in sys.argv[2].split(","):
    q = p.with_overrides({"policy": pol})
    run_replicate(q, seed=0)  # warm up imports and caches
    wall = moves = 0.0
    for s in range(int(sys.argv[1])):
        r = run_replicate(q, seed=s)
        wall += r.summary["wall_s"]
        moves += r.summary["cell_moves"]
    print(pol, wall / moves)
"""


def per_move_in(src: str, seeds: int, policies: str) -> dict[str, float]:
    """Wall s per cell-move of paper replicates, running the package found under ``src``."""
    env = {**os.environ, "PYTHONPATH": src}
    out = subprocess.run(
        [sys.executable, "-c", _PER_MOVE, str(seeds), policies], env=env, capture_output=True, text=True, check=True
    )
    return {line.split()[0]: float(line.split()[1]) for line in out.stdout.splitlines()}


def compare(old_src: str, repeats: int, seeds: int) -> None:
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    policies = "baseline,acr"
    new: dict[str, list[float]] = {}
    old: dict[str, list[float]] = {}
    for _ in range(repeats):  # alternate, so drifts of a shared machine hit both alike
        for k, v in per_move_in(here, seeds, policies).items():
            new.setdefault(k, []).append(v)
        for k, v in per_move_in(old_src, seeds, policies).items():
            old.setdefault(k, []).append(v)
    print(f"\n[cell-move cost against {old_src}] paper scenario, seeds 0..{seeds - 1}, median of {repeats}")
    for pol in policies.split(","):
        n, o = statistics.median(new[pol]), statistics.median(old[pol])
        print(f"{pol:>10}: this tree {1e6 * n:.2f} us, other {1e6 * o:.2f} us per cell-move: ratio {n / o:.2f}")


def median_time(fn, repeats: int) -> float:
    return statistics.median(fn() for _ in range(repeats))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--sizes", default="4,64,512,2048")
    ap.add_argument("--scaling-duration", type=float, default=200.0, help="simulated seconds per scaling run")
    ap.add_argument("--compare-with", metavar="SRC", help="another source tree to compare the cell-move cost with")
    ap.add_argument("--compare-seeds", type=int, default=10)
    ap.add_argument("--only-compare", action="store_true", help="skip everything but --compare-with")
    a = ap.parse_args(argv)
    if a.compare_with:
        compare(a.compare_with, a.repeats, a.compare_seeds)
        if a.only_compare:
            return 0
    print(f"acr_des {__version__}, simpy {simpy.__version__}, numpy {np.__version__}, python {sys.version.split()[0]}")

    # 1. a paper replicate
    p = load_scenario("paper")
    runs = [run_replicate(p, seed=s) for s in range(a.repeats)]
    walls = [r.summary["wall_s"] for r in runs]
    med = statistics.median(walls)
    print(
        f"\n[paper replicate] median wall {1000 * med:.1f} ms over {a.repeats} seeds; "
        f"{p.duration_s / med:,.0f} simulated s per wall s"
    )

    # 2. per cell-move against a bare SimPy loop with the same robots and moves, interleaved
    hop_s = p.cell_cm / p.speed_cm_s
    ratios, per_move, per_event = [], [], []
    for s in range(a.repeats):
        r = run_replicate(p, seed=s)
        moves = r.summary["cell_moves"]
        bare = bare_simpy(p.n_robots, max(1, moves // p.n_robots), hop_s)
        m = r.summary["wall_s"] / moves
        b = bare / (p.n_robots * max(1, moves // p.n_robots))
        ratios.append(m / b)
        per_move.append(m)
        per_event.append(b)
    ev_per_move = statistics.median(r.summary["n_events"] / r.summary["cell_moves"] for r in runs)
    print(
        f"[engine limit] model {1e6 * statistics.median(per_move):.2f} us per robot cell-move, bare SimPy "
        f"{1e6 * statistics.median(per_event):.2f} us per timeout: ratio {statistics.median(ratios):.2f} "
        f"(target <= 2); the model schedules {ev_per_move:.2f} events per cell-move"
    )

    # 3. scaling at the paper's density (one robot per 100 cm), fault at mid-tunnel
    sizes = [int(x) for x in a.sizes.split(",")]
    costs = []
    print(f"\n[scaling] tunnel grown with N at the paper's density, {a.scaling_duration:g} simulated s")
    print(f"{'N':>6} {'tunnel m':>9} {'wall s':>8} {'us/robot-s':>11} {'cell-moves':>11} {'us/move':>8}")
    for n in sizes:
        length = 100.0 * n if n >= 3 else 300.0
        q = p.with_overrides(
            {
                "n_robots": n,
                "tunnel_length_cm": length,
                "duration_s": a.scaling_duration,
                "faults": [Fault(x_cm=length / 2, theta_deg=90.0)],
            }
        )
        reps = 3 if n <= 512 else 1
        res = [run_replicate(q, seed=s) for s in range(reps)]
        wall = statistics.median(r.summary["wall_s"] for r in res)
        moves = statistics.median(r.summary["cell_moves"] for r in res)
        per = wall / (n * a.scaling_duration)
        costs.append(wall)
        print(f"{n:>6} {length / 100:>9.0f} {wall:>8.3f} {1e6 * per:>11.2f} {moves:>11.0f} {1e6 * wall / moves:>8.2f}")
    slope = np.polyfit(np.log(sizes), np.log(costs), 1)[0]
    print(f"fitted exponent of total wall time in N: {slope:.3f} (target <= 1.1)")

    if a.profile:
        prof = cProfile.Profile()
        prof.enable()
        for s in range(20):
            run_replicate(p, seed=s)
        prof.disable()
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(12)
        print("\n[profile] 20 paper replicates, by own time\n" + buf.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(main())
