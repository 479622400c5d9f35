"""Scalability study: swarms of 3 to 1000+ robots, Baseline and ACR, with and without a faulty robot.

    python studies/scaling.py            # N = 3 ... 1000, 8 replicates: about a minute on 2 cores
    python studies/scaling.py --full     # N = 3 ... 3000, 20 replicates: about ten minutes

Two tunnels: the paper's, fixed at 300 cm (crowding grows with N), and one grown with N as
``L = 300 cm * (N / 3) ** grow_exponent``. The default exponent 0.5 is a choice, stated here: at
constant density (exponent 1) a 1000-robot tunnel is 1 km, a one-way trip takes 1000 s at
10 cm/s and no robot could finish a trip in the 30-minute run; with 0.5 the 1000-robot tunnel
is 55 m and a round trip still fits. In the grown tunnel the give-up time T_g is scaled with L
(``give_up_s = 120 s * L / 300 cm``) so giving up means the same thing relative to a trip. The
faulty robot, when there is one, is perpendicular at mid-tunnel as in the paper.

Seeds: each policy is one sweep (``acr_des.sweep``) of the same design and root seed, so
Baseline and ACR replicate ``rep`` of a row share ``SeedSequence(root, spawn_key=(row, rep))``
(common random numbers). Sweeps resume: a killed study rerun with the same options continues.

Writes to data/results/scaling/ (or --out): replicates.csv (one row per replicate),
conditions.csv and .md (means and 95% intervals), gain.csv (ACR / Baseline with paired
Fieller intervals), four PNG figures, provenance.json, and the raw sweeps under runs/<policy>/.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _runs  # noqa: E402  (sets the Agg backend)
from _runs import fail  # noqa: E402

from acr_des import Fault, __version__, load_scenario, sweep  # noqa: E402
from acr_des.analysis import group_means, paired_ratio  # noqa: E402
from acr_des.experiment import source_revision
from acr_des.params import ParamError  # noqa: E402
from acr_des.plots import scaling as plots  # noqa: E402

RESULTS = _runs.RESULTS / "scaling"
DEFAULT_N = [3, 10, 30, 100, 300, 1000]
FULL_N = [3, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 3000]
POLICIES = ("baseline", "acr")
METRICS = (
    "pellets_per_min",
    "pellets_per_min_per_robot",
    "blocked_fraction",
    "blocked_fraction_active",
    "wall_s",
    "n_events",
)
PAPER_L_CM, PAPER_N, PAPER_TG_S = 300.0, 3, 120.0


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help=f"the large run: N = {FULL_N}, 20 replicates")
    ap.add_argument("--n", type=int, nargs="+", default=None, help=f"swarm sizes (default {DEFAULT_N})")
    ap.add_argument("--reps", type=int, default=None, help="replicates per condition (default 8; 20 with --full)")
    ap.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    ap.add_argument(
        "--grow-exponent", type=float, default=0.5, help="grown tunnel: L = 300 cm * (N/3)**e (default 0.5)"
    )
    ap.add_argument("--duration", type=float, default=None, help="simulated seconds per run (default: the paper's)")
    ap.add_argument("--scheduler", default="processes", help="sequential | processes | local | tcp://host:port")
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    ap.add_argument("--out", type=Path, default=RESULTS, help="output directory (default data/results/scaling)")
    ap.add_argument("--fresh", action="store_true", help="discard earlier runs in OUT/runs instead of resuming")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    a.n = a.n or (FULL_N if a.full else DEFAULT_N)
    a.reps = a.reps if a.reps is not None else (20 if a.full else 8)
    if any(n < 1 for n in a.n):
        fail(f"--n {a.n}: swarm sizes must be >= 1")
    if a.reps < 2:
        fail(f"--reps = {a.reps} must be >= 2 (intervals need a spread)")
    if a.seed < 0:
        fail(f"--seed = {a.seed} must be >= 0")
    if not 0.0 <= a.grow_exponent <= 1.0:
        fail(f"--grow-exponent = {a.grow_exponent} must be in [0, 1]")
    if a.duration is not None and not a.duration > 0:
        fail(f"--duration = {a.duration} must be > 0 s")
    if a.workers is not None and a.workers < 1:
        fail(f"--workers = {a.workers} must be >= 1")
    return a


def design(ns: list[int], grow_exponent: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(parameter rows for the sweep, their labels: tunnel and fault) in the same order."""
    rows, labels = [], []
    for tunnel in ("fixed", "grown"):
        for fault in (True, False):
            for n in sorted(set(ns)):
                scale = (n / PAPER_N) ** grow_exponent if tunnel == "grown" else 1.0
                length = round(PAPER_L_CM * max(scale, 1.0), 1)
                rows.append(
                    {
                        "n_robots": n,
                        "tunnel_length_cm": length,
                        "give_up_s": PAPER_TG_S * length / PAPER_L_CM,
                        "faults": [Fault(x_cm=length / 2, theta_deg=90.0)] if fault else [],
                    }
                )
                labels.append({"tunnel": tunnel, "fault": fault})
    return pd.DataFrame(rows), pd.DataFrame(labels)


def tidy(df: pd.DataFrame, labels: pd.DataFrame) -> pd.DataFrame:
    """One row per replicate with the study's labels and per-minute rates."""
    out = df.join(labels, on="row")
    minutes = out.duration_s / 60.0
    out["pellets_per_min"] = out.total_pellets / minutes
    out["pellets_per_min_per_robot"] = out.pellets_per_min / out.n_robots
    keep = ["tunnel", "fault", "policy", "n_robots", "tunnel_length_cm", "give_up_s", "duration_s", "row", "replicate"]
    keep += ["root_seed", "params_hash", "status", "error", "total_pellets", "pellets_at_10min", *METRICS]
    keep += ["fault_x_cm", "fault_theta_deg", "fault_exited", "acr_activations", "contacts_fault"]
    return out[keep]


def markdown(cond: pd.DataFrame, gn: pd.DataFrame, a: argparse.Namespace) -> str:
    lines = [
        "# Scalability study",
        "",
        f"acr_des {__version__}; {a.reps} replicates per condition; root seed {a.seed}; "
        f"grown tunnel L = 300 cm * (N/3)^{a.grow_exponent:g}, T_g scaled with L. "
        "Means with 95% t intervals; wall time is measured on a shared machine.",
        "",
        "| tunnel | fault | N | L (cm) | policy | pellets/min | per robot | blocked (of trip time) | wall s |",
        "|---|---|---:|---:|---|---:|---:|---:|---:|",
    ]
    for r in cond.itertuples():
        lines.append(
            f"| {r.tunnel} | {'yes' if r.fault else 'no'} | {r.n_robots} | {r.tunnel_length_cm:g} | {r.policy} | "
            f"{r.pellets_per_min_mean:.2f} ± {r.pellets_per_min_ci:.2f} | {r.pellets_per_min_per_robot_mean:.3g} | "
            f"{100 * r.blocked_fraction_active_mean:.1f}% | {r.wall_s_mean:.3f} |"
        )
    lines += ["", "## ACR gain (mean pellets ACR / Baseline, paired 95% Fieller interval)", ""]
    lines += ["| tunnel | fault | N | gain | interval |", "|---|---|---:|---:|---|"]
    for r in gn.itertuples():
        lines.append(
            f"| {r.tunnel} | {'yes' if r.fault else 'no'} | {r.n_robots} | {r.ratio:.2f} | "
            f"{r.ci_low:.2f} to {r.ci_high:.2f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    a = parse_args(argv)
    base = load_scenario("paper")
    if a.duration is not None:
        base = base.with_overrides({"duration_s": a.duration})
    rows, labels = design(a.n, a.grow_exponent)
    runs = a.out / "runs"
    if a.fresh and runs.exists():
        shutil.rmtree(runs)
    frames = []
    for policy in POLICIES:
        try:
            df = sweep.run(
                base.with_overrides({"policy": policy}),
                rows,
                a.reps,
                root_seed=a.seed,
                scheduler=a.scheduler,
                workers=a.workers,
                out=runs / policy,
                resume=True,
                progress=not a.no_progress,
            )
        except sweep.SweepError as e:
            fail(f"{e} (use --fresh to discard earlier runs)" if "resume" in str(e) else str(e))
        except (ParamError, ValueError, ImportError) as e:  # a bad value, scheduler, or no dask extra
            fail(str(e))
        frames.append(df)
    reps = tidy(pd.concat(frames, ignore_index=True), labels)
    cond = group_means(reps, ["tunnel", "fault", "policy", "n_robots", "tunnel_length_cm"], METRICS)
    ok = reps[reps.status == "ok"]
    gn = paired_ratio(ok, ["tunnel", "fault", "n_robots", "tunnel_length_cm"], policy="acr", pair="replicate")

    a.out.mkdir(parents=True, exist_ok=True)
    reps.to_csv(a.out / "replicates.csv", index=False)
    cond.to_csv(a.out / "conditions.csv", index=False)
    gn.to_csv(a.out / "gain.csv", index=False)
    (a.out / "conditions.md").write_text(markdown(cond, gn, a))
    figures = {
        "pellets_vs_n.png": plots.pellets_vs_n(cond),
        "gain_vs_n.png": plots.gain_vs_n(gn),
        "blocked_vs_n.png": plots.blocked_vs_n(cond),
        "wall_time_vs_n.png": plots.wall_time_vs_n(cond),
    }
    for name, fig in figures.items():
        _runs.save_figure(fig, a.out / name, dpi=130)
    provenance = {
        "study": "scaling",
        "package": "acr_des",
        "version": __version__,
        "source": source_revision(),
        "command": "python studies/scaling.py " + " ".join(sys.argv[1:] if argv is None else argv),
        "root_seed": a.seed,
        "seeds": "SeedSequence(root_seed, spawn_key=(row, replicate)), the same for both policies",
        "replicates": a.reps,
        "n_robots": sorted(set(a.n)),
        "grow_exponent": a.grow_exponent,
        "policies": list(POLICIES),
        "base_params": base.to_dict(),
        "design": json.loads(json.dumps(rows.to_dict("records"), default=lambda f: f.to_dict())),
        "labels": labels.to_dict("records"),
        "runs": {p: f"runs/{p}" for p in POLICIES},
    }
    (a.out / "provenance.json").write_text(json.dumps(provenance, indent=1) + "\n")
    n_err = int((reps.status != "ok").sum())
    print(f"{len(reps)} replicates ({n_err} errors); tables and figures in {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
