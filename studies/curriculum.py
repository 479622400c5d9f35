"""Curriculum and clustering: robots added gradually against all at once, and where robots cluster early.

    python studies/curriculum.py                       # both parts, 100 replicates: about 2 min on 2 cores
    python studies/curriculum.py --part curriculum     # one part (repeatable or a comma list)
    python studies/curriculum.py --quick               # a smoke run (seconds): 3 replicates, 3 and 6 robots

Part ``curriculum`` (claim C30: "a curriculum learning approach could be employed, where the number
of robots is increased gradually"). For each number of robots N of ``--robots`` in the paper's tunnel
with its faulty body: all N from t = 0 ("all at once") against ``--start`` robots from t = 0 and one
more every k minutes until there are N (one schedule per k of ``--every``; the robots that join
start at home with the first trip's P_e and an empty map), for every policy. Each run lasts
``--duration`` (default 60 min; this part only) and is read at 30 min and at its end: pellets, per robot (of
the N), robot-hours present, the time the body first left the tunnel (Kaplan-Meier median, share
out), the policy / Baseline ratio (Fieller's paired interval) and each schedule against all at once
(paired difference, t interval).

Part ``clustering`` (claim C29: "initial configuration of faulty robot obstructs traffic flow,
resulting in clustering at the middle of the tunnel"). The paper scenario (30 min) with the
timeline recorded, Baseline and ACR: per run the share of robot-time in the tunnel within one body
length of the body in minutes 0-5 and 20-30 and the first time a robot got past the body
(acr_des/analysis/runs_by.py), and ACR's mean space-time density map.

Writes under data/results/curriculum/: runs.parquet, pellets.csv, ratios.csv, schedules.csv,
exits.csv, curriculum.png (part curriculum); clustering_runs.parquet, clustering.csv, density.png
(part clustering); summary.md (a section per part) and provenance.json.

Seeds: common random numbers across every cell of a part: replicate ``rep`` of every (N, schedule,
policy) runs under ``SeedSequence(root_seed, spawn_key=(0, rep))`` (one seed group), so schedules
and policies are paired replicate by replicate.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np
import pandas as pd

from acr_des import study
from acr_des.analysis import kaplan_meier, mean_ci, paired_ratio, wilson_interval
from acr_des.analysis.clustering import density
from acr_des.analysis.intervals import t_interval
from acr_des.analysis.levels import paired_against
from acr_des.analysis.runs_by import clustering_by_run, exit_times, track_at
from acr_des.params import Params
from acr_des.params.arrivals import every, joined_at
from acr_des.plots.clustering import density_map
from acr_des.plots.curriculum import schedule_panels

STUDY = "curriculum"
PARTS = ("curriculum", "clustering")
POLICIES = ("baseline", "acr", "push_always")
ALL = "all at once"
READ_S = 1800.0  # the paper's 30 minutes; the runs are also read at their end
DURATION_S = 3600.0
CLUSTER_POLICIES = ("baseline", "acr")
EARLY, LATE = (0.0, 300.0), (1200.0, 1800.0)  # minutes 0-5 and 20-30 (the claim's windows)
MAP_DT_S, MAP_DX_CM = 30.0, 10.0


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = study.parser(__doc__)
    ap.add_argument("--part", action="append", default=None, help="curriculum | clustering (default: both)")
    ap.add_argument("--robots", default="3,6,9", help="curriculum: numbers of robots N")
    ap.add_argument("--every", default="2,5", help="curriculum: minutes between arrivals, one schedule each")
    ap.add_argument("--start", type=int, default=2, help="curriculum: robots from t = 0 in a gradual schedule")
    ap.add_argument("--policies", default=",".join(POLICIES), help="curriculum: policies (baseline is always run)")
    ap.add_argument("--quick", action="store_true", help="a smoke run: 3 replicates, robots 3,6, every 5 min")
    a = study.parse(ap, argv, study=STUDY, replicates=100, min_replicates=2, why=" (intervals need 2)")
    if a.quick:
        a.replicates, a.robots, a.every = 3, "3,6", "5"
    parts = [p.strip() for v in (a.part or [",".join(PARTS)]) for p in v.split(",") if p.strip()]
    bad = [p for p in parts if p not in PARTS]
    if bad or not parts:
        study.fail(f"--part {bad[0] if bad else ''!r} is unknown: allowed {', '.join(PARTS)}")
    a.parts = [p for p in PARTS if p in parts]
    a.ns = study.parse_ints(a.robots, "--robots")
    a.every_min = study.parse_floats(a.every, "--every", lo=1e-3)
    if a.start < 1 or any(n <= a.start for n in a.ns):
        study.fail(f"--start = {a.start}: must be >= 1 and below every N of --robots {a.robots!r}")
    a.duration_s = DURATION_S if a.duration is None else a.duration
    if a.duration_s < READ_S:
        study.fail(f"--duration = {a.duration_s:g} must be >= {READ_S:g} s (the runs are read at 30 min)")
    return a


def schedules(n: int, start: int, every_min: list[float]) -> dict[str, dict[str, Any]]:
    """Schedule label -> overrides (``n_robots``, ``arrivals``) for ``n`` robots: all at once, then one per k."""
    out: dict[str, dict[str, Any]] = {ALL: {"n_robots": n, "arrivals": []}}
    for k in every_min:
        out[f"every {k:g} min"] = {"n_robots": start, "arrivals": every(k * 60.0, n - start)}
    return out


def robot_hours(p: Params, t_s: float) -> float:
    """Robot-hours present up to ``t_s`` (a robot that joins counts from its arrival)."""
    return sum(max(0.0, t_s - j) for j in joined_at(p.n_robots, p.arrivals)) / 3600.0


def run_curriculum(base: Params, a: argparse.Namespace) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Sweep every (N, schedule, policy) under one seed group; one row per replicate and reading time."""
    policies = study.parse_policies(a.policies)
    cells, rows = [], []
    for n in a.ns:
        for name, over in schedules(n, a.start, a.every_min).items():
            for pol in policies:
                cells.append({"n_robots": n, "schedule": name, "config": 0})
                rows.append({**over, "policy": pol})
    design = pd.DataFrame(rows).astype(object)
    df, tabs = study.run(STUDY, base, design, a, seed_by=(), tables=("fault_track",))
    runs = study.summaries(df, pd.DataFrame(cells), keys=("pellets_at_30min", "total_pellets")).drop(columns="config")
    exits = exit_times(tabs["fault_track"], ["row", "replicate"], end_s=a.duration_s).set_index(["row", "replicate"])
    runs["exit_s"] = exits.exit_s.reindex(list(zip(df.row, df.replicate, strict=True))).to_numpy(float)
    row_params = [study.make_params(base, dict(r)) for r in rows]
    readings = [(READ_S, "pellets_at_30min"), (a.duration_s, "total_pellets")]
    long = []
    for t_s, col in readings[: 1 if a.duration_s == READ_S else 2]:
        hours = np.array([robot_hours(p, t_s) for p in row_params])
        part = runs.drop(columns=["pellets_at_30min", "total_pellets"]).assign(minute=t_s / 60.0, pellets=runs[col])
        part["exited"] = part.exit_s <= t_s
        part["robot_h"] = hours[df.row.to_numpy()]
        part["per_robot"] = part.pellets / part.n_robots
        long.append(part)
    return pd.concat(long, ignore_index=True), {"policies": policies, "design_rows": len(design)}


BY = ["minute", "n_robots", "schedule", "policy"]


def curriculum_tables(runs: pd.DataFrame, end_s: float) -> dict[str, pd.DataFrame]:
    """The part's tables: pellets (means), ratios (over Baseline), schedules (against all at once), exits."""
    pel = mean_ci(runs, BY, "pellets", sort=True)
    per = mean_ci(runs, BY, "per_robot", sort=True)
    pel["per_robot"], pel["per_robot_ci"] = per["mean"].to_numpy(), per["ci"].to_numpy()
    pel["robot_h"] = runs.groupby(BY, sort=True).robot_h.first().to_numpy()
    pel["per_robot_h"] = pel["mean"] / pel.robot_h
    others = [p for p in runs.policy.unique() if p != "baseline"]
    ratios = pd.concat([paired_ratio(runs, BY[:3], policy=p, value="pellets") for p in others], ignore_index=True)
    sched = paired_against(runs, ["minute", "n_robots", "policy"], "schedule", "pellets", ALL)
    # the body's first exit: Kaplan-Meier over the whole run (censored at its end), shares out by each reading
    end = runs[runs.minute == runs.minute.max()]
    km = kaplan_meier(end.assign(t=end.exit_s.fillna(end_s), e=end.exit_s.notna()), BY[1:], duration="t", event="e")
    median = km.groupby(BY[1:], sort=True).median_s.first() / 60.0
    rows = []
    for key, g in runs.groupby(BY, sort=True):
        share, lo, hi = wilson_interval(int(g.exited.sum()), len(g))
        rows.append({**dict(zip(BY, key, strict=True)), "out": share, "out_lo": lo, "out_hi": hi, "n": len(g)})
    exits = pd.DataFrame(rows)
    exits["median_exit_min"] = median.reindex(pd.MultiIndex.from_frame(exits[BY[1:]])).to_numpy()
    return {"pellets": pel, "ratios": ratios, "schedules": sched, "exits": exits}


def run_clustering(base: Params, a: argparse.Namespace) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Paper scenario, Baseline and ACR paired on seeds, timeline kept: per-run shares, ACR's mean density."""
    p = study.make_params(base, {"record_timeline": True})
    design = pd.DataFrame({"policy": list(CLUSTER_POLICIES)})
    df, tabs = study.run("clustering", p, design, a, seed_by=(), tables=("timeline", "fault_track"))
    keys = ["row", "replicate"]
    per_run = clustering_by_run(
        tabs["timeline"],
        tabs["fault_track"],
        keys,
        end_s=p.duration_s,
        body_cm=p.robot_length_cm,
        early=EARLY,
        late=LATE,
    )
    per_run.insert(0, "policy", design.policy.to_numpy()[per_run.row.to_numpy()])
    acr = design.index[design.policy == "acr"][0]
    tl, ft = (tabs[t][tabs[t].row == acr] for t in ("timeline", "fault_track"))
    maps = [
        density(g, end_s=p.duration_s, length_cm=p.tunnel_length_cm, dt_s=MAP_DT_S, dx_cm=MAP_DX_CM)
        for _, g in tl.groupby("replicate")
    ]
    mean_map = pd.concat(maps).groupby(["t0_s", "t1_s", "x0_cm", "x1_cm"], as_index=False)[["robot_s", "per_m"]].mean()
    body = track_at(ft, "replicate", np.arange(0.0, p.duration_s, MAP_DT_S))
    return per_run.drop(columns="row").rename(columns={"replicate": "rep"}), mean_map, body


def clustering_table(per_run: pd.DataFrame) -> pd.DataFrame:
    """Per policy: the early and late shares (t intervals), their paired difference, the first pass."""
    rows = []
    for pol, g in per_run.groupby("policy", sort=False):
        row: dict[str, Any] = {"policy": pol, "n": len(g)}
        for c in ("share_early", "share_late", "share_diff"):
            row[c], row[f"{c}_lo"], row[f"{c}_hi"] = t_interval(g[c].to_numpy(float))
        first = g.first_pass_s.fillna(np.inf).to_numpy(float)  # never: inf, so a median of them says so
        row["median_first_pass_min"] = float(np.median(first)) / 60.0
        row["passed"] = float(np.isfinite(first).mean())
        rows.append(row)
    return pd.DataFrame(rows)


def _ci(v: float, lo: float, hi: float, fmt: str = ".2f") -> str:
    return f"{v:{fmt}} [{lo:{fmt}}, {hi:{fmt}}]"


def curriculum_text(t: dict[str, pd.DataFrame], a: argparse.Namespace) -> list[str]:
    """The summary's curriculum section."""
    sched = t["schedules"]
    lines = [
        "## Robots added gradually against all at once (claim C30)",
        "",
        f"N robots in the paper's tunnel with its faulty body (perpendicular, mid-tunnel); a gradual schedule "
        f"starts {a.start} robots at t = 0 and adds one every k minutes until there are N. {a.replicates} "
        f"replicates per cell, every cell under the same seeds; runs of {a.duration_s / 60:g} min read at 30 min "
        "and at the end.",
        "",
        "![pellets by schedule](curriculum.png)",
        "",
        "### Each schedule against all at once (paired by seed; pellets, t interval; ratio, Fieller)",
        "",
    ]
    for r in sched.itertuples(index=False):
        lines.append(
            f"- {r.policy}, N = {r.n_robots}, {r.schedule}, at {r.minute:g} min: {r.mean:.2f} against "
            f"{r.mean_ref:.2f} all at once, "
            f"difference {_ci(r.diff, r.diff_lo, r.diff_hi, '+.2f')}, ratio {_ci(r.ratio, r.ratio_lo, r.ratio_hi)}"
        )
    ratio = t["ratios"]
    cols = ["minute", "n_robots", "schedule", "policy", "mean_ref", "mean_policy", "ratio", "ci_low", "ci_high"]
    pel = t["pellets"]
    ex = t["exits"]
    lines += [
        "",
        "### Policy / Baseline (Fieller's paired 95% interval)",
        "",
        study.markdown_table(ratio[cols]),
        "",
        "### Pellets (mean, 95% t half-width `ci`), per robot of the N, per robot-hour present",
        "",
        study.markdown_table(pel[[*BY, "mean", "ci", "per_robot", "per_robot_ci", "robot_h", "per_robot_h", "n"]]),
        "",
        "### The faulty body's first exit from the tunnel",
        "",
        "`out`: share of runs with the body out by then (Wilson interval); `median_exit_min`: Kaplan-Meier "
        "median over the whole run (inf: fewer than half the runs got it out).",
        "",
        study.markdown_table(ex),
        "",
    ]
    return lines


def clustering_text(table: pd.DataFrame, a: argparse.Namespace) -> list[str]:
    """The summary's clustering section."""
    lines = [
        "## Clustering near the faulty body (claim C29)",
        "",
        f"The paper scenario (30 min), {a.replicates} replicates per policy, Baseline and ACR under the same seeds. "
        "Share of robot-time in the tunnel (robots at home not counted) within one body length of the body's "
        "centre, minutes 0-5 against 20-30 (a body out of the tunnel has no robot near it), with the paired "
        "difference per run (t intervals); the first time a robot's centre got one body length past the "
        "body's (median over runs; never = inf).",
        "",
        "![ACR's mean density](density.png)",
        "",
    ]
    for r in table.itertuples(index=False):
        lines.append(
            f"- {r.policy}: {_ci(r.share_early, r.share_early_lo, r.share_early_hi)} in minutes 0-5, "
            f"{_ci(r.share_late, r.share_late_lo, r.share_late_hi)} in 20-30, difference "
            f"{_ci(r.share_diff, r.share_diff_lo, r.share_diff_hi, '+.2f')}; median first pass "
            f"{r.median_first_pass_min:.2f} min, {r.passed:.0%} of runs passed."
        )
    return [*lines, "", study.markdown_table(table), ""]


def main(argv: list[str] | None = None) -> int:
    a = parse(argv)
    out = study.out_dir(a)
    base = study.load_base(a, {"duration_s": a.duration_s}, scenario="paper")
    t0 = time.perf_counter()
    # the options that decide the numbers, never the folder (a summary names no path of this machine)
    cmd = (
        f"python studies/curriculum.py --part {','.join(a.parts)} --replicates {a.replicates} --seed {a.seed} "
        f"--robots {a.robots} --every {a.every} --start {a.start} --duration {a.duration_s:g}"
    )
    text = ["# Curriculum and clustering", "", f"Made by `{cmd}`.", ""]
    details: dict[str, Any] = {"parts": a.parts}
    if "curriculum" in a.parts:
        runs, info = run_curriculum(base, a)
        study.write_table(runs, out / "runs.parquet")
        t = curriculum_tables(runs, a.duration_s)
        for name, frame in t.items():
            study.write_table(frame, out / f"{name}.csv")
        study.save_figure(schedule_panels(t["pellets"]), out / "curriculum.png")
        text += curriculum_text(t, a)
        details.update(info, robots=a.ns, every_min=a.every_min, start=a.start, duration_s=a.duration_s)
    if "clustering" in a.parts:
        paper = study.load_base(a, {"duration_s": READ_S}, scenario="paper")
        per_run, mean_map, body = run_clustering(paper, a)
        study.write_table(per_run, out / "clustering_runs.parquet")
        table = clustering_table(per_run)
        study.write_table(table, out / "clustering.csv")
        title = f"ACR: mean robot density over {a.replicates} runs (line: the body's median centre)"
        study.save_figure(density_map(mean_map, body, title=title), out / "density.png")
        text += clustering_text(table, a)
        details.update(windows_s=[list(EARLY), list(LATE)], map_bins=[MAP_DT_S, MAP_DX_CM])
    study.write_text(out / "summary.md", "\n".join(text))
    details["wall_s"] = round(time.perf_counter() - t0, 1)
    seed_rule = "SeedSequence(root_seed, spawn_key=(0, rep)): every cell of a part shares replicate rep's seed"
    study.write_provenance(out, STUDY, a, base, details, argv=argv, seed_rule=seed_rule)
    print(f"{STUDY}: {', '.join(a.parts)} in {details['wall_s']:.0f} s -> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
