"""Why the pushing policies are slow early: paired ratios over the Baseline, and loaded robots' pushing time.

    python studies/early_phase.py [--replicates N] [--seed S] [--out DIR] [--workers W] [--quiet] [--resume]

The paper's scenario with and without its faulty robot, on fresh seeds (root seed 404, used by
nothing else), every policy of a configuration under the same seeds (paired). For each policy:
its pellets over the Baseline's by 3, 5 and 10 minutes (paired bootstrap interval), and the
time its robots spent pushing while loaded, between the end of the dig that loaded them and
the deposit, split by what they pushed (acr_des/analysis/pushing.py). Policies: baseline, acr,
push_always, push_fixed and, when the registry has them, oracle (pushes only the true body) and
the map variant acr_trips.

Writes ratios.csv, pushing.csv, early_phase.md and provenance.json under data/results/early_phase/.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import numpy as np
import pandas as pd

from acr_des import study
from acr_des.analysis.intervals import ratio_interval, t_interval
from acr_des.analysis.pushing import TARGETS, loaded_pushing
from acr_des.policies import REGISTRY

STUDY = "early_phase"
ROOT_SEED = 404
TIMES_S = (180.0, 300.0, 600.0)
POLICIES = ("baseline", "acr", "push_always", "push_fixed", "oracle", "acr_trips")
N_BOOT = 2000


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = study.parser(__doc__)
    return study.parse(ap, argv, study=STUDY, replicates=200, seed=ROOT_SEED, min_replicates=2)


def ratios(df: pd.DataFrame, dep: pd.DataFrame, policies: list[str], rng: np.random.Generator) -> pd.DataFrame:
    """Policy / Baseline pellets by each of TIMES_S, paired by seed, per configuration."""
    rows = []
    for cfg, runs in df.groupby("config_name", sort=False):
        for pol in policies:
            if pol == "baseline":
                continue
            for t in TIMES_S:
                got = {}
                for p in (pol, "baseline"):
                    reps = np.sort(runs[runs.policy == p].replicate.to_numpy())
                    d = dep[(dep.config_name == cfg) & (dep.policy == p) & (dep.time_s <= t)]
                    got[p] = d.groupby("replicate").pellets.sum().reindex(reps, fill_value=0).to_numpy(float)
                r, lo, hi = ratio_interval(got[pol], got["baseline"], rng, N_BOOT)
                rows.append(
                    {
                        "config": cfg,
                        "policy": pol,
                        "time_min": t / 60,
                        "policy_pellets": got[pol].mean(),
                        "baseline_pellets": got["baseline"].mean(),
                        "ratio": r,
                        "ci_low": lo,
                        "ci_high": hi,
                    }
                )
    return pd.DataFrame(rows)


def pushing_summary(legs: pd.DataFrame, df: pd.DataFrame) -> pd.DataFrame:
    """Per configuration and policy: loaded legs, their mean length and pushing time (t intervals over runs)."""
    rows = []
    for (cfg, pol), runs in df.groupby(["config_name", "policy"], sort=False):
        g = legs[(legs.config_name == cfg) & (legs.policy == pol)]
        first = g.sort_values("deposit_s").groupby("replicate").first()
        per_run = g.groupby("replicate")[["pushing_s", *(f"pushing_{x}_s" for x in TARGETS)]].sum()
        per_run = per_run.reindex(runs.replicate.to_numpy(), fill_value=0.0)
        m, lo, hi = t_interval(first.pushing_s.to_numpy(float))
        rows.append(
            {
                "config": cfg,
                "policy": pol,
                "deposits_per_run": len(g) / max(len(runs), 1),
                "mean_leg_s": g.leg_s.mean(),
                "mean_pushing_s": g.pushing_s.mean(),
                "share_legs_pushing": float((g.pushing_s > 0).mean()) if len(g) else np.nan,
                "max_pushing_s": g.pushing_s.max() if len(g) else np.nan,
                "first_deposit_pushing_s": m,
                "first_deposit_pushing_lo": lo,
                "first_deposit_pushing_hi": hi,
                "first_deposit_s": first.deposit_s.mean() if len(first) else np.nan,
                **{f"run_pushing_{x}_s": per_run[f"pushing_{x}_s"].mean() for x in TARGETS},
            }
        )
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    policies = [p for p in POLICIES if p in REGISTRY]
    base = study.load_base(args, {"record_timeline": True}, scenario="paper")
    body: list[dict[str, float]] = [{"x_cm": 150.0, "theta_deg": 90.0}]  # the paper's
    configs: list[tuple[dict[str, Any], dict[str, Any]]] = [
        ({"config_name": "fault"}, {"faults": body}),
        ({"config_name": "no_fault"}, {"faults": []}),
    ]
    rows, labels, seed_by = study.design(configs, policies)
    out = study.out_dir(args)
    t0 = time.perf_counter()
    df, tabs = study.run(STUDY, base, rows, args, seed_by=seed_by, tables=("deposits", "timeline", "contacts"))
    lab = labels.iloc[df.row.to_numpy()].reset_index(drop=True)
    df = df.assign(config_name=lab.config_name.to_numpy())

    def label(t: pd.DataFrame) -> pd.DataFrame:
        return t.assign(
            config_name=labels.config_name.iloc[t.row.to_numpy()].to_numpy(),
            policy=rows.policy.iloc[t.row.to_numpy()].to_numpy(),
        )

    dep, tl, ct = (label(tabs[k]) for k in ("deposits", "timeline", "contacts"))
    keys = ("config_name", "policy", "replicate")
    legs = loaded_pushing(tl, dep, ct, keys=keys)
    rat = ratios(df, dep, policies, np.random.default_rng(args.seed))
    push = pushing_summary(legs, df)
    study.write_table(rat, out / "ratios.csv")
    study.write_table(push, out / "pushing.csv")
    oracle = (
        "" if "oracle" in policies else "\nThe `oracle` policy is not in this model yet: its measurement is pending.\n"
    )
    text = (
        f"# The early phase: ratios over the Baseline, and loaded robots' pushing time\n\n"
        f"{args.replicates} replicates per configuration and policy, root seed {args.seed}, paired by seed "
        f"(`python studies/early_phase.py`).\n{oracle}\n## Pellets over the Baseline's (paired bootstrap, 95 %)\n\n"
        + study.markdown_table(rat.round(3))
        + "\n\n## Time loaded robots spend pushing before they deposit (s)\n\n"
        + study.markdown_table(push.round(2))
        + "\n"
    )
    study.write_text(out / "early_phase.md", text)
    details = {"replicates": args.replicates, "policies": policies, "times_s": list(TIMES_S)}
    details["wall_s"] = round(time.perf_counter() - t0, 1)
    study.write_provenance(
        out, STUDY, args, base, details, argv=argv, seed_rule="every policy of a configuration shares its seeds"
    )
    if not args.quiet:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
