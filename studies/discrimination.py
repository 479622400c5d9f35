"""Does the map tell the faulty body from active robots, and is that worth pushes? ``python studies/discrimination.py``.

    python studies/discrimination.py                  # both parts (grid: 80 replicates, cost: 300): ~6 min, 2 cores
    python studies/discrimination.py --part grid --replicates 4 --wall-rates 0.005,0.02 --misread 0,0.2 --duration 600
    python studies/discrimination.py --part cost --cost-replicates 4 --robot-hold none,0,1 --duration 600

Two parts (``--part grid|cost|both``).

**grid**: a grid of ``wall_contact_rate`` (wall contacts per cell outside the face zone, a judgement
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

**cost**: the map's worth over the cost of pushing an active robot, ``fault_physics.robot_hold``
(rho_r: the share of a robot's drive with which an active robot that drives nothing resists a
push; 0 = it is moved as freely as an empty cell allows, 1 = it holds and the push stalls; none,
the default, = ``body_resistance``, the law that moves the faulty body). At the default wall rate
and misread, in each of ``--scenarios`` (default the paper's, with the faulty body, and
``no_fault``), baseline, acr, push_always and oracle run at every level; paired differences of
pellets at 30 min with 95% t intervals: ACR - push_always and oracle - push_always (what the map,
and perfect discrimination, are worth against pushing at every contact), ACR - baseline and
push_always - baseline. The summary says from the table for which levels ACR - push_always is
above 0 (the map pays), below 0 (it costs) or neither (not distinguishable).

Writes under data/results/discrimination/: grid: runs.parquet (one row per replicate), auc.csv,
pellets.csv, paired.csv, sensitivity.png; cost: cost_runs.parquet, cost_region.csv,
cost_region.png; summary.md (a section per part run) and provenance.json.

Seeds: configuration i of the grid (wall rate outer, misread inner) runs replicate ``rep`` of
every policy under ``SeedSequence(root_seed, spawn_key=(i, rep))``. The cost part runs replicate
``rep`` of every scenario, level and policy under ``SeedSequence(root_seed, spawn_key=(0, rep))``
(common random numbers across policies and levels: the differences between levels are paired too).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pandas as pd

from acr_des import study
from acr_des.analysis import discrimination, mean_ci, paired_gain
from acr_des.params import Params
from acr_des.plots import cost_region, sensitivity_curves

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
PARTS = ("grid", "cost", "both")
COST_POLICIES = ("baseline", "acr", "push_always", "oracle")
# the cost part's comparisons, (policy, reference); the first decides the summary's verdict
COST_PAIRS = (
    ("acr", "push_always"),
    ("oracle", "push_always"),
    ("acr", "baseline"),
    ("push_always", "baseline"),
)
HOLD = "robot_hold"
# paired replicates per scenario, level and policy: 95% half-widths about 0.4 pellets without the fault and
# 0.6-0.8 with it (sd of a paired difference about 3 and 6.5 pellets); 340-390 CPU-s for 6-7 levels
COST_REPLICATES = 300


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = study.parser(__doc__)
    ap.add_argument("--wall-rates", default="0.0025,0.005,0.01,0.02", help="wall_contact_rate levels (1/cell)")
    ap.add_argument("--misread", default="0,0.05,0.1,0.2", help="sensing.misread_probability levels")
    ap.add_argument("--boot", type=int, default=2000, help="bootstrap draws of each AUC interval")
    ap.add_argument("--scenario", default="paper", help="base scenario of the grid part")
    ap.add_argument("--part", choices=PARTS, default="both", help="grid (wall rate x misread), cost (robot_hold), both")
    ap.add_argument(
        "--robot-hold",
        default="none,0,0.25,0.5,0.75,0.9,1",
        help="cost part: fault_physics.robot_hold levels in [0, 1]; none = the scenario's default (body_resistance)",
    )
    ap.add_argument("--scenarios", default="paper,no_fault", help="cost part: the scenarios, comma-separated")
    ap.add_argument("--cost-replicates", type=int, default=COST_REPLICATES, help="cost part: replicates per cell")
    args = study.parse(ap, argv, study=STUDY, replicates=80, min_replicates=2, why="intervals need 2")
    if args.boot < 1:
        study.fail(f"--boot = {args.boot} must be >= 1")
    if args.cost_replicates < 2:
        study.fail(f"--cost-replicates = {args.cost_replicates} must be >= 2 (intervals need 2)")
    return args


def parse_holds(text: str) -> tuple[list[float], bool]:
    """Return the numeric ``--robot-hold`` levels and whether ``none`` (the default law) is among them."""
    tokens = [t.strip().lower() for t in text.split(",") if t.strip()]
    numbers = [t for t in tokens if t != "none"]
    levels = study.parse_floats(",".join(numbers), "--robot-hold", lo=0.0, hi=1.0) if numbers else []
    if not tokens:
        study.fail(f"--robot-hold = {text!r} must hold at least one level: none or a number in [0, 1]")
    return levels, "none" in tokens


def parse_scenarios(text: str) -> list[str]:
    """Return the ``--scenarios`` names, each once, in order (a bad name exits 2 when it is loaded)."""
    names = list(dict.fromkeys(t.strip() for t in text.split(",") if t.strip()))
    if not names:
        study.fail(f"--scenarios = {text!r} must name at least one scenario (acr-des scenarios lists them)")
    return names


def default_hold(base: Params) -> float:
    """The robot_hold the scenario runs with: its own value, or body_resistance when it leaves it none."""
    fp = base.fault_physics
    return fp.body_resistance if fp.robot_hold is None else fp.robot_hold


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    parts = ("grid", "cost") if args.part == "both" else (args.part,)
    # every option is checked before anything runs
    if "grid" in parts:
        walls = study.parse_floats(args.wall_rates, "--wall-rates", lo=0.0, hi=1.0)
        misreads = study.parse_floats(args.misread, "--misread", lo=0.0, hi=1.0)
        base = study.load_base(args)
    if "cost" in parts:
        holds, with_none = parse_holds(args.robot_hold)
        bases = {name: study.load_base(args, scenario=name) for name in parse_scenarios(args.scenarios)}
        for name, b in bases.items():
            if b.fault_physics.push_law != "force":
                study.fail(f"--scenarios {name}: fault_physics.push_law = {b.fault_physics.push_law!r}: "
                           "robot_hold acts only under push_law = force")  # fmt: skip
    out = study.out_dir(args)
    sections: list[str] = []
    details: dict[str, Any] = {"parts": list(parts)}
    headlines: list[str] = []
    if "grid" in parts:
        text, grid_details, headline = _grid(args, out, base, walls, misreads)
        sections.append(text)
        details.update(grid_details)
        headlines.append(headline)
    if "cost" in parts:
        text, cost_details, headline = _cost(args, out, bases, holds, with_none)
        sections.append(text)
        details.update(cost_details)
        headlines.append(headline)
        if "grid" not in parts:
            base = next(iter(bases.values()))
    study.write_text(out / "summary.md", "\n".join(sections))
    study.write_provenance(out, STUDY, args, base, details, argv=argv)
    print(f"{STUDY}: {details.get('n_runs', 0) + details.get('cost_n_runs', 0)} runs -> {out}")
    print("\n".join(headlines))
    return 0


def _grid(
    args: argparse.Namespace,
    out: Path,
    base: Params,
    walls: list[float],
    misreads: list[float],
) -> tuple[str, dict[str, Any], str]:
    """The wall rate x misread grid: its files, its summary section, its provenance details and headline."""
    configs = [
        ({"wall_contact_rate": w, "misread_probability": m}, {"wall_contact_rate": w, "sensing.misread_probability": m})
        for w in walls
        for m in misreads
    ]
    # two sweeps over the same configurations in the same order: the same seeds (pairs across them)
    rows_m, labels_m, seed_by = study.design(configs, MAP_POLICIES)
    rows_p, labels_p, _ = study.design(configs, PUSH_POLICIES)
    df_m, tabs = study.run("maps", base, rows_m, args, seed_by=seed_by, tables=("contacts",))
    df_p, _ = study.run("pushers", base, rows_p, args, seed_by=seed_by)
    runs = pd.concat([study.summaries(df_m, labels_m), study.summaries(df_p, labels_p)], ignore_index=True)
    runs = runs.sort_values(["config", "policy", "rep"], kind="stable").reset_index(drop=True)
    study.write_table(runs, out / "runs.parquet")

    contacts = going_home_contacts(tabs["contacts"], rows_m, labels_m)
    auc = auc_table(contacts, args.boot, args.seed)
    study.write_table(auc, out / "auc.csv")
    pellets = mean_ci(runs, [*GRID, "policy"], VALUE, sort=True)
    study.write_table(pellets, out / "pellets.csv")
    paired = pd.concat(
        [paired_gain(runs, list(GRID), policy=a, reference=b).assign(reference=b) for a, b in PAIRS],
        ignore_index=True,
    )
    study.write_table(paired, out / "paired.csv")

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
    details = {
        "wall_contact_rate": walls,
        "misread_probability": misreads,
        "policies": list(POLICIES),
        "pairs": [list(p) for p in PAIRS],
        "n_runs": len(runs),
        "positives": "going_home contacts with true_type fault",
        "negatives": "going_home contacts with true_type robot",
    }
    return _summary(auc, pellets, paired, default, args), details, _headline(auc, paired, default)


def _cost(
    args: argparse.Namespace, out: Path, bases: dict[str, Params], holds: list[float], with_none: bool
) -> tuple[str, dict[str, Any], str]:
    """The robot_hold axis in every scenario: its files, its summary section, provenance details and headline."""
    parts, levels = [], {}
    for name, base in bases.items():
        default = default_hold(base)
        levels[name] = sorted(set(holds) | ({default} if with_none else set()))
        configs = [({"scenario": name, HOLD: h, "default": h == default}, {"fault_physics.robot_hold": h})
                   for h in levels[name]]  # fmt: skip
        rows, labels, _ = study.design(configs, COST_POLICIES)
        # one seed group for the whole part: replicate rep of every level and policy shares its seed
        df, _ = study.run(f"cost_{name}", base, rows, args, seed_by=(), replicates=args.cost_replicates)
        part = study.summaries(df, labels.assign(config=0)).drop(columns="config")
        parts.append(part.sort_values([HOLD, "policy", "rep"], kind="stable"))
    runs = pd.concat(parts, ignore_index=True)  # the scenarios in --scenarios order
    study.write_table(runs, out / "cost_runs.parquet")
    table = cost_table(runs)
    study.write_table(table, out / "cost_region.csv")
    defaults = {name: default_hold(b) for name, b in bases.items()}
    one_default = len(set(defaults.values())) == 1 and with_none
    fig = cost_region(
        table.assign(value=table["diff"], lo=table.diff_lo, hi=table.diff_hi),
        x=HOLD,
        panel="scenario",
        line="comparison",
        xlabel="robot_hold (rho_r: an idle robot's resistance, share of a drive)",
        ylabel="pellets at 30 min, paired difference",
        default_x=next(iter(defaults.values())) if one_default else None,
        suptitle=f"What the map is worth over the cost of pushing an active robot ({args.cost_replicates} "
        "paired replicates per point; 95% bands)",
    )
    study.save_figure(fig, out / "cost_region.png")
    details = {
        "scenarios": list(bases),
        "robot_hold": levels,
        "robot_hold_default": defaults,
        "cost_policies": list(COST_POLICIES),
        "cost_pairs": [list(p) for p in COST_PAIRS],
        "cost_seeds": "SeedSequence(root_seed, spawn_key=(0, rep)) for every scenario, level and policy",
        "cost_n_runs": len(runs),
    }
    return _cost_summary(table, runs, args), details, "\n".join(f"  {v}" for v in verdicts(table))


def cost_table(runs: pd.DataFrame) -> pd.DataFrame:
    """The paired differences of :data:`COST_PAIRS` per scenario and robot_hold level (cost_region.csv).

    Columns: ``scenario``, ``robot_hold``, ``default`` (the level the scenario runs with), ``comparison``
    ("acr - push_always", ...), then :func:`acr_des.analysis.paired_gain`'s (``policy``, ``reference``,
    ``mean_policy``, ``mean_ref``, ``diff``, ``diff_lo``, ``diff_hi``, ``n``, ``p_value``, ``verdict``).
    """
    by = ["scenario", HOLD, "default"]
    parts = [
        paired_gain(runs, by, policy=a, reference=b, value=VALUE).assign(comparison=f"{a} - {b}", reference=b)
        for a, b in COST_PAIRS
    ]
    table = pd.concat(parts, ignore_index=True)
    order = {name: k for k, name in enumerate(dict.fromkeys(runs.scenario))}
    table = table.sort_values(["scenario", HOLD], key=lambda c: c.map(order) if c.name == "scenario" else c,
                              kind="stable")  # fmt: skip
    first = ["scenario", HOLD, "default", "comparison", "policy", "reference", "mean_policy", "mean_ref"]
    rest = ["diff", "diff_lo", "diff_hi", "n", "p_value", "verdict"]
    return table[first + rest].reset_index(drop=True)


def _levels_at(values: list[float], default: float | None) -> str:
    """'at robot_hold 0, 0.9 (default)' or 'at no level'."""
    if not values:
        return "at no level"
    return "at robot_hold " + ", ".join(f"{v:g}" + (" (default)" if v == default else "") for v in values)


def region(table: pd.DataFrame, scenario: str, comparison: str) -> dict[str, list[float]]:
    """The robot_hold levels where ``comparison``'s 95% interval lies above 0, below 0, or contains 0.

    Read from the interval's ends (``diff_lo``, ``diff_hi``), not from a verdict column, so the
    rule is the one the summary states: above 0 = the interval's lower end > 0.
    """
    g = table[(table.scenario == scenario) & (table.comparison == comparison)].sort_values(HOLD)
    return {
        "above": g[HOLD][g.diff_lo > 0].tolist(),
        "below": g[HOLD][g.diff_hi < 0].tolist(),
        "neither": g[HOLD][(g.diff_lo <= 0) & (g.diff_hi >= 0)].tolist(),
    }


def verdicts(table: pd.DataFrame) -> list[str]:
    """One sentence per scenario: for which robot_hold levels the map pays, costs, or is not distinguishable."""
    lines = []
    for scenario in dict.fromkeys(table.scenario):
        marked = table[(table.scenario == scenario) & table.default.astype(bool)][HOLD]
        d = float(marked.iloc[0]) if len(marked) else None
        r = {k: _levels_at(v, d) for k, v in region(table, scenario, "acr - push_always").items()}
        o = {k: _levels_at(v, d) for k, v in region(table, scenario, "oracle - push_always").items()}
        lines.append(
            f"{scenario}: the map pays (ACR - push_always above 0) {r['above']}; it costs (below 0) {r['below']}; "
            f"it is not distinguishable from pushing always {r['neither']}. Perfect discrimination "
            f"(oracle - push_always) pays {o['above']}, costs {o['below']}, neither {o['neither']}."
        )
    return lines


def _cost_summary(table: pd.DataFrame, runs: pd.DataFrame, args: argparse.Namespace) -> str:
    pellets = mean_ci(runs, ["scenario", HOLD, "policy"], VALUE)
    lines = [
        "# The map's worth over the cost of pushing an active robot",
        "",
        f"`fault_physics.robot_hold` (rho_r) levels x scenarios, {args.cost_replicates} replicates per level,",
        "scenario and policy, every policy and level of a scenario under the same seeds (common random numbers).",
        "rho_r is the share of a robot's drive with which an active robot that drives nothing (digging, turning,",
        "waiting, in a maneuver) resists a push: it is moved at (1 - rho_r) of the speed; `default` marks the",
        "level each scenario runs with (robot_hold none = body_resistance). Pellets at 30 min; paired",
        "differences with 95% t intervals; the map pays where ACR - push_always has its interval above 0.",
        "",
        "## Verdict (computed from cost_region.csv)",
        "",
        *[f"- {v}" for v in verdicts(table)],
        "",
    ]
    for scenario in dict.fromkeys(table.scenario):
        g = table[table.scenario == scenario]
        cells = g.assign(cell=[_interval(d, lo, hi) for d, lo, hi in zip(g["diff"], g.diff_lo, g.diff_hi, strict=True)])
        wide = cells.pivot_table(index=[HOLD, "default"], columns="comparison", values="cell", aggfunc="first")
        wide = wide[[f"{a} - {b}" for a, b in COST_PAIRS]].reset_index()
        p = pellets[pellets.scenario == scenario].pivot_table(index=HOLD, columns="policy", values="mean")
        wide = wide.merge(p[list(COST_POLICIES)].add_prefix("mean ").reset_index(), on=HOLD)
        lines += [f"## {scenario}: paired differences, pellets at 30 min (mean [95% t interval])", ""]
        lines += [study.markdown_table(wide), ""]
    return "\n".join(lines)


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
