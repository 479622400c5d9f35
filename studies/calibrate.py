"""Calibrate the parameters MODEL.md leaves open against the paper's qualitative targets.

Only parameters move; the targets are scored from what the mechanics produce. The score is
the number of targets missed plus a distance to the middle of each target band, over seeds
0..29 per policy (the same replicates the calibration test uses), so a candidate that sits
on a band's edge loses to one in the middle.

    python studies/calibrate.py                 # evaluate the defaults
    python studies/calibrate.py --search        # the grid search that chose the defaults
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from acr_des import load_scenario, run_replicate
from acr_des.params import ParamError, Params

SEEDS = range(30)
# the grid the search walks: the parameters that MODEL.md section 9 found decisive
GRID = {
    "fault_physics.squeeze_perpendicular": [0.2, 0.3, 0.4],
    "fault_physics.push_success": [0.1, 0.2, 0.3, 0.5],
    "fault_physics.push_rotation_deg": [3.0, 5.0, 8.0, 15.0],
    "fault_physics.nudge_going_to_dig": [0.2, 0.3],
}


def _one(args: tuple[Params, int]) -> dict:
    p, seed = args
    s = run_replicate(p, seed=seed).summary
    return {"policy": p.policy, "seed": seed, **s}


def replicates(base: Params, workers: int = 2) -> pd.DataFrame:
    jobs = [(base.with_overrides({"policy": pol}), s) for pol in ("baseline", "acr") for s in SEEDS]
    with ProcessPoolExecutor(workers) as ex:
        return pd.DataFrame(list(ex.map(_one, jobs, chunksize=10)))


def targets(df: pd.DataFrame) -> dict[str, float]:
    """The figures issue 2 asks the defaults to reproduce (seeds 0..29 per policy)."""
    b, a = df[df.policy == "baseline"], df[df.policy == "acr"]
    less_obstructive = (a.fault_exited | (a.fault_theta_deg < 45.0)).mean()
    return {
        "ratio_30min": a.pellets_at_30min.mean() / b.pellets_at_30min.mean(),
        "ratio_10min": a.pellets_at_10min.mean() / max(b.pellets_at_10min.mean(), 1e-9),
        "baseline_30min": b.pellets_at_30min.mean(),
        "acr_30min": a.pellets_at_30min.mean(),
        "acr_displacement_cm": (a.fault_x_cm - a.fault_x0_cm).mean(),
        "baseline_displacement_cm": (b.fault_x_cm - b.fault_x0_cm).mean(),
        "acr_theta_deg": a.fault_theta_deg.mean(),
        "baseline_theta_deg": b.fault_theta_deg.mean(),
        "acr_less_obstructive": float(less_obstructive),
    }


BANDS = {"ratio_30min": (1.6, 2.5), "ratio_10min": (0.75, 1.33)}


def score(t: dict[str, float]) -> float:
    missed = 0.0
    for k, (lo, hi) in BANDS.items():
        mid, half = (lo + hi) / 2, (hi - lo) / 2
        missed += abs(t[k] - mid) / half  # < 1 inside the band
    missed += 2 * (t["acr_displacement_cm"] >= 0) + 2 * (t["baseline_displacement_cm"] <= 0)
    missed += 2 * (t["acr_theta_deg"] >= t["baseline_theta_deg"]) + 2 * (t["acr_less_obstructive"] < 0.6)
    return missed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--search", action="store_true", help="walk GRID around the defaults")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="evaluate with an override")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="data/results/calibration")
    a = ap.parse_args(argv)
    from acr_des.cli import parse_sets

    try:
        base = load_scenario("paper").with_overrides(parse_sets(a.set))
    except ParamError as e:
        print(f"calibrate: error: {e}", file=sys.stderr)
        return 2
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if not a.search:
        t = targets(replicates(base, a.workers))
        print(json.dumps({k: round(v, 3) for k, v in t.items()}, indent=1), "\nscore", round(score(t), 3))
        return 0
    rows = []
    keys = list(GRID)
    for values in itertools.product(*GRID.values()):
        p = base.with_overrides(dict(zip(keys, values, strict=True)))
        t = targets(replicates(p, a.workers))
        rows.append({**dict(zip(keys, values, strict=True)), **t, "score": score(t)})
        print(
            " ".join(f"{v:g}" for v in values),
            {k: round(t[k], 2) for k in ("ratio_30min", "ratio_10min")},
            "score",
            round(rows[-1]["score"], 3),
            flush=True,
        )
    df = pd.DataFrame(rows).sort_values("score")
    df.to_csv(out / "search.csv", index=False)
    print(df.head(10).to_string(index=False))
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
