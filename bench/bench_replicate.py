"""Benchmark one replicate against the engine's limit, and the engine's scaling at a constant event mix.

Everything is measured in this one process run, side by side, so ratios survive a noisy
shared machine; each figure is the median of several repeats.

    python bench/bench_replicate.py            # about two minutes
    python bench/bench_replicate.py --swarm    # also a 10,000-robot, 30-minute replicate (minutes)
    python bench/bench_replicate.py --only-swarm   # only that
    python bench/bench_replicate.py --grown-tunnel   # also the old scaling: one tunnel grown with N
    python bench/bench_replicate.py --profile  # also where a paper replicate's time goes
    python bench/bench_replicate.py --gc-ab 900   # the swarm for 900 simulated s with the GC's default
        # gen-0 threshold and with the scaled one (acr_des/engine/gc_tuning.py), in the order A B B A, one process

Constant event mix: k tunnels x 3 robots, no fault, for k = 10 .. 3000. Every tunnel is an
independent copy of the same workload, so the mix of events per robot does not change with k
and the cost per event measures the engine alone. Beside it, a bare SimPy loop with as many
processes (each a timeout loop) gives SimPy's own cost per event at that size: the heap grows
as log(processes) and the caches fill, whatever the model does. Memory per robot is the
tracemalloc peak of a run divided by its robots.
    python bench/bench_replicate.py --compare-with OLD_CHECKOUT   # cost per cell-move against
        # another source tree (e.g. `git worktree add --detach /tmp/old <commit>`), measured in
        # alternation in subprocesses on the same seeds
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import io
import os
import pstats
import statistics
import subprocess
import sys
import time
import tracemalloc

import numpy as np
import simpy

from acr_des import Fault, Params, __version__, load_scenario, run_replicate
from acr_des.engine.model import Model


def bare_loop(n_procs: int, events: int, seed: int = 0) -> float:
    """Wall s per event of a bare SimPy loop: ``n_procs`` processes, ``events`` timeouts in all.

    Each process waits its own delay (drawn once around a hop time), so the heap holds every
    process at distinct times, as the model's does.
    """
    delays = (0.4 * (0.8 + 0.4 * np.random.default_rng(seed).random(n_procs))).tolist()
    per = max(1, events // n_procs)

    def loop(env: simpy.Environment, dt: float):
        for _ in range(per):
            yield env.timeout(dt)

    env = simpy.Environment()
    for d in delays:
        env.process(loop(env, d))
    gc.collect()
    t0 = time.perf_counter()
    env.run()
    return (time.perf_counter() - t0) / (per * n_procs)


def mix_params(k: int, duration_s: float) -> Params:
    """k tunnels of the paper's 300 cm, 3 robots each, no fault: the constant event mix."""
    return Params().with_overrides({"tunnels": k, "n_robots": 3 * k, "duration_s": duration_s, "faults": []})


def model_per_event(p: Params, seed: int, min_events: int) -> tuple[float, float, int]:
    """(wall s per event of the runs, wall s per robot of building them, events of one run).

    Replicates of ``p`` from ``seed`` on until ``min_events`` events, so small sites are timed
    over as many events as large ones; building a model (per robot) is timed apart from running it.
    """
    run_s = build_s = 0.0
    events = runs = 0
    while events < min_events or runs == 0:
        gc.collect()
        t0 = time.perf_counter()
        m = Model(p, seed + runs)
        t1 = time.perf_counter()
        m.run()
        t2 = time.perf_counter()
        build_s += t1 - t0
        run_s += t2 - t1
        events += sum(r.hops + r.waits for r in m.robots)
        runs += 1
        del m
    return run_s / events, build_s / (runs * p.n_robots), events // runs


def constant_mix(sizes: list[int], duration_s: float, repeats: int, min_events: int) -> None:
    print(
        f"\n[constant event mix] k tunnels x 3 robots, no fault, {duration_s:g} simulated s; each figure the "
        f"median of {repeats} alternations of model and bare loop, each over >= {min_events:,} events"
    )
    print(
        f"{'k':>6} {'robots':>7} {'ev/run':>9} {'ev/robot':>9} {'build us/robot':>15} {'model us/ev':>12} "
        f"{'bare us/ev':>11} {'ratio':>6} {'model x':>8} {'bare x':>7}"
    )
    first: tuple[float, float] | None = None
    last = (0, 1.0, 1.0)
    for k in sizes:
        p = mix_params(k, duration_s)
        model_ev, bare_ev, build = [], [], []
        n = 0
        for rep in range(repeats):  # alternate model and bare loop, so drifts of the machine hit both
            m, b_robot, n = model_per_event(p, 1000 * rep, min_events)
            model_ev.append(m)
            build.append(b_robot)
            bare_ev.append(bare_loop(3 * k, max(n, min_events), seed=rep))
        m, b = statistics.median(model_ev), statistics.median(bare_ev)
        if first is None:
            first = (m, b)
        gm, gb = m / first[0], b / first[1]
        last = (k, gm, gb)
        print(
            f"{k:>6} {3 * k:>7} {n:>9} {n / (3 * k):>9.1f} {1e6 * statistics.median(build):>15.1f} "
            f"{1e6 * m:>12.2f} {1e6 * b:>11.2f} {m / b:>6.2f} {gm:>8.2f} {gb:>7.2f}"
        )
    k, gm, gb = last
    print(
        f"cost per event grew {gm:.2f}x from k = {sizes[0]} to {k}; a bare SimPy loop's grew {gb:.2f}x: "
        f"ratio {gm / gb:.2f} (target <= 1.3)"
    )


def memory_per_robot(sizes: list[int], duration_s: float) -> None:
    print(f"\n[memory] tracemalloc peak of one replicate per robot, k tunnels x 3 robots, {duration_s:g} simulated s")
    print(f"{'k':>6} {'robots':>7} {'peak MB':>8} {'kB/robot':>9} {'after run kB/robot':>19}")
    for k in sizes:
        p = mix_params(k, duration_s)
        gc.collect()
        tracemalloc.start()
        r = run_replicate(p, seed=0)
        current, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        del r
        n = 3 * k
        print(f"{k:>6} {n:>7} {peak / 1e6:>8.1f} {peak / n / 1e3:>9.2f} {current / n / 1e3:>19.2f}")


def swarm_replicate() -> None:
    p = load_scenario("swarm")
    print(
        f"\n[swarm] the swarm scenario: {p.n_robots} robots, {p.n_tunnels} tunnels, {p.duration_s:g} simulated s, "
        f"policy {p.policy}, failure rate {p.failure_rate_per_h:g}/h"
    )
    gc.collect()
    r = run_replicate(p, seed=0)
    n, wall = r.summary["n_events"], r.summary["wall_s"]
    bare = bare_loop(p.n_robots, n) * n
    print(
        f"wall {wall:.1f} s for {n:,} events ({1e6 * wall / n:.2f} us each); a bare SimPy loop with "
        f"{p.n_robots} processes doing as many events: {bare:.1f} s; ratio {wall / bare:.2f} (target <= 2)"
    )
    print(
        f"pellets {r.summary['total_pellets']}, faults {r.summary['n_faults']}, tunnels with pellets "
        f"{r.summary['tunnels_with_pellets']}, tunnels blocked at the end {r.summary['tunnels_blocked']}"
    )


def gc_ab(duration_s: float) -> None:
    """The swarm with the collector's default gen-0 threshold (A) and the run's scaled one (B), A B B A."""
    import acr_des.engine.gc_tuning as tuning

    p = load_scenario("swarm").with_overrides({"duration_s": duration_s})
    spent = [0.0, 0.0]  # [collection start, seconds in collections]

    def clock(phase: str, info: dict) -> None:
        if phase == "start":
            spent[0] = time.perf_counter()
        else:
            spent[1] += time.perf_counter() - spent[0]

    print(f"\n[gc a/b] the swarm scenario for {duration_s:g} simulated s: default threshold, scaled, scaled, default")
    gc.callbacks.append(clock)
    per_robot = tuning.ALLOCATIONS_PER_ROBOT
    try:
        for variant in ("default", "scaled", "scaled", "default"):
            tuning.ALLOCATIONS_PER_ROBOT = per_robot if variant == "scaled" else 0  # 0: never raised
            gc.collect()
            spent[1] = 0.0
            m = Model(p, 0)
            t0 = time.perf_counter()
            m.run()
            wall = time.perf_counter() - t0
            n = sum(r.hops + r.waits for r in m.robots)
            us = 1e6 * wall / n
            print(f"{variant:>8}: wall {wall:6.1f} s, in collections {spent[1]:5.1f} s, {us:.2f} us per event")
            del m
    finally:
        tuning.ALLOCATIONS_PER_ROBOT = per_robot
        gc.callbacks.remove(clock)


def bare_moves(moves: list[int], hop_s: float) -> tuple[float, int]:
    """(wall s, events scheduled) of the engine alone: one process per robot, robot i doing ``moves[i]``
    timeouts of ``hop_s``, one per cell-move. The events are ``next(env._eid)`` at the end: every event
    SimPy scheduled (the timeouts, each process's start and end)."""

    def mover(env: simpy.Environment, n: int):
        for _ in range(n):
            yield env.timeout(hop_s)

    env = simpy.Environment()
    for n in moves:
        env.process(mover(env, n))
    gc.collect()
    t0 = time.perf_counter()
    env.run()
    wall = time.perf_counter() - t0
    return wall, next(env._eid)


def bare_simpy(n_robots: int, moves_per_robot: int, hop_s: float) -> float:
    """Wall time of the engine alone: each robot a process doing one timeout per cell-move."""
    return bare_moves([moves_per_robot] * n_robots, hop_s)[0]


_PER_MOVE = """
import sys, time
from acr_des import load_scenario, run_replicate
p = load_scenario("paper")
if len(sys.argv) > 3 and sys.argv[3] == "legacy":  # this tree with the physics before issue 17
    from acr_des.params import LEGACY_PHYSICS
    p = p.with_overrides(LEGACY_PHYSICS)
for pol in sys.argv[2].split(","):
    q = p.with_overrides({"policy": pol})
    run_replicate(q, seed=0)  # warm up imports and caches
    wall = moves = sim = 0.0
    for s in range(int(sys.argv[1])):
        r = run_replicate(q, seed=s)
        wall += r.summary["wall_s"]
        moves += r.summary["cell_moves"]
        sim += q.duration_s
    print(pol, wall / moves, wall / sim)
"""


def per_move_in(src: str, seeds: int, policies: str, physics: str = "default") -> dict[str, tuple[float, float]]:
    """(wall s per cell-move, wall s per simulated s) of paper replicates, package under ``src``.

    ``physics = "legacy"`` runs them with ``acr_des.params.LEGACY_PHYSICS`` (the rules before issue 17).
    """
    env = {**os.environ, "PYTHONPATH": src}
    out = subprocess.run(
        [sys.executable, "-c", _PER_MOVE, str(seeds), policies, physics],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return {line.split()[0]: (float(line.split()[1]), float(line.split()[2])) for line in out.stdout.splitlines()}


def compare(old_src: str, repeats: int, seeds: int) -> None:
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    policies = "baseline,acr"
    new: dict[str, list[tuple[float, float]]] = {}
    old: dict[str, list[tuple[float, float]]] = {}
    settled: dict[str, list[tuple[float, float]]] = {}
    for _ in range(repeats):  # alternate, so drifts of a shared machine hit both alike
        for k, v in per_move_in(here, seeds, policies).items():
            new.setdefault(k, []).append(v)
        for k, v in per_move_in(old_src, seeds, policies).items():
            old.setdefault(k, []).append(v)
        for k, v in per_move_in(here, seeds, policies, "legacy").items():
            settled.setdefault(k, []).append(v)
    print(f"\n[cost against {old_src}] paper scenario, seeds 0..{seeds - 1}, median of {repeats}")
    for pol in policies.split(","):
        for i, unit in ((0, "cell-move"), (1, "simulated s")):
            n = statistics.median(v[i] for v in new[pol])
            o = statistics.median(v[i] for v in old[pol])
            st = statistics.median(v[i] for v in settled[pol])
            print(
                f"{pol:>10}: this tree {1e6 * n:.2f} us, other {1e6 * o:.2f} us per {unit}: ratio {n / o:.2f}; "
                f"legacy physics here {1e6 * st:.2f} us: ratio {st / o:.2f}"
            )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--tunnels", default="10,30,100,300,1000,3000", help="k for the constant event mix")
    ap.add_argument("--mix-duration", type=float, default=60.0, help="simulated seconds per constant-mix run")
    ap.add_argument("--mix-repeats", type=int, default=3)
    ap.add_argument("--min-events", type=int, default=200_000, help="events timed per constant-mix figure")
    ap.add_argument("--memory-tunnels", default="10,100,1000,3000")
    ap.add_argument("--swarm", action="store_true", help="also a 10,000-robot, 30-minute replicate (minutes)")
    ap.add_argument("--only-swarm", action="store_true", help="only the 10,000-robot replicate")
    ap.add_argument("--gc-ab", type=float, metavar="SECONDS", help="only the GC threshold A/B on the swarm")
    ap.add_argument("--grown-tunnel", action="store_true", help="also the old scaling: one tunnel grown with N")
    ap.add_argument("--sizes", default="4,64,512,2048", help="N for --grown-tunnel")
    ap.add_argument("--scaling-duration", type=float, default=200.0, help="simulated seconds per grown-tunnel run")
    ap.add_argument("--compare-with", metavar="SRC", help="another source tree to compare the cell-move cost with")
    ap.add_argument("--compare-seeds", type=int, default=10)
    ap.add_argument("--only-compare", action="store_true", help="skip everything but --compare-with")
    a = ap.parse_args(argv)
    if a.compare_with:
        compare(a.compare_with, a.repeats, a.compare_seeds)
        if a.only_compare:
            return 0
    print(f"acr_des {__version__}, simpy {simpy.__version__}, numpy {np.__version__}, python {sys.version.split()[0]}")
    if a.only_swarm:
        swarm_replicate()
        return 0
    if a.gc_ab:
        gc_ab(a.gc_ab)
        return 0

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

    # 3. the engine at a constant event mix, its memory per robot, and a swarm
    constant_mix([int(x) for x in a.tunnels.split(",")], a.mix_duration, a.mix_repeats, a.min_events)
    memory_per_robot([int(x) for x in a.memory_tunnels.split(",")], 30.0)
    if a.swarm:
        swarm_replicate()
    if a.grown_tunnel:
        grown_tunnel(p, [int(x) for x in a.sizes.split(",")], a.scaling_duration)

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


def grown_tunnel(p: Params, sizes: list[int], duration_s: float) -> None:
    """One tunnel grown with N at the paper's density (one robot per 100 cm), fault at mid-tunnel."""
    costs = []
    print(f"\n[scaling] tunnel grown with N at the paper's density, {duration_s:g} simulated s")
    print(f"{'N':>6} {'tunnel m':>9} {'wall s':>8} {'us/robot-s':>11} {'cell-moves':>11} {'us/move':>8}")
    for n in sizes:
        length = 100.0 * n if n >= 3 else 300.0
        q = p.with_overrides(
            {
                "n_robots": n,
                "tunnel_length_cm": length,
                "duration_s": duration_s,
                "faults": [Fault(x_cm=length / 2, theta_deg=90.0)],
            }
        )
        reps = 3 if n <= 512 else 1
        res = [run_replicate(q, seed=s) for s in range(reps)]
        wall = statistics.median(r.summary["wall_s"] for r in res)
        moves = statistics.median(r.summary["cell_moves"] for r in res)
        per = wall / (n * duration_s)
        costs.append(wall)
        print(f"{n:>6} {length / 100:>9.0f} {wall:>8.3f} {1e6 * per:>11.2f} {moves:>11.0f} {1e6 * wall / moves:>8.2f}")
    slope = np.polyfit(np.log(sizes), np.log(costs), 1)[0]
    print(f"fitted exponent of total wall time in N: {slope:.3f} (target <= 1.1)")


if __name__ == "__main__":
    sys.exit(main())
