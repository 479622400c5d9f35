"""How fast the swarm recovers when active robots fail mid-run, by policy, place, time and count.

    python studies/recovery.py                        # default design, under a minute on 2 cores
    python studies/recovery.py --replicates 4 --times 300 --k 1 --duration 900

Failures: from time ``at_s`` on, the first ``k`` active robots to hop with their centre inside
the zone fail there (stop in their lane, parallel). Zones: near home, mid-tunnel, near the face.
Recovery time is defined in acr_des/analysis/recovery.py (moving-window excavation rate back to
``--fraction`` of its pre-failure level, censored at the end of the run).

Writes under data/results/recovery/: runs.parquet (one row per replicate with its recovery
time), deposits.parquet, km.csv (Kaplan-Meier curves), logrank.csv, medians.csv, summary.md,
km_curves.png, rate_traces.png and provenance.json.

Seeds: configuration i is the i-th (zone, failure time, k) in that nesting order; every policy of
a configuration shares its seeds (see acr_des/study).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from acr_des import Fault, Params, study
from acr_des.analysis.recovery import kaplan_meier, logrank, moving_rate, recovery_times
from acr_des.plots import km_curves, rate_traces

STUDY = "recovery"
POLICIES = ("baseline", "acr", "acr_share")


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = study.parser(__doc__)
    ap.add_argument("--scenario", default="midrun_failure", help="base scenario (its faults are replaced)")
    ap.add_argument("--robots", type=int, default=None, help="active robots (default: the scenario's)")
    ap.add_argument("--times", default="300,600,900", help="earliest failure times (s, comma-separated)")
    ap.add_argument("--zones", default="0,100,200,300", help="zone edges along the tunnel (cm): home, mid, face")
    ap.add_argument("--k", default="1,2,3", help="numbers of robots that fail")
    ap.add_argument("--policies", default=",".join(POLICIES), help="policies to compare")
    ap.add_argument("--window", type=float, default=300.0, help="smoothing window of the rate (s)")
    ap.add_argument("--pre-window", type=float, default=300.0, help="window of the pre-failure level (s)")
    ap.add_argument("--fraction", type=float, default=0.8, help="share of the pre-failure level that is recovered")
    args = study.parse(ap, argv, study=STUDY, replicates=30)
    if not 0 < args.fraction <= 1:
        study.fail(f"--fraction = {args.fraction} must be in (0, 1]")
    if not (0 < args.window < math.inf and 0 < args.pre_window < math.inf):
        study.fail("--window and --pre-window must be finite and > 0 s")
    return args


ZONE_NAMES = ("home", "mid", "face")


def failure_runs(
    df: pd.DataFrame, labels: pd.DataFrame, deposits: pd.DataFrame, track: pd.DataFrame, base: Params
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(runs, deposits): one row per run (labels, failure times and place, end of run) and the long
    deposit table keyed by ``run`` (the replicate's position in the sweep, row by row)."""
    runs = study.summaries(
        df, labels, keys=("pellets_at_10min", "pellets_at_30min", "total_pellets", "acr_activations")
    )
    runs.insert(0, "run", np.arange(len(runs)))
    run_of = pd.Series(runs.run.to_numpy(), index=pd.MultiIndex.from_arrays([df.row, df.replicate]))
    # the faults present from the start come first in the track; the failures follow
    n_start = sum(1 for f in base.faults if f.present_at_start)
    failed = track[track.fault >= n_start].sort_values(["row", "replicate", "fault", "time_s"], kind="stable")
    g = failed.groupby(["row", "replicate", "fault"], sort=True)
    first, last = g.first().reset_index(), g.last().reset_index()
    per_run = first.groupby(["row", "replicate"]).agg(
        n_failed=("fault", "size"), failure_s=("time_s", "min"), last_failure_s=("time_s", "max")
    )
    earliest = first.sort_values("time_s", kind="stable").groupby(["row", "replicate"]).x_cm.first()
    exited = (last.lanes == 0).groupby([last.row, last.replicate]).sum()
    key = pd.MultiIndex.from_arrays([df.row, df.replicate])
    runs["n_failed"] = per_run.n_failed.reindex(key).fillna(0).astype(int).to_numpy()
    runs["failure_s"] = per_run.failure_s.reindex(key).to_numpy(float)
    runs["last_failure_s"] = per_run.last_failure_s.reindex(key).to_numpy(float)
    runs["failure_x_cm"] = earliest.reindex(key).to_numpy(float)
    runs["failed_exited"] = exited.reindex(key).fillna(0).astype(int).to_numpy()
    runs["end_s"] = df.duration_s.to_numpy(float)
    dep = deposits.sort_values(["row", "replicate", "time_s"], kind="stable")
    long = pd.DataFrame(
        {
            "run": run_of.reindex(pd.MultiIndex.from_arrays([dep.row, dep.replicate])).to_numpy(),
            "time_s": dep.time_s.to_numpy(float),
            "pellets": dep.pellets.to_numpy(float),
        }
    )
    return runs, long.reset_index(drop=True)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    times = study.parse_floats(args.times, "--times")
    edges = study.parse_floats(args.zones, "--zones")
    ks = study.parse_ints(args.k, "--k")
    policies = study.parse_policies(args.policies, with_baseline=False)
    if len(edges) < 2 or edges != sorted(edges) or len(set(edges)) < len(edges):
        study.fail(f"--zones = {args.zones!r} must be at least two increasing edges")
    overrides: dict[str, Any] = {"faults": [], "policy": policies[0] if policies else "x"}
    if args.robots is not None:
        overrides["n_robots"] = args.robots
    base = study.load_base(args, overrides)
    if edges[0] < 0 or edges[-1] > base.tunnel_length_cm:
        study.fail(f"--zones = {args.zones!r}: edges must lie in [0, tunnel_length_cm = {base.tunnel_length_cm:g}] cm")
    if any(k < 1 or k > base.n_robots for k in ks):
        study.fail(f"--k = {args.k!r}: each must be 1 to n_robots = {base.n_robots}")
    if any(not 0 <= t < base.duration_s for t in times):
        study.fail(f"--times = {args.times!r}: each must be in [0, duration = {base.duration_s:g}) s")
    names = [ZONE_NAMES[i] if len(edges) == 4 else f"{edges[i]:g}-{edges[i + 1]:g}" for i in range(len(edges) - 1)]
    zones = list(zip(names, edges[:-1], edges[1:], strict=True))

    configs = []
    for zname, lo, hi in zones:
        for at in times:
            for k in ks:
                meta = {"zone": zname, "zone_lo_cm": lo, "zone_hi_cm": hi, "at_s": at, "k": k}
                # from at_s on, the first k robots to hop with their centre in [lo, hi) fail there
                zone = Fault(at_s=at, x_range_cm=(lo, hi + (1e-9 if hi == edges[-1] else 0.0)))
                configs.append((meta, {"faults": [*base.faults, *([zone] * k)]}))
    rows, labels, seed_by = study.design(configs, policies)
    out = study.out_dir(args)
    df, tabs = study.run(STUDY, base, rows, args, seed_by=seed_by, tables=("deposits", "fault_track"))
    runs, deposits = failure_runs(df, labels, tabs["deposits"], tabs["fault_track"], base)
    rec = recovery_times(deposits, runs, window_s=args.window, pre_window_s=args.pre_window, fraction=args.fraction)
    rec["incomplete"] = rec.n_failed < rec.k

    study.write_table(rec, out / "runs.parquet")
    study.write_table(deposits, out / "deposits.parquet")
    km = kaplan_meier(rec, ["k", "zone", "policy"])
    study.write_table(km, out / "km.csv")
    lr = logrank(rec, "policy", strata=["k", "zone"])
    lr_pairs = pd.concat(
        [
            logrank(rec[rec.policy.isin(["baseline", p])], "policy", strata=["k", "zone"]).assign(pair=f"baseline-{p}")
            for p in policies
            if p != "baseline" and "baseline" in policies
        ]
        or [pd.DataFrame()],
        ignore_index=True,
    )
    lr_all = pd.concat([lr.assign(pair="all"), lr_pairs], ignore_index=True)
    study.write_table(lr_all, out / "logrank.csv")
    medians = _medians(rec)
    study.write_table(medians, out / "medians.csv")

    study.save_figure(_km_figure(km, names, policies, args, args.replicates * len(times)), out / "km_curves.png")
    t_mid = times[len(times) // 2]
    sel = rec[(rec.k == ks[0]) & (rec.at_s == t_mid)]
    rates = moving_rate(deposits[deposits.run.isin(sel.run)], window_s=args.window, t_end=base.duration_s)
    rates = rates.merge(sel[["run", "zone", "policy"]], on="run")
    mean_rates = rates.groupby(["zone", "policy", "time_s"], sort=False).rate_min.mean().reset_index()
    fig = rate_traces(mean_rates, facet="zone", failure_s=t_mid)
    fig.suptitle(f"Mean {args.window:g}-s excavation rate, {ks[0]} robot(s) failing from t = {t_mid:g} s", fontsize=10)
    study.save_figure(fig, out / "rate_traces.png")

    study.write_text(out / "summary.md", _summary(rec, medians, lr_all, args))
    study.write_provenance(
        out,
        STUDY,
        args,
        base,
        argv=argv,
        details={
            "zones_cm": zones,
            "failure_times_s": times,
            "k": ks,
            "policies": policies,
            "recovery": {"window_s": args.window, "pre_window_s": args.pre_window, "fraction": args.fraction},
            "failure_rule": "from at_s, the first k active robots to hop with their centre in the zone fail there",
            "n_runs": len(rec),
        },
    )
    print(f"{STUDY}: {len(rec)} runs -> {out}")
    print(study.markdown_table(medians))
    print(study.markdown_table(lr_all[lr_all.pair != "all"][["pair", "k", "zone", "n", "statistic", "p_value"]]))
    return 0


def _km_figure(km: pd.DataFrame, zones: list[str], policies: list[str], args: argparse.Namespace, runs: int) -> Figure:
    fig = km_curves(
        km, group="policy", row="k", col="zone", order={"zone": zones, "policy": policies},
        facet_names={"k": "k = {} failing", "zone": "zone " + "{}"},
        n_note="k = robots that fail in the zone; n = runs behind each curve, in the legend's order: of the "
        f"{runs} per policy (all failure times), those with nothing deposited just before the failure are left out",
    )  # fmt: skip
    fig.suptitle(
        f"Recovery: rate over {args.window:g} s back to {args.fraction:.0%} of the {args.pre_window:g} s\n"
        "before the first failure (Kaplan-Meier, 95% CI)",
        fontsize=10,
    )
    return fig


def _medians(rec: pd.DataFrame) -> pd.DataFrame:
    """Per (k, zone, policy): runs, defined runs, share recovered, KM median (s), pellets, faults pushed out."""
    km = kaplan_meier(rec, ["k", "zone", "policy"])
    med = km.groupby(["k", "zone", "policy"], sort=False).median_s.first()
    g = rec.groupby(["k", "zone", "policy"], sort=False)
    out = g.agg(
        runs=("run", "size"),
        defined=("defined", "sum"),
        incomplete=("incomplete", "sum"),
        failure_x_cm=("failure_x_cm", "mean"),
        pellets=("pellets_at_30min", "mean"),
        failed_pushed_out=("failed_exited", "mean"),
    )
    out["recovered_share"] = g.apply(lambda d: d.loc[d.defined, "recovered"].mean(), include_groups=False)
    out["km_median_s"] = med
    return out.reset_index()


def _summary(rec: pd.DataFrame, medians: pd.DataFrame, lr: pd.DataFrame, args: argparse.Namespace) -> str:
    lines = [
        "# Recovery from mid-run failures",
        "",
        "**Recovery time** (acr_des/analysis/recovery.py): from the first failure at t_f, the earliest start "
        "s >= t_f of a",
        f"{args.window:g}-s window whose deposits reach {args.fraction:.0%} of the rate over the {args.pre_window:g} s",
        "before t_f; recovery time = s - t_f. Censored at the last window that fits in the run if never reached.",
        "Runs with nothing deposited in the pre-failure window, or where no failure struck, are left out.",
        "",
        "Failures: from at_s on, the first k active robots to hop with their centre inside the zone fail there",
        f"(zones {args.zones} cm). 'incomplete' counts runs where fewer than k robots failed before the end",
        "(robots that stop entering the tunnel never reach the zone). Curves and tests pool the failure times.",
        "",
        "## Medians and recovery shares",
        "",
        study.markdown_table(medians),
        "",
        "## Log-rank tests (per k and zone; 'all' compares every policy at once)",
        "",
        study.markdown_table(lr),
        "",
    ]
    pairs = lr[lr.pair != "all"]
    sig = pairs[pairs.p_value < 0.05]
    lines.append(
        f"{len(sig)} of {len(pairs)} pairwise tests reject equal recovery distributions at 5% (no multiplicity "
        "correction)."
    )
    for r in sig.itertuples(index=False):
        m = medians[(medians.k == r.k) & (medians.zone == r.zone)].set_index("policy").km_median_s
        lines.append(f"- {r.pair}, k = {r.k}, zone {r.zone}: p = {r.p_value:.3g}; KM medians (s) {m.to_dict()}")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())
