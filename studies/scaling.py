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
(common random numbers). ``--resume`` continues a killed study.

Writes to data/results/scaling/ (or --out): replicates.csv (one row per replicate),
conditions.csv and .md (means and 95% intervals), gain.csv (ACR / Baseline with paired
Fieller intervals), three PNG figures, provenance.json; wall times (which differ from run to run)
go to timing/ (wall_time.csv, wall_time_vs_n.png; not committed), the raw sweeps to runs/<policy>/.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _runs  # noqa: E402  (sets the Agg backend)
from _runs import fail  # noqa: E402

from acr_des import Fault, load_scenario  # noqa: E402
from acr_des.analysis import group_means, paired_ratio  # noqa: E402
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
    "n_events",
)
TIMING = ("wall_s", "n_events")  # wall time changes from run to run: timing/, never the committed tables
PAPER_L_CM, PAPER_N, PAPER_TG_S = 300.0, 3, 120.0


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = _runs.parser(__doc__)
    ap.add_argument("--full", action="store_true", help=f"the large run: N = {FULL_N}, 20 replicates")
    ap.add_argument("--n", type=int, nargs="+", default=None, help=f"swarm sizes (default: {DEFAULT_N})")
    ap.add_argument("--grow-exponent", type=float, default=0.5, help="grown tunnel: L = 300 cm * (N/3)**e, e in [0, 1]")
    _runs.add_common(ap, study="scaling", replicates=8)
    ap.set_defaults(replicates=None)
    for action in ap._actions:
        if action.dest == "replicates":
            action.help = "replicates per condition and policy (default: 8; 20 with --full)"
    a = ap.parse_args(argv)
    a.n = a.n or (FULL_N if a.full else DEFAULT_N)
    a.replicates = a.replicates if a.replicates is not None else (20 if a.full else 8)
    _runs.check_common(a, min_replicates=2)  # intervals need a spread
    if any(n < 1 for n in a.n):
        fail(f"--n {a.n}: swarm sizes must be >= 1")
    if not 0.0 <= a.grow_exponent <= 1.0:
        fail(f"--grow-exponent = {a.grow_exponent} must be in [0, 1]")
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
    """One row per replicate with the study's labels and per-minute rates; ``row`` is the design row
    (both policies of it share the seed)."""
    out = df.join(labels, on="row")
    minutes = out.duration_s / 60.0
    out["pellets_per_min"] = out.total_pellets / minutes
    out["pellets_per_min_per_robot"] = out.pellets_per_min / out.n_robots
    keep = ["tunnel", "fault", "policy", "n_robots", "tunnel_length_cm", "give_up_s", "duration_s", "row", "replicate"]
    keep += ["root_seed", "params_hash", "status", "error", "total_pellets", "pellets_at_10min", *METRICS, "wall_s"]
    keep += ["fault_x_cm", "fault_theta_deg", "fault_exited", "acr_activations", "contacts_fault"]
    return out[keep]


def markdown(cond: pd.DataFrame, gn: pd.DataFrame, a: argparse.Namespace) -> str:
    lines = [
        "# Scalability study",
        "",
        f"{a.replicates} replicates per condition; root seed {a.seed}; "
        f"grown tunnel L = 300 cm * (N/3)^{a.grow_exponent:g}, T_g scaled with L. "
        "Means with 95% t intervals. Wall times: timing/wall_time.csv (not committed; they change from run to run).",
        "",
        "| tunnel | fault | N | L (cm) | policy | pellets/min | per robot | blocked (of trip time) |",
        "|---|---|---:|---:|---|---:|---:|---:|",
    ]
    for r in cond.itertuples():
        lines.append(
            f"| {r.tunnel} | {'yes' if r.fault else 'no'} | {r.n_robots} | {r.tunnel_length_cm:g} | {r.policy} | "
            f"{r.pellets_per_min_mean:.2f} ± {r.pellets_per_min_ci:.2f} | {r.pellets_per_min_per_robot_mean:.3g} | "
            f"{100 * r.blocked_fraction_active_mean:.1f}% |"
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
        base = _runs.make_params(base, {"duration_s": a.duration})
    rows, labels = design(a.n, a.grow_exponent)
    out = _runs.out_dir(a)
    # one sweep per policy over the same design: row j of both runs under SeedSequence(root, (j, rep))
    # (the fixed and the grown tunnel at N = 3 have the same parameters but are separate rows)
    frames = []
    for policy in POLICIES:
        df, _ = _runs.run(policy, _runs.make_params(base, {"policy": policy}), rows, a, seed_by=None)
        frames.append(df)
    reps = tidy(pd.concat(frames, ignore_index=True), labels)
    keys = ["tunnel", "fault", "policy", "n_robots", "tunnel_length_cm"]
    cond, timing = group_means(reps, keys, METRICS), group_means(reps, keys, TIMING)
    ok = reps[reps.status == "ok"]
    gn = paired_ratio(ok, ["tunnel", "fault", "n_robots", "tunnel_length_cm"], policy="acr", pair="replicate")

    reps.drop(columns=["wall_s"]).to_csv(out / "replicates.csv", index=False)
    cond.to_csv(out / "conditions.csv", index=False)
    gn.to_csv(out / "gain.csv", index=False)
    (out / "conditions.md").write_text(markdown(cond, gn, a))
    figures = {
        "pellets_vs_n.png": plots.pellets_vs_n(cond),
        "gain_vs_n.png": plots.gain_vs_n(gn),
        "blocked_vs_n.png": plots.blocked_vs_n(cond),
    }
    for name, fig in figures.items():
        _runs.save_figure(fig, out / name, dpi=130)
    (out / "timing").mkdir(exist_ok=True)
    timing.to_csv(out / "timing" / "wall_time.csv", index=False)
    _runs.save_figure(plots.wall_time_vs_n(timing), out / "timing" / "wall_time_vs_n.png", dpi=130)
    _runs.write_provenance(
        out,
        "scaling",
        a,
        base,
        {
            "n_robots": sorted(set(a.n)),
            "grow_exponent": a.grow_exponent,
            "policies": list(POLICIES),
            "design": rows.to_dict("records"),
            "labels": labels.to_dict("records"),
            "wall_s_total": float(reps.wall_s.sum()),
        },
        argv=argv,
        seed_rule="SeedSequence(root_seed, spawn_key=(row, replicate)), the same for both policies",
    )
    n_err = int((reps.status != "ok").sum())
    print(f"{len(reps)} replicates ({n_err} errors); tables and figures in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
