"""Crowding: 2 to 12 active robots in the paper's tunnel, every policy, with and without the faulty robot.

    python studies/crowding.py                        # default, about 1-2 min on 2 cores
    python studies/crowding.py --robots 2,4 --replicates 3 --duration 600

Writes under data/results/crowding/: runs.parquet, means.csv (pellets per robot count, policy
and fault condition), gain.csv (paired gain over Baseline), summary.md (the ACR gain against the
number of robots, where adding a robot stops paying, whether map sharing helps),
crowding.png and provenance.json.

Seeds: configuration 2 i is robot count i with the faulty robot, 2 i + 1 the same count without
it; every policy of a configuration shares its seeds (see acr_des/study).
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
import pandas as pd

from acr_des import study
from acr_des.analysis import gains_over_baseline, mean_ci, paired_gain, peaks
from acr_des.plots import crowding

STUDY = "crowding"
POLICIES = ("baseline", "acr", "acr_share")
VALUE = "pellets_at_30min"


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = study.parser(__doc__)
    ap.add_argument("--robots", default="2,3,4,5,6,7,8,9,10,11,12", help="numbers of active robots")
    ap.add_argument("--policies", default=",".join(POLICIES), help="policies (baseline is always run)")
    ap.add_argument("--scenario", default="paper", help="scenario with the faulty robot")
    return study.parse(ap, argv, study=STUDY, replicates=20)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    ns = study.parse_ints(args.robots, "--robots")
    if any(n < 1 for n in ns):
        study.fail(f"--robots = {args.robots!r}: each must be >= 1")
    policies = study.parse_policies(args.policies)
    base = study.load_base(args)
    configs: list[tuple[dict[str, Any], dict[str, Any]]] = []
    for n in ns:
        configs.append(({"n_robots": n, "fault": "faulty robot"}, {"n_robots": n, "faults": list(base.faults)}))
        configs.append(({"n_robots": n, "fault": "no fault"}, {"n_robots": n, "faults": []}))
    rows, labels, seed_by = study.design(configs, policies)
    out = study.out_dir(args)
    df, _ = study.run(STUDY, base, rows, args, seed_by=seed_by)
    runs = study.summaries(df, labels)
    # largest swarms first, as the table has always been ordered
    runs = runs.iloc[np.argsort(-runs.n_robots.to_numpy(), kind="stable")].reset_index(drop=True)
    runs["pellets_per_robot"] = runs[VALUE] / runs.n_robots

    study.write_table(runs, out / "runs.parquet")
    means = mean_ci(runs, ["n_robots", "policy", "fault"], VALUE, sort=True)
    means["per_robot"] = means["mean"] / means.n_robots
    study.write_table(means, out / "means.csv")
    gain = gains_over_baseline(runs, ["n_robots", "fault"], policies)
    if len(gain):  # interval of the ratio from the paired-difference interval (mean_ref held fixed)
        gain["ratio_lo"] = (gain.mean_ref + gain.diff_lo) / gain.mean_ref
        gain["ratio_hi"] = (gain.mean_ref + gain.diff_hi) / gain.mean_ref
    study.write_table(gain, out / "gain.csv")
    fig = crowding(means, gain)
    fig.suptitle(f"Crowding in the {base.tunnel_length_cm:g} cm tunnel ({args.replicates} replicates per point)")
    study.save_figure(fig, out / "crowding.png")
    share = None
    if {"acr", "acr_share"} <= set(policies):
        share = paired_gain(runs, ["n_robots", "fault"], policy="acr_share", reference="acr")
        study.write_table(share, out / "share_vs_acr.csv")
    study.write_text(out / "summary.md", _summary(means, gain, share, args))
    study.write_provenance(
        out, STUDY, args, base, {"n_robots": ns, "policies": policies, "n_runs": len(runs)}, argv=argv
    )
    print(f"{STUDY}: {len(runs)} runs -> {out}")
    print(study.markdown_table(peaks(means)))
    cols = ["policy", "fault", "n_robots", "ratio", "diff_lo", "diff_hi", "verdict"]
    print(study.markdown_table(gain[cols]))
    return 0


def _summary(means: pd.DataFrame, gain: pd.DataFrame, share: pd.DataFrame | None, args: argparse.Namespace) -> str:
    lines = [
        "# Crowding",
        "",
        f"{args.replicates} replicates per point; "
        "all policies of a (robot count, fault) point share seeds, so gains are",
        "paired. The faulty robot is the scenario's (paper: perpendicular at mid-tunnel).",
        "",
        "## Where adding robots stops paying",
        "",
        "best_n: robot count with the highest mean; first_clear_drop_at: first count whose 95% interval lies",
        "wholly below the previous count's (one more robot clearly lowers the output).",
        "",
        study.markdown_table(peaks(means)),
        "",
        "## Gain over Baseline",
        "",
        study.markdown_table(gain.drop(columns=["p_value"])),
        "",
    ]
    for (pol, fault), g in gain.groupby(["policy", "fault"], sort=False):
        helps = g[g.verdict == "helps"].n_robots.tolist()
        hurts = g[g.verdict == "hurts"].n_robots.tolist()
        lines.append(f"- {pol}, {fault}: helps at n = {helps or 'none'}; hurts at n = {hurts or 'none'}.")
    if share is not None and len(share):
        cols = ["n_robots", "fault", "mean_ref", "mean_policy", "diff", "diff_lo", "diff_hi", "verdict"]
        lines += ["", "## Map sharing against plain ACR (paired; ref = acr)", "", study.markdown_table(share[cols]), ""]
        lines.append("acr_share vs acr: " + ", ".join(f"{v}: {n}" for v, n in share.verdict.value_counts().items()))
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())
