"""Validation report: every testable claim of the paper checked against the model on fresh seeds.

    python studies/claims.py [--replicates N] [--seed S] [--out DIR] [--workers W] [--quiet]
                             [--resume] [--scheduler S] [--params-file chosen.toml] [--set KEY=VALUE ...]

Each claim (CLAIMS) quotes the paper's sentence it tests, names where the paper makes it, the
paper's value, a measure computed from the runs, and a verdict rule fixed here, in code, before
any result is seen. The rules cannot flatter:

* an **equivalence** claim ("alike", "similar", "nearly twice", "minimal degradation", "do not
  differ") passes only if its 95 % interval lies *inside* the band (``ci_inside``); an interval
  that merely overlaps it is too vague to show anything and fails (the note says so);
* a **difference** claim ("more", "deeper", "toward home", "beats") passes only if its 95 %
  interval clears a stated minimum effect (the ``*_MIN`` constants below, each with its reason),
  never merely zero: a 1 mm move is not "toward home";
* the within-method ANOVA claims compare the share of random 3-trial draws with p < 0.05 against
  the nominal 5 % (Wilson interval inside [0, 0.10]), not one draw;
* obstruction is judged by output (no pellets deposited in the last 10 minutes while the body is
  in the tunnel) or by the lanes the body holds, never by its angle.

A claim whose policy or mechanism the model lacks is "not testable", with the reason. The two
claims the calibration fitted (the 30-minute ratio and the 0-10 minute curves,
docs/calibration.md) are marked ``fitted``; everything else is a prediction. No parameter may be
chosen by looking at this report.

Runs: one ``acr_des.sweep.run`` per policy over the same design rows (the configurations below)
and root seed ``--seed`` (default 303, used by nothing else: the calibration fits on 101, its
test checks on 202), so replicate k of a configuration shares its seed across policies;
configurations are independent of each other. Baseline and ACR run every configuration but the
extra angles (Baseline only, the last rows); the other policies (push_always, push_fixed and,
when the registry has them, oracle and the map variant) run the paper configuration (row 0).
Two small ACR sweeps serve C29 and C30: ``c29_timeline`` reruns the paper configuration on its
seeds with the timeline kept, and ``c30_curriculum`` runs 6 robots all at once and added gradually
under one seed group (``--replicates`` each). The sweeps live under ``<out>/runs/<name>/``
(``--resume`` continues them). Writes
``claims.csv``, ``claims.md`` and ``provenance.json`` to ``--out`` (default data/results/claims).

``--posterior posterior.parquet --draws N`` (studies/infer.py's posterior) also evaluates every
rule under N parameter sets drawn from it by weight, each rerun with ``--draw-replicates``
replicates on root seeds of its own, and adds ``posterior_share`` (the share of draws under
which the rule holds), ``posterior_value_share`` (the share whose estimate lies in the rule's
region) and ``posterior_draws`` to the table.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from acr_des import Params, study
from acr_des.analysis import stats
from acr_des.analysis.headline import EARLY_GRID_S, EARLY_TOLERANCE, REPORT_TIMES_S, bootstrap_figures, early_distance
from acr_des.analysis.intervals import (
    bootstrap_ratio_draws,
    percentile_interval,
    ratio_interval,
    resample_indices,
    t_interval,
    welch_interval,
    wilson_interval,
)
from acr_des.analysis.paper_data import lanes_freed, obstructed
from acr_des.analysis.recovery import recovery_times
from acr_des.analysis.runs_by import clustering_by_run
from acr_des.core.fault import FaultyRobot
from acr_des.core.tunnel import Tunnel, body_cells, lattice_cells
from acr_des.params.arrivals import every
from acr_des.policies import REGISTRY as POLICY_NAMES  # the one list of policies

STUDY = "claims"
ROOT_SEED = 303
MID, HOME = 150.0, 50.0  # body centre (cm): the paper's, near home
MID_ANGLES = (15.0, 30.0, 45.0, 60.0, 75.0)  # with 0 (mid_parallel) and 90 (paper): which angle obstructs most
ORACLE, MAP_VARIANT = "oracle", "acr_trips"  # run and reported when the policy registry has them
ABLATIONS = ("push_always", "push_fixed", ORACLE, MAP_VARIANT)
N_BOOT = 2000
N_DRAWS = 1000  # random 3-trial draws of the within-method ANOVA

# --- minimum effects of the difference claims (fixed before any run) ------------------------------
PELLETS_MIN = 1.0  # one pellet clump per run at 30 min: the smallest amount the paper's scale shows
PER_ROBOT_MIN = 1.0 / 3.0  # one clump per group of the paper's three robots, per robot
DEEPER_MIN_CM = 20.0  # one body width (robot_width_cm of the paper scenario): "deeper", "toward home"
P_E_MIN = 0.05  # five points of entrance probability (one robot's entrance step of 0.1 moves a mean of 3 by 0.033)
SHARE_MIN = 0.10  # ten percentage points of runs (or of robot-time, C29a)
RATIO_MIN = 0.10  # a tenth of the paper's "nearly twice" ratio difference
ACTIVATIONS_MIN = 9.0  # one push per robot per 10 minutes (3 robots, 30 min)
PUSH_RATE_MIN = 0.02  # two pushes per hundred contacts with a robot body
RECOVERY_MIN_S = 60.0  # one minute of the 5-minute recovery window
ANOVA_BAND = (0.0, 0.10)  # share of 3-trial draws with p < 0.05: at most twice the nominal 5 %
ALPHA = 0.05  # the paper's significance threshold
OBSTRUCTED_WINDOW_S = 600.0  # "obstructed": no pellet deposited in the last 10 minutes, body in the tunnel
PREMISE_WINDOW_S = 300.0  # windows over which the robot-contact peak is located
PREMISE_MIN_CONTACTS = 5  # a window needs this many robot-sensed contacts to have a peak
FAILURE = {"robot": 0, "at_s": 600.0}  # the midrun_failure scenario's failure (4 robots, no body at t = 0)
FAILURE_ROBOTS = 4
RECOVERY = {"window_s": 300.0, "pre_window_s": 300.0, "fraction": 0.8}  # studies/recovery.py's defaults
# C29: clustering near the body in minutes 0-5 against 20-30 (the paper's "initial" and a late window
# wholly after its first 10 minutes), and robots getting past the body within the first 10 minutes
# (Fig. 4.2B's "subsequently", read as within the early phase the paper's Fig. 3.1 describes)
CLUSTER_EARLY, CLUSTER_LATE = (0.0, 300.0), (1200.0, 1800.0)
FIRST_PASS_MAX_MIN = 10.0
# C30: 6 robots (C18, C19's crowded case) all at once against 2 at t = 0 and one more every 2 min,
# so all 6 are in by 8 min and 22 of the 30 minutes run with all of them: a curriculum, not a
# smaller swarm (one every 5 min would leave only 10 minutes with six)
CURRICULUM_ROBOTS, CURRICULUM_START, CURRICULUM_EVERY_S = 6, 2, 120.0


# --- configurations (design rows; the paper configuration is row 0) ----------------------------


def _fault(x: float, theta: float) -> list[dict[str, float]]:
    return [{"x_cm": x, "theta_deg": theta}]


def face_x(base: Params) -> float:
    """Centre (cm) of the perpendicular body nearest the face that still lets a robot dig and turn there.

    A robot digs with its body in the last ``body_cells`` cells of a lane and then turns in place
    over ``turn_cells`` cells around its centre (both lanes: the body's diagonal is wider than a
    lane). A perpendicular body spans both lanes, so it must end before the digger's turning
    room begins; the nearest such centre on the half-cell grid is returned. The paper's "close
    to the excavation area" body is this one: at the face itself (x = 280 cm) it covers the
    digging cells and nobody can dig, whatever the policy (a degenerate 0 pellets).
    """
    cell = base.cell_cm
    cells = body_cells(base.robot_length_cm, cell)
    n = lattice_cells(base.tunnel_length_cm, cell, cells)
    turn = max(cells, math.ceil(math.hypot(base.robot_length_cm, base.robot_width_cm) / cell - 1e-9))
    free_from = n - cells - (turn - cells) // 2  # first cell of a digger's turning room
    x = base.tunnel_length_cm
    while x > 0:
        f = FaultyRobot.for_params(0, x, 90.0, 0, Tunnel(n), base)
        if f.lo >= 0 and f.hi <= free_from:
            return x
        x -= cell / 2
    raise ValueError("face_x: no perpendicular body fits before the face's digging and turning cells")


def configurations(base: Params) -> dict[str, dict[str, Any]]:
    """label -> overrides of ``base`` (the paper scenario); the order is the design's row order.

    Baseline and ACR run every row but the extra angles, which come last (Baseline only).
    """
    n = base.n_robots
    face = face_x(base)
    c: dict[str, dict[str, Any]] = {"paper": {"faults": _fault(MID, 90.0), "n_robots": n}}
    c["no_fault"] = {"faults": [], "n_robots": n}
    for x, where in ((HOME, "home"), (MID, "mid"), (face, "face")):
        for theta, how in ((0.0, "parallel"), (90.0, "perpendicular")):
            if (where, how) != ("mid", "perpendicular"):  # that one is "paper"
                c[f"{where}_{how}"] = {"faults": _fault(x, theta), "n_robots": n}
    c["six_robots"] = {"faults": _fault(MID, 90.0), "n_robots": 2 * n}
    # Section 5: P_r, T_r and T_g were tuned in preliminary trials; "adjustments ... may lead to
    # varied learning and convergence times, but the robots will demonstrate similar overall behavior"
    for name, values in (("reversal_probability", (0.2, 0.5)), ("give_up_s", (60.0, 240.0)), ("rest_s", (30.0, 120.0))):
        for v in values:
            c[f"{name}={v:g}"] = {"faults": _fault(MID, 90.0), "n_robots": n, name: v}
    c["midrun_failure"] = {"faults": [dict(FAILURE)], "n_robots": FAILURE_ROBOTS}
    for theta in MID_ANGLES:  # Baseline only, last
        c[angle_label(theta)] = {"faults": _fault(MID, theta), "n_robots": n}
    return c


BASELINE_ONLY = tuple(f"mid_{a:g}" for a in MID_ANGLES)


def angle_label(theta: float) -> str:
    """The configuration label of the body mid-tunnel at ``theta`` degrees."""
    return {0.0: "mid_parallel", 90.0: "paper"}.get(theta, f"mid_{theta:g}")


def grid_label(where: str, how: str) -> str:
    return "paper" if (where, how) == ("mid", "perpendicular") else f"{where}_{how}"


# --- verdict rules ---------------------------------------------------------------------------------


RULE_KINDS = ("ci_inside", "ci_above", "ci_below", "value_above", "value_below")


@dataclass(frozen=True)
class Rule:
    """How a verdict follows from (value, ci_low, ci_high); ``lo``/``hi`` are the band or threshold."""

    kind: str
    lo: float = math.nan
    hi: float = math.nan

    def text(self) -> str:
        return {
            "ci_inside": f"95% interval inside [{self.lo:g}, {self.hi:g}]",
            "ci_above": f"95% interval above {self.lo:g}",
            "ci_below": f"95% interval below {self.hi:g}",
            "value_above": f"value > {self.lo:g}",
            "value_below": f"value < {self.hi:g}",
        }[self.kind]


def verdict(kind: str, lo: float, hi: float, value: float, ci_low: float, ci_high: float) -> str:
    """The verdict of one row from its numbers (tests/test_claims.py recomputes it from the CSV)."""
    if kind not in RULE_KINDS:
        return "not testable"
    needs_ci = kind.startswith("ci_")
    if not math.isfinite(value) or (needs_ci and not (math.isfinite(ci_low) and math.isfinite(ci_high))):
        return "not testable"
    ok = {
        "ci_inside": lambda: lo <= ci_low and ci_high <= hi,
        "ci_above": lambda: ci_low > lo,
        "ci_below": lambda: ci_high < hi,
        "value_above": lambda: value > lo,
        "value_below": lambda: value < hi,
    }[kind]()
    return "reproduced" if ok else "not reproduced"


def too_vague(kind: str, lo: float, hi: float, ci_low: float, ci_high: float) -> bool:
    """True when an equivalence interval overlaps its band without lying inside it (it shows nothing)."""
    if kind != "ci_inside" or not (math.isfinite(ci_low) and math.isfinite(ci_high)):
        return False
    return ci_low <= hi and ci_high >= lo and not (lo <= ci_low and ci_high <= hi)


# --- pure measures on tables (tested on constructed data) ------------------------------------------


def contact_peaks(
    contacts: pd.DataFrame,
    track: pd.DataFrame,
    *,
    window_s: float,
    duration_s: float,
    tunnel_length_cm: float,
    bin_cm: float,
    body_length_cm: float,
    min_contacts: int,
) -> pd.DataFrame:
    """Where robot contacts peak, window by window, against where the body is.

    For each replicate and each window ``[k * window_s, (k + 1) * window_s)`` of the run: the
    contacts sensed as robot-robot (``sensed_type == "robot"``, the map's ``c_r`` row) at their
    estimated positions, counted in ``bin_cm`` bins and summed over one body length (the span
    R_c sums over); the peak is the centre of the busiest such span (the first one on a tie).
    The body's centre is its pose in ``track`` at the window's middle. Windows with fewer than
    ``min_contacts`` contacts, or with the body out of the tunnel, are left out.

    Returns
    -------
    DataFrame with ``replicate``, ``window`` (0-based), ``n`` (contacts), ``peak_x_cm``,
    ``body_x_cm`` and ``near`` (|peak - body| <= ``body_length_cm``).
    """
    n_bins = max(1, round(tunnel_length_cm / bin_cm))
    span = max(1, round(body_length_cm / bin_cm))
    robot = contacts[contacts.sensed_type == "robot"]
    rows = []
    tracks = {k: g.sort_values("time_s", kind="stable") for k, g in track.groupby("replicate")}
    for rep, g in robot.groupby("replicate"):
        tr = tracks.get(rep)
        if tr is None:
            continue
        for k in range(max(1, math.ceil(duration_s / window_s - 1e-9))):
            t0, t1 = k * window_s, min((k + 1) * window_s, duration_s)
            w = g[(g.time_s >= t0) & (g.time_s < t1)]
            if len(w) < min_contacts:
                continue
            pose = tr[tr.time_s <= (t0 + t1) / 2]
            if pose.empty or pose.lanes.iloc[-1] == 0 or pose.x_cm.iloc[-1] < 0:
                continue
            idx = np.clip(np.floor(w.est_x_cm.to_numpy(float) / bin_cm).astype(int), 0, n_bins - 1)
            hist = np.bincount(idx, minlength=n_bins).astype(float)
            sums = np.convolve(hist, np.ones(span), mode="valid")  # sums[i] = bins i .. i + span - 1
            peak = (int(np.argmax(sums)) + span / 2) * bin_cm
            body = float(pose.x_cm.iloc[-1])
            rows.append((rep, k, len(w), peak, body, abs(peak - body) <= body_length_cm))
    cols = ["replicate", "window", "n", "peak_x_cm", "body_x_cm", "near"]
    return pd.DataFrame(rows, columns=cols)


def displacement_clears(d: np.ndarray, min_cm: float, toward_face: bool) -> tuple[float, float, float, bool]:
    """(mean, lo, hi, passes): the body's mean displacement (cm, + toward the face) and whether its
    95 % interval clears ``min_cm`` in the stated direction."""
    m, lo, hi = t_interval(d)
    ok = lo > min_cm if toward_face else hi < -min_cm
    return m, lo, hi, bool(ok)


# --- the data the measures read -------------------------------------------------------------------


@dataclass
class Runs:
    summary: dict[str, pd.DataFrame]  # policy -> one row per replicate, with a "config" label
    tables: dict[str, dict[str, pd.DataFrame]]  # policy -> table -> rows of the configs kept, with "config"
    rng: np.random.Generator
    bin_s: float
    duration_s: float
    n_robots: int
    tunnel_length_cm: float
    robot_length_cm: float
    map_bin_cm: float
    clustering: pd.DataFrame | None = None  # ACR, paper: per run share_early, share_late, share_diff, first_pass_s
    seed: int = 0  # the root seed: claims added later draw from generators of their own, spawned from it

    def col(self, policy: str, config: str, column: str) -> np.ndarray:
        s = self.summary[policy]
        return s.loc[s.config == config].sort_values("replicate")[column].to_numpy(float)

    def reps(self, policy: str, config: str) -> np.ndarray:
        s = self.summary[policy]
        return np.sort(s.loc[s.config == config].replicate.to_numpy())

    def tab(self, policy: str, name: str, config: str = "paper") -> pd.DataFrame:
        t = self.tables[policy][name]
        return t[t.config == config]

    def has(self, policy: str) -> bool:
        return policy in self.summary


Measure = tuple[float, float, float, str]  # value, ci_low, ci_high, note
NAN3 = (math.nan, math.nan, math.nan)


@dataclass(frozen=True)
class Claim:
    id: str
    claim: str
    where: str
    sentence: str  # the paper's sentence (or the reason, for a claim the paper does not make)
    paper: str
    rule: Rule
    measure: Callable[[Runs], Measure]
    fitted: str = "no"


def m_ratio_30(r: Runs) -> Measure:
    a, b = r.col("acr", "paper", "pellets_at_30min"), r.col("baseline", "paper", "pellets_at_30min")
    v = ratio_interval(a, b, r.rng, N_BOOT)
    return (*v, f"means ACR {a.mean():.3g}, Baseline {b.mean():.3g} pellets; bootstrap over seed pairs")


def _cum(r: Runs, policy: str, t: float, config: str = "paper") -> np.ndarray:
    d = r.tab(policy, "deposits", config)
    got = d[d.time_s <= t].groupby("replicate").pellets.sum()
    return got.reindex(r.reps(policy, config), fill_value=0).to_numpy(float)


def m_ratio_at(t: float) -> Callable[[Runs], Measure]:
    def m(r: Runs) -> Measure:
        a, b = _cum(r, "acr", t), _cum(r, "baseline", t)
        v = ratio_interval(a, b, r.rng, N_BOOT)
        return (*v, f"means ACR {a.mean():.3g}, Baseline {b.mean():.3g} pellets by {t / 60:g} min")

    return m


def m_early_distance(r: Runs) -> Measure:
    a = np.stack([_cum(r, "acr", t) for t in EARLY_GRID_S], axis=1)
    b = np.stack([_cum(r, "baseline", t) for t in EARLY_GRID_S], axis=1)
    d = {"a30": np.zeros(len(a)), "b30": np.ones(len(a)), "a_early": a, "b_early": b}
    lo, hi = bootstrap_figures(d, n_boot=N_BOOT, seed=int(r.rng.integers(1 << 31)))["early_distance"]
    v = early_distance(a.mean(axis=0), b.mean(axis=0))
    return v, lo, hi, "relative L1 distance of the mean curves, 30 s grid over 0-10 min (0 = identical)"


def m_late_gain(r: Runs) -> Measure:
    late = {
        p: r.col(p, "paper", "pellets_at_30min") - r.col(p, "paper", "pellets_at_10min") for p in ("acr", "baseline")
    }
    v = t_interval(late["acr"] - late["baseline"])
    return (*v, f"pellets deposited 10-30 min: ACR {late['acr'].mean():.3g}, Baseline {late['baseline'].mean():.3g}")


def _missing(r: Runs, *policies: str) -> str | None:
    for p in policies:
        if not r.has(p):
            return f"policy {p!r} is not in this model ({', '.join(POLICY_NAMES)})"
    return None


def m_paired(policy: str, ref: str, config: str, column: str, what: str) -> Callable[[Runs], Measure]:
    def m(r: Runs) -> Measure:
        if (why := _missing(r, policy, ref)) is not None:
            return (*NAN3, why)
        a, b = r.col(policy, config, column), r.col(ref, config, column)
        v = t_interval(a - b)
        return (*v, f"{what}: {policy} {np.nanmean(a):.3g}, {ref} {np.nanmean(b):.3g} (paired by seed)")

    return m


def m_reversal_cause(r: Runs) -> Measure:
    c = r.tab("baseline", "contacts")
    rev = c[c.response == "reversal"]
    reps = r.reps("baseline", "paper")
    by_fault = rev[rev.true_type == "fault"].groupby("replicate").size().reindex(reps, fill_value=0)
    every = rev.groupby("replicate").size().reindex(reps, fill_value=0)
    v = ratio_interval(by_fault.to_numpy(float), every.to_numpy(float), r.rng, N_BOOT)
    fc = c[c.true_type == "fault"]
    led = float((fc.response == "reversal").mean()) if len(fc) else math.nan
    return (
        *v,
        f"Baseline give-ups on a contact: {every.mean():.3g} per run, {by_fault.mean():.3g} of them on the faulty "
        f"robot; {led:.0%} of its contacts with the faulty robot end in a give-up; bootstrap over runs",
    )


def m_displacement(policy: str) -> Callable[[Runs], Measure]:
    def m(r: Runs) -> Measure:
        d = r.col(policy, "paper", "fault_x_cm") - r.col(policy, "paper", "fault_x0_cm")
        mean, lo, hi, _ = displacement_clears(d, DEEPER_MIN_CM, toward_face=True)
        deeper = float(np.mean(d > DEEPER_MIN_CM))
        home = float(np.mean(d < -DEEPER_MIN_CM))
        return (
            mean,
            lo,
            hi,
            f"cm, + = toward the face; {deeper:.0%} of runs end more than one body width deeper, "
            f"{home:.0%} more than one body width nearer home",
        )

    return m


def _obstructed(r: Runs, policy: str, config: str = "paper") -> np.ndarray:
    exited = r.col(policy, config, "fault_exited") > 0
    dep = r.tab(policy, "deposits", config)
    return obstructed(dep, r.reps(policy, config), exited, r.duration_s, OBSTRUCTED_WINDOW_S)


def m_lanes_freed(r: Runs) -> Measure:
    freed = lanes_freed(r.tab("acr", "fault_track")).reindex(r.reps("acr", "paper"), fill_value=False)
    k, n = int(freed.sum()), len(freed)
    start = r.tab("acr", "fault_track").sort_values("time_s").groupby("replicate").lanes.first()
    return (
        *wilson_interval(k, n),
        f"share of ACR runs whose body ends holding fewer lanes than at the start ({start.mean():.2g} on average) "
        f"or out of the tunnel: {k}/{n}",
    )


def m_total_obstruction(r: Runs) -> Measure:
    bad = _obstructed(r, "acr")
    k, n = int(bad.sum()), len(bad)
    return (*wilson_interval(k, n), f"share of ACR runs with no pellet in the last 10 min, body in the tunnel: {k}/{n}")


def m_more_obstructed(r: Runs) -> Measure:
    b, a = _obstructed(r, "baseline").astype(float), _obstructed(r, "acr").astype(float)
    v = t_interval(b - a)
    what = "share obstructed at the end (no pellet in the last 10 min)"
    return (*v, f"{what}: Baseline {b.mean():.2g}, ACR {a.mean():.2g} (paired by seed)")


def m_anova(policy: str) -> Callable[[Runs], Measure]:
    def m(r: Runs) -> Measure:
        s = r.summary[policy]
        s = s[s.config == "paper"]
        trials = pd.DataFrame({"trial": s.replicate.to_numpy()})
        dep = r.tab(policy, "deposits").rename(columns={"replicate": "trial"})
        bins = stats.pellets_per_bin(dep, trials, r.bin_s, r.duration_s, by=("trial",))
        first = stats.one_way_anova(bins[bins.trial < 3], "pellets", "trial").iloc[0]
        draws = stats.anova_p_draws(bins, "pellets", "trial", n_draws=N_DRAWS, seed=int(r.rng.integers(1 << 31)))
        p = draws.p.dropna().to_numpy()
        k = int(np.sum(p < ALPHA))
        note = (
            f"{k}/{len(p)} random 3-trial draws ({r.bin_s / 60:g}-min bins) give p < {ALPHA:g} (nominal 5 %; "
            f"Wilson interval treats the draws as independent, though they share trials); "
            f"trials 0-2 alone: F({first.ddof1:g}, {first.ddof2:g}) = {first.F:.3g}, p = {first.p:.3g}"
        )
        return (*wilson_interval(k, len(p)), note)

    return m


def m_gain_difference(config: str, reference: str) -> Callable[[Runs], Measure]:
    """(mean paired ACR - Baseline gain at ``config``) - (the same at ``reference``), independent configs."""

    def m(r: Runs) -> Measure:
        g = {
            c: r.col("acr", c, "pellets_at_30min") - r.col("baseline", c, "pellets_at_30min")
            for c in (config, reference)
        }
        v = welch_interval(g[config], g[reference])
        base = r.col("baseline", config, "pellets_at_30min").mean()
        return (
            *v,
            f"ACR - Baseline pellets at 30 min: {config} {g[config].mean():.3g} (Baseline there {base:.3g}), "
            f"{reference} {g[reference].mean():.3g}",
        )

    return m


def m_ratio_difference(config: str, reference: str) -> Callable[[Runs], Measure]:
    def m(r: Runs) -> Measure:
        ratios, draws = {}, {}
        for c in (config, reference):
            a, b = r.col("acr", c, "pellets_at_30min"), r.col("baseline", c, "pellets_at_30min")
            ratios[c] = float(a.mean() / b.mean()) if b.mean() > 0 else math.nan
            draws[c] = bootstrap_ratio_draws(a, b, r.rng, N_BOOT)
        lo, hi = percentile_interval(draws[config] - draws[reference])
        return (
            ratios[config] - ratios[reference],
            lo,
            hi,
            f"ACR / Baseline: {config} {ratios[config]:.3g}, {reference} {ratios[reference]:.3g}",
        )

    return m


def m_per_robot(r: Runs) -> Measure:
    six = r.col("acr", "six_robots", "pellets_at_30min") / (2 * r.n_robots)
    three = r.col("acr", "paper", "pellets_at_30min") / r.n_robots
    v = welch_interval(six, three)
    return (*v, f"ACR pellets per robot at 30 min: 6 robots {six.mean():.3g}, 3 robots {three.mean():.3g}")


GRID = [(w, h) for w in ("home", "mid", "face") for h in ("parallel", "perpendicular")]


def m_extreme(target: tuple[str, str], lowest: bool) -> Callable[[Runs], Measure]:
    """Margin of the Baseline's pellets at ``target`` below (``lowest``) / above the nearest other grid cell."""

    def m(r: Runs) -> Measure:
        means = {c: r.col("baseline", grid_label(*c), "pellets_at_30min") for c in GRID}
        t = means[target]
        others = {c: v for c, v in means.items() if c != target}
        pick = min if lowest else max  # the runner-up: the other cell closest to the target's side
        runner = pick(others, key=lambda c: others[c].mean())
        v = welch_interval(others[runner], t) if lowest else welch_interval(t, others[runner])
        cells = ", ".join(f"{w}/{h} {means[(w, h)].mean():.3g}" for w, h in GRID)
        return (*v, f"Baseline pellets at 30 min: {cells}; runner-up {runner[0]}/{runner[1]}")

    return m


def m_most_obstructive_angle(r: Runs) -> Measure:
    angles = (0.0, *MID_ANGLES, 90.0)
    pel = {a: r.col("baseline", angle_label(a), "pellets_at_30min") for a in angles}
    worst = min(angles, key=lambda a: pel[a].mean())
    runner = min((a for a in angles if a != 90.0), key=lambda a: pel[a].mean())
    v = welch_interval(pel[runner], pel[90.0])
    cells = ", ".join(f"{a:g} deg {pel[a].mean():.3g}" for a in angles)
    return (
        *v,
        f"Baseline pellets at 30 min, body mid-tunnel: {cells}; most obstructive {worst:g} deg; "
        f"margin of 90 deg below the lowest other angle ({runner:g} deg)",
    )


def m_activation_rate(r: Runs) -> Measure:
    def rate(c: str) -> np.ndarray:
        act = r.col("acr", c, "acr_activations")
        touch = r.col("acr", c, "contacts_robot") + r.col("acr", c, "contacts_fault")
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(touch > 0, act / touch, np.nan)

    a, b = rate("no_fault"), rate("paper")
    v = welch_interval(a, b)
    return (*v, f"ACR pushes per contact with a robot body: no fault {np.nanmean(a):.3g}, paper {np.nanmean(b):.3g}")


def m_degradation(r: Runs) -> Measure:
    a, b = r.col("acr", "paper", "pellets_at_30min"), r.col("acr", "no_fault", "pellets_at_30min")
    v = ratio_interval(a, b, r.rng, N_BOOT, paired=False)  # two configurations: independent seeds
    return (*v, f"ACR pellets at 30 min with the fault {a.mean():.3g}, without {b.mean():.3g}")


def m_robust(r: Runs) -> Measure:
    variants = [c for c in r.summary["acr"].config.unique() if "=" in c]
    worst: tuple[float, float, float, str] | None = None
    parts = []
    for c in variants:
        d = r.col("acr", c, "pellets_at_30min") - r.col("baseline", c, "pellets_at_30min")
        m, lo, hi = t_interval(d)
        parts.append(f"{c} {m:.3g}")
        if worst is None or lo < worst[1]:
            worst = (m, lo, hi, c)
    if worst is None:
        return (*NAN3, "no variants")
    return worst[0], worst[1], worst[2], f"ACR - Baseline at 30 min, worst variant {worst[3]}; all: {'; '.join(parts)}"


def _recovery(r: Runs, policy: str) -> pd.DataFrame:
    reps = r.reps(policy, "midrun_failure")
    failures = pd.DataFrame(
        {"run": reps, "failure_s": r.col(policy, "midrun_failure", "first_failure_s"), "end_s": r.duration_s}
    )
    dep = r.tab(policy, "deposits", "midrun_failure").rename(columns={"replicate": "run"})
    return recovery_times(
        dep[["run", "time_s", "pellets"]],
        failures,
        window_s=RECOVERY["window_s"],
        pre_window_s=RECOVERY["pre_window_s"],
        fraction=RECOVERY["fraction"],
    ).set_index("run")


def m_recovery(r: Runs) -> Measure:
    b, a = _recovery(r, "baseline"), _recovery(r, "acr")
    both = b.defined & a.defined
    d = (b.recovery_s - a.recovery_s)[both].to_numpy(float)
    v = t_interval(d)
    rec = {k: f"{t.recovered[t.defined].mean():.0%} of {int(t.defined.sum())}" for k, t in (("B", b), ("A", a))}
    return (
        *v,
        f"Baseline - ACR recovery time (s; rate back to {RECOVERY['fraction']:g} of the 5 min before robot 0 fails at "
        f"600 s, 4 robots; a run that never recovers counts at its censoring time), {int(both.sum())} pairs with a "
        f"defined time; recovered: Baseline {rec['B']}, ACR {rec['A']}; means Baseline "
        f"{b.recovery_s[both].mean():.0f} s, ACR {a.recovery_s[both].mean():.0f} s",
    )


def m_contact_peak(r: Runs) -> Measure:
    p = contact_peaks(
        r.tab("acr", "contacts"),
        r.tab("acr", "fault_track"),
        window_s=PREMISE_WINDOW_S,
        duration_s=r.duration_s,
        tunnel_length_cm=r.tunnel_length_cm,
        bin_cm=r.map_bin_cm,
        body_length_cm=r.robot_length_cm,
        min_contacts=PREMISE_MIN_CONTACTS,
    )
    if p.empty:
        return (*NAN3, "no window with enough robot contacts and the body in the tunnel")
    g = p.groupby("replicate").near
    v = ratio_interval(g.sum().to_numpy(float), g.size().to_numpy(float), r.rng, N_BOOT)
    chance = 2 * r.robot_length_cm / r.tunnel_length_cm
    by_w = p.groupby("window").near.mean()
    mins = PREMISE_WINDOW_S / 60
    trend = ", ".join(f"{int(w) * mins:g}-{(int(w) + 1) * mins:g} min {s:.0%}" for w, s in by_w.items())
    return (
        *v,
        f"share of {len(p)} ACR run-windows ({PREMISE_WINDOW_S / 60:g} min, >= {PREMISE_MIN_CONTACTS} robot-sensed "
        f"contacts, body in the tunnel) whose robot-contact peak lies within one body length of the body; "
        f"{chance:.0%} if contacts were uniform; by window: {trend}; bootstrap over runs",
    )


NO_TIMELINE = (*NAN3, "no timeline of ACR's paper runs")


def m_cluster_shares(r: Runs) -> Measure:
    if (c := r.clustering) is None or c.empty:
        return NO_TIMELINE
    e, late = c.share_early.mean(), c.share_late.mean()  # NaN (no robot in the tunnel) skipped
    (a0, a1), (b0, b1) = CLUSTER_EARLY, CLUSTER_LATE
    where = f"minutes {a0 / 60:g}-{a1 / 60:g} {e:.2f} against {b0 / 60:g}-{b1 / 60:g} {late:.2f}"
    return (
        *t_interval(c.share_diff.to_numpy(float)),
        f"ACR, paper: share of robot-time in the tunnel within one body length of the body, {where} "
        f"(paired by run, {len(c)} runs; a body out of the tunnel has no robot near it)",
    )


def m_first_pass(r: Runs) -> Measure:
    if (c := r.clustering) is None or c.empty:
        return NO_TIMELINE
    t = c.first_pass_s.fillna(r.duration_s).to_numpy(float) / 60.0  # never: censored at the end
    # a generator of its own: drawing from r.rng would move the bootstrap of every claim after this one
    rng = np.random.default_rng(np.random.SeedSequence(r.seed, spawn_key=(29,)))
    meds = np.median(t[resample_indices(rng, len(t), N_BOOT)], axis=1)
    lo, hi = percentile_interval(meds)
    never = int(c.first_pass_s.isna().sum())
    return (
        float(np.median(t)),
        lo,
        hi,
        f"ACR, paper: median over {len(t)} runs of the first time a robot's centre was one body length past "
        f"the body's (min; {never} runs never, counted at the end); bootstrap over runs",
    )


def m_curriculum(r: Runs) -> Measure:
    a = r.col("acr", "curriculum_gradual", "pellets_at_30min")
    b = r.col("acr", "curriculum_all", "pellets_at_30min")
    v = t_interval(a - b)
    return (
        *v,
        f"ACR pellets at 30 min, {CURRICULUM_ROBOTS} robots: {CURRICULUM_START} at t = 0 and one more every "
        f"{CURRICULUM_EVERY_S / 60:g} min {a.mean():.3g}, all at once {b.mean():.3g} (paired by seed)",
    )


def not_testable(reason: str) -> Callable[[Runs], Measure]:
    return lambda r: (*NAN3, reason)


# --- the paper's sentences (quoted from the paper's text, LaTeX markup dropped) --------------------

Q_EARLY = (
    "Initially, both methods demonstrate similar excavation rates during the first 10 minutes, but a divergence "
    "occurs as the experiment progresses."
)
Q_LATE = "The Baseline method exhibits a consistently lower excavation rate throughout the remainder of the experiment."
Q_DECLINE = (
    "This decline is largely due to frequent collisions with the faulty robot, which led to more robots giving up "
    "and resting rather than attempting to reposition the faulty robot to a less obstructive configuration."
)
Q_TWICE = (
    "By the end of the 30-minute experiment, the ACR method had excavated and deposited nearly twice as many "
    "pellets as the baseline method."
)
Q_LESS = (
    "the ACR method successfully displaced and reoriented the faulty robot into a less obstructive position in "
    "two of the three trials."
)
Q_TOTAL = (
    "The third trial is not considered a failure, as no total obstruction occurred. Typically, total obstruction "
    "arises when the faulty robot is oriented perpendicular to the tunnel, preventing the active robots from "
    "bypassing it."
)
Q_MORE = (
    "In contrast, the Baseline method resulted in more obstructive final configurations across all trials, which "
    "directly contributed to the reduced excavation performance"
)
Q_DEEPER = (
    "The Baseline method trajectories depict a scenario where active robots unintentionally pushed the faulty "
    "robot deeper into the tunnel, exacerbating the obstruction near the excavation site."
)
Q_HOME = (
    "In contrast, the ACR method resulted in active robots consistently pushing the faulty robot out of the tunnel "
    "towards the home area, reducing its obstruction potential."
)
Q_ANGLE = (
    "Faulty robots positioned perpendicularly to the tunnel create the most severe obstructions, which was more "
    "common in the baseline trials."
)
Q_ANOVA = (
    "A statistical analysis was conducted on three trials per method, with ANOVA tests performed on the results "
    "(Baseline: one-way ANOVA F=0.74, P=0.49; ACR: one-way ANOVA F=0.31, P=0.74). The p-values exceeded the "
    "significance threshold of alpha = 0.05, confirming that the trials adequately capture the distribution of "
    "experimental data for our objectives."
)
Q_DEAD_END = (
    "Specifically, the method struggles with edge cases where the faulty robot is positioned in dead-end areas "
    "(e.g., excavation zone), rendering active pushing ineffective."
)
Q_CROWD = (
    "Additionally, as the number of robots increases, convergence becomes more difficult due to overcrowding and "
    "the highly non-stationary environment, which impedes task execution."
)
Q_MAX = (
    "For example, the interference is maximum when the passive robot's orientation is perpendicular to the "
    "longitudinal direction of the tunnel, as well as when its position is close to the excavation area, where "
    "robots would need to execute turning maneuvers more frequently"
)
Q_MIN = (
    "On the other hand, interference is minimal when the faulty robot's orientation is parallel to the longitudinal "
    "direction of the tunnel and its position is close to the home area, where there is enough space for the "
    "robots to make turns without much collision or interference."
)
Q_BOTTLENECK = (
    "However, when the faulty robot is positioned in the middle of the tunnel or near the excavation area, it "
    "creates a substantial bottleneck, decreasing the number of active robots and increasing the likelihood of "
    "ACR activation."
)
Q_UNIFORM = (
    "In the case when there is no faulty robot in the tunnel, the collision map or collision frequency across the "
    "tunnel length would follow a uniform distribution. This implicitly reduces the probability that a contact "
    "interaction stems from a stationary robot."
)
Q_ABSTRACT = (
    "Experimental results indicate that the ACR method significantly improves the system's recovery time from "
    "robot failures, enabling continued collective excavation with minimal performance degradation."
)
Q_TUNED = (
    "Adjustments to these parameters may lead to varied learning and convergence times, but the robots will "
    "demonstrate similar overall behavior."
)
Q_PREMISE = (
    "The rationale for this expression relies on the normal distribution of robot contact frequency along the "
    "tunnel's length, where the mean contact frequency correlates with the location of the faulty robot."
)
Q_MAP = (
    "Upon encountering another robot, a robot can use this map to predict whether it has contacted a faulty "
    "stationary robot."
)
Q_CLUSTER = (
    "(A) Initial configuration of faulty robot obstructs traffic flow, resulting in clustering at the middle of the "
    "tunnel. (B) Subsequently, active robots update their collision map and maneuver around the faulty robot to "
    "reach the excavation area."
)
Q_CURRICULUM = (
    'To mitigate this challenge, a "curriculum learning" approach could be employed, where the the number of '
    "robots is increased gradually."
)

S6 = "sec. 6 Results"
CLAIMS: tuple[Claim, ...] = (
    Claim(
        "C01",
        "ACR deposits nearly twice the Baseline's pellets by 30 min",
        f"{S6} para. 1, Fig. 3.1",
        Q_TWICE,
        "nearly 2x",
        Rule("ci_inside", 1.6, 2.4),
        m_ratio_30,
        fitted="yes",
    ),
    *(
        Claim(
            f"C0{2 + i}",
            f"both methods alike early: ACR / Baseline by {t / 60:g} min",
            f"{S6} para. 1, Fig. 3.1",
            Q_EARLY,
            "similar for the first 10 min",
            Rule("ci_inside", 0.8, 1.25),
            m_ratio_at(t),
            fitted="yes",
        )
        for i, t in enumerate(REPORT_TIMES_S)
    ),
    Claim(
        "C06",
        "cumulative curves alike over 0-10 min (distance)",
        f"{S6} para. 1, Fig. 3.1",
        Q_EARLY,
        "similar",
        Rule("ci_inside", 0.0, EARLY_TOLERANCE),
        m_early_distance,
        fitted="yes",
    ),
    Claim(
        "C07",
        "curves diverge after 10 min: Baseline consistently lower rate (by at least 1 pellet over 10-30 min)",
        f"{S6} para. 1, Fig. 3.1",
        Q_LATE,
        "ACR higher 10-30 min",
        Rule("ci_above", PELLETS_MIN),
        m_late_gain,
        fitted="partly (follows from C01-C06)",
    ),
    Claim(
        "C08",
        "Baseline: more robots give up and rest (final mean P_e lower by at least 0.05)",
        f"{S6} para. 1",
        Q_DECLINE,
        "lower P_e under Baseline",
        Rule("ci_below", hi=-P_E_MIN),
        m_paired("baseline", "acr", "paper", "mean_p_e_final", "final mean P_e"),
    ),
    Claim(
        "C09",
        "Baseline: the give-ups come largely from collisions with the faulty robot (share of give-ups > 1/2)",
        f"{S6} para. 1",
        Q_DECLINE,
        "largely due to collisions with the faulty robot",
        Rule("ci_above", 0.5),
        m_reversal_cause,
    ),
    Claim(
        "C10",
        "ACR leaves the faulty robot less obstructive in most trials (fewer lanes held at the end, or out)",
        f"{S6} para. 2, Fig. 3.2B",
        Q_LESS,
        "2 of 3 trials",
        Rule("ci_above", 0.5),
        m_lanes_freed,
    ),
    Claim(
        "C11",
        "no ACR trial ends in total obstruction (no pellet in the last 10 min, body in the tunnel)",
        f"{S6} para. 2, Fig. 3.2B",
        Q_TOTAL,
        "0 of 3 trials",
        Rule("ci_below", hi=0.1),
        m_total_obstruction,
    ),
    Claim(
        "C12",
        "Baseline ends obstructed more often than ACR (by at least 10 points of runs)",
        f"{S6} para. 2, Fig. 3.2A",
        Q_MORE,
        "all 3 Baseline trials",
        Rule("ci_above", SHARE_MIN),
        m_more_obstructed,
    ),
    Claim(
        "C13",
        "Baseline pushes the faulty robot deeper into the tunnel (by at least one body width)",
        f"{S6} para. 3, Fig. 4.1A",
        Q_DEEPER,
        "deeper (toward the face)",
        Rule("ci_above", DEEPER_MIN_CM),
        m_displacement("baseline"),
    ),
    Claim(
        "C14",
        "ACR pushes the faulty robot toward home (by at least one body width)",
        f"{S6} para. 3, Fig. 4.1B",
        Q_HOME,
        "toward home",
        Rule("ci_below", hi=-DEEPER_MIN_CM),
        m_displacement("acr"),
    ),
    Claim(
        "C15",
        "trials of the Baseline do not differ (share of random 3-trial ANOVAs with p < 0.05)",
        f"{S6} last para.",
        Q_ANOVA,
        "F = 0.74, P = 0.49",
        Rule("ci_inside", *ANOVA_BAND),
        m_anova("baseline"),
    ),
    Claim(
        "C16",
        "trials of ACR do not differ (share of random 3-trial ANOVAs with p < 0.05)",
        f"{S6} last para.",
        Q_ANOVA,
        "F = 0.31, P = 0.74",
        Rule("ci_inside", *ANOVA_BAND),
        m_anova("acr"),
    ),
    Claim(
        "C17",
        "pushing fails at a dead end: ACR gains at least 1 pellet less with the body near the face than mid-tunnel",
        f"{S6} para. 5 (limitations)",
        Q_DEAD_END,
        "ACR struggles at the face",
        Rule("ci_below", hi=-PELLETS_MIN),
        m_gain_difference("face_perpendicular", "paper"),
    ),
    Claim(
        "C18",
        "more robots make convergence harder: ACR's ratio over Baseline lower with 6 robots than 3 (by >= 0.1)",
        f"{S6} para. 5 (limitations)",
        Q_CROWD,
        "harder with more robots",
        Rule("ci_below", hi=-RATIO_MIN),
        m_ratio_difference("six_robots", "paper"),
    ),
    Claim(
        "C19",
        "more robots: overcrowding impedes the task (ACR pellets per robot fall, 6 vs 3, by >= 1/3)",
        f"{S6} para. 5 (limitations)",
        Q_CROWD,
        "overcrowding",
        Rule("ci_below", hi=-PER_ROBOT_MIN),
        m_per_robot,
    ),
    Claim(
        "C20",
        "interference largest perpendicular and near the face (Baseline pellets lowest there, by >= 1)",
        "sec. 5 para. 4",
        Q_MAX,
        "maximum",
        Rule("ci_above", PELLETS_MIN),
        m_extreme(("face", "perpendicular"), lowest=True),
    ),
    Claim(
        "C21",
        "interference smallest parallel and near home (Baseline pellets highest there, by >= 1)",
        "sec. 5 para. 5",
        Q_MIN,
        "minimal",
        Rule("ci_above", PELLETS_MIN),
        m_extreme(("home", "parallel"), lowest=False),
    ),
    Claim(
        "C22",
        "a body mid-tunnel, perpendicular, triggers more ACR activations than one parallel near home (>= 9 more)",
        f"{S6} para. 4",
        Q_BOTTLENECK,
        "more ACR activation",
        Rule("ci_above", ACTIVATIONS_MIN),
        lambda r: _config_diff(r, "acr_activations"),
    ),
    Claim(
        "C23",
        "a body mid-tunnel, perpendicular, leaves fewer robots active than one parallel near home (P_e, >= 0.05)",
        f"{S6} para. 4",
        Q_BOTTLENECK,
        "fewer active robots",
        Rule("ci_below", hi=-P_E_MIN),
        lambda r: _config_diff(r, "mean_p_e_final"),
    ),
    Claim(
        "C24",
        "without a faulty robot the map is uniform and ACR pushes less often per contact (by >= 0.02)",
        "sec. 5 para. 7",
        Q_UNIFORM,
        "lower R_c without a fault",
        Rule("ci_below", hi=-PUSH_RATE_MIN),
        m_activation_rate,
    ),
    Claim(
        "C25",
        "ACR keeps excavating with minimal degradation (with / without the fault)",
        "abstract",
        Q_ABSTRACT,
        "minimal degradation",
        Rule("ci_inside", 0.8, 1.2),
        m_degradation,
    ),
    Claim(
        "C26",
        "similar overall behaviour when P_r, T_r, T_g are changed (ACR beats Baseline by >= 1 in every variant)",
        "sec. 5 para. 8",
        Q_TUNED,
        "similar behaviour",
        Rule("ci_above", PELLETS_MIN),
        m_robust,
    ),
    Claim(
        "C27",
        "the map matters: ACR beats push_always (no map, always push) by >= 1 pellet",
        "sec. 1, sec. 4 (ACR uses R_c from the map)",
        Q_MAP,
        "not tested in the paper",
        Rule("ci_above", PELLETS_MIN),
        m_paired("acr", "push_always", "paper", "pellets_at_30min", "pellets at 30 min"),
    ),
    Claim(
        "C28",
        "the map matters: ACR beats push_fixed (fixed push probability) by >= 1 pellet",
        "sec. 1, sec. 4 (ACR uses R_c from the map)",
        Q_MAP,
        "not tested in the paper",
        Rule("ci_above", PELLETS_MIN),
        m_paired("acr", "push_fixed", "paper", "pellets_at_30min", "pellets at 30 min"),
    ),
    Claim(
        "C29a",
        "ACR: robots cluster near the body early (share of robot-time within one body length, 0-5 min over "
        "20-30 min, by >= 0.1)",
        "Fig. 4.2A",
        Q_CLUSTER,
        "clustering at the middle (snapshot)",
        Rule("ci_above", SHARE_MIN),
        m_cluster_shares,
    ),
    Claim(
        "C29b",
        f"ACR: robots then get past the body (median first pass below {FIRST_PASS_MAX_MIN:g} min)",
        "Fig. 4.2B",
        Q_CLUSTER,
        "maneuver around (snapshot)",
        Rule("ci_below", hi=FIRST_PASS_MAX_MIN),
        m_first_pass,
    ),
    Claim(
        "C30",
        "curriculum: adding robots gradually raises ACR's pellets at 30 min with 6 robots (by >= 1)",
        f"{S6} para. 5",
        Q_CURRICULUM,
        "proposed, not measured",
        Rule("ci_above", PELLETS_MIN),
        m_curriculum,
    ),
    Claim(
        "C31",
        "ACR recovers faster than the Baseline after a robot fails mid-run (by >= 1 min)",
        "abstract",
        Q_ABSTRACT,
        "significantly improves recovery time",
        Rule("ci_above", RECOVERY_MIN_S),
        m_recovery,
    ),
    Claim(
        "C32",
        "robot contacts peak within one body length of the faulty robot, over time (most run-windows)",
        "sec. 4 (R_c)",
        Q_PREMISE,
        "mean contact frequency at the faulty robot",
        Rule("ci_above", 0.5),
        m_contact_peak,
    ),
    Claim(
        "C33",
        "perpendicular is the most obstructive angle (Baseline pellets lowest at 90 deg, by >= 1)",
        f"{S6} para. 3",
        Q_ANGLE,
        "perpendicular most severe",
        Rule("ci_above", PELLETS_MIN),
        m_most_obstructive_angle,
    ),
    Claim(
        "C34",
        f"discrimination pays: the {ORACLE} (pushes only the true body; an upper bound) beats ACR by >= 1 pellet",
        "not a paper claim (issue: is the map worth it?)",
        Q_MAP,
        "not tested in the paper",
        Rule("ci_above", PELLETS_MIN),
        m_paired(ORACLE, "acr", "paper", "pellets_at_30min", "pellets at 30 min"),
    ),
    Claim(
        "C35",
        f"a map that tells a stationary body from a moving one ({MAP_VARIANT}) beats ACR by >= 1 pellet",
        "not a paper claim (issue: is the map worth it?)",
        Q_MAP,
        "not tested in the paper",
        Rule("ci_above", PELLETS_MIN),
        m_paired(MAP_VARIANT, "acr", "paper", "pellets_at_30min", "pellets at 30 min"),
    ),
)


def _config_diff(r: Runs, column: str) -> Measure:
    a, b = r.col("acr", "paper", column), r.col("acr", "home_parallel", column)
    v = welch_interval(a, b)
    return (*v, f"ACR {column}: mid/perpendicular {a.mean():.3g}, home/parallel {b.mean():.3g}")


# --- running ---------------------------------------------------------------------------------------

KEEP = {  # table -> the configurations whose rows the measures read
    "deposits": ("paper", "midrun_failure"),
    "contacts": ("paper",),
    "fault_track": ("paper",),
}


def run_all(base: Params, args: argparse.Namespace, prefix: str = "") -> Runs:
    """One sweep per policy over the configurations (the other policies: the paper configuration, row 0).

    Sweep ``<out>/runs/<policy>``: row r, replicate k runs under ``SeedSequence(--seed, spawn_key=(r, k))``
    for every policy (no seed_by: the rows are the seed groups). ACR's rows are a prefix of the
    Baseline's (the Baseline-only angles come last), so shared rows share seeds.
    """
    confs = configurations(base)
    labels = list(confs)
    design = pd.DataFrame([confs[c] for c in labels])
    shared = design.iloc[: len(labels) - len(BASELINE_ONLY)]
    policies = ["baseline", "acr", *[p for p in ABLATIONS if p in POLICY_NAMES]]
    summaries, tables = {}, {}
    for pol in policies:
        d = design if pol == "baseline" else shared if pol == "acr" else design.iloc[:1]
        if not args.quiet:
            print(f"{pol}: {len(d)} configurations x {args.replicates} replicates", file=sys.stderr, flush=True)
        s, tabs = study.run(
            prefix + pol, base.with_overrides({"policy": pol}), d, args, seed_by=None, tables=tuple(KEEP)
        )
        s["config"] = [labels[i] for i in s.row]
        summaries[pol] = s
        kept = {}
        for name, configs in KEEP.items():
            t = tabs[name]
            rows = [labels.index(c) for c in configs]
            t = t[t.row.isin(rows)].copy()
            t["config"] = [labels[i] for i in t.row]
            kept[name] = t
        tables[pol] = kept
    clustering = None
    if "acr" in summaries:
        clustering = _c29_runs(base, design.iloc[:1], args, prefix)
        s = _c30_runs(base, design.iloc[:1], args, prefix)
        summaries["acr"] = pd.concat([summaries["acr"], s], ignore_index=True)
    return Runs(
        summaries,
        tables,
        np.random.default_rng(args.seed),
        stats.PAPER_BIN_S,
        base.duration_s,
        base.n_robots,
        base.tunnel_length_cm,
        base.robot_length_cm,
        base.contact_map.bin_cm,
        clustering,
        args.seed,
    )


def _c29_runs(base: Params, paper: pd.DataFrame, args: argparse.Namespace, prefix: str = "") -> pd.DataFrame:
    """ACR's paper runs again with the timeline kept (row 0: the paper row's seeds), measured per run."""
    p = base.with_overrides({"policy": "acr", "record_timeline": True})
    _, tabs = study.run(prefix + "c29_timeline", p, paper, args, seed_by=None, tables=("timeline", "fault_track"))
    return clustering_by_run(
        tabs["timeline"],
        tabs["fault_track"],
        ["replicate"],
        end_s=base.duration_s,
        body_cm=base.robot_length_cm,
        early=CLUSTER_EARLY,
        late=CLUSTER_LATE,
    )


def _c30_runs(base: Params, paper: pd.DataFrame, args: argparse.Namespace, prefix: str = "") -> pd.DataFrame:
    """ACR with 6 robots all at once and added gradually, one seed group (paired replicate by replicate)."""
    over = dict(paper.iloc[0])
    n, start = CURRICULUM_ROBOTS, CURRICULUM_START
    rows = pd.DataFrame(
        [
            {**over, "n_robots": n, "arrivals": []},
            {**over, "n_robots": start, "arrivals": every(CURRICULUM_EVERY_S, n - start)},
        ]
    ).astype(object)
    s, _ = study.run(prefix + "c30_curriculum", base.with_overrides({"policy": "acr"}), rows, args, seed_by=())
    s["config"] = [("curriculum_all", "curriculum_gradual")[i] for i in s.row]
    return s


def table(runs: Runs) -> pd.DataFrame:
    rows = []
    for c in CLAIMS:
        value, lo, hi, note = c.measure(runs)
        if too_vague(c.rule.kind, c.rule.lo, c.rule.hi, lo, hi):
            note = f"interval overlaps the band but is not inside it (too vague to show the claim); {note}"
        rows.append(
            {
                "id": c.id,
                "claim": c.claim,
                "where": c.where,
                "paper_value": c.paper,
                "model_value": value,
                "ci_low": lo,
                "ci_high": hi,
                "rule": c.rule.text() if c.rule.kind in RULE_KINDS else "none",
                "rule_kind": c.rule.kind,
                "rule_lo": c.rule.lo,
                "rule_hi": c.rule.hi,
                "verdict": verdict(c.rule.kind, c.rule.lo, c.rule.hi, value, lo, hi),
                "fitted": c.fitted,
                "note": note,
                "sentence": c.sentence,
            }
        )
    return pd.DataFrame(rows)


POSTERIOR_KEY = 7  # spawn key of the posterior draws and of their root seeds (nothing else here spawns it)


def posterior_draws(path: Path, n: int, seed: int) -> list[dict[str, float]]:
    """``n`` parameter sets drawn by weight from studies/infer.py's posterior.parquet (exit 2 if unreadable)."""
    try:
        post = pd.read_parquet(path)
    except (OSError, ValueError) as e:
        study.fail(f"--posterior {path}: cannot be read as a posterior table ({e})")
    if "weight" not in post or len(post) == 0:
        study.fail(f"--posterior {path}: needs particles and a weight column (studies/infer.py's posterior.parquet)")
    w = post.weight.to_numpy(float)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(POSTERIOR_KEY,)))
    idx = rng.choice(len(post), size=n, p=w / w.sum())
    cols = [c for c in post.columns if c != "weight"]
    return [{c: float(post[c].iloc[i]) for c in cols} for i in idx]


def posterior_shares(base: Params, args: argparse.Namespace, draws: list[dict[str, float]]) -> pd.DataFrame:
    """Per claim: the share of posterior draws under which its rule holds (``reproduced``), among testable draws.

    Draw ``k`` reruns every configuration with ``--draw-replicates`` replicates under its own root
    seed (``SeedSequence(--seed, spawn_key=(POSTERIOR_KEY, k))``), into ``<out>/runs/draw<k>/``, and
    reads the same rules as the point estimate. Returns ``id``, ``posterior_share``,
    ``posterior_value_share`` (:func:`value_in_region`) and ``posterior_draws``.
    """
    verdicts, values = [], []
    for k, d in enumerate(draws):
        seed = int(np.random.SeedSequence(args.seed, spawn_key=(POSTERIOR_KEY, k)).generate_state(1, np.uint64)[0])
        a = argparse.Namespace(**{**vars(args), "replicates": args.draw_replicates, "seed": seed})
        if not args.quiet:
            print(f"posterior draw {k + 1} of {len(draws)}", file=sys.stderr, flush=True)
        t = table(run_all(study.make_params(base, d), a, prefix=f"draw{k}/"))
        verdicts.append(t.verdict.to_numpy())
        values.append(value_in_region(t))
    v = np.array(verdicts)
    testable = (v != "not testable").sum(axis=0)
    held = (v == "reproduced").sum(axis=0)
    inside = np.where(v != "not testable", np.array(values), False).sum(axis=0)
    n = np.maximum(testable, 1)
    return pd.DataFrame(
        {
            "id": [c.id for c in CLAIMS],
            "posterior_share": np.where(testable > 0, held / n, np.nan),
            "posterior_value_share": np.where(testable > 0, inside / n, np.nan),
            "posterior_draws": testable,
        }
    )


def value_in_region(t: pd.DataFrame) -> np.ndarray:
    """Per row: the model's estimate itself (not its interval) lies where the rule asks the interval to lie.

    With few replicates per posterior draw an interval rule fails for want of width (0 of 20 runs
    has a Wilson upper bound of 0.16, over C11's 0.1), so ``posterior_share`` mixes the
    parameters' uncertainty with the draw's own noise; the share of draws whose estimate lies in
    the region reads the parameters' part (blurred by that noise near a boundary).
    """
    v, lo, hi = (t[c].to_numpy(float) for c in ("model_value", "rule_lo", "rule_hi"))
    kind = t.rule_kind.to_numpy()
    with np.errstate(invalid="ignore"):
        regions = [(v >= lo) & (v <= hi), v > lo, v < hi]
        return np.select([kind == "ci_inside", kind == "ci_above", kind == "ci_below"], regions, False)


def _num(v: float) -> str:
    return "" if not math.isfinite(v) else f"{v:.3g}"


def markdown(t: pd.DataFrame) -> str:
    shares = "posterior_share" in t.columns  # --posterior: the share of posterior draws under which the rule holds
    head = "| id | claim | where | paper | model [95% interval] | rule | verdict |"
    head += " P(holds), posterior draws | P(estimate in region) |" if shares else ""
    lines = [head + " fitted | note |", "|---|---|---|---|---|---|---|---|---|" + ("---|---|" if shares else "")]
    for r in t.itertuples(index=False):
        model = (
            "" if not math.isfinite(r.model_value) else f"{_num(r.model_value)} [{_num(r.ci_low)}, {_num(r.ci_high)}]"
        )
        cells = [r.id, r.claim, r.where, r.paper_value, model, r.rule, f"**{r.verdict}**"]
        if shares:
            cells.append(f"{_num(r.posterior_share)} of {r.posterior_draws}")
            cells.append(_num(getattr(r, "posterior_value_share", math.nan)))
        cells += [r.fitted, r.note]
        lines.append("| " + " | ".join(str(x).replace("|", "/") for x in cells) + " |")
    return "\n".join(lines) + "\n"


MIN_EFFECTS = (
    ("PELLETS_MIN", PELLETS_MIN, "pellets at 30 min: one clump, the smallest amount the paper's scale shows"),
    ("PER_ROBOT_MIN", PER_ROBOT_MIN, "pellets per robot: one clump per group of the paper's three robots"),
    ("DEEPER_MIN_CM", DEEPER_MIN_CM, "cm the body moves: one body width (robot_width_cm)"),
    ("P_E_MIN", P_E_MIN, "final mean P_e: five points (one robot's entrance step of 0.1 moves a mean of 3 by 0.033)"),
    ("SHARE_MIN", SHARE_MIN, "share of runs: ten percentage points"),
    ("RATIO_MIN", RATIO_MIN, "ACR / Baseline ratio: a tenth"),
    ("ACTIVATIONS_MIN", ACTIVATIONS_MIN, "pushes per run: one per robot per 10 minutes"),
    ("PUSH_RATE_MIN", PUSH_RATE_MIN, "pushes per contact with a robot body: two per hundred"),
    ("RECOVERY_MIN_S", RECOVERY_MIN_S, "s of recovery time: a minute, a fifth of the 5-minute recovery window"),
)


def rules_text(base: Params) -> str:
    """The fixed rules and minimum effects, and where the face body stands, as Markdown."""
    lines = [
        "## Rules (fixed in studies/claims.py before the run)\n",
        "- Equivalence claims pass only if the 95 % interval lies inside the band; an interval that overlaps "
        "it without lying inside is too vague and fails (its note says so).",
        "- Difference claims pass only if the 95 % interval clears the minimum effect:",
        *(f"  - `{name}` = {v:.3g}: {why}" for name, v, why in MIN_EFFECTS),
        f"- Within-method ANOVA: {N_DRAWS} random 3-trial draws of one policy's paper runs; the share with "
        f"p < {ALPHA:g} has a Wilson interval that must lie inside [{ANOVA_BAND[0]:g}, {ANOVA_BAND[1]:g}] "
        "(exchangeable trials give 5 %).",
        f"- Obstruction is judged by output: a run is obstructed when no pellet is deposited in the last "
        f"{OBSTRUCTED_WINDOW_S / 60:g} minutes with the body still in the tunnel; or by the lanes the body holds.",
        f"- The body near the face stands at x = {face_x(base):g} cm (not at the face): the nearest centre where a "
        "perpendicular body leaves a digger at the face its cells and its turning room (studies/claims.py face_x).",
        f"- Recovery (C31): the {FAILURE_ROBOTS}-robot run in which robot {FAILURE['robot']} fails at "
        f"{FAILURE['at_s']:g} s (the midrun_failure scenario); recovery time as acr_des/analysis/recovery.py "
        f"defines it (window {RECOVERY['window_s']:g} s, pre-window {RECOVERY['pre_window_s']:g} s, fraction "
        f"{RECOVERY['fraction']:g}).",
        f"- Clustering (C29a, C29b): ACR's paper runs rerun on the same seeds with the timeline kept; the share "
        f"of robot-time in the tunnel within one body length of the body in minutes {CLUSTER_EARLY[0] / 60:g}-"
        f"{CLUSTER_EARLY[1] / 60:g} minus that in {CLUSTER_LATE[0] / 60:g}-{CLUSTER_LATE[1] / 60:g}, per run "
        f"(acr_des/analysis/runs_by.py); the median first pass of the body must be below {FIRST_PASS_MAX_MIN:g} "
        "min (a run where no robot passes counts at the end). C29 holds when both do.",
        f"- Curriculum (C30): ACR with {CURRICULUM_ROBOTS} robots all at once against {CURRICULUM_START} at "
        f"t = 0 and one more every {CURRICULUM_EVERY_S / 60:g} min, one seed group (paired by replicate).",
        "",
    ]
    return "\n".join(lines) + "\n"


def sentences_text(t: pd.DataFrame) -> str:
    """The paper's sentence each claim tests, as Markdown."""
    lines = ["## The paper's sentences\n"]
    lines += [f'- {r.id} ({r.where}): "{r.sentence}"' for r in t.itertuples(index=False)]
    return "\n".join(lines) + "\n"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = study.parser(__doc__)
    ap.add_argument(
        "--params-file", type=Path, default=None, help="TOML of overrides, e.g. the calibration's chosen.toml"
    )
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a further override")
    ap.add_argument(
        "--posterior",
        type=Path,
        default=None,
        help="studies/infer.py's posterior.parquet: also report the share of its draws under which each rule holds",
    )
    ap.add_argument("--draws", type=int, default=20, help="--posterior: parameter sets drawn by weight")
    ap.add_argument("--draw-replicates", type=int, default=20, help="--posterior: replicates per draw and policy")
    why = " (the ANOVA draws 3 trials from them)"
    a = study.parse(ap, argv, study=STUDY, replicates=100, seed=ROOT_SEED, min_replicates=4, why=why)
    if a.posterior is not None:
        if not a.posterior.is_file():
            study.fail(f"--posterior {a.posterior}: no such file (studies/infer.py writes posterior.parquet)")
        if a.draws < 1:
            study.fail(f"--draws = {a.draws} must be >= 1")
        if a.draw_replicates < 4:
            study.fail(f"--draw-replicates = {a.draw_replicates} must be >= 4{why}")
    return a


def main(argv: list[str] | None = None) -> int:
    a = parse_args(argv)
    overrides = study.overrides_from(a.params_file, a.set)
    if a.duration is not None:
        overrides["duration_s"] = a.duration
    base = study.load_base(a, overrides, scenario="paper")
    out = study.out_dir(a)
    t0 = time.perf_counter()
    runs = run_all(base, a)
    t = table(runs)
    if a.posterior is not None:
        t = t.merge(posterior_shares(base, a, posterior_draws(a.posterior, a.draws, a.seed)), on="id", how="left")
    wall = time.perf_counter() - t0
    study.write_table(t, out / "claims.csv")
    counts = t.verdict.value_counts().to_dict()
    header = (
        f"# The paper's claims against the model\n\n{a.replicates} replicates per configuration and policy, "
        f"root seed {a.seed}, overrides {overrides or 'none'}. Verdicts: "
        + ", ".join(f"{k} {v}" for k, v in counts.items())
        + ". `fitted` marks what the calibration fitted (docs/calibration.md); everything else is a prediction.\n\n"
    )
    if a.posterior is not None:
        half = 1.96 * math.sqrt(0.25 / a.draws)
        header += (
            f"P(holds): the share of {a.draws} draws of the posterior ({a.posterior.name}, studies/infer.py; "
            f"{a.draw_replicates} replicates per draw) under which the rule holds, beside the verdict at the "
            f"defaults; a share of {a.draws} draws is known to within +/- {half:.2f} at worst (binomial, 95 %). "
            f"With {a.draw_replicates} replicates a draw's interval is wide, so an interval rule can fail for want "
            "of replicates (0 of 20 runs has a Wilson upper bound of 0.16): P(estimate in region) is the share "
            "of draws whose estimate itself lies where the rule asks the interval to lie, the parameters' part "
            "of the uncertainty.\n\n"
        )
    study.write_text(out / "claims.md", header + markdown(t) + "\n" + rules_text(base) + sentences_text(t))
    details = {
        "replicates": a.replicates,
        "overrides": overrides,
        "configurations": configurations(base),
        "baseline_only": list(BASELINE_ONLY),
        "policies": sorted(runs.summary),
        "anova_bin_s": stats.PAPER_BIN_S,
        "face_x_cm": face_x(base),
        "min_effects": {name: v for name, v, _ in MIN_EFFECTS},
        "c29": {"early_s": list(CLUSTER_EARLY), "late_s": list(CLUSTER_LATE), "first_pass_max_min": FIRST_PASS_MAX_MIN},
        "c30": {"robots": CURRICULUM_ROBOTS, "start": CURRICULUM_START, "every_s": CURRICULUM_EVERY_S},
        "posterior": None if a.posterior is None else {"draws": a.draws, "replicates": a.draw_replicates},
        "wall_s": round(wall, 1),
    }
    seed_rule = "SeedSequence(root_seed, spawn_key=(configuration row, replicate)); every policy shares it"
    study.write_provenance(out, STUDY, a, base, details, argv=argv, seed_rule=seed_rule)
    print(markdown(t))
    print(f"{len(t)} claims in {wall:.0f} s; wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
