"""Does the map tell the faulty body from active robots, and is that worth pushes? ``python studies/discrimination.py``.

    python studies/discrimination.py                  # default grid, 80 replicates: about 3 min on 2 cores
    python studies/discrimination.py --replicates 4 --wall-rates 0.005,0.02 --misread 0,0.2 --duration 600

A grid of ``wall_contact_rate`` (wall contacts per cell outside the face zone, a judgement
value) x ``sensing.misread_probability`` (the map's weights follow it: w_r = w_w = 1 - misread).
In every cell of the grid four policies run under the same seeds (common random numbers):

- ``acr``: the paper's map, push with probability R_c;
- ``acr_trips``: the map counts trips that met something at a place, not contacts;
- ``push_always``: push at every triggering contact on the way home (no map);
- ``oracle``: push only the true faulty body: an upper bound on what discrimination is worth,
  NOT implementable on a robot (it reads the true contact type).

Discrimination: at the contacts of robots going home whose true type is the faulty body
(positives) or an active robot (negatives), the AUC of the R_c a robot's map gave (Mann-Whitney
U / (n_pos n_neg); 0.5 = no discrimination), for ACR and acr_trips; ``contacts = triggering``
keeps only those sensed as robot-robot (the ones where R_c decides a push, by default), ``all``
every one. Intervals: percentile bootstrap over replicates (``acr_des.analysis.discrimination``).
Pellets at 30 min: mean and 95% t interval per policy, and paired differences (same seeds).

Writes under data/results/discrimination/: runs.parquet (one row per replicate), auc.csv,
pellets.csv, paired.csv, summary.md, sensitivity.png and provenance.json.

Seeds: configuration i of the grid (wall rate outer, misread inner) runs replicate ``rep`` of
every policy under ``SeedSequence(root_seed, spawn_key=(i, rep))``.
"""

from __future__ import annotations

import argparse
from typing import Any

import pandas as pd

from acr_des import study
from acr_des.analysis import discrimination, mean_ci, paired_gain
from acr_des.plots import sensitivity_curves

STUDY = "discrimination"
MAP_POLICIES = ("acr", "acr_trips")  # their contacts are kept: R_c per contact
PUSH_POLICIES = ("push_always", "oracle")  # no map: summaries only
POLICIES = (*MAP_POLICIES, *PUSH_POLICIES)
GRID = ("wall_contact_rate", "misread_probability")
# (policy, reference) pairs of the paired comparison of pellets at 30 min
PAIRS = (
    ("acr", "push_always"),
    ("acr_trips", "push_always"),
    ("oracle", "push_always"),
    ("oracle", "acr"),
    ("acr_trips", "acr"),
)
VALUE = "pellets_at_30min"


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = study.parser(__doc__)
    ap.add_argument("--wall-rates", default="0.0025,0.005,0.01,0.02", help="wall_contact_rate levels (1/cell)")
    ap.add_argument("--misread", default="0,0.05,0.1,0.2", help="sensing.misread_probability levels")
    ap.add_argument("--boot", type=int, default=2000, help="bootstrap draws of each AUC interval")
    ap.add_argument("--scenario", default="paper", help="base scenario")
    args = study.parse(ap, argv, study=STUDY, replicates=80, min_replicates=2, why="intervals need 2")
    if args.boot < 1:
        study.fail(f"--boot = {args.boot} must be >= 1")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    walls = study.parse_floats(args.wall_rates, "--wall-rates", lo=0.0, hi=1.0)
    misreads = study.parse_floats(args.misread, "--misread", lo=0.0, hi=1.0)
    base = study.load_base(args)
    configs = [
        ({"wall_contact_rate": w, "misread_probability": m}, {"wall_contact_rate": w, "sensing.misread_probability": m})
        for w in walls
        for m in misreads
    ]
    out = study.out_dir(args)
    # two sweeps over the same configurations in the same order: the same seeds (pairs across them)
    rows_m, labels_m, seed_by = study.design(configs, MAP_POLICIES)
    rows_p, labels_p, _ = study.design(configs, PUSH_POLICIES)
    df_m, tabs = study.run("maps", base, rows_m, args, seed_by=seed_by, tables=("contacts",))
    df_p, _ = study.run("pushers", base, rows_p, args, seed_by=seed_by)
    runs = pd.concat([study.summaries(df_m, labels_m), study.summaries(df_p, labels_p)], ignore_index=True)
    runs = runs.sort_values(["config", "policy", "rep"], kind="stable").reset_index(drop=True)
    runs.to_parquet(out / "runs.parquet", index=False)

    contacts = going_home_contacts(tabs["contacts"], rows_m, labels_m)
    auc = auc_table(contacts, args.boot, args.seed)
    auc.to_csv(out / "auc.csv", index=False)
    pellets = mean_ci(runs, [*GRID, "policy"], VALUE, sort=True)
    pellets.to_csv(out / "pellets.csv", index=False)
    paired = pd.concat(
        [paired_gain(runs, list(GRID), policy=a, reference=b).assign(reference=b) for a, b in PAIRS],
        ignore_index=True,
    )
    paired.to_csv(out / "paired.csv", index=False)

    default = {"wall_contact_rate": base.wall_contact_rate, "misread_probability": base.sensing.misread_probability}
    fig = sensitivity_curves(
        _curves(auc, paired),
        x="wall_contact_rate",
        hue="misread_probability",
        panels=[
            ("ACR: AUC of R_c", "AUC (body vs active robot)", 0.5),
            ("acr_trips: AUC of R_c", "AUC (body vs active robot)", 0.5),
            ("ACR - push_always", "pellets at 30 min, paired difference", 0.0),
            ("oracle - push_always", "pellets at 30 min, paired difference", 0.0),
        ],
        xlabel="wall_contact_rate (1/cell)",
        hue_label="misread probability",
        suptitle=f"Discrimination at triggering going-home contacts, and what it is worth ({args.replicates} "
        "replicates per cell; 95% intervals)",
        logx=min(walls) > 0 and len(walls) > 1,
    )
    study.save_figure(fig, out / "sensitivity.png")
    (out / "summary.md").write_text(_summary(auc, pellets, paired, default, args))
    study.write_provenance(
        out,
        STUDY,
        args,
        base,
        {
            "wall_contact_rate": walls,
            "misread_probability": misreads,
            "policies": list(POLICIES),
            "pairs": [list(p) for p in PAIRS],
            "n_runs": len(runs),
            "positives": "going_home contacts with true_type fault",
            "negatives": "going_home contacts with true_type robot",
        },
        argv=argv,
    )
    print(f"{STUDY}: {len(runs)} runs -> {out}")
    print(_headline(auc, paired, default))
    return 0


def going_home_contacts(contacts: pd.DataFrame, rows: pd.DataFrame, labels: pd.DataFrame) -> pd.DataFrame:
    """The contacts of robots going home with the faulty body or an active robot, labelled by grid cell and policy."""
    sel = contacts[(contacts.state == "going_home") & contacts.true_type.isin(["fault", "robot"])]
    at = sel.row.to_numpy()
    return sel.assign(
        policy=rows.policy.iloc[at].to_numpy(),
        **{g: labels[g].iloc[at].to_numpy() for g in GRID},
    ).reset_index(drop=True)


def auc_table(contacts: pd.DataFrame, n_boot: int, seed: int) -> pd.DataFrame:
    """AUC of R_c (body against active robot) per grid cell, policy and contact set, with the push shares.

    Returns :func:`acr_des.analysis.discrimination`'s columns plus ``contacts`` (``triggering``:
    sensed as robot-robot; ``all``), ``push_at_fault`` and ``push_at_robot`` (share of those
    contacts answered with a push).
    """
    by = [*GRID, "policy", "contacts"]
    sets = pd.concat(
        [
            contacts[contacts.sensed_type == "robot"].assign(contacts="triggering"),
            contacts.assign(contacts="all"),
        ],
        ignore_index=True,
    )
    table = discrimination(sets, by, n_boot=n_boot, seed=seed)
    push = (
        sets.assign(push=sets.response == "acr")
        .pivot_table(index=by, columns="true_type", values="push", aggfunc="mean")
        .rename(columns={"fault": "push_at_fault", "robot": "push_at_robot"})
        .reset_index()
    )
    return table.merge(push[[*by, "push_at_fault", "push_at_robot"]], on=by, how="left")


def _curves(auc: pd.DataFrame, paired: pd.DataFrame) -> pd.DataFrame:
    trig = auc[auc.contacts == "triggering"]
    parts: list[pd.DataFrame] = []
    for pol in MAP_POLICIES:
        g = trig[trig.policy == pol]
        parts.append(
            pd.DataFrame(
                {
                    **{c: g[c] for c in GRID},
                    "panel": f"{'ACR' if pol == 'acr' else pol}: AUC of R_c",
                    "value": g.auc,
                    "lo": g.auc_lo,
                    "hi": g.auc_hi,
                }  # fmt: skip
            )
        )
    for pol, name in (("acr", "ACR"), ("oracle", "oracle")):
        g = paired[(paired.policy == pol) & (paired.reference == "push_always")]
        parts.append(
            pd.DataFrame(
                {
                    **{c: g[c] for c in GRID},
                    "panel": f"{name} - push_always",
                    "value": g["diff"],
                    "lo": g.diff_lo,
                    "hi": g.diff_hi,
                }  # fmt: skip
            )
        )
    return pd.concat(parts, ignore_index=True)


def _at(df: pd.DataFrame, default: dict[str, float]) -> pd.DataFrame:
    here = (df.wall_contact_rate == default["wall_contact_rate"]) & (
        df.misread_probability == default["misread_probability"]
    )
    return df[here]


def _interval(v: float, lo: float, hi: float, fmt: str = "+.2f") -> str:
    return f"{v:{fmt}} [{lo:{fmt}}, {hi:{fmt}}]"


def _pivot(df: pd.DataFrame, cell: Any) -> pd.DataFrame:
    t = df.assign(cell=df.apply(cell, axis=1)).pivot_table(
        index="wall_contact_rate", columns="misread_probability", values="cell", aggfunc="first"
    )
    t.columns = [f"misread {c:g}" for c in t.columns]
    return t.reset_index()


def _summary(
    auc: pd.DataFrame, pellets: pd.DataFrame, paired: pd.DataFrame, default: dict[str, float], args: argparse.Namespace
) -> str:
    lines = [
        "# What discriminates: the contact map's AUC and what discrimination is worth",
        "",
        f"{args.replicates} replicates per grid cell and policy, every policy of a cell under the same seeds.",
        "oracle pushes only the true faulty body: an upper bound on what discrimination is worth, NOT",
        "implementable on a robot. AUC: R_c at going-home contacts with the faulty body against those with",
        "active robots (0.5 = no discrimination, below 0.5 = higher R_c at active robots); `triggering` = the",
        "contacts sensed as robot-robot, where R_c decides a push. `auc` pools every replicate's contacts,",
        "`auc_within` compares only contacts of the same replicate; intervals: percentile bootstrap over",
        f"replicates ({args.boot} draws). Pellets: 95% t intervals; differences paired on seeds.",
        "",
    ]
    here = _at(pellets, default)
    if len(here):
        cell = f"wall_contact_rate = {default['wall_contact_rate']:g}, misread = {default['misread_probability']:g}"
        lines += [f"## At the defaults ({cell})", ""]
        lines += ["Pellets at 30 min: mean and the half-width `ci` of its 95% t interval.", ""]
        lines += [study.markdown_table(here[["policy", "mean", "ci", "sd", "n"]]), ""]
        for r in _at(paired, default).itertuples(index=False):
            lines.append(
                f"- {r.policy} - {r.reference}: {_interval(r.diff, r.diff_lo, r.diff_hi)} pellets "
                f"(n = {int(r.n)}): {r.verdict}."
            )
        lines.append("")
        for r in _at(auc, default).itertuples(index=False):
            lines.append(
                f"- AUC of R_c, {r.policy}, {r.contacts} contacts: "
                f"pooled {_interval(r.auc, r.auc_lo, r.auc_hi, '.3f')}, "
                f"within replicates {_interval(r.auc_within, r.auc_within_lo, r.auc_within_hi, '.3f')}; "
                f"mean R_c {r.mean_pos:.3f} at the body (n = {r.n_pos}) and {r.mean_neg:.3f} at active robots "
                f"(n = {r.n_neg}); pushes at {r.push_at_fault:.2f} and {r.push_at_robot:.2f} of them."
            )
        lines.append("")
    trig = auc[auc.contacts == "triggering"]
    lines += ["## Sensitivity", ""]
    for pol in MAP_POLICIES:
        g = trig[trig.policy == pol]
        lines += [f"### AUC of R_c, {pol} (triggering contacts, pooled [95% interval])", ""]
        lines += [study.markdown_table(_pivot(g, lambda r: _interval(r.auc, r.auc_lo, r.auc_hi, ".2f"))), ""]
    for a, b in PAIRS:
        g = paired[(paired.policy == a) & (paired.reference == b)]
        lines += [f"### {a} - {b}, {VALUE} (paired mean [95% t interval])", ""]
        lines += [study.markdown_table(_pivot(g, lambda r: _interval(r["diff"], r.diff_lo, r.diff_hi))), ""]
    lines += ["## Every AUC row", "", study.markdown_table(auc), ""]
    return "\n".join(lines)


def _headline(auc: pd.DataFrame, paired: pd.DataFrame, default: dict[str, float]) -> str:
    lines = []
    for r in _at(auc[auc.contacts == "triggering"], default).itertuples(index=False):
        lines.append(f"  AUC {r.policy}: {_interval(r.auc, r.auc_lo, r.auc_hi, '.3f')}")
    for r in _at(paired, default).itertuples(index=False):
        lines.append(f"  {r.policy} - {r.reference}: {_interval(r.diff, r.diff_lo, r.diff_hi)} ({r.verdict})")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
