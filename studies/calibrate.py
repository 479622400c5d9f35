"""Fit the parameters marked "calibrated" to the paper's headline, and to nothing else.

What is fitted (paper section 6, Fig. 3.1; MODEL.md section 8), on the paper scenario:

(a) the 30-minute ratio of mean cumulative pellets, ACR / Baseline. The paper: "By the end of
    the 30-minute experiment, the ACR method had excavated and deposited nearly twice as many
    pellets as the baseline method". "Nearly twice" is a little under 2; we aim at 1.9 and
    accept [1.7, 2.1] (RATIO_BAND): symmetric in log-ratio about 1.9, because the paper's own
    three trials per method (shaded sd in Fig. 3.1) cannot pin the ratio closer than that.
(b) the shape of the cumulative curves over 0-10 minutes: "both methods demonstrate similar
    excavation rates during the first 10 minutes". Scored by a scale-free distance between the
    mean curves, D = sum_t |A(t) - B(t)| / sum_t (A(t) + B(t)) / 2 over t = 30, 60, ..., 600 s
    (a relative L1 distance; 0 = identical curves), accepted at D <= 0.2 (EARLY_TOLERANCE,
    our judgement of "similar": within 20 % of the mean curve). Ratios at 3, 5, 7.5 and 10
    minutes are reported beside it.

The objective is J = (ln(r30 / 1.9) / ln(2.1 / 1.9))^2 + (D / 0.2)^2: each term is below 1
inside its band, and J is scale-free. Only the parameters whose ``source`` metadata is
"calibrated" move (:func:`calibrated_names`). The
search: a Latin hypercube of ``--candidates`` points over SEARCH_RANGES plus the current
defaults, each run for Baseline and ACR with ``--replicates`` replicates through
``acr_des.sweep.run`` on the fit seed range (root seed ``--seed``, FIT_ROOT_SEED; the two policies use the
same design rows and root seed, so replicate k of candidate r shares its seed across
policies); then the ``--refine`` best are rerun with ``--refine-replicates`` fresh replicates
(root FIT_ROOT_SEED + 1000000, so no replicate repeats stage 1) and the lowest J there is chosen. The test
(tests/test_calibration.py) checks the bands on root seed TEST_ROOT_SEED, which the search
never sees; studies/claims.py uses yet another root seed.

    python studies/calibrate.py --search     # the search; writes search.csv, chosen.toml, fit.json
    python studies/calibrate.py              # the figures at the defaults + chosen.toml, fit seeds
    python studies/calibrate.py --seed 202 --replicates 200   # the same on the test seeds

Every run writes what it computed to ``--out`` (default data/results/calibration): the search its
search.csv, chosen.toml and fit.json; an evaluation (no ``--search``) evaluation.csv (the figures
with 95 % bootstrap intervals) and evaluation.md; both provenance.json. ``--seed`` is the root seed
of the run (default FIT_ROOT_SEED; the search's stage 2 uses ``--seed`` + 1000000 and its Latin
hypercube ``--seed``); ``--root-seed`` is its old, deprecated name. The sweeps live under
``<out>/runs/`` (``--resume`` continues them).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.stats import qmc

from acr_des import Params, __version__, study
from acr_des.analysis.headline import (
    EARLY_GRID_S,
    EARLY_TOLERANCE,
    RATIO_BAND,
    RATIO_TARGET,
    bootstrap_figures,
    figures_from,
)
from acr_des.params import calibrated_names
from acr_des.provenance import source_revision

STUDY = "calibration"
RESULTS = study.RESULTS / STUDY
CHOSEN = RESULTS / "chosen.toml"

FIT_ROOT_SEED = 101  # the search's seed range: nothing else uses it
TEST_ROOT_SEED = 202  # tests/test_calibration.py: disjoint from the fit range

# the targets (RATIO_TARGET, RATIO_BAND, EARLY_TOLERANCE, EARLY_GRID_S): acr_des.analysis.headline
POLICIES = ("baseline", "acr")

# Search box per calibrated parameter (probabilities; wide enough to hold the paper's regimes,
# MODEL.md section 9: squeeze 0.2-0.5 gave "crowd in the middle, then get around it").
# Issue 24 widened the boxes to every value the parameter can take, or (body_resistance) to every
# push speed a robot could plausibly reach: the fit of issue 17 reached its box's edge
# (push_success 0.8 did better than its fit; nudge_going_home at 0.265 of 0.3), and a first fit
# under the force law reached its own (nudge_going_home 0.767 of 0.8, body_resistance 0.527 of
# 0.5). The probabilities' boxes are now their whole range: a fit at 0 or 1 is a finding.
# body_resistance replaced push_success: the body moves at (1 - rho_f) of the speed, so
# 0.2 - 0.99 is 8 - 0.1 cm/s.
SEARCH_RANGES: dict[str, tuple[float, float]] = {
    "fault_physics.squeeze_no_gap": (0.0, 1.0),
    "fault_physics.body_resistance": (0.2, 0.99),
    "fault_physics.nudge_going_to_dig": (0.0, 1.0),
    "fault_physics.nudge_going_home": (0.0, 1.0),
}
SEED_RULE = "SeedSequence(root_seed, spawn_key=(candidate row, replicate)); Baseline and ACR share it"
DECIMALS = 3  # candidates are rounded before they run, so the chosen values are the ones evaluated


# --- which parameters move --------------------------------------------------------------------


def parameter_sources(params: Params | None = None) -> dict[str, str]:
    """Dotted name -> ``source`` metadata for every parameter that has one (empty on an old core)."""
    params = params or Params()
    out: dict[str, str] = {}
    for f in fields(params):
        value = getattr(params, f.name)
        if is_dataclass(value) and not isinstance(value, type):
            for g in fields(value):
                if "source" in g.metadata:
                    out[f"{f.name}.{g.name}"] = g.metadata["source"]
        elif "source" in f.metadata:
            out[f.name] = f.metadata["source"]
    return out


def search_box(names: Sequence[str]) -> dict[str, tuple[float, float]]:
    missing = [n for n in names if n not in SEARCH_RANGES]
    if missing:
        study.fail(f"calibrated parameter {missing[0]} has no search range: add it to SEARCH_RANGES")
    return {n: SEARCH_RANGES[n] for n in names}


def candidates(base: Params, names: Sequence[str], n: int, seed: int = FIT_ROOT_SEED) -> pd.DataFrame:
    """Row 0: the current values of ``names``; rows 1..n: a Latin hypercube over their boxes."""
    box = search_box(names)
    flat = base.flat()
    lo = np.array([box[k][0] for k in names])
    hi = np.array([box[k][1] for k in names])
    pts = qmc.LatinHypercube(d=len(names), seed=seed).random(n) if n > 0 else np.empty((0, len(names)))
    rows = np.vstack([[float(flat[k]) for k in names], lo + pts * (hi - lo)]).round(DECIMALS)
    return pd.DataFrame(rows, columns=list(names))


# --- running -----------------------------------------------------------------------------------


def run_pair(
    base: Params,
    design: pd.DataFrame,
    replicates: int,
    root_seed: int,
    workers: int = 2,
    policies: Sequence[str] = POLICIES,
    *,
    folder: Path | None = None,
    scheduler: str = "processes",
    resume: bool = False,
    quiet: bool = True,
    engine: str = "runs",
) -> dict[str, tuple[pd.DataFrame, pd.DataFrame]]:
    """policy -> (summary rows, deposits) of ``design`` x ``replicates`` through ``sweep.run``.

    One sweep per policy (``folder/<policy>``; a temporary folder without ``folder``) with the
    same design and root seed: row r, replicate k runs under ``SeedSequence(root_seed,
    spawn_key=(r, k))`` for every policy (common random numbers).
    """
    out: dict[str, tuple[pd.DataFrame, pd.DataFrame]] = {}
    with tempfile.TemporaryDirectory(prefix="calib-") as tmp:
        for pol in policies:
            summ, tabs = study.sweep_into(
                Path(folder or tmp) / pol,
                base.with_overrides({"policy": pol}),
                design,
                replicates=replicates,
                seed=root_seed,
                seed_by=None,
                tables=("deposits",),
                workers=workers,
                scheduler=scheduler,
                resume=resume,
                quiet=quiet,
                engine=engine,
            )
            out[pol] = (summ, tabs["deposits"])
    return out


def _sweep_options(a: argparse.Namespace, name: str) -> dict[str, Any]:
    """run_pair's keywords from the common options: the sweeps go to ``<out>/runs/<name>/<policy>``."""
    return {
        "folder": Path(a.out) / "runs" / name,
        "scheduler": a.scheduler,
        "resume": a.resume,
        "quiet": a.quiet,
        "engine": a.engine,
    }


def cumulative(summ: pd.DataFrame, deposits: pd.DataFrame, times_s: Sequence[float]) -> pd.DataFrame:
    """Cumulative pellets at ``times_s`` (columns ``t<seconds>``) per (row, replicate), zeros included."""
    idx = pd.MultiIndex.from_frame(summ[["row", "replicate"]])
    cols = {}
    for t in times_s:
        d = deposits[deposits.time_s <= t].groupby(["row", "replicate"]).pellets.sum()
        cols[f"t{t:g}"] = d.reindex(idx, fill_value=0).to_numpy(float)
    return pd.DataFrame(cols, index=idx)


# --- figures (the statistics: acr_des.analysis.headline) ------------------------------------------

bootstrap = bootstrap_figures  # the name tests/test_calibration.py and older notebooks use


def per_row_arrays(runs: Mapping[str, tuple[pd.DataFrame, pd.DataFrame]]) -> dict[int, dict[str, np.ndarray]]:
    """row -> {"a30", "b30", "a_early", "b_early"}: ACR and Baseline aligned by replicate."""
    out: dict[int, dict[str, np.ndarray]] = {}
    parts = {}
    for pol, key in (("acr", "a"), ("baseline", "b")):
        summ, deps = runs[pol]
        summ = summ.sort_values(["row", "replicate"])
        parts[key] = (summ, cumulative(summ, deps, EARLY_GRID_S))
    for row in sorted(parts["a"][0].row.unique()):
        d: dict[str, np.ndarray] = {}
        for key in ("a", "b"):
            summ, cum = parts[key]
            s = summ[summ.row == row]
            d[f"{key}30"] = s.pellets_at_30min.to_numpy(float)
            d[f"{key}_early"] = cum.loc[row].to_numpy(float)
        out[int(row)] = d
    return out


def evaluate(base: Params, replicates: int, root_seed: int, workers: int = 2, **sweep: Any) -> dict[str, np.ndarray]:
    """Per-replicate arrays of ``base`` (one design row) for both policies on ``root_seed``.

    ``sweep``: run_pair's keywords (folder, scheduler, resume, quiet, engine).
    """
    # one explicit row: sweep.run turns a design without columns into zero rows
    one = pd.DataFrame({"n_robots": [base.n_robots]})
    return per_row_arrays(run_pair(base, one, replicates, root_seed, workers, **sweep))[0]


def score_design(
    base: Params, design: pd.DataFrame, replicates: int, root_seed: int, workers: int, **sweep: Any
) -> pd.DataFrame:
    arrays = per_row_arrays(run_pair(base, design, replicates, root_seed, workers, **sweep))
    rows = [figures_from(**arrays[r]) for r in range(len(design))]
    return pd.concat([design.reset_index(drop=True), pd.DataFrame(rows)], axis=1)


# --- chosen values ---------------------------------------------------------------------------------


def load_chosen(path: Path = CHOSEN) -> dict[str, Any]:
    """Dotted name -> value from a chosen.toml (nested tables flattened); {} if it does not exist."""
    return study.read_overrides(path)


def write_chosen(path: Path, values: Mapping[str, float], meta: Mapping[str, Any]) -> None:
    header = ["Values chosen by studies/calibrate.py --search (docs/calibration.md)."]
    header += [f"{k}: {v}" for k, v in meta.items()]
    study.write_overrides(path, values, header)


# --- command line ------------------------------------------------------------------------------------


class _RootSeed(argparse.Action):
    """``--root-seed``: the old name of ``--seed``, still accepted (with a note on stderr)."""

    def __call__(self, parser: argparse.ArgumentParser, ns: argparse.Namespace, value: Any, opt: Any = None) -> None:
        print("calibrate: --root-seed is deprecated: use --seed", file=sys.stderr)
        ns.seed = value


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = study.parser(__doc__)
    ap.add_argument("--search", action="store_true", help="run the search and write its outputs")
    ap.add_argument("--candidates", type=int, default=40, help="Latin-hypercube points besides the defaults")
    ap.add_argument("--refine", type=int, default=5, help="best candidates rerun in stage 2")
    ap.add_argument("--refine-replicates", type=int, default=160, help="replicates per policy in stage 2")
    help_chosen = "overrides applied when evaluating (default: data/results/calibration/chosen.toml)"
    ap.add_argument("--chosen", type=Path, default=None, help=help_chosen)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a further override")
    ap.add_argument(
        "--root-seed", type=int, action=_RootSeed, default=argparse.SUPPRESS, help="deprecated name of --seed"
    )
    a = study.parse(ap, argv, study=STUDY, replicates=40, seed=FIT_ROOT_SEED)
    for name in ("candidates", "refine"):
        if getattr(a, name) < 0:
            study.fail(f"--{name} = {getattr(a, name)} must be >= 0")
    if a.refine_replicates < 1:
        study.fail(f"--refine-replicates = {a.refine_replicates} must be >= 1")
    return a


def _print(fig: Mapping[str, float], ci: Mapping[str, tuple[float, float]] | None = None) -> None:
    for k, v in fig.items():
        extra = f"  95% [{ci[k][0]:.3f}, {ci[k][1]:.3f}]" if ci and k in ci else ""
        print(f"  {k:<16} {v:.3f}{extra}")


def search(a: argparse.Namespace, base: Params, argv: list[str] | None = None) -> int:
    names = calibrated_names()
    sources = parameter_sources(base)
    fit_seeds = [a.seed, a.seed + 1_000_000]  # stage 1, stage 2 (default: FIT_ROOT_SEED and FIT_ROOT_SEED + 1e6)
    design = candidates(base, names, a.candidates, seed=a.seed)
    t0 = time.perf_counter()
    print(f"stage 1: {len(design)} candidates x {len(POLICIES)} policies x {a.replicates} replicates", flush=True)
    s1 = score_design(base, design, a.replicates, fit_seeds[0], a.workers, **_sweep_options(a, "stage1"))
    s1 = s1.assign(stage=1, candidate=design.index)
    best = s1.sort_values("objective").head(a.refine)
    print(best.to_string(index=False), flush=True)
    top = best[names].reset_index(drop=True)
    print(f"stage 2: {len(top)} candidates x {a.refine_replicates} replicates", flush=True)
    # stage-2 rows are 0..refine-1 of a new design, so their seeds differ from stage 1's
    s2 = score_design(base, top, a.refine_replicates, fit_seeds[1], a.workers, **_sweep_options(a, "stage2"))
    s2 = s2.assign(stage=2, candidate=best.candidate.to_numpy())
    wall = time.perf_counter() - t0
    table = pd.concat([s1, s2], ignore_index=True)
    out = study.out_dir(a)
    study.write_table(table, out / "search.csv")
    win = s2.sort_values("objective").iloc[0]
    chosen = {k: float(win[k]) for k in names}
    write_chosen(
        out / "chosen.toml",
        chosen,
        {
            "objective": "J = (ln(r30/1.9)/ln(2.1/1.9))^2 + (D/0.2)^2, lowest J in stage 2",
            "fit seeds": f"root {fit_seeds[0]} (stage 1) and {fit_seeds[1]} (stage 2)",
            "stage 2": f"{a.refine_replicates} replicates per policy, J = {win.objective:.3f}",
            "source revision": source_revision(),
        },
    )
    fit = {
        "chosen": chosen,
        "calibrated_parameters": names,
        "sources_from_metadata": bool(sources),
        "fit_figures_stage2": {k: float(win[k]) for k in win.index if k not in names and k not in ("stage",)},
        "ratio_band": RATIO_BAND,
        "ratio_target": RATIO_TARGET,
        "early_tolerance": EARLY_TOLERANCE,
        "early_grid_s": EARLY_GRID_S,
        "fit_root_seeds": fit_seeds,
        "test_root_seed": TEST_ROOT_SEED,
        "search": {
            "candidates": a.candidates,
            "replicates": a.replicates,
            "refine": a.refine,
            "refine_replicates": a.refine_replicates,
            "lhs_seed": a.seed,
            "ranges": search_box(names),
        },
        "version": __version__,
        "source": source_revision(),
        "base_params": base.to_dict(),
        "wall_s": round(wall, 1),
    }
    study.write_text(out / "fit.json", json.dumps(fit, indent=1, default=str) + "\n")
    details = {"mode": "search", "chosen": chosen, "fit_root_seeds": fit_seeds, "wall_s": round(wall, 1)}
    study.write_provenance(out, STUDY, a, base, details, argv=argv, seed_rule=SEED_RULE)
    print(f"chosen {chosen}  (J = {win.objective:.3f}, {wall:.0f} s); wrote {out}")
    return 0


def evaluation_table(fig: Mapping[str, float], ci: Mapping[str, tuple[float, float]]) -> pd.DataFrame:
    """The evaluated figures, one row each: ``figure``, ``value``, ``ci_low``, ``ci_high`` (NaN: no interval)."""
    nan = (float("nan"), float("nan"))
    return pd.DataFrame(
        [{"figure": k, "value": v, "ci_low": ci.get(k, nan)[0], "ci_high": ci.get(k, nan)[1]} for k, v in fig.items()]
    )


def evaluation_markdown(t: pd.DataFrame, a: argparse.Namespace, over: Mapping[str, Any]) -> str:
    lines = [
        "# The fitted headline, evaluated",
        "",
        f"root seed {a.seed}, {a.replicates} replicates per policy, overrides {dict(over) or 'none'}; "
        f"targets: ratio {RATIO_TARGET:g} in [{RATIO_BAND[0]:g}, {RATIO_BAND[1]:g}], "
        f"early distance <= {EARLY_TOLERANCE:g} (docs/calibration.md). "
        "Intervals: 95 % bootstrap over seed pairs.",
        "",
        study.markdown_table(t),
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    a = parse_args(argv)
    base = study.load_base(a, scenario="paper")
    if a.search:
        return search(a, base, argv)
    chosen = CHOSEN if a.chosen is None else a.chosen  # the default may be missing: no overrides
    over = study.overrides_from(chosen if a.chosen is not None or chosen.exists() else None, a.set, option="--chosen")
    p = study.make_params(base, over) if over else base
    out = study.out_dir(a)
    t0 = time.perf_counter()
    d = evaluate(p, a.replicates, a.seed, a.workers, **_sweep_options(a, "evaluate"))
    fig, ci = figures_from(**d), bootstrap_figures(d)
    table = evaluation_table(fig, ci)
    study.write_table(table, out / "evaluation.csv")
    study.write_text(out / "evaluation.md", evaluation_markdown(table, a, over))
    details = {"mode": "evaluate", "overrides": over, "wall_s": round(time.perf_counter() - t0, 1)}
    study.write_provenance(out, STUDY, a, p, details, argv=argv, seed_rule=SEED_RULE)
    print(f"root seed {a.seed}, {a.replicates} replicates per policy, overrides {over}")
    _print(fig, ci)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
