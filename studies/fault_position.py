"""Where the faulty robot is: initial position x angle, every policy, with a no-fault reference.

    python studies/fault_position.py                  # default grid, about 1-2 min on 2 cores
    python studies/fault_position.py --replicates 4 --x 60,240 --theta 0,90 --duration 600

Writes under data/results/fault_position/: runs.parquet (one row per replicate), cells.csv
(means per policy x position x angle), gain.csv (paired ACR - Baseline and acr_share - Baseline
per cell), summary.md (which configurations ACR helps, where it cannot, the no-fault cost),
heatmaps (pellets, ratio to Baseline, final displacement, final angle) and provenance.json;
``--replot`` redraws the heatmaps from cells.csv and gain.csv.

Seeds: configuration 0 is the no-fault reference, configuration 1 + i the i-th placement (x
outer, angle inner); every policy of a configuration shares its seeds (see acr_des/study).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pandas as pd
from matplotlib.figure import Figure

from acr_des import Fault, Params, study
from acr_des.analysis import gains_over_baseline, paired_gain
from acr_des.errors import AcrError
from acr_des.plots import heatmaps

STUDY = "fault_position"
POLICIES = ("baseline", "acr", "acr_share", "push_always", "push_fixed", "oracle", "acr_trips")
# ACR without its map, and at a fixed push probability (issue 8); what discriminates (issue 17):
# oracle pushes only the true faulty body (an upper bound, NOT implementable on a robot), acr_trips
# maps trips instead of contacts
ABLATIONS = ("push_always", "push_fixed", "oracle", "acr_trips")


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = study.parser(__doc__)
    ap.add_argument("--x", default="20,60,100,150,200,240,280", help="faulty robot centres (cm, comma-separated)")
    ap.add_argument("--theta", default="0,15,30,45,60,75,90", help="initial angles (deg in [0, 90], 0 = parallel)")
    ap.add_argument("--policies", default=",".join(POLICIES), help="policies to compare (baseline is always run)")
    ap.add_argument("--scenario", default="paper", help="base scenario (its faults are replaced)")
    study.add_replot(ap)
    return study.parse(ap, argv, study=STUDY, replicates=20)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    xs = study.parse_floats(args.x, "--x")
    thetas = study.parse_floats(args.theta, "--theta", lo=0.0, hi=90.0)
    policies = study.parse_policies(args.policies)
    base = study.load_base(args)
    if args.replot:
        _draw(study.out_dir(args), base.duration_s)
        return 0
    configs: list[tuple[dict[str, Any], dict[str, Any]]] = [
        ({"x_cm": -1.0, "theta_deg": -1.0, "fault": "none"}, {"faults": []})
    ]
    for x in xs:
        for th in thetas:
            configs.append(({"x_cm": x, "theta_deg": th, "fault": "faulty"}, {"faults": [Fault(x_cm=x, theta_deg=th)]}))
    _check_placements(base, configs)
    rows, labels, seed_by = study.design(configs, policies)
    out = study.out_dir(args)
    df, _ = study.run(STUDY, base, rows, args, seed_by=seed_by)
    runs = study.summaries(df, labels)
    runs["displacement_cm"] = runs.fault_x_cm - runs.fault_x0_cm

    study.write_table(runs, out / "runs.parquet")
    faulty = runs[runs.fault == "faulty"]
    cells = (
        faulty.groupby(["policy", "x_cm", "theta_deg"], sort=False)
        .agg(
            pellets=("pellets_at_30min", "mean"),
            pellets_sd=("pellets_at_30min", "std"),
            displacement_cm=("displacement_cm", "mean"),
            final_theta_deg=("fault_theta_deg", "mean"),
            exited_share=("fault_exited", "mean"),
            n=("rep", "size"),
        )
        .reset_index()
    )
    study.write_table(cells, out / "cells.csv")
    gain = gains_over_baseline(faulty, ["x_cm", "theta_deg"], policies)
    study.write_table(gain, out / "gain.csv")
    nofault = runs[runs.fault == "none"]
    nf_gain = gains_over_baseline(nofault, ["fault"], policies)
    study.write_table(nf_gain, out / "no_fault.csv")
    ablation = acr_vs_ablations(runs, policies)
    study.write_table(ablation, out / "ablation.csv")

    _draw(out, base.duration_s)
    study.write_text(
        out / "summary.md",
        _summary(cells, gain, nf_gain, nofault, args, base.tunnel_length_cm, 2 * base.robot_length_cm)
        + _ablation_summary(ablation),
    )
    study.write_provenance(
        out,
        STUDY,
        args,
        base,
        {"x_cm": xs, "theta_deg": thetas, "policies": policies, "n_runs": len(runs)},
        argv=argv,
    )
    print(f"{STUDY}: {len(runs)} runs -> {out}")
    print(_headline(gain, nf_gain))
    return 0


def acr_vs_ablations(runs: pd.DataFrame, policies: list[str]) -> pd.DataFrame:
    """ACR against each ablation it was run with, paired on seeds: per placement, over all placements, no fault.

    Returns :func:`acr_des.analysis.paired_gain`'s columns plus ``reference`` (the ablation) and
    ``scope`` (``placement``, ``all placements`` or ``no fault``). Over all placements every
    (placement, replicate) is one pair: placements run under independent seeds.
    """
    parts = []
    if "acr" not in policies:
        return pd.DataFrame()
    runs = runs.assign(pair=runs.x_cm.astype(str) + "/" + runs.theta_deg.astype(str) + "/" + runs.rep.astype(str))
    faulty, nofault = runs[runs.fault == "faulty"], runs[runs.fault == "none"]
    for ctl in (c for c in ABLATIONS if c in policies):
        kw = {"policy": "acr", "reference": ctl}
        per = paired_gain(faulty, ["x_cm", "theta_deg"], **kw).assign(scope="placement")
        pooled = paired_gain(faulty, ["fault"], pair="pair", **kw).assign(scope="all placements")
        none = paired_gain(nofault, ["fault"], **kw).assign(scope="no fault")
        parts += [df.assign(reference=ctl) for df in (pooled, none, per)]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def _ablation_summary(ab: pd.DataFrame) -> str:
    if not len(ab):
        return ""
    lines = [
        "",
        "## ACR against its ablations",
        "",
        "push_always pushes on every robot contact on the way home (no map); push_fixed pushes with a fixed",
        "probability; oracle pushes only the true faulty body (an upper bound on what discrimination is worth,",
        "NOT implementable on a robot); acr_trips is ACR whose map counts trips, not contacts.",
        "Paired on seeds; the verdict reads the 95% t interval of ACR - ablation.",
        "",
    ]
    for ctl, g in ab.groupby("reference", sort=False):
        for scope in ("all placements", "no fault"):
            r = g[g.scope == scope].iloc[0]
            lines.append(
                f"- ACR - {ctl}, {scope}: {r['diff']:+.2f} pellets, 95% CI [{r.diff_lo:+.2f}, {r.diff_hi:+.2f}] "
                f"(n = {int(r.n)}): {r.verdict}."
            )
        per = g[g.scope == "placement"].verdict.value_counts()
        lines.append(f"- per placement, ACR vs {ctl}: " + ", ".join(f"{v}: {n}" for v, n in per.items()) + ".")
    return "\n".join(lines) + "\n"


def _check_placements(base: Params, configs: list[tuple[dict[str, Any], dict[str, Any]]]) -> None:
    """Fail early, with the core's message, on a faulty robot that cannot be placed (Params checks it)."""
    for _, ov in configs:
        try:
            study.make_params(base, ov)
        except AcrError as e:
            study.fail(str(e))


def _draw(out: Path, duration_s: float) -> None:
    """Draw the heatmaps from the tables under ``out``: a run and ``--replot`` share this code and these bytes."""
    cells, gain = study.read_tables(out, "cells", "gain")
    for name, fig in _figures(cells, gain, duration_s).items():
        study.save_figure(fig, out / f"{name}.png")


def _figures(cells: pd.DataFrame, gain: pd.DataFrame, duration_s: float) -> dict[str, Figure]:
    minutes = f"{duration_s / 60:g} min"
    kw: dict[str, Any] = {"x": "x_cm", "y": "theta_deg", "facet": "policy",
                          "xlabel": "faulty robot centre x (cm; face at right)",
                          "ylabel": "initial angle (deg, 0 = parallel)"}  # fmt: skip
    figs: dict[str, Figure] = {
        "pellets_heatmap": heatmaps(cells, value="pellets", cbar_label=f"mean pellets at {minutes}",
                                    suptitle=f"Pellets deposited by {minutes}, by faulty robot placement", **kw),
        "displacement_heatmap": heatmaps(cells, value="displacement_cm", center=0.0, fmt="{:.0f}",
                                         cbar_label="mean final - initial x (cm; < 0 toward home)",
                                         suptitle="Where contacts moved the faulty robot", **kw),
        "final_angle_heatmap": heatmaps(cells, value="final_theta_deg", fmt="{:.0f}",
                                        cbar_label="mean final angle (deg, 0 = parallel)",
                                        suptitle="Faulty robot's final angle", **kw),
    }  # fmt: skip
    if len(gain):
        figs["ratio_heatmap"] = heatmaps(
            gain, value="ratio", ratio=True, fmt="{:.2f}", cbar_label=f"mean pellets ratio to Baseline at {minutes}",
            titles={"acr": "ACR / Baseline", "acr_share": "ACR + map sharing / Baseline"},
            suptitle="Gain over Baseline (blue > 1: better than Baseline)", interval=("diff_lo", "diff_hi"),
            interval_of="the paired difference in pellets (policy - Baseline)",
            blank=_blank_note(gain), **kw,
        )  # fmt: skip
    return figs


def _blank_note(gain: pd.DataFrame) -> str | None:
    """Why a ratio cell is blank: neither policy deposited a pellet there (0 / 0), and where that happens."""
    empty = gain[gain.ratio.isna()]
    if empty.empty:
        return None
    where = ", ".join(f"{x:g} cm" for x in sorted(empty.x_cm.unique()))
    angles = sorted(empty.theta_deg.unique())
    return (f"no pellets under either policy (0 / 0: at {where}, angles {angles[0]:g}-{angles[-1]:g} deg, the "
            "body leaves no digging room)")  # fmt: skip


def _headline(gain: pd.DataFrame, nf_gain: pd.DataFrame) -> str:
    lines = []
    for pol, g in gain.groupby("policy", sort=False):
        counts = g.verdict.value_counts().to_dict()
        lines.append(f"  {pol} vs baseline over {len(g)} placements: {counts}; ratio median {g.ratio.median():.2f}")
    for r in nf_gain.itertuples(index=False):
        lines.append(
            f"  no fault: {r.policy} - baseline = {r.diff:+.2f} pellets "
            f"[{r.diff_lo:+.2f}, {r.diff_hi:+.2f}] ({r.verdict})"
        )
    return "\n".join(lines)


def _summary(
    cells: pd.DataFrame,
    gain: pd.DataFrame,
    nf_gain: pd.DataFrame,
    nofault: pd.DataFrame,
    args: argparse.Namespace,
    length_cm: float,
    face_cm: float,
) -> str:
    lines = [
        "# Fault position study",
        "",
        f"{args.replicates} replicates per placement and policy; "
        "every policy of a placement runs under the same seeds,",
        "so the comparison to Baseline is paired. Verdict: the 95% t interval of the mean paired difference in",
        "pellets at the end of the run lies above 0 (helps), below 0 (hurts), or covers 0 (no detectable difference).",
        "No correction for the many placements: read single cells with care (about 1 in 20 may flip by chance).",
        "",
    ]
    for pol, g in gain.groupby("policy", sort=False):
        counts = g.verdict.value_counts()
        lines += [f"## {pol} against Baseline", ""]
        lines.append(", ".join(f"{v}: {n}" for v, n in counts.items()) + f" of {len(g)} placements.")
        for verdict in ("helps", "hurts"):
            sel = g[g.verdict == verdict]
            if len(sel):
                where = "; ".join(
                    f"x = {x:g} cm at theta = {', '.join(f'{t:g}' for t in part.theta_deg)} deg"
                    for x, part in sel.groupby("x_cm")
                )
                lines.append(f"It {verdict} at {where}.")
        best = g.loc[g.ratio.idxmax()] if g.ratio.notna().any() else None
        if best is not None:
            lines.append(f"Largest ratio {best.ratio:.2f} at x = {best.x_cm:g} cm, theta = {best.theta_deg:g} deg.")
        face = g[g.x_cm >= length_cm - face_cm]
        rest = g[g.x_cm < length_cm - face_cm]
        if len(face) and len(rest):
            lines.append(
                f"Faulty robot within {face_cm:g} cm of the face (a dead end: it can only be pushed toward home): "
                f"mean ratio {face.ratio.mean():.2f} ("
                + ", ".join(f"{v}: {n}" for v, n in face.verdict.value_counts().items())
                + f"), against {rest.ratio.mean():.2f} elsewhere."
            )
        lines += ["", study.markdown_table(g.drop(columns=["policy"])), ""]
    lines += ["## No faulty robot", ""]
    means = nofault.groupby("policy").pellets_at_30min.agg(["mean", "std", "size"]).reset_index()
    lines += [study.markdown_table(means), ""]
    for r in nf_gain.itertuples(index=False):
        lines.append(
            f"- {r.policy} - Baseline: {r.diff:+.2f} pellets, 95% CI [{r.diff_lo:+.2f}, {r.diff_hi:+.2f}], "
            f"ratio {r.ratio:.3f}: {r.verdict}."
        )
    lines += ["", "## Cell means", "", study.markdown_table(cells), ""]
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
