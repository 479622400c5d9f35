"""Does halving a discretization step (rates held) move the headline? One block per step.

For every entry of ``acr_des.params.discretization.DISCRETIZATIONS`` it runs ``--replicates``
paired seeds of Baseline and ACR in the paper scenario at the defaults and with the entry's
``halve(params)`` overrides (the same seeds), and prints ACR / Baseline pellets at 30 min
(Fieller 95%) and ACR - Baseline (paired t 95%) for both, how far each moved against the
half-width of the default step's interval, and the CPU time of a replicate at each step.

    python bench/bench_discretization.py                        # 200 pairs, every entry
    python bench/bench_discretization.py --only "lattice cell" --replicates 400
    python bench/bench_discretization.py --set fault_physics.push_s=1 --quick

An entry whose fields the parameters lack (``room poll`` needs ``room_poll_s``) is reported
as missing. tests/test_discretization.py asserts the same figures (slow).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from typing import Any

import pandas as pd

from acr_des import load_scenario, run_replicate, sweep
from acr_des.analysis import paired_gain, paired_ratio
from acr_des.params import Params
from acr_des.params.discretization import DISCRETIZATIONS, Discretization
from acr_des.seeds import check_seed
from acr_des.study.options import fail, make_params, overrides_from
from acr_des.study.outputs import markdown_table
from acr_des.sweep.executors import max_workers

VALUE = "pellets_at_30min"
POLICIES = ("baseline", "acr")


def headline(df: pd.DataFrame) -> dict[str, float]:
    """ACR / Baseline with Fieller's interval and ACR - Baseline with the paired t interval, of one step's runs."""
    r = paired_ratio(df.assign(g=0), ["g"], policy="acr", value=VALUE).iloc[0]
    d = paired_gain(df.assign(g=0), ["g"], policy="acr", value=VALUE).iloc[0]
    return {
        "n": int(r.n),
        "ratio": float(r.ratio),
        "ratio_lo": float(r.ci_low),
        "ratio_hi": float(r.ci_high),
        "diff": float(d["diff"]),
        "diff_lo": float(d.diff_lo),
        "diff_hi": float(d.diff_hi),
    }


def invariance(entry: Discretization, base: Params, pairs: int, root_seed: int, workers: int = 2) -> dict[str, Any]:
    """The headline at the default step and halved, on the same ``pairs`` seeds (SeedSequence(root_seed, (0, r))).

    Returns ``{"default": headline, "halved": headline, "overrides": ..., "moves": {...}}``
    where ``moves`` gives, for ``ratio`` and ``diff``, the change on halving and the half-width
    of the default step's 95% interval. Raises AttributeError if ``base`` lacks the entry's fields.
    """
    halved = entry.halve(base)
    flat = base.flat()
    rows = [{**{k: flat[k] for k in halved}, "policy": p} for p in POLICIES]
    rows += [{**halved, "policy": p} for p in POLICIES]
    df = sweep.run(base, pd.DataFrame(rows), pairs, root_seed=root_seed, seed_by=(), workers=workers, progress=False)
    df = df.rename(columns={"replicate": "rep"})
    at = {"default": headline(df[df.row < 2]), "halved": headline(df[df.row >= 2])}
    d, h = at["default"], at["halved"]
    moves = {
        "ratio": {"moved": h["ratio"] - d["ratio"], "half_width": (d["ratio_hi"] - d["ratio_lo"]) / 2},
        "diff": {"moved": h["diff"] - d["diff"], "half_width": (d["diff_hi"] - d["diff_lo"]) / 2},
    }
    return {**at, "overrides": halved, "moves": moves}


def cpu_per_replicate(base: Params, overrides: dict[str, Any], seeds: int) -> float:
    """CPU seconds of one paper replicate (Baseline and ACR alternated) with ``overrides``, mean over ``seeds``."""
    p = base.with_overrides(overrides)
    t0 = time.process_time()
    for s in range(seeds):
        for pol in POLICIES:
            run_replicate(p.with_overrides({"policy": pol}), s)
    return (time.process_time() - t0) / (2 * seeds)


def block(entry: Discretization, base: Params, args: argparse.Namespace) -> str:
    """The entry's lines: the two headlines, what moved, the CPU time of a replicate."""
    try:
        r = invariance(entry, base, args.replicates, args.root_seed, args.workers)
    except AttributeError as e:  # a field the parameters do not have yet
        return f"## {entry.name}: missing ({e})"
    flat = base.flat()
    cpu_d = cpu_per_replicate(base, {k: flat[k] for k in r["overrides"]}, args.cpu_seeds)
    cpu_h = cpu_per_replicate(base, r["overrides"], args.cpu_seeds)
    rows = []
    for name, cpu in (("default", cpu_d), ("halved", cpu_h)):
        h = r[name]
        rows.append(
            {
                "step": name,
                "n": h["n"],
                "ACR / Baseline": f"{h['ratio']:.3f}",
                "95% CI": f"[{h['ratio_lo']:.3f}, {h['ratio_hi']:.3f}]",
                "ACR - Baseline": f"{h['diff']:+.2f}",
                "95% CI ": f"[{h['diff_lo']:+.2f}, {h['diff_hi']:+.2f}]",
                "CPU s / replicate": f"{cpu:.4f}",
            }
        )
    lines = [f"## {entry.name}: {entry.meaning}", f"halved: {r['overrides']}", "", markdown_table(pd.DataFrame(rows))]
    for k, m in r["moves"].items():
        verdict = "within" if abs(m["moved"]) <= m["half_width"] else "OUTSIDE"
        lines.append(f"{k} moved {m['moved']:+.3f}; the default's 95% half-width {m['half_width']:.3f}: {verdict}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Print one block per discretization."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=200, help="paired seeds per step (default 200)")
    ap.add_argument("--root-seed", type=int, default=16000)
    ap.add_argument("--only", action="append", default=[], metavar="NAME", help="just this entry (repeatable)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="parameter override (repeatable)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--cpu-seeds", type=int, default=10, help="replicates timed per step for the CPU column")
    ap.add_argument("--quick", action="store_true", help="a smoke run: 20 pairs, 2 timed replicates")
    args = ap.parse_args(argv)
    if args.quick:
        args.replicates, args.cpu_seeds = 20, 2
    names = [d.name for d in DISCRETIZATIONS]
    for name in args.only:
        if name not in names:
            fail(f"--only {name!r} is not a discretization: allowed {', '.join(map(repr, names))}")
    if args.replicates < 2:
        fail(f"--replicates = {args.replicates} must be >= 2 (an interval needs two pairs)")
    if args.cpu_seeds < 1:
        fail(f"--cpu-seeds = {args.cpu_seeds} must be >= 1")
    if not 1 <= args.workers <= max_workers():
        fail(f"--workers = {args.workers} must be in 1..{max_workers()} (4 per core)")
    try:
        check_seed(args.root_seed, "--root-seed")
    except ValueError as e:
        fail(str(e))
    base = make_params(load_scenario("paper"), overrides_from(None, args.set))
    print(f"paper scenario, {args.replicates} paired seeds, root seed {args.root_seed}\n")
    for entry in DISCRETIZATIONS:
        if not args.only or entry.name in args.only:
            print(block(entry, base, args) + "\n", flush=True)


if __name__ == "__main__":
    main()
