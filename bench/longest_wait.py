"""The longest continuous stay of a robot in one state, over many paper fault runs per policy.

A stay is a maximal stretch of a robot's timeline in one state (its position may change
meanwhile: a robot waiting for turning room backs up in ``turning``). Per run the figure is
the longest stay over its robots in the waiting states (going_to_dig, going_home, turning,
pushing); digging (an exponential work time), resting (T_r), at_home and faulty are left out.

    python bench/longest_wait.py                      # 500 runs per policy, defaults
    python bench/longest_wait.py --legacy             # the physics before issue 17 (no bound)
    python bench/longest_wait.py --runs 100 --set fault_physics.give_up_wait_s=120

It prints, per policy, the percentiles of the per-run longest stay, the counts of runs above
600 s and 1,500 s, and which state held the longest stays.
"""

from __future__ import annotations

import argparse
import ast
from collections import Counter
from collections.abc import Sequence

import numpy as np

from acr_des import load_scenario, run_replicate
from acr_des.engine.recorders import longest_stays
from acr_des.params import LEGACY_PHYSICS, Params

WAITING = ("going_to_dig", "going_home", "turning", "pushing")
POLICIES = ("baseline", "acr", "push_always", "push_fixed")


def run_longest(p: Params, seed: int) -> tuple[float, str]:
    """(longest stay in a waiting state, that state) of one replicate of ``p`` (with its timeline on)."""
    res = run_replicate(p.with_overrides({"record_timeline": True}), seed)
    tl = res.timeline
    assert tl is not None
    best = longest_stays(zip(tl["time_s"], tl["robot"], tl["state"], strict=True), p.duration_s)
    waits = {s: v for s, v in best.items() if s in WAITING}
    state = max(waits, key=waits.__getitem__)
    return waits[state], state


def summarize(values: Sequence[float], states: Sequence[str], cut_s: float) -> str:
    """One line: percentiles, counts above 600 s, 1,500 s and ``cut_s``, the states of the long stays."""
    v = np.asarray(values)
    q = np.percentile(v, [50, 90, 99, 100])
    long_states = Counter(s for s, x in zip(states, values, strict=True) if x > cut_s)
    return (
        f"p50 {q[0]:7.1f}  p90 {q[1]:7.1f}  p99 {q[2]:7.1f}  max {q[3]:7.1f}  "
        f">600 s {int((v > 600).sum()):4d}  >1500 s {int((v > 1500).sum()):4d}  "
        f">{cut_s:g} s {int((v > cut_s).sum()):4d}"
        f"  states>{cut_s:g}: {dict(long_states)}"
    )


def main(argv: list[str] | None = None) -> None:
    """Run the measurement and print one line per policy."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--legacy", action="store_true", help="the physics before issue 17 (LEGACY_PHYSICS)")
    ap.add_argument("--runs", type=int, default=500)
    ap.add_argument("--seed0", type=int, default=0)
    ap.add_argument("--policies", default=",".join(POLICIES))
    ap.add_argument("--set", action="append", default=[], help="override NAME=VALUE (a Python literal)")
    args = ap.parse_args(argv)
    base = load_scenario(args.scenario)
    overrides = {}
    for item in args.set:
        k, _, v = item.partition("=")
        try:
            overrides[k] = ast.literal_eval(v)
        except (ValueError, SyntaxError):
            overrides[k] = v
    base = base.with_overrides({**(LEGACY_PHYSICS if args.legacy else {}), **overrides})
    cut = base.give_up_s + 60.0
    print(f"scenario {args.scenario} {overrides or ''}, {args.runs} runs per policy, seeds {args.seed0}..")
    for pol in args.policies.split(","):
        p = base.with_overrides({"policy": pol})
        out = [run_longest(p, args.seed0 + i) for i in range(args.runs)]
        print(f"{pol:12s} " + summarize([o[0] for o in out], [o[1] for o in out], cut))


if __name__ == "__main__":
    main()
