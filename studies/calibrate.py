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
``acr_des.sweep.run`` on the fit seed range (root seed FIT_ROOT_SEED; the two policies use the
same design rows and root seed, so replicate k of candidate r shares its seed across
policies); then the ``--refine`` best are rerun with ``--refine-replicates`` fresh replicates
(root FIT_ROOT_SEED + 1000000, so no replicate repeats stage 1) and the lowest J there is chosen. The test
(tests/test_calibration.py) checks the bands on root seed TEST_ROOT_SEED, which the search
never sees; studies/claims.py uses yet another root seed.

    python studies/calibrate.py --search     # the search; writes search.csv, chosen.toml, fit.json
    python studies/calibrate.py              # the figures at the defaults + chosen.toml, fit seeds
    python studies/calibrate.py --root-seed 202 --replicates 200   # the same on the test seeds
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.stats import qmc

from acr_des import Params, __version__, load_scenario, sweep
from acr_des.experiment import source_revision
from acr_des.params import ParamError

RESULTS = Path(__file__).resolve().parent.parent / "data" / "results" / "calibration"
CHOSEN = RESULTS / "chosen.toml"

FIT_ROOT_SEED = 101  # the search's seed range: nothing else uses it
TEST_ROOT_SEED = 202  # tests/test_calibration.py: disjoint from the fit range

RATIO_TARGET = 1.9
RATIO_BAND = (1.7, 2.1)
EARLY_TOLERANCE = 0.2
EARLY_GRID_S = tuple(float(t) for t in range(30, 601, 30))  # where the curve distance is read
REPORT_TIMES_S = (180.0, 300.0, 450.0, 600.0)  # 3, 5, 7.5, 10 min
POLICIES = ("baseline", "acr")

# Search box per calibrated parameter (probabilities; wide enough to hold the paper's regimes,
# MODEL.md section 9: squeeze 0.2-0.5 gave "crowd in the middle, then get around it").
SEARCH_RANGES: dict[str, tuple[float, float]] = {
    "fault_physics.squeeze_no_gap": (0.02, 0.6),
    "fault_physics.push_success": (0.03, 0.8),
    "fault_physics.nudge_going_to_dig": (0.02, 0.5),
    "fault_physics.nudge_going_home": (0.0, 0.3),
}
DECIMALS = 3  # candidates are rounded before they run, so the chosen values are the ones evaluated


class CalibrationError(ValueError):
    """Bad input or a core this search cannot handle (one line, exit 2)."""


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


def calibrated_names(params: Params | None = None) -> list[str]:
    """The parameters the search may move: those marked ``source = "calibrated"``."""
    return [k for k, v in parameter_sources(params).items() if v == "calibrated"]


def search_box(names: Sequence[str]) -> dict[str, tuple[float, float]]:
    missing = [n for n in names if n not in SEARCH_RANGES]
    if missing:
        raise CalibrationError(f"calibrated parameter {missing[0]} has no search range: add it to SEARCH_RANGES")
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
) -> dict[str, tuple[pd.DataFrame, pd.DataFrame]]:
    """policy -> (summary rows, deposits) of ``design`` x ``replicates`` through ``sweep.run``.

    One sweep per policy with the same design and root seed: row r, replicate k runs under
    ``SeedSequence(root_seed, spawn_key=(r, k))`` for every policy (common random numbers).
    """
    out: dict[str, tuple[pd.DataFrame, pd.DataFrame]] = {}
    scheduler = "sequential" if workers <= 1 else "processes"
    with tempfile.TemporaryDirectory(prefix="calib-") as tmp:
        for pol in policies:
            folder = Path(tmp) / pol
            summ = sweep.run(
                base.with_overrides({"policy": pol}),
                design,
                replicates,
                root_seed=root_seed,
                scheduler=scheduler,
                out=folder,
                progress=False,
                tables=("deposits",),
                workers=None if workers <= 1 else workers,
            )
            bad = summ[summ.status != "ok"]
            if len(bad):
                raise RuntimeError(f"{pol}: {len(bad)} replicates failed, first: {bad.error.iloc[0]}")
            out[pol] = (summ, sweep.load(folder, table="deposits"))
    return out


def cumulative(summ: pd.DataFrame, deposits: pd.DataFrame, times_s: Sequence[float]) -> pd.DataFrame:
    """Cumulative pellets at ``times_s`` (columns ``t<seconds>``) per (row, replicate), zeros included."""
    idx = pd.MultiIndex.from_frame(summ[["row", "replicate"]])
    cols = {}
    for t in times_s:
        d = deposits[deposits.time_s <= t].groupby(["row", "replicate"]).pellets.sum()
        cols[f"t{t:g}"] = d.reindex(idx, fill_value=0).to_numpy(float)
    return pd.DataFrame(cols, index=idx)


# --- figures and objective ----------------------------------------------------------------------


def early_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Relative L1 distance of two mean curves read on the same grid (0 = identical; NaN if both 0)."""
    denom = float(np.sum((a + b) / 2.0))
    return float(np.sum(np.abs(a - b)) / denom) if denom > 0 else math.nan


def objective(ratio_30: float, distance: float) -> float:
    """J: squared log-distance of the ratio to its target in band half-widths, plus (D / tolerance)^2."""
    if not (ratio_30 > 0 and math.isfinite(ratio_30) and math.isfinite(distance)):
        return math.inf
    half = math.log(RATIO_BAND[1] / RATIO_TARGET)
    return (math.log(ratio_30 / RATIO_TARGET) / half) ** 2 + (distance / EARLY_TOLERANCE) ** 2


def figures_from(a30: np.ndarray, b30: np.ndarray, a_early: np.ndarray, b_early: np.ndarray) -> dict[str, float]:
    """The fitted figures from per-replicate arrays: ``*30`` (n,), ``*_early`` (n, len(EARLY_GRID_S))."""
    mb = float(b30.mean())
    ratio = float(a30.mean()) / mb if mb > 0 else math.nan
    ma, mb_e = a_early.mean(axis=0), b_early.mean(axis=0)
    d = early_distance(ma, mb_e)
    out = {
        "n": float(len(a30)),
        "baseline_30min": mb,
        "acr_30min": float(a30.mean()),
        "ratio_30min": ratio,
        "early_distance": d,
        "objective": objective(ratio, d),
    }
    for t in REPORT_TIMES_S:
        j = EARLY_GRID_S.index(t)
        out[f"ratio_{t / 60:g}min"] = float(ma[j] / mb_e[j]) if mb_e[j] > 0 else math.nan
    return out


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


def bootstrap(d: Mapping[str, np.ndarray], n_boot: int = 2000, seed: int = 0) -> dict[str, tuple[float, float]]:
    """95 % percentile intervals of the ratio and the early distance, resampling replicates in pairs
    (replicate k of both policies shares a seed, so it is resampled as one unit)."""
    rng = np.random.default_rng(seed)
    n = len(d["a30"])
    ratios, dists = np.empty(n_boot), np.empty(n_boot)
    for i in range(n_boot):
        k = rng.integers(0, n, n)
        mb = d["b30"][k].mean()
        ratios[i] = d["a30"][k].mean() / mb if mb > 0 else np.nan
        dists[i] = early_distance(d["a_early"][k].mean(axis=0), d["b_early"][k].mean(axis=0))
    return {
        "ratio_30min": (float(np.nanpercentile(ratios, 2.5)), float(np.nanpercentile(ratios, 97.5))),
        "early_distance": (float(np.nanpercentile(dists, 2.5)), float(np.nanpercentile(dists, 97.5))),
    }


def evaluate(base: Params, replicates: int, root_seed: int, workers: int = 2) -> dict[str, np.ndarray]:
    """Per-replicate arrays of ``base`` (one design row) for both policies on ``root_seed``."""
    # one explicit row: sweep.run turns a design without columns into zero rows
    one = pd.DataFrame({"n_robots": [base.n_robots]})
    return per_row_arrays(run_pair(base, one, replicates, root_seed, workers))[0]


def score_design(base: Params, design: pd.DataFrame, replicates: int, root_seed: int, workers: int) -> pd.DataFrame:
    arrays = per_row_arrays(run_pair(base, design, replicates, root_seed, workers))
    rows = [figures_from(**arrays[r]) for r in range(len(design))]
    return pd.concat([design.reset_index(drop=True), pd.DataFrame(rows)], axis=1)


# --- chosen values ---------------------------------------------------------------------------------


def load_chosen(path: Path = CHOSEN) -> dict[str, Any]:
    """Dotted name -> value from a chosen.toml (nested tables flattened); {} if it does not exist."""
    if not path.exists():
        return {}
    data = tomllib.loads(path.read_text())
    data.pop("meta", None)
    flat: dict[str, Any] = {}
    for k, v in data.items():
        if isinstance(v, dict):
            flat.update({f"{k}.{kk}": vv for kk, vv in v.items()})
        else:
            flat[k] = v
    return flat


def write_chosen(path: Path, values: Mapping[str, float], meta: Mapping[str, Any]) -> None:
    groups: dict[str, dict[str, float]] = {}
    top: dict[str, float] = {}
    for k, v in values.items():
        head, _, tail = k.partition(".")
        (groups.setdefault(head, {}).__setitem__(tail, v) if tail else top.__setitem__(k, v))
    lines = ["# Values chosen by studies/calibrate.py --search (docs/calibration.md)."]
    lines += [f"# {k}: {v}" for k, v in meta.items()]
    lines += [f"{k} = {v!r}" for k, v in top.items()]
    for g, kv in groups.items():
        lines += ["", f"[{g}]", *(f"{k} = {v!r}" for k, v in kv.items())]
    path.write_text("\n".join(lines) + "\n")


# --- command line ------------------------------------------------------------------------------------


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--search", action="store_true", help="run the search and write its outputs")
    ap.add_argument("--candidates", type=int, default=40, help="Latin-hypercube points besides the defaults")
    ap.add_argument("--replicates", type=int, default=40, help="replicates per policy and candidate (stage 1)")
    ap.add_argument("--refine", type=int, default=5, help="best candidates rerun in stage 2")
    ap.add_argument("--refine-replicates", type=int, default=160, help="replicates per policy in stage 2")
    ap.add_argument("--root-seed", type=int, default=FIT_ROOT_SEED, help="seed range (evaluation only)")
    ap.add_argument("--chosen", type=Path, default=CHOSEN, help="overrides applied when evaluating")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a further override")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=RESULTS)
    a = ap.parse_args(argv)
    for name in ("candidates", "refine"):
        if getattr(a, name) < 0:
            raise CalibrationError(f"--{name} = {getattr(a, name)} must be >= 0")
    for name in ("replicates", "refine_replicates", "workers"):
        if getattr(a, name) < 1:
            raise CalibrationError(f"--{name.replace('_', '-')} = {getattr(a, name)} must be >= 1")
    if a.root_seed < 0:
        raise CalibrationError(f"--root-seed = {a.root_seed} must be >= 0")
    return a


def _print(fig: Mapping[str, float], ci: Mapping[str, tuple[float, float]] | None = None) -> None:
    for k, v in fig.items():
        extra = f"  95% [{ci[k][0]:.3f}, {ci[k][1]:.3f}]" if ci and k in ci else ""
        print(f"  {k:<16} {v:.3f}{extra}")


def search(a: argparse.Namespace, base: Params) -> int:
    names = calibrated_names(base)
    sources = parameter_sources(base)
    design = candidates(base, names, a.candidates)
    t0 = time.perf_counter()
    print(f"stage 1: {len(design)} candidates x {len(POLICIES)} policies x {a.replicates} replicates", flush=True)
    s1 = score_design(base, design, a.replicates, FIT_ROOT_SEED, a.workers).assign(stage=1, candidate=design.index)
    best = s1.sort_values("objective").head(a.refine)
    print(best.to_string(index=False), flush=True)
    top = best[names].reset_index(drop=True)
    print(f"stage 2: {len(top)} candidates x {a.refine_replicates} replicates", flush=True)
    # stage-2 rows are 0..refine-1 of a new design, so their seeds differ from stage 1's
    s2 = score_design(base, top, a.refine_replicates, FIT_ROOT_SEED + 1_000_000, a.workers)
    s2 = s2.assign(stage=2, candidate=best.candidate.to_numpy())
    wall = time.perf_counter() - t0
    table = pd.concat([s1, s2], ignore_index=True)
    a.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(a.out / "search.csv", index=False)
    win = s2.sort_values("objective").iloc[0]
    chosen = {k: float(win[k]) for k in names}
    write_chosen(
        a.out / "chosen.toml",
        chosen,
        {
            "objective": "J = (ln(r30/1.9)/ln(2.1/1.9))^2 + (D/0.2)^2, lowest J in stage 2",
            "fit seeds": f"root {FIT_ROOT_SEED} (stage 1) and {FIT_ROOT_SEED + 1_000_000} (stage 2)",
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
        "fit_root_seeds": [FIT_ROOT_SEED, FIT_ROOT_SEED + 1_000_000],
        "test_root_seed": TEST_ROOT_SEED,
        "search": {
            "candidates": a.candidates,
            "replicates": a.replicates,
            "refine": a.refine,
            "refine_replicates": a.refine_replicates,
            "lhs_seed": FIT_ROOT_SEED,
            "ranges": search_box(names),
        },
        "version": __version__,
        "source": source_revision(),
        "base_params": base.to_dict(),
        "wall_s": round(wall, 1),
    }
    (a.out / "fit.json").write_text(json.dumps(fit, indent=1, default=str) + "\n")
    print(f"chosen {chosen}  (J = {win.objective:.3f}, {wall:.0f} s); wrote {a.out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    from acr_des.design import parse_sets
    from acr_des.errors import CliError

    try:
        a = parse_args(argv)
        base = load_scenario("paper")
        if a.search:
            return search(a, base)
        over = {**load_chosen(a.chosen), **parse_sets(a.set)}
        p = base.with_overrides(over) if over else base
    except (CalibrationError, ParamError, CliError, tomllib.TOMLDecodeError) as e:
        print(f"calibrate: error: {e}", file=sys.stderr)
        return 2
    d = evaluate(p, a.replicates, a.root_seed, a.workers)
    print(f"root seed {a.root_seed}, {a.replicates} replicates per policy, overrides {over}")
    _print(figures_from(**d), bootstrap(d))
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
