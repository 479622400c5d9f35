"""What sensing noise costs ACR, and which contact-map parameters matter: one-at-a-time and Sobol.

    python studies/sensing.py                         # default, about 1-2 min on 2 cores
    python studies/sensing.py --replicates 3 --sobol-n 16 --sobol-replicates 1 --duration 600

One-at-a-time (OAT): each parameter in turn over a range of levels, the others at the base
scenario's values; ACR, and Baseline for the two sensing parameters (Baseline has no map, but
a misread contact type changes its reversals too). Global: a Saltelli/Sobol design and
first/total-order indices from SALib over all seven parameters at once.

Writes under data/results/sensing/: oat_runs.parquet, oat.csv (mean and 95% CI per level),
tornado.csv, sobol_design.csv (every design point and its output), sobol_indices.csv,
summary.md, oat_curves.png, tornado.png, sobol_indices.png and provenance.json.

Seeds (common random numbers): replicate ``rep`` of every one-at-a-time level, of every
parameter and both policies, runs under ``SeedSequence(root_seed, spawn_key=(0, rep))``; so
does replicate ``rep`` of every Sobol design point. (Before the studies ran through
``acr_des.sweep``, parameter i used ``(i, rep)`` and the Sobol points ``(10000, rep)``.)
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from acr_des import Params, study
from acr_des.analysis import mean_ci, tornado_table
from acr_des.plots import oat_curves, sobol_bars, tornado

STUDY = "sensing"
# parameter -> (label, OAT levels, Sobol bounds)
PARAMS: dict[str, tuple[str, list[float], tuple[float, float]]] = {
    "sensing.misread_probability": ("contact-type misread probability", [0.0, 0.05, 0.1, 0.2, 0.3, 0.5], (0.0, 0.5)),
    "sensing.position_noise_cm": ("position noise sd (cm)", [0.0, 4.0, 8.0, 16.0, 32.0, 64.0], (0.0, 40.0)),
    "contact_map.weight": ("W, contact weight", [0.25, 0.5, 1.0, 2.0, 4.0], (0.25, 4.0)),
    "contact_map.decay": ("beta, decay per interval", [0.0, 0.01, 0.05, 0.1, 0.2, 0.5], (0.0, 0.3)),
    "contact_map.decay_interval_s": ("dC, decay interval (s)", [2.0, 5.0, 10.0, 20.0, 60.0], (2.0, 60.0)),
    "contact_map.w_robot": ("w_r, robot-contact likelihood", [0.5, 0.6, 0.7, 0.8, 0.9, 1.0], (0.5, 1.0)),
    "contact_map.w_wall": ("w_w, wall-contact likelihood", [0.5, 0.6, 0.7, 0.8, 0.9, 1.0], (0.5, 1.0)),
}
SENSING = ("sensing.misread_probability", "sensing.position_noise_cm")
VALUE = "pellets_at_30min"


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = study.parser(__doc__)
    ap.add_argument("--scenario", default="paper", help="base scenario")
    ap.add_argument("--sobol-n", type=int, default=128, help="Saltelli base sample size N (a power of 2)")
    ap.add_argument("--sobol-replicates", type=int, default=4, help="replicates averaged per Sobol design point")
    ap.add_argument("--skip-sobol", action="store_true", help="one-at-a-time only")
    args = study.parse(ap, argv, study=STUDY, replicates=20)
    n = args.sobol_n
    if n < 2 or n & (n - 1):
        study.fail(f"--sobol-n = {n} must be a power of 2 >= 2 (Sobol sequences need it)")
    if args.sobol_replicates < 1:
        study.fail(f"--sobol-replicates = {args.sobol_replicates} must be >= 1")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    base = study.load_base(args, {"policy": "acr"})
    value_label = f"pellets deposited at {min(base.duration_s, 1800.0) / 60:g} min"
    defaults = base.flat()
    # unset map weights default to the sensor's accuracy: the level they really run at
    defaults["contact_map.w_robot"], defaults["contact_map.w_wall"] = base.map_weights
    out = study.out_dir(args)

    # --- one at a time; common random numbers: every level of every parameter shares the seeds
    rows, meta = [], []
    for name, (_, levels, _) in PARAMS.items():
        for lv in sorted(set(levels) | {float(defaults[name])}):
            for pol in ("baseline", "acr") if name in SENSING else ("acr",):
                rows.append({name: lv, "policy": pol})
                meta.append({"parameter": name, "level": lv, "default": float(defaults[name]), "config": 0})
    design = pd.DataFrame(rows)
    design = design.astype(object).where(design.notna(), None)
    df, _ = study.run("oat", base, design, args, seed_by=())
    oat_runs = study.summaries(df, pd.DataFrame(meta))
    oat_runs.to_parquet(out / "oat_runs.parquet", index=False)
    oat = mean_ci(oat_runs, ["parameter", "level", "default", "policy"], VALUE)
    oat.to_csv(out / "oat.csv", index=False)
    acr = oat[oat.policy == "acr"]
    ref = float(acr[acr.level == acr.default][["mean"]].mean().iloc[0])
    torn = tornado_table(acr)
    torn.to_csv(out / "tornado.csv", index=False)
    labels = {k: v[0] for k, v in PARAMS.items()}
    fig = oat_curves(oat, value="mean", value_label=value_label, labels=labels)
    fig.suptitle("ACR (and Baseline for sensing) against one parameter at a time; others at defaults", fontsize=10)
    study.save_figure(fig, out / "oat_curves.png")
    fig = tornado(
        torn.assign(parameter=torn.parameter.map(labels)),
        value_label=value_label,
        title=f"ACR, one parameter at a time ({args.replicates} replicates per level)",
    )
    study.save_figure(fig, out / "tornado.png")

    # --- global: Sobol
    indices = sobol_points = None
    if not args.skip_sobol:
        indices, sobol_points, share = _sobol(base, args)
        sobol_points.to_csv(out / "sobol_design.csv", index=False)
        indices.to_csv(out / "sobol_indices.csv", index=False)
        fig = sobol_bars(
            indices.assign(parameter=indices.parameter.map(labels)),
            title=f"Sobol indices of ACR's {value_label}\n(N = {args.sobol_n}, "
            f"{args.sobol_replicates} replicates per point; "
            f"replicate noise ~{share:.0%} of the output variance)",
        )
        study.save_figure(fig, out / "sobol_indices.png")
    else:
        share = float("nan")

    (out / "summary.md").write_text(_summary(oat, torn, indices, ref, share, args, labels))
    study.write_provenance(
        out,
        STUDY,
        args,
        base,
        {
            "oat_levels": {k: v[1] for k, v in PARAMS.items()},
            "sobol_bounds": {k: v[2] for k, v in PARAMS.items()},
            "sobol": {"N": args.sobol_n, "replicates_per_point": args.sobol_replicates, "calc_second_order": False},
            "output": VALUE,
        },
        argv=argv,
        seed_rule="SeedSequence(root_seed, spawn_key=(0, rep)) for every OAT level, policy and Sobol point",
    )
    print(
        f"{STUDY}: {len(oat_runs)} OAT runs"
        + (f", {len(sobol_points) * args.sobol_replicates} Sobol runs" if sobol_points is not None else "")
    )
    print(study.markdown_table(torn))
    if indices is not None:
        print(study.markdown_table(indices))
    return 0


def _sobol(base: Params, args: argparse.Namespace) -> tuple[pd.DataFrame, pd.DataFrame, float]:
    from SALib.analyze import sobol as sobol_analyze
    from SALib.sample import sobol as sobol_sample

    names = list(PARAMS)
    problem = {"num_vars": len(names), "names": names, "bounds": [list(PARAMS[n][2]) for n in names]}
    x = sobol_sample.sample(problem, args.sobol_n, calc_second_order=False, seed=args.seed)
    # Common random numbers: every design point runs under the same sobol_replicates seeds, so the
    # estimators' differences f(A) - f(AB_i) are not swamped by independent replicate noise.
    points = pd.DataFrame(x.astype(float), columns=names)
    df, _ = study.run("sobol", base, points, args, seed_by=(), replicates=args.sobol_replicates)
    runs = pd.DataFrame({"point": df.row.to_numpy(), "rep": df.replicate.to_numpy(), VALUE: df[VALUE].to_numpy()})
    y = runs.groupby("point")[VALUE].mean().sort_index().to_numpy(float)
    # Share of the averaged output's variance that is replicate noise, from the covariance of the
    # replicates across points: cov(f_r, f_r') estimates var(signal) when the noise is independent
    per_rep = runs.pivot_table(index="point", columns="rep", values=VALUE).to_numpy(float)
    noise_share = float("nan")
    if args.sobol_replicates > 1:
        cov = np.cov(per_rep, rowvar=False)
        off = cov[~np.eye(len(cov), dtype=bool)]
        var_g = max(float(off.mean()), 0.0)
        var_e = max(float(np.diag(cov).mean()) - var_g, 0.0)
        noise_share = (var_e / args.sobol_replicates) / (var_g + var_e / args.sobol_replicates)
    # SALib seeds its bootstrap only for a truthy seed: shift by one so --seed 0 is reproducible too
    si = sobol_analyze.analyze(problem, y, calc_second_order=False, seed=args.seed + 1)
    indices = pd.DataFrame(
        {"parameter": names, "S1": si["S1"], "S1_conf": si["S1_conf"], "ST": si["ST"], "ST_conf": si["ST_conf"]}
    )
    design = pd.DataFrame(x, columns=names).assign(**{VALUE: y})
    return indices.sort_values("ST", ascending=False).reset_index(drop=True), design, noise_share


def _summary(
    oat: pd.DataFrame,
    torn: pd.DataFrame,
    indices: pd.DataFrame | None,
    ref: float,
    noise_share: float,
    args: argparse.Namespace,
    labels: dict[str, str],
) -> str:
    lines = [
        "# Sensing and contact-map sensitivity of ACR",
        "",
        f"Output: {VALUE}, ACR at the paper scenario unless stated. At the defaults ACR deposits {ref:.2f} on average.",
        "",
        "## One at a time",
        "",
        f"{args.replicates} replicates per level. Range of the mean over the levels tried (largest first); a range",
        "smaller than about twice the typical 95% half-width is not distinguishable from noise.",
        "",
        study.markdown_table(torn.assign(parameter=torn.parameter.map(labels))),
        "",
    ]
    for name in SENSING:
        part = oat[oat.parameter == name].pivot_table(index="level", columns="policy", values="mean")
        lines += [f"### {labels[name]}", "", study.markdown_table(part.reset_index()), ""]
    if indices is not None:
        lines += [
            "## Global (Sobol, SALib)",
            "",
            f"Saltelli design with N = {args.sobol_n} ({args.sobol_n * (len(PARAMS) + 2)} points), "
            f"{args.sobol_replicates} replicate(s) averaged per point, the same seeds at every point",
            "(common random numbers); bounds in provenance.json. From the covariance of the replicates across",
            f"points, about {noise_share:.0%} of",
            "the averaged output's variance is replicate noise that no parameter explains; it inflates the",
            "total-order indices (mostly) and widens the intervals. Read S_T well below that share as 'no effect'.",
            "",
            study.markdown_table(indices.assign(parameter=indices.parameter.map(labels))),
            "",
        ]
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
