"""Scaling: crowding in one tunnel, swarm size on a site of many tunnels, and failures at a rate.

    python studies/scaling.py --workers 2                  # all three parts (about 45 min on 2 cores)
    python studies/scaling.py --part crowding,failures     # some parts (repeatable or a comma list)
    python studies/scaling.py --part size --max-n 1000     # stop at a smaller swarm

Three parts, each with a figure, 95% intervals and a section of summary.md. Every number is a
prediction of the model: nothing here is fitted.

1. crowding: the paper's 300 cm tunnel with 1 to 12 active robots, Baseline, ACR and the two push
   ablations, with the paper's faulty robot (perpendicular at mid-tunnel) and without it. n_robots
   counts the *active* robots: the faulty robot comes on top (the paper's scenario is 3 active + 1
   faulty). Output = pellets at 30 min, total and per robot. Where clogging begins, by rules fixed
   here before any data were seen: on the total, ``best_n`` (the count with the highest mean) and
   ``first_clear_drop_at`` (the first count whose 95% interval lies wholly below the previous
   count's, :func:`acr_des.analysis.peaks`); on the per-robot output, ``per_robot_best_n`` and
   ``per_robot_clear_drop_at`` (the first larger count whose interval lies wholly below the best
   count's, :func:`acr_des.analysis.levels.clear_drop_after_best`). Cost: about 1 core-minute
   (1,920 replicates; 1.1 min on one worker, measured).
2. size: N in {3, 30, 300, 1000, 3000, 10000} robots at a constant 3 robots per tunnel
   (tunnels = round(N / 3): 1, 10, 100, 333, 1000 and 3333 tunnels, so 10,000 robots dig 3,333
   tunnels), the ``swarm`` scenario's rules otherwise (learned tunnel choice, 0.3 failures per hour
   of trip time, 300 cm tunnels, 30 min), Baseline and ACR. Output = pellets per robot-minute over
   the run. Test: per-robot throughput at each N against the reference N (3000, the largest size with
   5 replicates; with ``--max-n`` below it, the largest N run), difference of means with Welch's 95%
   interval. Replicates by cost: ``--replicates`` for N <= 300, at most 5 for N <= 3000, at most 3
   above. Cost: about 47 core-minutes, 24 min on two workers (measured): six 10,000-robot replicates
   of about 4 min each are half of it; 3000 robots take about 1 min, 1000 robots about 30 s per
   replicate (two running at once on a shared 2-core machine).
3. failures: 1000 robots in 333 tunnels (3 per tunnel), failure_rate_per_h in {0, 0.5, 1, 2, 4, 8}
   (8 per hour breaks about three robots in four within the 30 min; the table gives the share that
   failed, n_faults / n_robots), Baseline, ACR and the two push ablations, 5 replicates. Output =
   pellets at 30 min and its loss against no failures, paired on the replicate (ratio with Fieller's
   paired interval, and the paired difference), and cumulative pellets over time per rate (from the
   runs' deposits). Cost: about 18 core-minutes (120 replicates of about 9 s; 18.4 min on one worker,
   measured: robots that break stop moving, so the higher rates cost less).

Seeds (``SeedSequence(root_seed, spawn_key=(group, rep))``; see acr_des/sweep/plan.py):
- crowding, runs/crowding: group = configuration (robot count, fault), numbered in the order
  n = 1 with the faulty robot, n = 1 without, n = 2 with, ...; all policies of a configuration share it.
- size, runs/size_n<N>: one sweep per N, group 0: Baseline and ACR share the seed of replicate rep.
  Different N reuse the spawn keys but run different models whose draws interleave differently from
  the first event on; they are compared as independent samples (Welch), never paired.
- failures, runs/failures: group 0 for every rate and policy (``seed_by=()``): replicate rep runs
  under the same seed at every rate and under every policy, so the loss is paired on rep.

Writes to data/results/scaling/ (or --out): summary.md (a section per part; a part not run keeps its
section), crowding_runs.csv, crowding_means.csv, crowding_onset.csv, crowding.png; size_runs.csv,
size_means.csv, size.png; failures_runs.csv, failures_means.csv, failures_loss.csv,
failures_gain.csv (each policy against Baseline per rate), failures_over_time.csv (means) and
failures_curves.csv (per replicate), failures.png,
failures_over_time.png; provenance.json. Raw sweeps go to runs/ and wall times to timing/
(neither committed). Every figure is drawn from the tables its part wrote, so ``--replot`` (with
``--part`` as usual) redraws it from those tables alone, with the same code, and runs nothing.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from acr_des import Params, study
from acr_des.analysis import gains_over_baseline, group_means, mean_ci, peaks
from acr_des.analysis.levels import clear_drop_after_best, paired_against, welch_against
from acr_des.plots import scaling as plots
from acr_des.study import fail

STUDY = "scaling"
PARTS = ("crowding", "size", "failures")
POLICIES = ("baseline", "acr", "push_always", "push_fixed")
SIZE_POLICIES = ("baseline", "acr")
ROBOTS = "1,2,3,4,5,6,7,8,9,10,11,12"
SIZES = "3,30,300,1000,3000,10000"
RATES = "0,0.5,1,2,4,8"
PER_TUNNEL = 3  # robots per tunnel in the size and failures parts
REFERENCE_N = 3000
VALUE = "pellets_at_30min"
# wall seconds of one 30-min replicate (swarm rules, 3 robots per tunnel, 0.3 failures per hour), for the
# printed estimate only: the size part's means with two workers on a shared 2-core machine
COST_S = {3: 0.06, 30: 0.65, 300: 9.5, 1000: 32.0, 3000: 62.0, 10000: 243.0}
CROWDING_COST_S = 0.035
# the failures part's replicates cost less (broken robots stop moving): 1098 core-s for its 120 replicates
# of 1000 robots, about 0.29 of COST_S[1000] each
FAILURES_COST_FACTOR = 0.29


def size_replicates(n: int, replicates: int) -> int:
    """Replicates at swarm size ``n``: all of them up to 300 robots, at most 5 up to 3000, at most 3 above."""
    return replicates if n <= 300 else min(replicates, 5) if n <= 3000 else min(replicates, 3)


def tunnels_for(n: int) -> int:
    """Tunnels for ``n`` robots at 3 per tunnel: round(n / 3) (n / 3 is never a half, so no tie)."""
    return round(n / PER_TUNNEL)


def reference_n(sizes: Sequence[int]) -> int:
    """The size the others are compared with: 3000 if run, else the largest size run up to 3000, else
    the smallest size run."""
    below = [n for n in sizes if n <= REFERENCE_N]
    return max(below) if below else min(sizes)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = study.parser(__doc__)
    ap.add_argument("--part", action="append", default=None, help="crowding | size | failures (default: all)")
    ap.add_argument("--robots", default=ROBOTS, help="crowding: active robots in the one tunnel")
    ap.add_argument("--sizes", default=SIZES, help="size: swarm sizes N (tunnels = round(N/3))")
    ap.add_argument("--max-n", type=int, default=None, help="size: run only N <= MAX_N (default: all sizes)")
    ap.add_argument("--rates", default=RATES, help="failures: failure_rate_per_h values (0 is the reference)")
    ap.add_argument("--failure-robots", type=int, default=1000, help="failures: robots (tunnels = round(N/3))")
    ap.add_argument("--failure-replicates", type=int, default=5, help="failures: replicates per rate and policy")
    study.add_replot(ap)
    study.add_common(ap, study=STUDY, replicates=20)
    a = ap.parse_args(argv)
    study.check_common(a, min_replicates=2)  # intervals need a spread
    parts = [p.strip() for v in (a.part or [",".join(PARTS)]) for p in v.split(",") if p.strip()]
    bad = [p for p in parts if p not in PARTS]
    if bad or not parts:
        fail(f"--part {bad[0] if bad else ''!r} is unknown: allowed {', '.join(PARTS)}")
    a.parts = [p for p in PARTS if p in parts]
    a.robots_list = study.parse_ints(a.robots, "--robots")
    if any(n < 1 for n in a.robots_list):
        fail(f"--robots = {a.robots!r}: each must be >= 1")
    sizes = study.parse_ints(a.sizes, "--sizes")
    if any(n < 2 for n in sizes):
        fail(f"--sizes = {a.sizes!r}: each must be >= 2 (round(N/3) >= 1 tunnel)")
    if a.max_n is not None:
        sizes = [n for n in sizes if n <= a.max_n]
        if not sizes:
            fail(f"--max-n = {a.max_n} leaves no size of --sizes {a.sizes!r}")
    a.sizes_list = sorted(sizes)
    a.rates_list = sorted(study.parse_floats(a.rates, "--rates", lo=0.0))
    if 0.0 not in a.rates_list or len(a.rates_list) < 2:
        fail(f"--rates = {a.rates!r} must hold 0 (the reference) and at least one rate > 0")
    if a.failure_robots < 2:
        fail(f"--failure-robots = {a.failure_robots} must be >= 2 (round(N/3) >= 1 tunnel)")
    if a.failure_replicates < 2:
        fail(f"--failure-replicates = {a.failure_replicates} must be >= 2")
    return a


def _cost_s(n: int) -> float:
    """Expected wall seconds of one 30-min replicate of ``n`` robots: COST_S interpolated on log-log axes,
    proportional to ``n`` beyond its ends."""
    ns = sorted(COST_S)
    lo, hi = ns[0], ns[-1]
    if n <= lo or n >= hi:
        edge = lo if n <= lo else hi
        return COST_S[edge] * n / edge
    xs, ys = np.log(np.array(ns, float)), np.log(np.array([COST_S[k] for k in ns]))
    return float(np.exp(np.interp(math.log(n), xs, ys)))


def expected_cost_s(a: argparse.Namespace) -> dict[str, float]:
    """Expected core-seconds of each selected part (before the engine work; printed, never tested)."""
    scale = (a.duration or 1800.0) / 1800.0
    cost: dict[str, float] = {}
    if "crowding" in a.parts:
        cost["crowding"] = CROWDING_COST_S * len(a.robots_list) * 2 * len(POLICIES) * a.replicates * scale
    if "size" in a.parts:
        cost["size"] = sum(
            _cost_s(n) * len(SIZE_POLICIES) * size_replicates(n, a.replicates) * scale for n in a.sizes_list
        )
    if "failures" in a.parts:
        per = FAILURES_COST_FACTOR * _cost_s(a.failure_robots) * scale
        cost["failures"] = per * len(a.rates_list) * len(POLICIES) * a.failure_replicates
    return cost


def _core_s(df: pd.DataFrame) -> float:
    """Summed wall seconds of a part's replicates, as the sweeps recorded them when they ran (a resumed
    study reads them back): its cost in core-seconds, for provenance.json only."""
    return round(float(df.wall_s.sum()), 1)


def _timing(out: Path, name: str, frame: pd.DataFrame) -> None:
    (out / "timing").mkdir(exist_ok=True)
    study.write_table(frame, out / "timing" / f"{name}.csv")


# --- crowding --------------------------------------------------------------------------------------


def crowding_part(a: argparse.Namespace, out: Path) -> tuple[str, dict[str, Any]]:
    base = study.load_base(a, scenario="paper")
    configs: list[tuple[dict[str, Any], dict[str, Any]]] = []
    for n in a.robots_list:
        configs.append(({"n_robots": n, "fault": "faulty robot"}, {"n_robots": n, "faults": list(base.faults)}))
        configs.append(({"n_robots": n, "fault": "no fault"}, {"n_robots": n, "faults": []}))
    rows, labels, seed_by = study.design(configs, POLICIES)
    df, _ = study.run("crowding", base, rows, a, seed_by=seed_by)
    keys = ["pellets_at_10min", VALUE, "total_pellets", "n_faults", "fault_exited", "blocked_fraction_active"]
    runs = study.summaries(df, labels, keys)
    runs["per_robot"] = runs[VALUE] / runs.n_robots
    runs = runs.sort_values(["fault", "policy", "n_robots", "rep"], kind="stable").reset_index(drop=True)
    tot = mean_ci(runs, ["fault", "policy", "n_robots"], VALUE, sort=True)
    per = mean_ci(runs, ["fault", "policy", "n_robots"], "per_robot", sort=True)
    means = tot.merge(
        per.rename(columns={"mean": "per_robot_mean", "sd": "per_robot_sd", "ci": "per_robot_ci"}).drop(columns="n"),
        on=["fault", "policy", "n_robots"],
    )
    onset = peaks(means, by=("policy", "fault"))
    per_onset = clear_drop_after_best(means, ["policy", "fault"], value="per_robot_mean", ci="per_robot_ci")
    onset = onset.merge(
        per_onset.rename(
            columns={
                "best_n": "per_robot_best_n",
                "best_mean": "per_robot_best",
                "clear_drop_at": "per_robot_clear_drop_at",
            }
        ),
        on=["policy", "fault"],
    )
    order = {p: i for i, p in enumerate(POLICIES)}
    onset = onset.sort_values(
        ["fault", "policy"], key=lambda c: c.map(order) if c.name == "policy" else c, kind="stable"
    )
    onset = onset.reset_index(drop=True)
    study.write_table(runs, out / "crowding_runs.csv")
    study.write_table(means, out / "crowding_means.csv")
    study.write_table(onset, out / "crowding_onset.csv")
    draw_figures(out, "crowding")
    _timing(out, "crowding_wall", df[["row", "replicate", "policy", "n_robots", "wall_s"]])
    text = _crowding_md(means, onset, a, base)
    return text, {"robots": a.robots_list, "policies": list(POLICIES), "n_runs": len(runs),
                  "replicate_wall_s": _core_s(df), "base": base.to_dict()}  # fmt: skip


def _crowding_md(means: pd.DataFrame, onset: pd.DataFrame, a: argparse.Namespace, base: Params) -> str:
    wide = means.assign(
        total=[f"{m:.1f} ± {c:.1f}" for m, c in zip(means["mean"], means["ci"], strict=True)],
        per_robot=[f"{m:.2f} ± {c:.2f}" for m, c in zip(means.per_robot_mean, means.per_robot_ci, strict=True)],
    )
    lines = [
        "## 1. Crowding in one tunnel",
        "",
        f"The paper's {base.tunnel_length_cm:g} cm tunnel, {_minutes(base)} min, {a.replicates} replicates per point; "
        "n_robots counts the active robots, the faulty robot (perpendicular at mid-tunnel) comes on top. "
        "Every policy of a (n_robots, fault) point runs under the same seeds. Pellets by 30 min (by the end "
        "of a shorter run), mean ± 95% t half-width. A prediction: nothing is fitted.",
        "",
        "Where clogging begins (rules fixed in studies/scaling.py before the data): best_n = robot count with the "
        "highest mean total; first_clear_drop_at = first count whose interval lies wholly below the previous "
        "count's; per_robot_best_n / per_robot_clear_drop_at = the same for the per-robot output, the drop "
        "measured against the best count's interval.",
        "",
        study.markdown_table(onset),
        "",
    ]
    for fault in ("faulty robot", "no fault"):
        w = wide[wide.fault == fault]
        if w.empty:
            continue
        for col, what in (("total", "total pellets"), ("per_robot", "pellets per robot")):
            t = w.pivot(index="n_robots", columns="policy", values=col)[[p for p in POLICIES if p in set(w.policy)]]
            lines += [f"{what}, {fault}:", "", study.markdown_table(t.reset_index()), ""]
    return "\n".join(lines)


# --- size ------------------------------------------------------------------------------------------


def size_part(a: argparse.Namespace, out: Path) -> tuple[str, dict[str, Any]]:
    base = study.load_base(a, scenario="swarm")
    frames, walls, seeds = [], [], {}
    for n in a.sizes_list:
        reps = size_replicates(n, a.replicates)
        configs = [({"n_robots": n, "tunnels": tunnels_for(n)}, {"n_robots": n, "tunnels": tunnels_for(n)})]
        rows, labels, seed_by = study.design(configs, SIZE_POLICIES)
        df, _ = study.run(f"size_n{n}", base, rows, a, seed_by=seed_by, replicates=reps)
        keys = ["total_pellets", VALUE, "n_faults", "tunnels_with_pellets", "blocked_fraction_active", "n_events"]
        runs = study.summaries(df, labels, keys).drop(columns="config")
        runs.insert(2, "replicates", reps)
        frames.append(runs)
        walls.append(df[["policy", "replicate", "wall_s", "n_events"]].assign(n_robots=n))
        seeds[str(n)] = {"sweep": f"runs/size_n{n}", "replicates": reps, "spawn_key": "(0, rep)"}
    runs = pd.concat(frames, ignore_index=True)
    minutes = base.duration_s / 60.0
    runs["per_robot_min"] = runs.total_pellets / (runs.n_robots * minutes)
    runs["share_failed"] = runs.n_faults / runs.n_robots
    ref = reference_n(a.sizes_list)
    means = welch_against(runs, ["policy"], "n_robots", "per_robot_min", ref)
    means.insert(2, "tunnels", [tunnels_for(int(n)) for n in means.n_robots])
    fails = runs.groupby(["policy", "n_robots"], as_index=False).share_failed.mean()
    means = means.merge(fails, on=["policy", "n_robots"], how="left")
    study.write_table(runs, out / "size_runs.csv")
    study.write_table(means, out / "size_means.csv")
    draw_figures(out, "size")
    wall = pd.concat(walls, ignore_index=True)
    per_n = wall.groupby(["n_robots", "policy"]).agg(
        wall_s=("wall_s", "mean"), n=("wall_s", "size"), n_events=("n_events", "mean")
    )
    _timing(out, "size_wall", per_n.reset_index())
    text = _size_md(means, a, base, ref)
    return text, {"sizes": a.sizes_list, "reference_n": ref, "policies": list(SIZE_POLICIES), "seeds": seeds,
                  "n_runs": len(runs), "replicate_wall_s": _core_s(wall), "base": base.to_dict()}  # fmt: skip


def _size_md(means: pd.DataFrame, a: argparse.Namespace, base: Params, ref: int) -> str:
    t = means.assign(
        per_robot_min=[f"{m:.4f} ± {c:.4f}" for m, c in zip(means["mean"], means["ci"], strict=True)],
        vs_ref=[
            "reference" if v == "reference" else f"{d:+.4f} ({lo:+.4f} to {hi:+.4f})"
            for v, d, lo, hi in zip(means.verdict, means["diff"], means.diff_lo, means.diff_hi, strict=True)
        ],
    )[["policy", "n_robots", "tunnels", "n", "per_robot_min", "vs_ref", "verdict", "share_failed"]]
    lines = [
        "## 2. Swarm size at 3 robots per tunnel",
        "",
        f"N robots in round(N/3) tunnels of {base.tunnel_length_cm:g} cm (10,000 robots: 3,333 tunnels), the swarm "
        f"scenario's rules otherwise (tunnel choice {base.tunnel_choice}, {base.failure_rate_per_h:g} failures per "
        f"hour of trip time, {_minutes(base)} min). Pellets per robot-minute, mean ± 95% t half-width; n = replicates "
        f"(--replicates for N <= 300, at most 5 to 3000, at most 3 above). Test: difference of means against N = {ref} "
        "with Welch's 95% interval (independent seeds across N); verdict above / below when it excludes 0. "
        "Flat if the model is sound; a prediction, nothing is fitted. share_failed = mean n_faults / N.",
        "",
        study.markdown_table(t, floatfmt=".3f"),
        "",
    ]
    for pol, g in means.groupby("policy", sort=False):
        off = g[g.verdict.isin(["above", "below"])]
        what = ", ".join(f"N = {int(r.n_robots)} {r.verdict}" for r in off.itertuples()) or "none"
        lo, hi = g["mean"].min(), g["mean"].max()
        lines.append(f"- {pol}: per-robot throughput {lo:.4f} to {hi:.4f}; clearly off N = {ref}: {what}.")
    return "\n".join(lines) + "\n"


# --- failures --------------------------------------------------------------------------------------


def failures_part(a: argparse.Namespace, out: Path) -> tuple[str, dict[str, Any]]:
    n = a.failure_robots
    base = study.load_base(a, {"n_robots": n, "tunnels": tunnels_for(n)}, scenario="swarm")
    rows = pd.DataFrame([{"failure_rate_per_h": r, "policy": p} for r in a.rates_list for p in POLICIES])
    labels = pd.DataFrame([{"failure_rate_per_h": r, "config": 0} for r in rows.failure_rate_per_h])
    df, tabs = study.run(
        "failures", base, rows, a, seed_by=(), tables=("deposits",), replicates=a.failure_replicates
    )  # seed_by=(): one seed group, replicate rep shares its seed across every rate and policy
    keys = ["pellets_at_10min", VALUE, "total_pellets", "n_faults", "first_failure_s", "tunnels_with_pellets"]
    keys += ["tunnels_blocked", "faults_exited", "contacts_fault", "acr_activations"]  # the mechanism's side
    runs = study.summaries(df, labels, keys).drop(columns="config")
    runs.insert(0, "n_robots", n)
    runs.insert(1, "tunnels", tunnels_for(n))
    runs["share_failed"] = runs.n_faults / n
    runs = runs.sort_values(["policy", "failure_rate_per_h", "rep"], kind="stable").reset_index(drop=True)
    means = group_means(
        runs,
        ["policy", "failure_rate_per_h"],
        [VALUE, "pellets_at_10min", "share_failed", "tunnels_blocked", "faults_exited"],
        status=None,
    )
    loss = paired_against(runs, ["policy"], "failure_rate_per_h", VALUE, 0.0, pair="rep")
    gain = gains_over_baseline(runs, ["failure_rate_per_h"], POLICIES, value=VALUE)  # same seeds: paired on rep
    curves = cumulative_curves(tabs["deposits"], df, base.duration_s)
    over = mean_ci(curves, ["policy", "failure_rate_per_h", "minute"], "pellets", sort=True)
    study.write_table(runs, out / "failures_runs.csv")
    study.write_table(means, out / "failures_means.csv")
    study.write_table(loss, out / "failures_loss.csv")
    study.write_table(gain, out / "failures_gain.csv")
    study.write_table(curves, out / "failures_curves.csv")
    study.write_table(over, out / "failures_over_time.csv")
    draw_figures(out, "failures")
    _timing(out, "failures_wall", df[["policy", "failure_rate_per_h", "replicate", "wall_s"]])
    text = _failures_md(means, loss, gain, a, base)
    return text, {"robots": n, "tunnels": tunnels_for(n), "rates": a.rates_list, "policies": list(POLICIES),
                  "replicates": a.failure_replicates, "seeds": "spawn_key (0, rep) at every rate and policy",
                  "n_runs": len(runs), "replicate_wall_s": _core_s(df), "base": base.to_dict()}  # fmt: skip


def cumulative_curves(deposits: pd.DataFrame, summary: pd.DataFrame, duration_s: float) -> pd.DataFrame:
    """Cumulative pellets of every replicate at each whole minute 0, 1, ..., duration (deposits at or
    before the minute), with its policy and rate: one row per (replicate, minute)."""
    minutes = np.arange(0, int(math.floor(duration_s / 60.0)) + 1)
    parts = []
    dep = deposits.groupby(["row", "replicate"])
    for r in summary.itertuples():
        try:
            d = dep.get_group((r.row, r.replicate))
            t, p = d.time_s.to_numpy(float), d.pellets.to_numpy(float)
        except KeyError:  # no deposit at all
            t, p = np.zeros(0), np.zeros(0)
        order = np.argsort(t, kind="stable")
        cum = np.concatenate([[0.0], np.cumsum(p[order])])
        idx = np.searchsorted(t[order], minutes * 60.0, side="right")
        parts.append(
            pd.DataFrame(
                {
                    "policy": r.policy,
                    "failure_rate_per_h": r.failure_rate_per_h,
                    "rep": r.replicate,
                    "minute": minutes,
                    "pellets": cum[idx],
                }  # fmt: skip
            )
        )
    out = pd.concat(parts, ignore_index=True)
    return out.sort_values(["policy", "failure_rate_per_h", "rep", "minute"], kind="stable").reset_index(drop=True)


def _failures_md(
    means: pd.DataFrame, loss: pd.DataFrame, gain: pd.DataFrame, a: argparse.Namespace, base: Params
) -> str:
    m = means.merge(loss, on=["policy", "failure_rate_per_h"], how="left")
    t = pd.DataFrame(
        {
            "policy": m.policy,
            "rate_per_h": m.failure_rate_per_h,
            "share_failed": [f"{x:.2f} ± {c:.2f}" for x, c in zip(m.share_failed_mean, m.share_failed_ci, strict=True)],
            "pellets_30min": [f"{x:.0f} ± {c:.0f}" for x, c in zip(m[f"{VALUE}_mean"], m[f"{VALUE}_ci"], strict=True)],
            "ratio_to_0": [
                "reference" if pd.isna(r) else f"{r:.3f} ({lo:.3f} to {hi:.3f})"
                for r, lo, hi in zip(m.ratio, m.ratio_lo, m.ratio_hi, strict=True)
            ],
            "paired_diff": [
                "" if pd.isna(d) else f"{d:.0f} ({lo:.0f} to {hi:.0f})"
                for d, lo, hi in zip(m["diff"], m.diff_lo, m.diff_hi, strict=True)
            ],
        }
    )
    top = means[means.failure_rate_per_h == max(a.rates_list)]
    lines = [
        "## 3. Failures at a rate",
        "",
        f"{base.n_robots} robots in {tunnels_for(base.n_robots)} tunnels of {base.tunnel_length_cm:g} cm (3 per "
        f"tunnel), the swarm scenario's rules, {_minutes(base)} min, {a.failure_replicates} replicates; replicate rep "
        "runs under the same seed at every rate and policy, so the loss against no failures is paired on rep: "
        "ratio of mean pellets at 30 min with Fieller's paired 95% interval, and the mean paired difference with "
        "its t interval. share_failed = n_faults / n_robots (mean ± 95% half-width). Cumulative pellets over time "
        "per rate: failures_over_time.png / .csv. A prediction: nothing is fitted.",
        "",
        study.markdown_table(t),
        "",
        f"At the top rate ({max(a.rates_list):g} per hour) the share failed is "
        + ", ".join(f"{r.policy} {r.share_failed_mean:.2f}" for r in top.itertuples())
        + (
            " (most robots, > 0.5, for every policy)."
            if (top.share_failed_mean > 0.5).all()
            else " (not most robots for every policy)."
        ),
        "",
        "What the failed robots do to the others: tunnels a body blocks in both lanes at the end, mean over "
        f"every rate and replicate, {means.tunnels_blocked_mean.max():g} at most (a robot breaks down where it "
        "stands, in its lane); failed bodies pushed out of their tunnel by the end at the top rate: "
        + ", ".join(f"{r.policy} {r.faults_exited_mean:.1f}" for r in top.itertuples())
        + " (failures_means.csv).",
        "",
        "Each policy against Baseline at the same rate (same seeds, paired on rep): mean paired difference in "
        "pellets at 30 min with its 95% t interval (failures_gain.csv).",
        "",
    ]
    if len(gain):
        cells = zip(gain["diff"], gain.diff_lo, gain.diff_hi, strict=True)
        g = gain.assign(cell=[f"{d:+.0f} ({lo:+.0f} to {hi:+.0f})" for d, lo, hi in cells])
        wide = g.pivot(index="failure_rate_per_h", columns="policy", values="cell")
        wide = wide[[p for p in POLICIES if p in wide.columns]].reset_index()
        lines += [study.markdown_table(wide.rename(columns={"failure_rate_per_h": "rate_per_h"})), ""]
    return "\n".join(lines)


# --- summary, provenance ---------------------------------------------------------------------------

_MARK = "<!-- part: {} -->"


def _old_sections(path: Path) -> dict[str, str]:
    """The sections of an earlier summary.md, by part (a part not rerun keeps its section)."""
    if not path.exists():
        return {}
    text = path.read_text()
    found = {}
    for part in PARTS:
        m = re.search(re.escape(_MARK.format(part)) + r"\n(.*?)(?=\n<!-- part: |\Z)", text, flags=re.S)
        if m:
            found[part] = m.group(1).rstrip("\n") + "\n"
    return found


def write_summary(out: Path, sections: dict[str, str]) -> None:
    old = _old_sections(out / "summary.md")
    merged = {p: sections.get(p, old.get(p)) for p in PARTS}
    head = [
        "# Scaling: crowding in one tunnel, swarm size, failures at a rate",
        "",
        "Written by studies/scaling.py (its docstring has the design, the seeds and the cost). Every number here "
        "is a prediction of the model: nothing is fitted. Intervals are 95%.",
        "",
    ]
    body = [f"{_MARK.format(p)}\n{merged[p]}" for p in PARTS if merged[p]]
    study.write_text(out / "summary.md", "\n".join(head) + "\n" + "\n".join(body))


def write_provenance(
    out: Path, a: argparse.Namespace, details: dict[str, dict[str, Any]], argv: list[str] | None
) -> None:
    old: dict[str, Any] = {}
    if (out / "provenance.json").exists():
        try:
            old = json.loads((out / "provenance.json").read_text()).get("details", {}).get("parts", {})
        except (json.JSONDecodeError, AttributeError):
            old = {}
    command = study.command(argv)
    parts = {p: {**details[p], "command": command} if p in details else old.get(p) for p in PARTS}
    parts = {p: v for p, v in parts.items() if v is not None}
    base = study.load_base(a, scenario="swarm")
    seed_rule = (
        "SeedSequence(root_seed, spawn_key=(group, rep)): crowding group = configuration (all policies share it); "
        "size group 0 per sweep runs/size_n<N> (both policies share it); failures group 0 (every rate and policy)"
    )
    study.write_provenance(out, STUDY, a, base, {"parts": parts}, argv=argv, seed_rule=seed_rule)


def _minutes(p: Params) -> str:
    return f"{p.duration_s / 60:g}"


# every figure of a part, from the tables the part wrote: a run and --replot draw it with this one code
FIGURES: dict[str, tuple[tuple[str, tuple[str, ...], Callable[..., Figure]], ...]] = {
    "crowding": (("crowding.png", ("crowding_means",), plots.crowding_vs_n),),
    "size": (("size.png", ("size_means",), plots.size_vs_n),),
    "failures": (
        ("failures.png", ("failures_means", "failures_loss"), plots.failures_vs_rate),
        ("failures_over_time.png", ("failures_over_time",), plots.failures_over_time),
    ),
}


def draw_figures(out: Path, part: str) -> None:
    for png, tables, draw in FIGURES[part]:
        study.save_figure(draw(*study.read_tables(out, *tables)), out / png)


def main(argv: list[str] | None = None) -> int:
    a = parse_args(argv)
    out = study.out_dir(a)
    if a.replot:
        for part in a.parts:
            draw_figures(out, part)
        print(f"{STUDY}: redrew the figures of {', '.join(a.parts)} from the tables under {out}")
        return 0
    cost = expected_cost_s(a)
    total = sum(cost.values())
    print(
        f"{STUDY}: parts {', '.join(a.parts)}; expected cost about {total / 60:.0f} core-minutes "
        f"(about {total / 60 / a.workers:.0f} min on {a.workers} worker(s)): "
        + ", ".join(f"{k} {v / 60:.1f}" for k, v in cost.items()),
        flush=True,
    )
    run = {"crowding": crowding_part, "size": size_part, "failures": failures_part}
    sections, details, walls = {}, {}, []
    for part in a.parts:
        t0 = time.monotonic()
        sections[part], details[part] = run[part](a, out)
        walls.append({"part": part, "wall_s": time.monotonic() - t0, "workers": a.workers})
        details[part]["wall_s"] = round(walls[-1]["wall_s"], 1)  # provenance.json only: it changes run to run
        print(f"{STUDY}: {part} done in {walls[-1]['wall_s'] / 60:.1f} min", flush=True)
    write_summary(out, sections)
    write_provenance(out, a, details, argv)
    _timing(out, "parts_wall", pd.DataFrame(walls))
    print(f"{STUDY}: wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
