"""The paper's experiment and statistics: ``python studies/anova.py``.

1. The paper's design: three trials per method (Baseline, ACR) of the ``paper`` scenario, and
   for each method a one-way ANOVA across its trials of the pellets per time bin (3-minute bins
   give the paper's F(2, 27)), beside the paper's F and P.
2. The comparison the paper implies: final pellets at 30 min (Welch t-test, Cohen's d), a
   two-way ANOVA of pellets per bin (method x bin) and the ratio ACR / Baseline at 30 min with
   a bootstrap 95% interval, for the 3 trials and for all ``--trials`` trials.
3. What three trials could not show: the distribution of the within-method p-value over many
   random 3-trial draws (near uniform: trials differ only by seed) and the trials per method a
   t-test needs to detect the observed effect.

Seeds: one ``SeedSequence(--seed)`` spawns one child per method, which spawns one per trial, so
the two methods' trials are independent, as physical trials are. The paper's design is trials
0-2 of each method. Outputs go to ``--out`` (default ``data/results/anova``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _runs  # noqa: E402  (sets the Agg backend)

from acr_des import Params, __version__, load_scenario, plots, run_replicate  # noqa: E402
from acr_des.analysis import stats  # noqa: E402
from acr_des.experiment import source_revision

METHODS = ("baseline", "acr")
PAPER_TRIALS = 3
MAP_TIMES_S = (30.0, 60.0, 120.0, 180.0)
CUM_STEP_S = 10.0


class UsageError(Exception):
    """Bad input: printed as one line, exit code 2."""


# --- running ----------------------------------------------------------------------------


def run_trial(task: tuple[Params, str, int, np.random.SeedSequence, bool]) -> dict[str, Any]:
    """One replicate of one method (picklable: runs in worker processes). Small tables only."""
    base, method, trial, seed, detail = task
    over: dict[str, Any] = {"policy": method}
    if detail:
        over["trajectory_dt_s"] = 1.0
        over["map_snapshots_s"] = tuple(t for t in MAP_TIMES_S if t < base.duration_s)
    res = run_replicate(base.with_overrides(over), seed)
    tag = {"method": method, "trial": trial}
    out: dict[str, Any] = {
        "summary": {**tag, "seed_entropy": int(seed.entropy), "seed_spawn_key": "/".join(map(str, seed.spawn_key))}
        | res.summary,
        "deposits": res.deposits.assign(**tag),
    }
    if detail:
        out["trajectory"] = res.trajectory.assign(**tag)
        out["fault_track"] = res.fault_track.assign(**tag)
        out["maps"] = res.maps.assign(**tag) if res.maps is not None else None
        out["contacts"] = res.contacts.assign(**tag)
    return out


def run_all(base: Params, trials: int, seed: int, workers: int, progress: bool) -> list[dict[str, Any]]:
    """Every trial of every method, in order (method, trial). Trial ``i`` of method ``m`` (its index
    in METHODS) runs under ``SeedSequence(seed).spawn(2)[m].spawn(trials)[i]``, which is
    ``SeedSequence(seed, spawn_key=(m, i))``: the shared runner's seed of config ``m``, rep ``i``."""
    tasks = [
        (base, method, i, _runs.seed_for(seed, m, i), i < PAPER_TRIALS)
        for m, method in enumerate(METHODS)
        for i in range(trials)
    ]
    return _runs.map_tasks(run_trial, tasks, workers, progress, "replicates")


# --- statistics ------------------------------------------------------------------------


def _row(part: str, quantity: str, method: str, value: float, **kw: Any) -> dict[str, Any]:
    return {"part": part, "quantity": quantity, "method": method, "value": value, **kw}


def _fmt_df(*d: float) -> str:
    return ", ".join(f"{x:.3g}" if not float(x).is_integer() else f"{int(x)}" for x in d)


def comparison_rows(part: str, summ: pd.DataFrame, bins: pd.DataFrame, n_boot: int, seed: int) -> list[dict[str, Any]]:
    rows = []
    for m in METHODS:
        x = summ.loc[summ.method == m, "pellets_at_30min"]
        rows.append(
            _row(part, "mean pellets at 30 min (sd)", m, x.mean(), detail=f"sd {x.std(ddof=1):.3g}, n {len(x)}")
        )
    w = stats.welch_ttest(summ, "pellets_at_30min", "method", "baseline", "acr").iloc[0]
    rows.append(_row(part, "Welch t, pellets at 30 min (ACR - Baseline)", "both", w["T"], df=_fmt_df(w.dof), p=w.p))
    rows.append(_row(part, "Cohen's d, pellets at 30 min", "both", w.cohen_d, detail=f"Hedges g {w.hedges_g:.3g}"))
    b = stats.bootstrap_ratio(summ, "pellets_at_30min", "method", "acr", "baseline", n_boot=n_boot, seed=seed).iloc[0]
    rows.append(
        _row(
            part,
            "ratio ACR / Baseline, pellets at 30 min",
            "both",
            b.ratio,
            ci_low=b.ci_low,
            ci_high=b.ci_high,
            detail=f"bootstrap {b.ci:.0%} ({b.n_boot} resamples)",
            paper="nearly 2",
        )
    )
    two = stats.two_way_anova(bins, "pellets", "method", "bin")
    dfres = int(two.loc[two.source == "Residual", "ddof"].iloc[0])
    for _, r in two[two.source != "Residual"].iterrows():
        rows.append(
            _row(
                part,
                f"two-way ANOVA of pellets per bin: {r.source}",
                "both",
                r.F,
                df=_fmt_df(r.ddof, dfres),
                p=r.p,
                detail=f"partial eta2 {r.np2:.3g}",
            )
        )
    return rows


def analyse(results: list[dict[str, Any]], base: Params, args: argparse.Namespace) -> dict[str, pd.DataFrame]:
    summ = pd.DataFrame([r["summary"] for r in results]).sort_values(["method", "trial"], kind="stable")
    deposits = pd.concat([r["deposits"] for r in results], ignore_index=True)
    keys = summ[["method", "trial"]]
    bins = stats.pellets_per_bin(deposits, keys, args.bin_s, base.duration_s)
    paper_summ, paper_bins = summ[summ.trial < PAPER_TRIALS], bins[bins.trial < PAPER_TRIALS]
    n = args.trials
    rows: list[dict[str, Any]] = []

    part1 = f"1. paper design ({PAPER_TRIALS} trials, {args.bin_s:g} s bins)"
    paper_anova = []
    for m in METHODS:
        a = stats.one_way_anova(paper_bins[paper_bins.method == m], "pellets", "trial").assign(method=m)
        paper_anova.append(a)
        r = a.iloc[0]
        f_p, p_p = stats.PAPER_ANOVA[m]
        rows.append(
            _row(
                part1,
                "one-way ANOVA across trials, pellets per bin",
                m,
                r.F,
                df=_fmt_df(r.ddof1, r.ddof2),
                p=r.p,
                paper=f"F = {f_p}, P = {p_p}",
            )
        )
    rows += comparison_rows(f"2. between methods ({PAPER_TRIALS} trials)", paper_summ, paper_bins, args.boot, args.seed)
    rows += comparison_rows(f"2. between methods ({n} trials)", summ, bins, args.boot, args.seed)

    part3 = f"3. many trials ({n} per method)"
    draws = []
    for k, m in enumerate(METHODS):
        b = bins[bins.method == m]
        # control: the same bins shuffled across trials within each time bin (no trial identity left)
        null = stats.shuffle_trials(b, "pellets", "trial", "bin", seed=args.seed + 100 + k)
        for kind, data in (("simulated trials", b), ("control: bins shuffled across trials", null)):
            d = stats.anova_p_draws(data, "pellets", "trial", n_draws=args.draws, seed=args.seed + k)
            draws.append(d.assign(method=m, kind=kind))
            u = stats.uniformity(d.p).iloc[0]
            rows.append(
                _row(
                    part3,
                    f"3-trial ANOVA p over {args.draws} random draws, share below 0.05 ({kind})",
                    m,
                    u.frac_below_alpha,
                    # draws share trials, so they are not independent: no binomial or KS p here;
                    # the all-trials ANOVA below is the test of a trial effect
                    detail=f"mean p {u.mean_p:.3f} (uniform 0.5); KS distance to uniform D = {u.ks_stat:.3f}; "
                    f"{int(u.n_nan)} draws with no variance",
                    paper="0.05 if trials differ only by chance",
                )
            )
        a = stats.one_way_anova(b, "pellets", "trial").iloc[0]
        rows.append(
            _row(
                part3,
                f"one-way ANOVA across all {n} trials, pellets per bin",
                m,
                a.F,
                df=_fmt_df(a.ddof1, a.ddof2),
                p=a.p,
                detail=f"ICC(1) {a.icc1:.3f}: share of per-bin variance between trials",
            )
        )
    d_obs = stats.welch_ttest(summ, "pellets_at_30min", "method", "baseline", "acr").iloc[0].cohen_d
    d_paper = stats.welch_ttest(paper_summ, "pellets_at_30min", "method", "baseline", "acr").iloc[0].cohen_d
    power = pd.concat(
        [
            stats.power_table(d, alphas=(0.05,), powers=(0.8, 0.95)).assign(effect_from=src)
            for d, src in ((d_obs, f"{n} trials"), (d_paper, f"{PAPER_TRIALS} trials"))
            if math.isfinite(d) and d != 0
        ],
        ignore_index=True,
    )
    for _, r in power.iterrows():
        rows.append(
            _row(
                part3,
                f"trials per method for power {r.power:g} at alpha 0.05 (d = {r.effect_size:.3g} from {r.effect_from})",
                "both",
                r.n_needed,
                detail=f"exact {r.n_per_group:.2f}",
            )
        )
    if math.isfinite(d_obs) and d_obs != 0:
        rows.append(
            _row(
                part3,
                f"power of {PAPER_TRIALS} vs {PAPER_TRIALS} trials at d = {abs(d_obs):.3g}",
                "both",
                stats.achieved_power(d_obs, PAPER_TRIALS),
            )
        )
    table = pd.DataFrame(rows)
    for c in ("df", "p", "ci_low", "ci_high", "detail", "paper"):
        if c not in table:
            table[c] = np.nan
    table = table[["part", "quantity", "method", "value", "df", "p", "ci_low", "ci_high", "detail", "paper"]]
    cum = stats.cumulative_pellets(deposits, keys, np.arange(0.0, base.duration_s + CUM_STEP_S / 2, CUM_STEP_S))
    return {
        "results": table,
        "trials": summ,
        "bins": bins,
        "paper_anova": pd.concat(paper_anova, ignore_index=True),
        "p_draws": pd.concat(draws, ignore_index=True),
        "power": power,
        "cumulative": cum,
    }


# --- output ----------------------------------------------------------------------------


def _cell(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v).replace("|", "/")


def markdown(table: pd.DataFrame) -> str:
    cols = list(table.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in table.itertuples(index=False)]
    return "\n".join(lines) + "\n"


def print_table(table: pd.DataFrame) -> None:
    for part, g in table.groupby("part", sort=False):
        print(f"\n{part}")
        for r in g.itertuples(index=False):
            bits = [f"{r.method:<8}", f"{r.quantity:<72}", f"{_cell(r.value):>8}"]
            if isinstance(r.df, str):
                bits.append(f"df ({r.df})")
            if not pd.isna(r.p):
                bits.append(f"p {_cell(r.p)}")
            if not pd.isna(r.ci_low):
                bits.append(f"95% CI [{_cell(r.ci_low)}, {_cell(r.ci_high)}]")
            if isinstance(r.paper, str):
                bits.append(f"(paper: {r.paper})")
            if isinstance(r.detail, str):
                bits.append(f"[{r.detail}]")
            print("  " + "  ".join(bits))


def figures(results: list[dict[str, Any]], out: dict[str, pd.DataFrame], base: Params, folder: Path) -> list[Path]:
    detail = [r for r in results if "trajectory" in r]
    paths = []

    def save(fig: Any, name: str) -> None:
        paths.append(folder / name)
        _runs.save_figure(fig, paths[-1], dpi=130)

    cum = out["cumulative"]
    save(
        plots.cumulative_pellets(cum[cum.trial < PAPER_TRIALS], title="Paper design: 3 trials per method"),
        "fig_cumulative_3trials.png",
    )
    save(
        plots.cumulative_pellets(cum, title=f"All {out['trials'].trial.nunique()} trials per method"),
        "fig_cumulative_all.png",
    )
    s = out["trials"]
    final = s.rename(
        columns={
            "fault_x0_cm": "x0_cm",
            "fault_theta0_deg": "theta0_deg",
            "fault_x_cm": "x_cm",
            "fault_theta_deg": "theta_deg",
            "fault_exited": "exited",
        }
    )
    save(
        plots.fault_final(final[final.trial < PAPER_TRIALS], tunnel_length_cm=base.tunnel_length_cm),
        "fig_fault_final.png",
    )
    save(
        plots.fault_final(
            final, tunnel_length_cm=base.tunnel_length_cm, title="Final configuration of the faulty robot, all trials"
        ),
        "fig_fault_final_all.png",
    )
    first = [r for r in detail if r["summary"]["trial"] == 0]
    traj = pd.concat([r["trajectory"] for r in first], ignore_index=True)
    track = pd.concat([r["fault_track"] for r in first], ignore_index=True)
    save(plots.space_time(traj, track, duration_s=base.duration_s), "fig_space_time.png")
    acr0 = next((r for r in first if r["summary"]["method"] == "acr" and r["maps"] is not None), None)
    if acr0 is not None:
        # the robot that touched the faulty robot most often by the last snapshot
        c = acr0["contacts"]
        c = c[(c.true_type == "fault") & (c.time_s <= max(MAP_TIMES_S))]
        rid = int(c.robot.value_counts().idxmax()) if len(c) else 0
        maps = acr0["maps"][acr0["maps"].robot == rid]
        ft = acr0["fault_track"].sort_values("time_s")
        fx = pd.DataFrame(
            {"time_s": list(MAP_TIMES_S), "x_cm": [ft.loc[ft.time_s <= t, "x_cm"].iloc[-1] for t in MAP_TIMES_S]}
        )
        save(
            plots.contact_map(maps, fx, title=f"Contact map of robot {rid} (ACR, trial 0) as it forms"),
            "fig_contact_map.png",
        )
    save(plots.p_value_hist(out["p_draws"]), "fig_p_values.png")
    return paths


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--trials", type=int, default=100, help="trials per method for parts 2-3 (>= 4; the first 3 are the paper's)"
    )
    ap.add_argument("--seed", type=int, default=0, help="root seed (>= 0)")
    ap.add_argument(
        "--bin-s", type=float, default=stats.PAPER_BIN_S, help="ANOVA time-bin width in s (default: the paper's df)"
    )
    ap.add_argument("--out", type=Path, default=Path("data/results/anova"), help="output folder")
    ap.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, help="worker processes (1: run in this process)"
    )
    ap.add_argument("--draws", type=int, default=2000, help="random 3-trial draws for the p-value distribution")
    ap.add_argument("--boot", type=int, default=5000, help="bootstrap resamples for the ratio's interval")
    ap.add_argument("--scenario", default="paper", help="scenario to run (default: paper)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap.parse_args(argv)


def check_args(args: argparse.Namespace, base: Params) -> None:
    if args.trials < PAPER_TRIALS + 1:
        raise UsageError(
            f"--trials {args.trials}: need at least {PAPER_TRIALS + 1} (the paper's 3 and more to draw from)"
        )
    if args.seed < 0:
        raise UsageError(f"--seed {args.seed}: must be >= 0")
    if args.workers < 1:
        raise UsageError(f"--workers {args.workers}: must be >= 1")
    if args.draws < 1 or args.boot < 10:
        raise UsageError("--draws must be >= 1 and --boot >= 10")
    n_bins = base.duration_s / args.bin_s if args.bin_s > 0 else math.nan
    if not (math.isfinite(n_bins) and abs(n_bins - round(n_bins)) < 1e-9 and round(n_bins) >= 2):
        raise UsageError(
            f"--bin-s {args.bin_s:g}: must divide the {base.duration_s:g} s run into at least 2 whole bins"
        )
    if not base.faults:
        raise UsageError(f"--scenario {args.scenario}: has no faulty robot; this study needs one")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        base = load_scenario(args.scenario)
        check_args(args, base)
        args.out.mkdir(parents=True, exist_ok=True)
    except (UsageError, ValueError, OSError) as e:
        print(f"anova.py: error: {e}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    results = run_all(base, args.trials, args.seed, args.workers, not args.no_progress)
    t_run = time.perf_counter() - t0
    out = analyse(results, base, args)
    for name in ("results", "trials", "bins", "paper_anova", "p_draws", "power"):
        out[name].to_csv(args.out / f"{name}.csv", index=False)
    (args.out / "results.md").write_text(
        f"# The paper's ANOVA study\n\n{args.trials} trials per method of scenario `{args.scenario}`, "
        f"seed {args.seed}, {args.bin_s:g} s bins; the paper's design is trials 0-{PAPER_TRIALS - 1}.\n\n"
        + markdown(out["results"])
    )
    figs = figures(results, out, base, args.out)
    prov = {
        "study": "anova",
        "package": "acr_des",
        "version": __version__,
        "source": source_revision(),
        "command": ["studies/anova.py", *(argv if argv is not None else sys.argv[1:])],
        "root_seed": args.seed,
        "seeding": "SeedSequence(root_seed).spawn(2) -> [baseline, acr]; each .spawn(trials) -> trial i",
        "options": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
        "methods": list(METHODS),
        "paper_trials": list(range(PAPER_TRIALS)),
        "map_snapshots_s": list(MAP_TIMES_S),
        "scenario": args.scenario,
        "params": base.to_dict(),
        "run_wall_s": round(t_run, 3),
        "outputs": sorted(p.name for p in args.out.iterdir() if p.suffix in (".csv", ".md", ".png")),
    }
    (args.out / "provenance.json").write_text(json.dumps(prov, indent=2, default=str) + "\n")
    print_table(out["results"])
    print(f"\n{len(results)} replicates in {t_run:.1f} s; wrote {len(figs)} figures and tables to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
