"""What sensing noise costs ACR, and which contact-map parameters matter: one-at-a-time and Sobol.

    python studies/sensing.py                         # default, about 1-2 min on 2 cores
    python studies/sensing.py --replicates 3 --sobol-n 16 --sobol-replicates 2 --duration 600

One-at-a-time (OAT): each parameter in turn over a range of levels, the others at the base
scenario's values; ACR, and Baseline for the two sensing parameters (Baseline has no map, but
a misread contact type changes its reversals too). Global: a Saltelli/Sobol design (SALib) over
all seven parameters at once, replicates per point on independent seeds, and the first/total-order
indices of the mean output with the replicate noise taken out (acr_des.analysis.sobol_stochastic).

Writes under data/results/sensing/: oat_runs.parquet, oat.csv (mean and 95% CI per level),
tornado.csv, sobol_design.csv (every design point and its output), sobol_indices.csv,
summary.md, oat_curves.png, tornado.png, sobol_indices.png and provenance.json.

Seeds (common random numbers): replicate ``rep`` of every one-at-a-time level, of every
parameter and both policies, runs under ``SeedSequence(root_seed, spawn_key=(0, rep))``; so
replicate ``rep`` of Sobol design point ``i`` runs under ``SeedSequence(root_seed, spawn_key=(i, rep))``
(independent noise per point; before issue 27 every point shared the seeds of (0, rep)).
"""

from __future__ import annotations

import argparse

import pandas as pd

from acr_des import Params, study
from acr_des.analysis import mean_ci, sobol_stochastic, tornado_table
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
    if args.sobol_replicates < 2:
        study.fail(f"--sobol-replicates = {args.sobol_replicates} must be >= 2 (the noise is estimated from them)")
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
    study.write_table(oat_runs, out / "oat_runs.parquet")
    oat = mean_ci(oat_runs, ["parameter", "level", "default", "policy"], VALUE)
    study.write_table(oat, out / "oat.csv")
    acr = oat[oat.policy == "acr"]
    ref = float(acr[acr.level == acr.default][["mean"]].mean().iloc[0])
    torn = tornado_table(acr)
    study.write_table(torn, out / "tornado.csv")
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
        study.write_table(sobol_points, out / "sobol_design.csv")
        study.write_table(indices, out / "sobol_indices.csv")
        fig = sobol_bars(
            indices.assign(parameter=indices.parameter.map(labels)),
            title=f"Sobol indices of ACR's {value_label} (N = {args.sobol_n})",
            note=SOBOL_NOTE.format(reps=args.sobol_replicates, share=share, n=args.sobol_n),
        )
        study.save_figure(fig, out / "sobol_indices.png")
    else:
        share = float("nan")

    study.write_text(out / "summary.md", _summary(oat, torn, indices, ref, share, args, labels))
    study.write_provenance(
        out,
        STUDY,
        args,
        base,
        {
            "oat_levels": {k: v[1] for k, v in PARAMS.items()},
            "sobol_bounds": {k: v[2] for k, v in PARAMS.items()},
            "sobol": {
                "N": args.sobol_n,
                "replicates_per_point": args.sobol_replicates,
                "calc_second_order": False,
                "estimator": "mean-output indices, replicate noise taken out (acr_des.analysis.sobol_stochastic)",
                "seeds": "independent per design point",
            },
            "output": VALUE,
        },
        argv=argv,
        seed_rule="SeedSequence(root_seed, spawn_key=(0, rep)) for every OAT level and policy; "
        "(i, rep) for Sobol point i",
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
    from SALib.sample import sobol as sobol_sample

    names = list(PARAMS)
    problem = {"num_vars": len(names), "names": names, "bounds": [list(PARAMS[n][2]) for n in names]}
    x = sobol_sample.sample(problem, args.sobol_n, calc_second_order=False, seed=args.seed)
    # Independent seeds per design point (seed_by=None: each row its own seed group), so that the
    # replicate noise of two points is independent and the estimator can take it out exactly
    # (acr_des.analysis.sobol_stochastic); the indices are those of the mean output.
    points = pd.DataFrame(x.astype(float), columns=names)
    df, _ = study.run("sobol", base, points, args, seed_by=None, replicates=args.sobol_replicates)
    runs = pd.DataFrame({"point": df.row.to_numpy(), "rep": df.replicate.to_numpy(), VALUE: df[VALUE].to_numpy()})
    indices, noise_share = sobol_stochastic(runs, names, value=VALUE, seed=args.seed)
    y = runs.groupby("point")[VALUE].mean().sort_index().to_numpy(float)
    sd = runs.groupby("point")[VALUE].std(ddof=1).sort_index().to_numpy(float)
    design = pd.DataFrame(x, columns=names).assign(**{VALUE: y, f"{VALUE}_sd": sd})
    return indices, design, noise_share


SOBOL_NOTE = (
    "Indices of the mean output over {reps} replicates per point (independent seeds per point), with the "
    "replicate noise ({share:.0%} of the averaged output's variance) taken out of the estimators; 95% "
    "bootstrap intervals over the {n} base samples, cut to [0, 1] where every index lies."
)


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
            "## Global (Sobol)",
            "",
            f"Saltelli design (SALib) with N = {args.sobol_n} ({args.sobol_n * (len(PARAMS) + 2)} points), "
            f"{args.sobol_replicates} replicates per point on independent seeds; bounds in provenance.json.",
            f"About {noise_share:.0%} of the averaged output's variance is replicate noise that no parameter explains.",
            "The indices are those of the mean output: the estimators take that noise out (the noise of",
            "independent replicates adds exactly its variance to the total-order estimator and nothing to the",
            "first-order one; acr_des.analysis.sobol_stochastic). S1/ST are cut to [0, 1], where every index lies",
            "(S1_raw/ST_raw: before the cut); lo/hi are 95% bootstrap intervals over the base samples, cut likewise.",
            "",
            study.markdown_table(indices.assign(parameter=indices.parameter.map(labels))),
            "",
        ]
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
