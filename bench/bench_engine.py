"""The two engines side by side against a bare SimPy loop: wall time per cell move and per event (issue 20).

    python bench/bench_engine.py               # paper, network and growth; several minutes
    python bench/bench_engine.py --swarm       # also the 10,000-robot swarm (--swarm-duration)
    python bench/bench_engine.py --quick       # a small smoke run (seconds): not figures to quote
    python bench/bench_engine.py --json OUT    # every figure as JSON too

Variants, all in this one process: the hop engine (``engine="hops"``, one event per cell, the
reference), the free-run engine (``engine="runs"``, one event per run of cells) and a bare SimPy
loop: one process per robot, each doing one ``env.timeout(dt)`` per cell move, with the replicate's
robots and each robot's own number of moves (``bench_replicate.bare_moves``). A repeat runs every
variant once over the same seeds, in the order hops, runs, bare, hops, runs, bare, ..., so a drift
of the shared machine hits all three alike; each figure is the median over the repeats (a ratio
is the median of the per-repeat ratios, paired on the same seeds).

Counted after each run: cell moves = the sum of ``robot.hops`` over the robots; events = the events
SimPy scheduled, ``next(model.env._eid)`` at the end (the bare loop counts its own the same way).
Only ``run()`` is timed (building a model, or the bare loop's processes, is not).

Workloads: the paper scenario (ACR and Baseline) with its fault and without (``faults=[]``); a
network of 6 tunnels and 18 robots with every kind of fault (tests/golden/corpus.py NETWORK,
without its map snapshots); with ``--swarm`` the 10,000-robot ``swarm`` scenario; growth: k tunnels
x 3 robots, no fault (``bench_replicate.mix_params``), for k = 10, 100, 1000, 3000; and memory per
robot, the tracemalloc peak of building and running one replicate divided by its robots.

Targets (issue 20): a paper replicate (ACR and Baseline, with the fault) at most 1.0x the bare
move loop per cell move; the swarm at most 1.0x; per-event cost growth from the smallest to the
largest k within 1.3x of the bare loop's; memory per robot flat (largest k within 1.2x of the
smallest).
"""

from __future__ import annotations

import argparse
import gc
import importlib.util
import json
import statistics
import sys
import time
import tracemalloc
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import simpy
from bench_replicate import bare_moves, mix_params

from acr_des import Params, __version__, load_scenario
from acr_des.engine.model import Model

ROOT = Path(__file__).resolve().parents[1]
ENGINES = ("hops", "runs")
VARIANTS = (*ENGINES, "bare")
PAPER_TARGET = 1.0  # x the bare move loop per cell move
SWARM_TARGET = 1.0
GROWTH_TARGET = 1.3  # engine's growth / the bare loop's growth
MEMORY_FLAT = 1.2  # kB per robot at the largest k / at the smallest


def network_params(duration_s: float | None = None) -> Params:
    """The network of the identity corpus (tests/golden/corpus.py NETWORK) on today's physics, no map snapshots."""
    spec = importlib.util.spec_from_file_location("golden_corpus", ROOT / "tests" / "golden" / "corpus.py")
    assert spec is not None and spec.loader is not None
    corpus = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(corpus)
    over = {k: v for k, v in corpus.NETWORK.items() if k != "map_snapshots_s"}
    if duration_s is not None:
        over["duration_s"] = duration_s
    return load_scenario("network").with_overrides(over)


# --- one run of each variant ------------------------------------------------------------------------


def run_engine(p: Params, seed: int, engine: str) -> tuple[float, int, list[int]]:
    """(wall s of run(), events scheduled, each robot's hops) of one replicate on ``engine``."""
    m = Model(p, seed, engine=engine)
    gc.collect()
    t0 = time.perf_counter()
    m.run()
    wall = time.perf_counter() - t0
    events = next(m.env._eid)  # the count of events SimPy scheduled (ids are drawn in order from 0)
    hops = [r.hops for r in m.robots]
    del m
    return wall, events, hops


@dataclass
class Sample:
    """One variant over a workload's seeds in one repeat: summed wall time, events and cell moves."""

    wall: float = 0.0
    events: int = 0
    moves: int = 0

    @property
    def per_move(self) -> float:
        return self.wall / max(self.moves, 1)

    @property
    def per_event(self) -> float:
        return self.wall / max(self.events, 1)


@dataclass
class Workload:
    """A workload's samples per variant (one per repeat) and what its seeds move."""

    name: str
    params: Params
    seeds: list[int]
    target: float | None = None
    samples: dict[str, list[Sample]] = field(default_factory=lambda: {v: [] for v in VARIANTS})
    hop_lists: list[list[int]] = field(default_factory=list)  # per seed, each robot's hops (hop engine)
    same_moves: bool = True  # every run moved every robot as many cells as the hop engine's first

    def median(self, variant: str, what: str) -> float:
        return statistics.median(getattr(s, what) for s in self.samples[variant])

    def ratio(self, variant: str, what: str) -> float:
        """Median over repeats of variant / bare, ``what`` = per_move or per_event."""
        pairs = zip(self.samples[variant], self.samples["bare"], strict=True)
        return statistics.median(getattr(a, what) / getattr(b, what) for a, b in pairs)


def seeds_for(p: Params, min_events: int, max_seeds: int = 500) -> tuple[list[int], list[list[int]]]:
    """Seeds 0, 1, ... until the hop engine has scheduled ``min_events`` events (a warm-up too), and their hops."""
    seeds: list[int] = []
    hop_lists: list[list[int]] = []
    events = 0
    while (events < min_events or not seeds) and len(seeds) < max_seeds:
        _, ev, hops = run_engine(p, len(seeds), "hops")
        seeds.append(len(seeds))
        hop_lists.append(hops)
        events += ev
    return seeds, hop_lists


def measure(w: Workload, repeats: int, warm: bool = True) -> None:
    """Run ``repeats`` rounds of hops, runs, bare over the workload's seeds, appending one Sample each.

    The bare loop of a seed repeats the hops the hop engine made on it (taken from the first round
    when the workload has none yet); ``warm`` runs the runs engine once first, untimed.
    """
    hop_s = w.params.cell_cm / w.params.speed_cm_s
    if warm:
        run_engine(w.params, w.seeds[0], "runs")
    for _ in range(repeats):
        for variant in VARIANTS:
            s = Sample()
            for i, seed in enumerate(w.seeds):
                if variant == "bare":
                    wall, events = bare_moves(w.hop_lists[i], hop_s)
                    moves = sum(w.hop_lists[i])
                else:
                    wall, events, hops = run_engine(w.params, seed, variant)
                    moves = sum(hops)
                    if i == len(w.hop_lists):
                        w.hop_lists.append(hops)
                    elif hops != w.hop_lists[i]:
                        w.same_moves = False
                s.wall += wall
                s.events += events
                s.moves += moves
            w.samples[variant].append(s)


def memory_kb_per_robot(p: Params, engine: str) -> float:
    """The tracemalloc peak of building and running one replicate, per robot (kB)."""
    gc.collect()
    tracemalloc.start()
    m = Model(p, 0, engine=engine)
    m.run()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    del m
    return peak / p.n_robots / 1e3


# --- the tables -------------------------------------------------------------------------------------


def verdict(value: float, target: float | None) -> str:
    if target is None:
        return "(no target)"
    return f"<= {target:g}: {'reached' if value <= target else 'NOT reached'}"


def print_workloads(ws: list[Workload]) -> None:
    head = (
        f"{'workload':<24} {'variant':<5} {'moves':>9} {'events':>9} {'ev/move':>7} {'us/move':>8} "
        f"{'us/event':>8} {'x bare/move':>11} {'x bare/ev':>9}  target"
    )
    print(head)
    for w in ws:
        for v in VARIANTS:
            s = w.samples[v][0]
            line = (
                f"{w.name:<24} {v:<5} {s.moves:>9,} {s.events:>9,} {s.events / max(s.moves, 1):>7.2f} "
                f"{1e6 * w.median(v, 'per_move'):>8.2f} {1e6 * w.median(v, 'per_event'):>8.2f}"
            )
            if v != "bare":
                r = w.ratio(v, "per_move")
                line += f" {r:>11.2f} {w.ratio(v, 'per_event'):>9.2f}  {verdict(r, w.target)}"
            print(line)
        if not w.same_moves:
            print(f"{'':<24} note: a run moved the robots differently from the hop engine's first run")


def growth(ks: list[int], duration_s: float, repeats: int, min_events: int) -> dict[str, Any]:
    print(
        f"\n[growth] k tunnels x 3 robots, no fault, {duration_s:g} simulated s; per event, each engine against "
        "the bare loop of the same robots and moves"
    )
    print(
        f"{'k':>6} {'robots':>7} {'seeds':>5} {'hops us/ev':>10} {'runs us/ev':>10} {'bare us/ev':>10} "
        f"{'hops x bare':>11} {'runs x bare':>11}"
    )
    rows = []
    for k in ks:
        w = Workload(f"growth k={k}", mix_params(k, duration_s), [])
        w.seeds, w.hop_lists = seeds_for(w.params, min_events)
        measure(w, repeats)
        per = {v: w.median(v, "per_event") for v in VARIANTS}
        rows.append({"k": k, "robots": 3 * k, "seeds": len(w.seeds), **{f"{v}_s_per_event": per[v] for v in VARIANTS}})
        print(
            f"{k:>6} {3 * k:>7} {len(w.seeds):>5} {1e6 * per['hops']:>10.2f} {1e6 * per['runs']:>10.2f} "
            f"{1e6 * per['bare']:>10.2f} {w.ratio('hops', 'per_event'):>11.2f} {w.ratio('runs', 'per_event'):>11.2f}"
        )
    first, last = rows[0], rows[-1]
    bare_growth = last["bare_s_per_event"] / first["bare_s_per_event"]
    out: dict[str, Any] = {"rows": rows, "bare_growth": bare_growth}
    for e in ENGINES:
        g = last[f"{e}_s_per_event"] / first[f"{e}_s_per_event"]
        out[f"{e}_growth"] = g
        out[f"{e}_growth_vs_bare"] = g / bare_growth
        print(
            f"{e}: cost per event grew {g:.2f}x from k = {first['k']} to {last['k']}, the bare loop's "
            f"{bare_growth:.2f}x: ratio {g / bare_growth:.2f} ({verdict(g / bare_growth, GROWTH_TARGET)})"
        )
    return out


def memory(ks: list[int], duration_s: float) -> dict[str, Any]:
    print(f"\n[memory] tracemalloc peak of building and running one replicate, per robot, {duration_s:g} simulated s")
    print(f"{'k':>6} {'robots':>7} {'hops kB/robot':>13} {'runs kB/robot':>13}")
    rows = []
    for k in ks:
        p = mix_params(k, duration_s)
        kb = {e: memory_kb_per_robot(p, e) for e in ENGINES}
        rows.append({"k": k, "robots": 3 * k, **{f"{e}_kb_per_robot": kb[e] for e in ENGINES}})
        print(f"{k:>6} {3 * k:>7} {kb['hops']:>13.2f} {kb['runs']:>13.2f}")
    out: dict[str, Any] = {"rows": rows}
    for e in ENGINES:
        f = rows[-1][f"{e}_kb_per_robot"] / rows[0][f"{e}_kb_per_robot"]
        out[f"{e}_growth"] = f
        print(f"{e}: kB per robot at k = {ks[-1]} / at k = {ks[0]}: {f:.2f} ({verdict(f, MEMORY_FLAT)})")
    return out


def workload_json(w: Workload) -> dict[str, Any]:
    d: dict[str, Any] = {"seeds": len(w.seeds), "same_moves": w.same_moves, "target": w.target}
    for v in VARIANTS:
        d[v] = {
            "s_per_move": w.median(v, "per_move"),
            "s_per_event": w.median(v, "per_event"),
            "moves": w.samples[v][0].moves,
            "events": w.samples[v][0].events,
        }
        if v != "bare":
            d[v]["x_bare_per_move"] = w.ratio(v, "per_move")
            d[v]["x_bare_per_event"] = w.ratio(v, "per_event")
    return d


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5, help="rounds of hops, runs, bare; each figure their median")
    ap.add_argument("--quick", action="store_true", help="a small smoke run: fewer events, k = 10, 100, short runs")
    ap.add_argument("--swarm", action="store_true", help="also the 10,000-robot swarm scenario")
    ap.add_argument("--swarm-duration", type=float, default=300.0, help="simulated s of the swarm (its own: 1800)")
    ap.add_argument("--swarm-repeats", type=int, default=3, help="rounds for the swarm (minutes each)")
    ap.add_argument("--min-events", type=int, default=200_000, help="events (hop engine) per variant and repeat")
    ap.add_argument("--tunnels", default="10,100,1000,3000", help="k of the growth workload")
    ap.add_argument("--mix-duration", type=float, default=60.0, help="simulated seconds per growth run")
    ap.add_argument("--memory-tunnels", default="10,3000", help="k of the memory figure")
    ap.add_argument("--json", metavar="OUT", default=None, help="write every figure to this JSON file")
    a = ap.parse_args(argv)
    if a.repeats < 1 or a.swarm_repeats < 1 or a.min_events < 1:
        ap.error("--repeats, --swarm-repeats and --min-events must be >= 1")
    ks = [int(x) for x in a.tunnels.split(",") if x.strip()]
    mem_ks = [int(x) for x in a.memory_tunnels.split(",") if x.strip()]
    network_s: float | None = None
    if a.quick:
        a.repeats, a.swarm_repeats, a.min_events = min(a.repeats, 2), 1, 20_000
        ks, mem_ks, a.mix_duration, network_s = [10, 100], [10, 100], 10.0, 300.0
        a.swarm_duration = min(a.swarm_duration, 20.0)
    print(f"acr_des {__version__}, simpy {simpy.__version__}, numpy {np.__version__}, python {sys.version.split()[0]}")
    print(
        f"{a.repeats} repeats, variants interleaved (hops runs bare ...); each figure the median; events = "
        "next(env._eid) at the end of a run, the count of events SimPy scheduled; moves = sum of robot.hops"
    )
    paper = load_scenario("paper")
    ws = []
    for pol in ("acr", "baseline"):
        q = paper.with_overrides({"policy": pol})
        ws.append(Workload(f"paper {pol} fault", q, [], PAPER_TARGET))
        ws.append(Workload(f"paper {pol} no fault", q.with_overrides({"faults": []}), []))
    ws.append(Workload("network 6x3 faults", network_params(network_s), []))
    print(f"\n[replicates] each variant over the seeds that give the hop engine >= {a.min_events:,} events")
    for w in ws:
        w.seeds, w.hop_lists = seeds_for(w.params, a.min_events)
        measure(w, a.repeats)
    if a.swarm:
        sw = Workload(
            f"swarm {a.swarm_duration:g} s", load_scenario("swarm").with_overrides({"duration_s": a.swarm_duration}), []
        )
        sw.target, sw.seeds = SWARM_TARGET, [0]
        measure(sw, a.swarm_repeats, warm=False)  # a run of minutes: no untimed warm-up
        ws.append(sw)
    print_workloads(ws)
    grown = growth(ks, a.mix_duration, a.repeats, a.min_events)
    mem = memory(mem_ks, 30.0 if not a.quick else 10.0)

    print("\n[targets of issue 20]")
    for w in ws:
        if w.target is not None:
            for e in ENGINES:
                r = w.ratio(e, "per_move")
                print(f"  {w.name:<24} {e}: {r:.2f}x the bare move loop per cell move ({verdict(r, w.target)})")
    if not a.swarm:
        print("  swarm: not measured (--swarm)")
    for e in ENGINES:
        g = grown[f"{e}_growth_vs_bare"]
        print(f"  growth k={ks[0]}..{ks[-1]:<11} {e}: {g:.2f}x the bare loop's growth ({verdict(g, GROWTH_TARGET)})")
    for e in ENGINES:
        f = mem[f"{e}_growth"]
        print(f"  memory k={mem_ks[0]}..{mem_ks[-1]:<11} {e}: {f:.2f}x the kB per robot ({verdict(f, MEMORY_FLAT)})")
    if a.quick:
        print("  (--quick: a smoke run, too small to quote)")
    if a.json:
        doc = {
            "version": __version__,
            "repeats": a.repeats,
            "quick": a.quick,
            "events": "next(env._eid) at the end of a run: the events SimPy scheduled",
            "workloads": {w.name: workload_json(w) for w in ws},
            "growth": grown,
            "memory": mem,
        }
        Path(a.json).write_text(json.dumps(doc, indent=2) + "\n")
        print(f"wrote {a.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
