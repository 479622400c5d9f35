"""Does the physics have issue 24's artifacts? Every figure the issue lists, on any parameters.

    python bench/physics_audit.py                      # defaults: 300 pairs, 100 fault runs per policy
    python bench/physics_audit.py --quick              # a smoke run (few replicates)
    python bench/physics_audit.py --set fault_physics.push_s=1 --json audit.json

(a) no-fault parity: ACR / Baseline and push_always / Baseline pellets at 30 min in the
    no_fault scenario, paired by seed, Fieller 95% intervals, and push_always with
    robot_hold = 1 (no push moves a robot: the priority ablation);
(b) the map's worth: ACR - push_always and oracle - push_always pellets at 30 min (no_fault
    and paper), paired differences with t 95% intervals;
(c) jumps: steps of more than one cell between two consecutive timeline rows of a robot, and
    steps between two samples of a trajectory (every second) longer than its own hops cover
    (trajectory_cells), per policy of the registry over paper fault runs;
(d) standstills (analysis.artifacts.standstills): per policy, how many over T_g +
    wait_limit_s, the longest, and the share of runs with one over 300 s, 600 s, T_g + wait_limit_s;
(e) the push_s sweep: ACR / Baseline at 30 and 10 min for push_s = 1, 2, 4 s, as set and
    with push_success rescaled to the same success per second (only while the push is a number
    of attempts: fault_physics.push_s exists and push_law is not "force").

Replicate r of every policy in a part runs with the same seed, SeedSequence(root + part, (0, r))
as a sweep with ``seed_by=()``: parts (a), (b) paper, (c)+(d) and (e) take root + 0, 1, 2, 3.
``--set`` changes both scenarios (a bad key or value is one line on stderr, exit 2).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

from acr_des import jsonio, load_scenario, run_replicate, sweep
from acr_des.analysis import jumps, paired_gain, paired_ratio, standstills
from acr_des.params import Params
from acr_des.policies import REGISTRY
from acr_des.seeds import check_seed
from acr_des.study.options import fail, make_params, overrides_from
from acr_des.study.outputs import markdown_table
from acr_des.sweep.executors import max_workers

TRAJECTORY_DT_S = 1.0  # cheap to record; a jump through a body (13-18 cells) is far above its allowance
STANDSTILL_FLOOR_S = 60.0  # stays shorter than this are not kept (joining their states is the slow part)
VALUE = "pellets_at_30min"
HELD = "push_always (robot_hold 1)"  # (a)'s priority ablation: no push moves a robot


# The rules before issue 24, each told by its own switch (a tree without the switch has that
# rule): the tests that they fail expect it while the defaults keep it, and turn real after.
def squeeze_physics(p: Params) -> bool:
    """True if a robot passes a body by a jump (no ``passing`` parameter, or ``passing = "squeeze"``)."""
    return getattr(p, "passing", "squeeze") == "squeeze"


def burst_pushes(p: Params) -> bool:
    """True if a force-law push may advance faster than the pusher drives (no ``push_timing``, or "poisson")."""
    fp = p.fault_physics
    return getattr(fp, "push_law", "attempts") == "force" and getattr(fp, "push_timing", "poisson") == "poisson"


def state_clock(p: Params) -> bool:
    """True if a change of state restarts the waiting clock (no ``wait_clock``, or ``wait_clock = "state"``)."""
    return getattr(p, "wait_clock", "state") == "state"


def attempt_pushes(p: Params) -> bool:
    """True if a push advances a body one cell per attempt of push_s (no ``push_law``, or "attempts")."""
    return getattr(p.fault_physics, "push_law", "attempts") == "attempts"


def bound_s(p: Params) -> float:
    """T_g + wait_limit_s, the longest a robot may stand still (inf when waits are unbounded)."""
    return math.inf if p.wait_limit_s is None else p.give_up_s + p.wait_limit_s


def trajectory_cells(p: Params, dt_s: float) -> float:
    """The most cells a robot's own drive covers between two trajectory samples dt_s apart.

    A hop takes at least cell / speed * (1 - hop_jitter), so a window of dt_s holds at most
    floor(dt_s / that) + 1 hop ends (the first may come just after the window opens).
    """
    fastest = p.cell_cm / p.speed_cm_s * (1.0 - p.hop_jitter)
    return math.floor(dt_s / fastest + 1e-9) + 1.0


def seed(root: int, rep: int) -> np.random.SeedSequence:
    """Replicate ``rep``'s seed, the one a sweep with seed_by=() gives it (seed group 0)."""
    return np.random.SeedSequence(root, spawn_key=(0, rep))


def recording(p: Params, *, trajectory: bool = True) -> Params:
    """``p`` with its timeline recorded, and its trajectory every TRAJECTORY_DT_S if ``trajectory``."""
    return p.with_overrides({"record_timeline": True, "trajectory_dt_s": TRAJECTORY_DT_S if trajectory else None})


def audit_run(task: tuple[Params, Any]) -> dict[str, Any]:
    """Jumps and standstills of one replicate ``(params, seed)``; ``params`` record the timeline (:func:`recording`).

    Returns a dict: ``jumps`` (timeline steps over one cell), ``trajectory_jumps`` (sampled
    steps over :func:`trajectory_cells`; 0 without a trajectory), ``standstills`` (durations,
    s, of the stays over STANDSTILL_FLOOR_S).
    """
    p, s = task
    res = run_replicate(p, s)
    tl, tr = res.timeline, res.trajectory
    assert tl is not None, "audit_run needs record_timeline (see recording)"
    dt = p.trajectory_dt_s
    tr_jumps = 0 if tr is None or dt is None else len(jumps(tr, p.cell_cm, max_cells=trajectory_cells(p, dt)))
    still = standstills(tl, p.duration_s, min_s=STANDSTILL_FLOOR_S)
    return {
        "jumps": len(jumps(tl, p.cell_cm)),
        "trajectory_jumps": tr_jumps,
        "standstills": still.duration_s.tolist(),
    }


def pool_map(fn: Callable[[Any], Any], tasks: Sequence[Any], workers: int, *, desc: str, progress: bool) -> list[Any]:
    """``[fn(t) for t in tasks]`` on ``workers`` processes, in order, with a tqdm bar on stderr."""
    with ProcessPoolExecutor(workers) as ex:
        done = ex.map(fn, tasks, chunksize=4)  # small: the bar moves, and tasks are 0.05-0.2 s each
        return list(tqdm(done, total=len(tasks), desc=desc, disable=not progress, file=sys.stderr))


def summaries(
    base: Params, design: Mapping[str, Sequence[Any]] | pd.DataFrame, pairs: int, root: int, args: argparse.Namespace
) -> pd.DataFrame:
    """One summary row per replicate of every design row, paired on seeds (a sweep with seed_by=())."""
    df = sweep.run(base, design, pairs, root_seed=root, seed_by=(), workers=args.workers, progress=not args.quiet)
    return df.rename(columns={"replicate": "rep"})


def parity(
    no_fault: Params, pairs: int, root: int, args: argparse.Namespace
) -> tuple[list[dict[str, Any]], pd.DataFrame]:
    """(a): ACR and push_always over Baseline without a fault; also returns the runs for (b).

    Beside them, the priority ablation: push_always with ``robot_hold = 1``, so that no push
    moves a robot (the pusher holds its lane and waits until the way is free, or T_g) on the
    same seeds. What it keeps of push_always's gain comes from one robot holding while the other
    gets around (the Baseline's two robots both maneuver, and may both slide into the one free
    lane), not from robots moved by a push (docs/model.md, "No-fault parity").
    """
    df = summaries(no_fault, {"policy": ["baseline", "acr", "push_always", "oracle"]}, pairs, root, args)
    held = no_fault.with_overrides({"fault_physics.robot_hold": 1.0})
    ablation = summaries(held, {"policy": ["push_always"]}, pairs, root, args).assign(policy=HELD)
    df["scenario"] = ablation["scenario"] = "no_fault"
    both = pd.concat([df, ablation], ignore_index=True)
    pols = ("acr", "push_always", HELD)
    rows = [paired_ratio(both, ["scenario"], policy=pol, value=VALUE).iloc[0].to_dict() for pol in pols]
    return rows, df


def map_worth(frames: Iterable[pd.DataFrame]) -> list[dict[str, Any]]:
    """(b): ACR - push_always and oracle - push_always, per scenario, paired."""
    df = pd.concat(frames, ignore_index=True)
    out = []
    for pol in ("acr", "oracle"):
        out += paired_gain(df, ["scenario"], policy=pol, reference="push_always", value=VALUE).to_dict("records")
    return out


def artifacts(paper: Params, runs: int, root: int, args: argparse.Namespace) -> list[dict[str, Any]]:
    """(c) and (d): per policy, jumps and standstills over ``runs`` paper fault runs."""
    pols = list(REGISTRY)
    tasks = [(recording(paper.with_overrides({"policy": pol})), seed(root, r)) for pol in pols for r in range(runs)]
    res = pool_map(audit_run, tasks, args.workers, desc="jumps, standstills", progress=not args.quiet)
    bound = bound_s(paper)
    out = []
    for i, pol in enumerate(pols):
        mine = res[i * runs : (i + 1) * runs]
        longest = np.array([max(r["standstills"], default=0.0) for r in mine])
        out.append(
            {
                "policy": pol,
                "runs": runs,
                "jumps": sum(r["jumps"] for r in mine),
                "runs_with_jumps": sum(r["jumps"] > 0 for r in mine),
                "trajectory_jumps": sum(r["trajectory_jumps"] for r in mine),
                "standstills_over_bound": sum(sum(d > bound for d in r["standstills"]) for r in mine),
                "longest_standstill_s": float(longest.max()),
                "share_over_300s": float((longest > 300).mean()),
                "share_over_600s": float((longest > 600).mean()),
                "share_over_bound": float((longest > bound).mean()),
            }
        )
    return out


def push_sweep(paper: Params, pairs: int, root: int, args: argparse.Namespace) -> list[dict[str, Any]]:
    """(e): ACR / Baseline at 30 and 10 min over push_s, as set and with the success per second held."""
    fp = paper.fault_physics
    steps = [1.0, 2.0, 4.0]
    # the same chance per second of a push advancing: 1 - (1 - p)^(push_s / push_s0)
    held = [1.0 - (1.0 - fp.push_success) ** (s / fp.push_s) for s in steps]
    rows = [
        (rule, {"fault_physics.push_s": s, "fault_physics.push_success": q, "policy": pol})
        for rule, qs in (("as set", [fp.push_success] * 3), ("rate held", held))
        for s, q in zip(steps, qs, strict=True)
        for pol in ("baseline", "acr")
    ]
    df = summaries(paper, pd.DataFrame([r for _, r in rows]), pairs, root, args)
    df["rule"] = df.row.map(dict(enumerate(rule for rule, _ in rows)))
    out = []
    for value in ("pellets_at_30min", "pellets_at_10min"):
        r = paired_ratio(df, ["rule", "fault_physics.push_s"], policy="acr", value=value)
        out += r.assign(value=value).to_dict("records")
    return out


def fmt_ci(lo: float, hi: float) -> str:
    """``[lo, hi]`` with 3 significant digits."""
    return f"[{lo:.3g}, {hi:.3g}]"


def longest(s: float) -> str:
    """A longest standstill in seconds; stays under STANDSTILL_FLOOR_S are not kept."""
    return f"{s:.0f}" if s > 0 else f"< {STANDSTILL_FLOOR_S:g}"


def tables(fig: dict[str, Any]) -> dict[str, pd.DataFrame]:
    """Each part's figures as a table of printable cells, by title."""
    par = pd.DataFrame(fig["parity"])
    out = {
        "(a) no-fault parity (pellets at 30 min, Fieller 95%)": pd.DataFrame(
            {
                "policies": par.policy + " / baseline",
                "n": par.n,
                "ratio": par.ratio.map("{:.3f}".format),
                "95% CI": [fmt_ci(a, b) for a, b in zip(par.ci_low, par.ci_high, strict=True)],
            }
        )
    }
    mw = pd.DataFrame(fig["map_worth"])
    out["(b) the map's worth (pellets at 30 min, paired t 95%)"] = pd.DataFrame(
        {
            "scenario": mw.scenario,
            "difference": mw.policy + " - push_always",
            "n": mw.n,
            "mean": mw["diff"].map("{:+.2f}".format),
            "95% CI": [fmt_ci(a, b) for a, b in zip(mw.diff_lo, mw.diff_hi, strict=True)],
        }
    )
    art = pd.DataFrame(fig["artifacts"])
    art["longest_standstill_s"] = art.longest_standstill_s.map(longest)
    for c in ("share_over_300s", "share_over_600s", "share_over_bound"):
        art[c] = art[c].map("{:.0%}".format)
    out["(c, d) jumps and standstills (paper, fault)"] = art
    if fig["push_s"] is not None:
        ps = pd.DataFrame(fig["push_s"])
        out["(e) the push_s sweep (ACR / Baseline, Fieller 95%)"] = pd.DataFrame(
            {
                "push_success": ps.rule,
                "push_s": ps["fault_physics.push_s"].map("{:g}".format),
                "at": ps.value.str.removeprefix("pellets_at_"),
                "n": ps.n,
                "ratio": ps.ratio.map("{:.3f}".format),
                "95% CI": [fmt_ci(a, b) for a, b in zip(ps.ci_low, ps.ci_high, strict=True)],
            }
        )
    return out


def report(fig: dict[str, Any], p: Params) -> str:
    """The figures as compact markdown tables."""
    parts = [f"## {title}\n\n{markdown_table(df)}" for title, df in tables(fig).items()]
    parts.append(f"standstill bound T_g + wait_limit_s = {bound_s(p):g} s")
    if fig["push_s"] is None:
        parts.append("## (e) the push has no step (no fault_physics.push_s, or push_law = force): nothing to sweep")
    return "\n\n".join(parts)


def parse(argv: Sequence[str] | None) -> argparse.Namespace:
    """The options, checked (one line and exit 2 on a bad one)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=300, help="pairs for (a), (b), (e) (default 300)")
    ap.add_argument("--runs", type=int, default=100, help="fault runs per policy for (c), (d) (default 100)")
    ap.add_argument("--root-seed", type=int, default=16000)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="parameter override (repeatable)")
    ap.add_argument("--json", type=Path, default=None, metavar="OUT", help="also write every figure to OUT")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="a smoke run: 20 pairs, 10 runs per policy")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    args = ap.parse_args(argv)
    if args.quick:
        args.replicates, args.runs = 20, 10
    for name in ("replicates", "runs"):
        if getattr(args, name) < 2:
            fail(f"--{name} = {getattr(args, name)} must be >= 2 (an interval needs two pairs)")
    if not 1 <= args.workers <= max_workers():
        fail(f"--workers = {args.workers} must be in 1..{max_workers()} (4 per core)")
    try:
        check_seed(args.root_seed, "--root-seed")
        check_seed(args.root_seed + 3, "--root-seed + 3 (the last part's root)")
    except ValueError as e:
        fail(str(e))
    if args.json is not None and (args.json.is_dir() or not args.json.parent.is_dir()):
        fail(f"--json {str(args.json)!r}: give a file in an existing folder")
    return args


def main(argv: Sequence[str] | None = None) -> None:
    """Measure every figure, print the tables and write the JSON."""
    args = parse(argv)
    overrides = overrides_from(None, args.set)
    no_fault = make_params(load_scenario("no_fault"), overrides)
    paper = make_params(load_scenario("paper"), overrides)
    t0 = time.perf_counter()
    root = args.root_seed
    par, nf = parity(no_fault, args.replicates, root, args)
    pp = summaries(paper, {"policy": ["push_always", "acr", "oracle"]}, args.replicates, root + 1, args)
    fig: dict[str, Any] = {"parity": par, "map_worth": map_worth([nf, pp.assign(scenario="paper")])}
    fig["artifacts"] = artifacts(paper, args.runs, root + 2, args)
    fig["push_s"] = push_sweep(paper, args.replicates, root + 3, args) if attempt_pushes(paper) else None
    wall = time.perf_counter() - t0
    fig["run"] = {"replicates": args.replicates, "runs": args.runs, "root_seed": root, "overrides": overrides}
    fig["run"] |= {"workers": args.workers, "wall_s": round(wall, 1)}
    print(report(fig, paper))
    print(f"\n{args.replicates} pairs, {args.runs} fault runs per policy, root seed {root}, {wall:.0f} s wall")
    if args.json is not None:
        try:
            jsonio.write(args.json, fig)
        except OSError as e:  # the tables are printed already: nothing is lost
            fail(f"--json {str(args.json)!r}: {e.strerror or e}")


if __name__ == "__main__":
    main()
