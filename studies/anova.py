"""The paper's experiment and statistics: ``python studies/anova.py``.

1. The paper's design: three trials per policy (Baseline, ACR) of the ``paper`` scenario, and
   for each policy a one-way ANOVA across its trials of the pellets per time bin (3-minute bins
   give the paper's F(2, 27)), beside the paper's F and P.
2. The comparison the paper implies: final pellets at 30 min (Welch t-test, Cohen's d), a
   two-way ANOVA of pellets per bin (policy x bin) and the ratio ACR / Baseline at 30 min with
   a bootstrap 95% interval, for the 3 trials and for all ``--replicates`` trials.
3. What three trials could not show: the distribution of the within-policy p-value over many
   random 3-trial draws (near uniform: trials differ only by seed) and the trials per policy a
   t-test needs to detect the observed effect.
4. ACR against its ablations (push_always: no map; push_fixed: a fixed push probability) and
   against the two policies that ask what discriminates (oracle: pushes only the true faulty
   body, an upper bound not implementable on a robot; acr_trips: a map of trips, not contacts),
   run as policies 2-5 beside the paper's two: Welch t and a bootstrap ratio, whatever the answer.

Seeds: trial ``i`` of policy ``m`` (0 Baseline, 1 ACR, 2 push_always, 3 push_fixed, 4 oracle, 5 acr_trips)
runs under ``SeedSequence(--seed, spawn_key=(m, i))`` (the child
``SeedSequence(--seed).spawn(6)[m].spawn(trials)[i]``), so the policies' trials are independent,
as physical trials are. The paper's design is trials 0-2 of each
policy. Outputs go to ``--out`` (default ``data/results/anova``).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from acr_des import Params, plots, study
from acr_des.analysis import stats
from acr_des.experiment import SUMMARY_DOC

POLICIES = ("baseline", "acr")
# ablations of ACR (issue 8): the same pushes without the map (push_always) or at a fixed
# probability (push_fixed); run beside the paper's two, compared with ACR in part 4
# and (issue 17) what discriminates: oracle (pushes only the true body: an upper bound, NOT
# implementable on a robot) and acr_trips (a map of trips); rows 4 and 5, so rows 0-3 keep their seeds
CONTROLS = ("push_always", "push_fixed", "oracle", "acr_trips")
PAPER_TRIALS = 3
MAP_TIMES_S = (30.0, 60.0, 120.0, 180.0)
CUM_STEP_S = 10.0


# --- running ----------------------------------------------------------------------------


def run_all(base: Params, args: argparse.Namespace) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, pd.DataFrame]]:
    """(trials, deposits, detail tables) of every trial of every policy.

    Trial ``i`` of policy ``m`` (its index in POLICIES) runs under ``SeedSequence(seed, spawn_key=(m,
    i))``: one sweep row per policy, no common random numbers (the two policies' trials are
    independent, as physical trials are). The paper's trials 0-2 run once more with the
    trajectory and contact maps recorded (same seeds; recording changes no result); their
    ``trajectory``, ``fault_track``, ``maps`` and ``contacts`` make the figures.
    """
    rows = pd.DataFrame({"policy": [*POLICIES, *CONTROLS]})  # rows 0, 1 keep the paper policies' seeds
    df, tabs = study.run("trials", base, rows, args, seed_by=None, tables=("deposits",))
    tag = pd.DataFrame({"policy": df.policy, "trial": df.replicate})
    seed = pd.DataFrame(
        {"seed_entropy": df.root_seed, "seed_spawn_key": df.row.astype(str) + "/" + df.replicate.astype(str)}
    )
    summ = pd.concat([tag, seed, df[[k for k in SUMMARY_DOC if k != "wall_s"]]], axis=1)
    deposits = _tagged(tabs["deposits"], df)
    detail_base = base.with_overrides(
        {"trajectory_dt_s": 1.0, "map_snapshots_s": tuple(t for t in MAP_TIMES_S if t < base.duration_s)}
    )
    names = ("trajectory", "fault_track", "maps", "contacts")
    d_df, d_tabs = study.run(
        "detail",
        detail_base,
        rows[rows.policy.isin(POLICIES)],
        args,
        seed_by=None,
        tables=names,
        replicates=PAPER_TRIALS,
    )
    detail = {name: _tagged(d_tabs[name], d_df) for name in names}
    return summ, deposits, detail


def _tagged(table: pd.DataFrame, df: pd.DataFrame) -> pd.DataFrame:
    """A sweep table with ``policy`` and ``trial`` instead of the sweep's ``row`` and ``replicate``."""
    policy = df.drop_duplicates("row").set_index("row").policy
    out = table.sort_values(["row", "replicate"], kind="stable")
    out = out.assign(policy=policy.reindex(out.row).to_numpy(), trial=out.replicate.to_numpy())
    return out.drop(columns=["row", "replicate"]).reset_index(drop=True)


# --- statistics ------------------------------------------------------------------------


def _row(part: str, quantity: str, policy: str, value: float, **kw: Any) -> dict[str, Any]:
    return {"part": part, "quantity": quantity, "policy": policy, "value": value, **kw}


def _fmt_df(*d: float) -> str:
    return ", ".join(f"{x:.3g}" if not float(x).is_integer() else f"{int(x)}" for x in d)


def _mean_row(part: str, summ: pd.DataFrame, policy: str) -> dict[str, Any]:
    x = summ.loc[summ.policy == policy, "pellets_at_30min"]
    return _row(part, "mean pellets at 30 min (sd)", policy, x.mean(), detail=f"sd {x.std(ddof=1):.3g}, n {len(x)}")


def comparison_rows(part: str, summ: pd.DataFrame, bins: pd.DataFrame, n_boot: int, seed: int) -> list[dict[str, Any]]:
    rows = [_mean_row(part, summ, m) for m in POLICIES]
    w, welch, ratio = _acr_against(part, summ, "baseline", "Baseline", n_boot, seed, paper="nearly 2")
    cohen = _row(part, "Cohen's d, pellets at 30 min", "both", w.cohen_d, detail=f"Hedges g {w.hedges_g:.3g}")
    rows += [welch, cohen, ratio]
    two = stats.two_way_anova(bins, "pellets", "policy", "bin")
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


def ablation_rows(part: str, summ: pd.DataFrame, n_boot: int, seed: int) -> list[dict[str, Any]]:
    """ACR against each ablation: Welch t on pellets at 30 min and a bootstrap ratio, whatever the answer.

    The trials are independent (no common random numbers), so the intervals are unpaired.
    """
    rows = []
    for ctl in CONTROLS:
        if not (summ.policy == ctl).any():
            continue
        _, welch, ratio = _acr_against(part, summ, ctl, ctl, n_boot, seed, paper="not in the paper", verdict=True)
        rows += [_mean_row(part, summ, ctl), welch, ratio]
    return rows


def _acr_against(
    part: str, summ: pd.DataFrame, ref: str, name: str, n_boot: int, seed: int, *, paper: str, verdict: bool = False
) -> tuple[pd.Series, dict[str, Any], dict[str, Any]]:
    """ACR against policy ``ref`` (shown as ``name``) on pellets at 30 min: (the Welch t row of
    :func:`acr_des.analysis.stats.welch_ttest`, a results row of it, a results row of the bootstrap ratio)."""
    w = stats.welch_ttest(summ, "pellets_at_30min", "policy", ref, "acr").iloc[0]
    welch = _row(part, f"Welch t, pellets at 30 min (ACR - {name})", "both", w["T"], df=_fmt_df(w.dof), p=w.p)
    b = stats.bootstrap_ratio(summ, "pellets_at_30min", "policy", "acr", ref, n_boot=n_boot, seed=seed).iloc[0]
    detail = f"bootstrap {b.ci:.0%} ({b.n_boot} resamples)"
    if verdict:
        better = "ACR better" if b.ci_low > 1 else "ACR worse" if b.ci_high < 1 else "no detectable difference"
        detail += f": {better}"
    label = f"ratio ACR / {name}, pellets at 30 min"
    ratio = _row(part, label, "both", b.ratio, ci_low=b.ci_low, ci_high=b.ci_high, detail=detail, paper=paper)
    return w, welch, ratio


def analyse(
    summ: pd.DataFrame, deposits: pd.DataFrame, base: Params, args: argparse.Namespace
) -> dict[str, pd.DataFrame]:
    controls = summ[summ.policy.isin(CONTROLS + ("acr",))]
    summ = summ[summ.policy.isin(POLICIES)].sort_values(["policy", "trial"], kind="stable")
    deposits = deposits[deposits.policy.isin(POLICIES)]
    keys = summ[["policy", "trial"]]
    by = ("policy", "trial")
    bins = stats.pellets_per_bin(deposits, keys, args.bin_s, base.duration_s, by=by)
    paper_summ, paper_bins = summ[summ.trial < PAPER_TRIALS], bins[bins.trial < PAPER_TRIALS]
    n = args.replicates
    rows: list[dict[str, Any]] = []

    part1 = f"1. paper design ({PAPER_TRIALS} trials, {args.bin_s:g} s bins)"
    paper_anova = []
    for m in POLICIES:
        a = stats.one_way_anova(paper_bins[paper_bins.policy == m], "pellets", "trial").assign(policy=m)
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
    rows += comparison_rows(
        f"2. between policies ({PAPER_TRIALS} trials)", paper_summ, paper_bins, args.boot, args.seed
    )
    rows += comparison_rows(f"2. between policies ({n} trials)", summ, bins, args.boot, args.seed)

    part3 = f"3. many trials ({n} per policy)"
    draws = []
    for k, m in enumerate(POLICIES):
        b = bins[bins.policy == m]
        # control: the same bins shuffled across trials within each time bin (no trial identity left)
        null = stats.shuffle_trials(b, "pellets", "trial", "bin", seed=args.seed + 100 + k)
        for kind, data in (("simulated trials", b), ("control: bins shuffled across trials", null)):
            d = stats.anova_p_draws(data, "pellets", "trial", n_draws=args.draws, seed=args.seed + k)
            draws.append(d.assign(policy=m, kind=kind))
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
    d_obs = stats.welch_ttest(summ, "pellets_at_30min", "policy", "baseline", "acr").iloc[0].cohen_d
    d_paper = stats.welch_ttest(paper_summ, "pellets_at_30min", "policy", "baseline", "acr").iloc[0].cohen_d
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
                f"trials per policy for power {r.power:g} at alpha 0.05 (d = {r.effect_size:.3g} from {r.effect_from})",
                "both",
                r.n_needed,
                detail=f"exact {r.n_per_group:.2f}"
                if math.isfinite(r.n_per_group)
                else f"2 suffice, the fewest a t-test takes: power {stats.achieved_power(r.effect_size, 2):.3f} at 2",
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
    rows += ablation_rows(f"4. ACR against its ablations ({n} trials)", controls, args.boot, args.seed)
    table = pd.DataFrame(rows)
    for c in ("df", "p", "ci_low", "ci_high", "detail", "paper"):
        if c not in table:
            table[c] = np.nan
    table = table[["part", "quantity", "policy", "value", "df", "p", "ci_low", "ci_high", "detail", "paper"]]
    times = np.arange(0.0, base.duration_s + CUM_STEP_S / 2, CUM_STEP_S).tolist()
    cum = stats.cumulative_pellets(deposits, keys, times, by=by)
    return {
        "results": table,
        "trials": pd.concat([summ, controls[controls.policy != "acr"]], ignore_index=True),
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
            bits = [f"{r.policy:<8}", f"{r.quantity:<72}", f"{_cell(r.value):>8}"]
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


def figures(detail: dict[str, pd.DataFrame], out: dict[str, pd.DataFrame], base: Params, folder: Path) -> list[Path]:
    paths = []

    def save(fig: Any, name: str) -> None:
        paths.append(folder / name)
        study.save_figure(fig, paths[-1], dpi=130)

    cum = out["cumulative"]
    save(
        plots.cumulative_pellets(cum[cum.trial < PAPER_TRIALS], title="Paper design: 3 trials per policy"),
        "fig_cumulative_3trials.png",
    )
    save(
        plots.cumulative_pellets(cum, title=f"All {out['trials'].trial.nunique()} trials per policy"),
        "fig_cumulative_all.png",
    )
    final = out["trials"].rename(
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
        plots.fault_final_summary(
            final,
            tunnel_length_cm=base.tunnel_length_cm,
            title=f"Final configuration of the faulty robot, all {final.trial.nunique()} trials per policy",
        ),
        "fig_fault_final_all.png",
    )
    first = {name: t[t.trial == 0] for name, t in detail.items()}
    save(plots.space_time(first["trajectory"], first["fault_track"], duration_s=base.duration_s), "fig_space_time.png")
    maps = first["maps"]
    if len(maps[maps.policy == "acr"]):
        # the robot that touched the faulty robot most often by the last snapshot
        c = first["contacts"]
        c = c[(c.policy == "acr") & (c.true_type == "fault") & (c.time_s <= max(MAP_TIMES_S))]
        rid = int(c.robot.value_counts().idxmax()) if len(c) else 0
        maps = maps[(maps.policy == "acr") & (maps.robot == rid)]
        ft = first["fault_track"]
        ft = ft[ft.policy == "acr"].sort_values("time_s", kind="stable")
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
    ap = study.parser(__doc__)
    ap.add_argument("--bin-s", type=float, default=stats.PAPER_BIN_S, help="ANOVA time-bin width in s (the paper's df)")
    ap.add_argument("--draws", type=int, default=2000, help="random 3-trial draws for the p-value distribution")
    ap.add_argument("--boot", type=int, default=5000, help="bootstrap resamples for the ratio's interval")
    ap.add_argument("--scenario", default="paper", help="scenario to run")
    study.add_common(ap, study="anova", replicates=100, duration=False)
    for action in ap._actions:
        if action.dest == "replicates":
            action.help = "trials per policy for parts 2-3 (>= 4; the first 3 are the paper's)"
    args = ap.parse_args(argv)
    study.check_common(args, min_replicates=PAPER_TRIALS + 1)
    return args


def check_args(args: argparse.Namespace, base: Params) -> None:
    if args.draws < 1 or args.boot < 10:
        study.fail("--draws must be >= 1 and --boot >= 10")
    n_bins = base.duration_s / args.bin_s if args.bin_s > 0 else math.nan
    if not (math.isfinite(n_bins) and abs(n_bins - round(n_bins)) < 1e-9 and round(n_bins) >= 2):
        study.fail(f"--bin-s {args.bin_s:g}: must divide the {base.duration_s:g} s run into at least 2 whole bins")
    if not base.faults:
        study.fail(f"--scenario {args.scenario}: has no faulty robot; this study needs one")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    base = study.load_base(args)
    check_args(args, base)
    out_dir = study.out_dir(args)
    t0 = time.perf_counter()
    summ, deposits, detail = run_all(base, args)
    t_run = time.perf_counter() - t0
    out = analyse(summ, deposits, base, args)
    for name in ("results", "trials", "bins", "paper_anova", "p_draws", "power"):
        study.write_table(out[name], out_dir / f"{name}.csv")
    study.write_text(
        out_dir / "results.md",
        f"# The paper's ANOVA study\n\n{args.replicates} trials per policy of scenario `{args.scenario}`, "
        f"seed {args.seed}, {args.bin_s:g} s bins; the paper's design is trials 0-{PAPER_TRIALS - 1}.\n\n"
        + markdown(out["results"]),
    )
    figs = figures(detail, out, base, out_dir)
    study.write_provenance(
        out_dir,
        "anova",
        args,
        base,
        {
            "policies": list(POLICIES),
            "controls": list(CONTROLS),
            "paper_trials": list(range(PAPER_TRIALS)),
            "map_snapshots_s": list(MAP_TIMES_S),
            "run_wall_s": round(t_run, 3),
            "outputs": sorted(p.name for p in out_dir.iterdir() if p.suffix in (".csv", ".md", ".png")),
        },
        argv=argv,
        seed_rule="SeedSequence(root_seed, spawn_key=(policy index in [baseline, acr, push_always, push_fixed, "
        "oracle, acr_trips], "
        "trial)); no common random numbers: the policies' trials are independent",
    )
    print_table(out["results"])
    print(f"\n{len(summ)} replicates in {t_run:.1f} s; wrote {len(figs)} figures and tables to {out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
