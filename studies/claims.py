"""Validation report: every testable claim of the paper checked against the model on fresh seeds.

    python studies/claims.py [--out DIR] [--replicates N] [--seed S] [--quiet]
                             [--params-file chosen.toml] [--set KEY=VALUE ...]

Each claim (CLAIMS) names where the paper makes it, the paper's value, a measure computed from
the runs, and a verdict rule fixed here, in code, before any result is seen: a 95 % interval
overlaps a band, lies above or below a threshold, or a point value does. A claim whose policy
or mechanism the model lacks is "not testable", with the reason. The two claims the
calibration fitted (the 30-minute ratio and the 0-10 minute curves, docs/calibration.md) are
marked ``fitted``; everything else is a prediction. No parameter may be chosen by looking at
this report.

Runs: one ``acr_des.sweep.run`` per policy over the same design rows (the configurations
below) and root seed ``--seed`` (default 303, used by nothing else: the calibration fits on
101, its test checks on 202), so replicate k of a configuration shares its seed across
policies; configurations are independent of each other. Writes ``claims.csv``, ``claims.md``
and ``provenance.json`` to ``--out`` (default data/results/claims).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as sps

sys.path.insert(0, str(Path(__file__).resolve().parent))
import calibrate  # noqa: E402

from acr_des import Params, load_scenario, provenance, sweep  # noqa: E402
from acr_des.analysis import stats  # noqa: E402
from acr_des.params import POLICY_NAMES, ParamError  # noqa: E402

RESULTS = Path(__file__).resolve().parent.parent / "data" / "results" / "claims"
ROOT_SEED = 303
MID, HOME, FACE = 150.0, 50.0, 280.0  # body centre (cm): the paper's, near home, in the face zone
TOTAL_OBSTRUCTION_DEG = 75.0  # "total obstruction arises when the faulty robot is oriented perpendicular"
ABLATIONS = ("push_always", "push_fixed")
N_BOOT = 2000


# --- configurations (design rows; the paper configuration is row 0) ----------------------------


def _fault(x: float, theta: float) -> list[dict[str, float]]:
    return [{"x_cm": x, "theta_deg": theta}]


def configurations(base: Params) -> dict[str, dict[str, Any]]:
    """label -> overrides of ``base`` (the paper scenario); the order is the design's row order."""
    n = base.n_robots
    c: dict[str, dict[str, Any]] = {"paper": {"faults": _fault(MID, 90.0), "n_robots": n}}
    c["no_fault"] = {"faults": [], "n_robots": n}
    for x, where in ((HOME, "home"), (MID, "mid"), (FACE, "face")):
        for theta, how in ((0.0, "parallel"), (90.0, "perpendicular")):
            if (where, how) != ("mid", "perpendicular"):  # that one is "paper"
                c[f"{where}_{how}"] = {"faults": _fault(x, theta), "n_robots": n}
    c["six_robots"] = {"faults": _fault(MID, 90.0), "n_robots": 2 * n}
    # Section 5: P_r, T_r and T_g were tuned in preliminary trials; "adjustments ... may lead to
    # varied learning and convergence times, but the robots will demonstrate similar overall behavior"
    for name, values in (("reversal_probability", (0.2, 0.5)), ("give_up_s", (60.0, 240.0)), ("rest_s", (30.0, 120.0))):
        for v in values:
            c[f"{name}={v:g}"] = {"faults": _fault(MID, 90.0), "n_robots": n, name: v}
    return c


def grid_label(where: str, how: str) -> str:
    return "paper" if (where, how) == ("mid", "perpendicular") else f"{where}_{how}"


# --- statistics (95 % intervals) -------------------------------------------------------------------


def t_interval(x: np.ndarray) -> tuple[float, float, float]:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    n = len(x)
    if n < 2:
        return (float(x.mean()) if n else math.nan, math.nan, math.nan)
    m, se = float(x.mean()), float(x.std(ddof=1) / math.sqrt(n))
    h = float(sps.t.ppf(0.975, n - 1)) * se
    return m, m - h, m + h


def welch_interval(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float]:
    """mean(a) - mean(b) with a Welch 95 % interval (independent samples)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    d = float(a.mean() - b.mean())
    se = math.sqrt(va + vb)
    if se == 0:
        return d, d, d
    dof = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    h = float(sps.t.ppf(0.975, dof)) * se
    return d, d - h, d + h


def wilson(k: int, n: int) -> tuple[float, float, float]:
    if n == 0:
        return math.nan, math.nan, math.nan
    z, p = 1.959964, k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return p, max(0.0, mid - half), min(1.0, mid + half)


def boot_ratio(a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Bootstrap draws of mean(a) / mean(b), resampling pairs (a[k], b[k] share a seed)."""
    n = len(a)
    k = rng.integers(0, n, (N_BOOT, n))
    mb = b[k].mean(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(mb > 0, a[k].mean(axis=1) / mb, np.nan)


def ratio_interval(a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> tuple[float, float, float]:
    mb = float(np.mean(b))
    r = float(np.mean(a)) / mb if mb > 0 else math.nan
    draws = boot_ratio(np.asarray(a, float), np.asarray(b, float), rng)
    if not np.isfinite(draws).any():
        return r, math.nan, math.nan
    return r, float(np.nanpercentile(draws, 2.5)), float(np.nanpercentile(draws, 97.5))


# --- verdict rules ---------------------------------------------------------------------------------


RULE_KINDS = ("ci_overlaps", "ci_above", "ci_below", "value_above", "value_below")


@dataclass(frozen=True)
class Rule:
    """How a verdict follows from (value, ci_low, ci_high); ``lo``/``hi`` are the band or threshold."""

    kind: str
    lo: float = math.nan
    hi: float = math.nan

    def text(self) -> str:
        return {
            "ci_overlaps": f"95% interval overlaps [{self.lo:g}, {self.hi:g}]",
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
        "ci_overlaps": lambda: ci_low <= hi and ci_high >= lo,
        "ci_above": lambda: ci_low > lo,
        "ci_below": lambda: ci_high < hi,
        "value_above": lambda: value > lo,
        "value_below": lambda: value < hi,
    }[kind]()
    return "reproduced" if ok else "not reproduced"


# --- the data the measures read -------------------------------------------------------------------


@dataclass
class Runs:
    summary: dict[str, pd.DataFrame]  # policy -> one row per replicate, with a "config" label
    deposits: dict[str, pd.DataFrame]  # policy -> deposits of the paper configuration (row 0)
    rng: np.random.Generator
    bin_s: float
    duration_s: float
    n_robots: int

    def col(self, policy: str, config: str, column: str) -> np.ndarray:
        s = self.summary[policy]
        return s.loc[s.config == config].sort_values("replicate")[column].to_numpy(float)

    def has(self, policy: str) -> bool:
        return policy in self.summary


Measure = tuple[float, float, float, str]  # value, ci_low, ci_high, note


@dataclass(frozen=True)
class Claim:
    id: str
    claim: str
    where: str
    paper: str
    rule: Rule
    measure: Callable[[Runs], Measure]
    fitted: str = "no"


def _fmt(*v: float) -> str:
    return ", ".join(f"{x:.3g}" for x in v)


def m_ratio_30(r: Runs) -> Measure:
    a, b = r.col("acr", "paper", "pellets_at_30min"), r.col("baseline", "paper", "pellets_at_30min")
    v = ratio_interval(a, b, r.rng)
    return (*v, f"means ACR {a.mean():.3g}, Baseline {b.mean():.3g} pellets; bootstrap over seed pairs")


def _cum(r: Runs, policy: str, t: float) -> np.ndarray:
    s = r.summary[policy]
    s = s[s.config == "paper"].sort_values("replicate")
    d = r.deposits[policy]
    got = d[d.time_s <= t].groupby("replicate").pellets.sum()
    return got.reindex(s.replicate.to_numpy(), fill_value=0).to_numpy(float)


def m_ratio_at(t: float) -> Callable[[Runs], Measure]:
    def m(r: Runs) -> Measure:
        a, b = _cum(r, "acr", t), _cum(r, "baseline", t)
        v = ratio_interval(a, b, r.rng)
        return (*v, f"means ACR {a.mean():.3g}, Baseline {b.mean():.3g} pellets by {t / 60:g} min")

    return m


def m_early_distance(r: Runs) -> Measure:
    a = np.stack([_cum(r, "acr", t) for t in calibrate.EARLY_GRID_S], axis=1)
    b = np.stack([_cum(r, "baseline", t) for t in calibrate.EARLY_GRID_S], axis=1)
    d = {"a30": np.zeros(len(a)), "b30": np.ones(len(a)), "a_early": a, "b_early": b}
    lo, hi = calibrate.bootstrap(d, n_boot=N_BOOT, seed=int(r.rng.integers(1 << 31)))["early_distance"]
    v = calibrate.early_distance(a.mean(axis=0), b.mean(axis=0))
    return v, lo, hi, "relative L1 distance of the mean curves, 30 s grid over 0-10 min (0 = identical)"


def m_late_gain(r: Runs) -> Measure:
    late = {
        p: r.col(p, "paper", "pellets_at_30min") - r.col(p, "paper", "pellets_at_10min") for p in ("acr", "baseline")
    }
    v = t_interval(late["acr"] - late["baseline"])
    return (*v, f"pellets deposited 10-30 min: ACR {late['acr'].mean():.3g}, Baseline {late['baseline'].mean():.3g}")


def m_paired(policy: str, ref: str, config: str, column: str, what: str) -> Callable[[Runs], Measure]:
    def m(r: Runs) -> Measure:
        if not (r.has(policy) and r.has(ref)):
            missing = policy if not r.has(policy) else ref
            return math.nan, math.nan, math.nan, f"policy {missing!r} is not in this model ({', '.join(POLICY_NAMES)})"
        a, b = r.col(policy, config, column), r.col(ref, config, column)
        v = t_interval(a - b)
        return (*v, f"{what}: {policy} {np.nanmean(a):.3g}, {ref} {np.nanmean(b):.3g} (paired by seed)")

    return m


def m_mean(policy: str, config: str, column: str, what: str) -> Callable[[Runs], Measure]:
    def m(r: Runs) -> Measure:
        v = t_interval(r.col(policy, config, column))
        return (*v, what)

    return m


def m_displacement(policy: str) -> Callable[[Runs], Measure]:
    def m(r: Runs) -> Measure:
        d = r.col(policy, "paper", "fault_x_cm") - r.col(policy, "paper", "fault_x0_cm")
        v = t_interval(d)
        share = float(np.mean(d > 0))
        return (*v, f"cm, + = toward the face; {share:.0%} of runs end deeper than the start")

    return m


def _less_obstructive(r: Runs, policy: str, config: str = "paper") -> np.ndarray:
    x, x0 = r.col(policy, config, "fault_x_cm"), r.col(policy, config, "fault_x0_cm")
    th, th0 = r.col(policy, config, "fault_theta_deg"), r.col(policy, config, "fault_theta0_deg")
    exited = r.col(policy, config, "fault_exited") > 0
    return exited | ((x < x0) & (th < th0))


def m_share_less_obstructive(r: Runs) -> Measure:
    ok = _less_obstructive(r, "acr")
    v = wilson(int(ok.sum()), len(ok))
    return (*v, f"share of ACR runs ending nearer home and nearer parallel (or out); {int(ok.sum())}/{len(ok)}")


def m_share_total_obstruction(r: Runs) -> Measure:
    th = r.col("acr", "paper", "fault_theta_deg")
    exited = r.col("acr", "paper", "fault_exited") > 0
    bad = (~exited) & (th >= TOTAL_OBSTRUCTION_DEG)
    v = wilson(int(bad.sum()), len(bad))
    return (
        *v,
        f"share of ACR runs ending at >= {TOTAL_OBSTRUCTION_DEG:g} deg inside the tunnel; {int(bad.sum())}/{len(bad)}",
    )


def m_anova(policy: str) -> Callable[[Runs], Measure]:
    def m(r: Runs) -> Measure:
        s = r.summary[policy]
        s = s[s.config == "paper"]
        trials = pd.DataFrame({"trial": s.replicate.to_numpy()})
        bins = stats.pellets_per_bin(
            r.deposits[policy].rename(columns={"replicate": "trial"}), trials, r.bin_s, r.duration_s, by=("trial",)
        )
        first = bins[bins.trial < 3]
        a = stats.one_way_anova(first, "pellets", "trial").iloc[0]
        draws = stats.anova_p_draws(bins, "pellets", "trial", n_draws=1000, seed=int(r.rng.integers(1 << 31)))
        p = draws.p.dropna().to_numpy()
        lo, hi = (float(np.percentile(p, 2.5)), float(np.percentile(p, 97.5))) if len(p) else (math.nan, math.nan)
        note = (
            f"trials 0-2, {r.bin_s / 60:g}-min bins: F({a.ddof1:g}, {a.ddof2:g}) = {a.F:.3g}, p = {a.p:.3g}; "
            f"interval: 2.5-97.5 % of p over 1000 random 3-trial draws, {np.mean(p < 0.05):.0%} below 0.05"
        )
        return float(a.p), lo, hi, note

    return m


def m_gain_difference(config: str, reference: str) -> Callable[[Runs], Measure]:
    """(mean paired ACR - Baseline gain at ``config``) - (the same at ``reference``), independent configs."""

    def m(r: Runs) -> Measure:
        g = {
            c: r.col("acr", c, "pellets_at_30min") - r.col("baseline", c, "pellets_at_30min")
            for c in (config, reference)
        }
        v = welch_interval(g[config], g[reference])
        return (
            *v,
            f"ACR - Baseline pellets at 30 min: {config} {g[config].mean():.3g}, {reference} {g[reference].mean():.3g}",
        )

    return m


def m_ratio_difference(config: str, reference: str) -> Callable[[Runs], Measure]:
    def m(r: Runs) -> Measure:
        ratios, draws = {}, {}
        for c in (config, reference):
            a, b = r.col("acr", c, "pellets_at_30min"), r.col("baseline", c, "pellets_at_30min")
            ratios[c] = float(a.mean() / b.mean()) if b.mean() > 0 else math.nan
            draws[c] = boot_ratio(a, b, r.rng)
        diff = draws[config] - draws[reference]
        lo, hi = float(np.nanpercentile(diff, 2.5)), float(np.nanpercentile(diff, 97.5))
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
    """Margin of the Baseline's pellets at ``target`` below (``lowest``) / above every other grid cell."""

    def m(r: Runs) -> Measure:
        means = {c: r.col("baseline", grid_label(*c), "pellets_at_30min") for c in GRID}
        t = means[target]
        others = {c: v for c, v in means.items() if c != target}
        # the runner-up: the other cell closest to the target's side
        pick = min if lowest else max
        runner = pick(others, key=lambda c: others[c].mean())
        diff = others[runner] - t if lowest else t - others[runner]
        _, lo, hi = welch_interval(others[runner], t) if lowest else welch_interval(t, others[runner])
        cells = ", ".join(f"{w}/{h} {means[(w, h)].mean():.3g}" for w, h in GRID)
        return float(np.mean(diff)), lo, hi, f"Baseline pellets at 30 min: {cells}; runner-up {runner[0]}/{runner[1]}"

    return m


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
    rng = r.rng
    ra = a[rng.integers(0, len(a), (N_BOOT, len(a)))].mean(axis=1)
    rb = b[rng.integers(0, len(b), (N_BOOT, len(b)))].mean(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(rb > 0, ra / rb, np.nan)
    v = float(a.mean() / b.mean()) if b.mean() > 0 else math.nan
    return (
        v,
        float(np.nanpercentile(d, 2.5)),
        float(np.nanpercentile(d, 97.5)),
        (f"ACR pellets at 30 min with the fault {a.mean():.3g}, without {b.mean():.3g}"),
    )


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
        return math.nan, math.nan, math.nan, "no variants"
    return worst[0], worst[1], worst[2], f"ACR - Baseline at 30 min, worst variant {worst[3]}; all: {'; '.join(parts)}"


def not_testable(reason: str) -> Callable[[Runs], Measure]:
    return lambda r: (math.nan, math.nan, math.nan, reason)


S6 = "sec. 6 Results"
CLAIMS: tuple[Claim, ...] = (
    Claim(
        "C01",
        "ACR deposits nearly twice the Baseline's pellets by 30 min",
        f"{S6} para. 1, Fig. 3.1",
        "nearly 2x",
        Rule("ci_overlaps", 1.6, 2.4),
        m_ratio_30,
        fitted="yes",
    ),
    *(
        Claim(
            f"C0{2 + i}",
            f"both methods alike early: ACR / Baseline by {t / 60:g} min",
            f"{S6} para. 1, Fig. 3.1",
            "similar for the first 10 min",
            Rule("ci_overlaps", 0.8, 1.25),
            m_ratio_at(t),
            fitted="yes",
        )
        for i, t in enumerate(calibrate.REPORT_TIMES_S)
    ),
    Claim(
        "C06",
        "cumulative curves alike over 0-10 min (distance)",
        f"{S6} para. 1, Fig. 3.1",
        "similar",
        Rule("ci_overlaps", 0.0, calibrate.EARLY_TOLERANCE),
        m_early_distance,
        fitted="yes",
    ),
    Claim(
        "C07",
        "curves diverge after 10 min: Baseline consistently lower rate",
        f"{S6} para. 1, Fig. 3.1",
        "ACR higher 10-30 min",
        Rule("ci_above", 0.0),
        m_late_gain,
        fitted="partly (follows from C01-C06)",
    ),
    Claim(
        "C08",
        "Baseline: more robots give up and rest",
        f"{S6} para. 1",
        "lower P_e under Baseline",
        Rule("ci_below", hi=0.0),
        m_paired("baseline", "acr", "paper", "mean_p_e_final", "final mean P_e"),
    ),
    Claim(
        "C09",
        "Baseline: more frequent collisions with the faulty robot",
        f"{S6} para. 1",
        "more under Baseline",
        Rule("ci_above", 0.0),
        m_paired("baseline", "acr", "paper", "contacts_fault", "contacts with the faulty robot"),
    ),
    Claim(
        "C10",
        "ACR moves the faulty robot toward home and toward parallel in most trials",
        f"{S6} para. 2, Fig. 3.2B",
        "2 of 3 trials",
        Rule("ci_above", 0.5),
        m_share_less_obstructive,
    ),
    Claim(
        "C11",
        "no ACR trial ends in total obstruction (perpendicular, in the tunnel)",
        f"{S6} para. 2, Fig. 3.2B",
        "0 of 3 trials",
        Rule("ci_below", hi=0.1),
        m_share_total_obstruction,
    ),
    Claim(
        "C12",
        "Baseline ends more obstructive than ACR (final angle)",
        f"{S6} para. 2, Fig. 3.2A",
        "all 3 Baseline trials",
        Rule("ci_above", 0.0),
        m_paired("baseline", "acr", "paper", "fault_theta_deg", "final angle (deg)"),
    ),
    Claim(
        "C13",
        "Baseline pushes the faulty robot deeper into the tunnel",
        f"{S6} para. 3, Fig. 4.1A",
        "deeper (toward the face)",
        Rule("ci_above", 0.0),
        m_displacement("baseline"),
    ),
    Claim(
        "C14",
        "ACR pushes the faulty robot toward home",
        f"{S6} para. 3, Fig. 4.1B",
        "toward home",
        Rule("ci_below", hi=0.0),
        m_displacement("acr"),
    ),
    Claim(
        "C15",
        "trials of the Baseline do not differ (one-way ANOVA, p)",
        f"{S6} last para.",
        "F = 0.74, P = 0.49",
        Rule("value_above", 0.05),
        m_anova("baseline"),
    ),
    Claim(
        "C16",
        "trials of ACR do not differ (one-way ANOVA, p)",
        f"{S6} last para.",
        "F = 0.31, P = 0.74",
        Rule("value_above", 0.05),
        m_anova("acr"),
    ),
    Claim(
        "C17",
        "pushing fails at a dead end: ACR gains less with the body at the face than mid-tunnel",
        f"{S6} para. 5 (limitations)",
        "ACR struggles at the face",
        Rule("ci_below", hi=0.0),
        m_gain_difference("face_perpendicular", "paper"),
    ),
    Claim(
        "C18",
        "more robots make convergence harder: ACR's ratio over Baseline lower with 6 robots than 3",
        f"{S6} para. 5 (limitations)",
        "harder with more robots",
        Rule("ci_below", hi=0.0),
        m_ratio_difference("six_robots", "paper"),
    ),
    Claim(
        "C19",
        "more robots: overcrowding impedes the task (ACR pellets per robot fall, 6 vs 3)",
        f"{S6} para. 5 (limitations)",
        "overcrowding",
        Rule("ci_below", hi=0.0),
        m_per_robot,
    ),
    Claim(
        "C20",
        "interference largest perpendicular and near the face (Baseline pellets lowest there)",
        "sec. 5 para. 4",
        "maximum",
        Rule("value_above", 0.0),
        m_extreme(("face", "perpendicular"), lowest=True),
    ),
    Claim(
        "C21",
        "interference smallest parallel and near home (Baseline pellets highest there)",
        "sec. 5 para. 5",
        "minimal",
        Rule("value_above", 0.0),
        m_extreme(("home", "parallel"), lowest=False),
    ),
    Claim(
        "C22",
        "a body mid-tunnel, perpendicular, triggers more ACR activations than one parallel near home",
        f"{S6} para. 4",
        "more ACR activation",
        Rule("ci_above", 0.0),
        lambda r: _config_diff(r, "acr_activations"),
    ),
    Claim(
        "C23",
        "a body mid-tunnel, perpendicular, leaves fewer robots active than one parallel near home",
        f"{S6} para. 4",
        "fewer active robots",
        Rule("ci_below", hi=0.0),
        lambda r: _config_diff(r, "mean_p_e_final"),
    ),
    Claim(
        "C24",
        "without a faulty robot the map is uniform and ACR pushes less often per contact",
        "sec. 5 para. 7",
        "lower R_c without a fault",
        Rule("ci_below", hi=0.0),
        m_activation_rate,
    ),
    Claim(
        "C25",
        "ACR keeps excavating with minimal degradation (with / without the fault)",
        "abstract",
        "minimal degradation",
        Rule("ci_overlaps", 0.8, 1.2),
        m_degradation,
    ),
    Claim(
        "C26",
        "similar overall behaviour when P_r, T_r, T_g are changed (ACR still beats Baseline)",
        "sec. 5 para. 8",
        "similar behaviour",
        Rule("ci_above", 0.0),
        m_robust,
    ),
    Claim(
        "C27",
        "the map matters: ACR beats push_always (no map, always push)",
        "sec. 4 (ACR uses R_c from the map)",
        "not tested in the paper",
        Rule("ci_above", 0.0),
        m_paired("acr", "push_always", "paper", "pellets_at_30min", "pellets at 30 min"),
    ),
    Claim(
        "C28",
        "the map matters: ACR beats push_fixed (fixed push probability)",
        "sec. 4 (ACR uses R_c from the map)",
        "not tested in the paper",
        Rule("ci_above", 0.0),
        m_paired("acr", "push_fixed", "paper", "pellets_at_30min", "pellets at 30 min"),
    ),
    Claim(
        "C29",
        "early clustering in the middle of the tunnel, then robots get around the body",
        "Fig. 4.2A-B",
        "qualitative snapshots",
        Rule("none"),
        not_testable("needs robot positions over time; this report keeps per-run summaries only"),
    ),
    Claim(
        "C30",
        "curriculum learning (adding robots gradually) would ease convergence",
        f"{S6} para. 5",
        "proposed, not measured",
        Rule("none"),
        not_testable("the model has no schedule of robot numbers"),
    ),
)


def _config_diff(r: Runs, column: str) -> Measure:
    a, b = r.col("acr", "paper", column), r.col("acr", "home_parallel", column)
    v = welch_interval(a, b)
    return (*v, f"ACR {column}: mid/perpendicular {a.mean():.3g}, home/parallel {b.mean():.3g}")


# --- running ---------------------------------------------------------------------------------------


def run_all(base: Params, reps: int, root_seed: int, workers: int, quiet: bool) -> Runs:
    """One sweep per policy over the configurations (ablations: the paper configuration only, row 0)."""
    confs = configurations(base)
    labels = list(confs)
    design = pd.DataFrame([confs[c] for c in labels])
    policies = ["baseline", "acr", *[p for p in ABLATIONS if p in POLICY_NAMES]]
    summaries, deposits = {}, {}
    scheduler = "sequential" if workers <= 1 else "processes"
    with tempfile.TemporaryDirectory(prefix="claims-") as tmp:
        for pol in policies:
            d = design if pol in ("baseline", "acr") else design.iloc[:1]
            folder = Path(tmp) / pol
            if not quiet:
                print(f"{pol}: {len(d)} configurations x {reps} replicates", file=sys.stderr, flush=True)
            s = sweep.run(
                base.with_overrides({"policy": pol}),
                d,
                reps,
                root_seed=root_seed,
                scheduler=scheduler,
                out=folder,
                progress=not quiet,
                tables=("deposits",),
                workers=None if workers <= 1 else workers,
            )
            bad = s[s.status != "ok"]
            if len(bad):
                raise RuntimeError(f"{pol}: {len(bad)} replicates failed, first: {bad.error.iloc[0]}")
            s["config"] = [labels[i] for i in s.row]
            summaries[pol] = s
            dep = sweep.load(folder, table="deposits")
            deposits[pol] = dep[dep.row == 0]
    return Runs(
        summaries, deposits, np.random.default_rng(root_seed), stats.PAPER_BIN_S, base.duration_s, base.n_robots
    )


def table(runs: Runs) -> pd.DataFrame:
    rows = []
    for c in CLAIMS:
        value, lo, hi, note = c.measure(runs)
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
            }
        )
    return pd.DataFrame(rows)


def _num(v: float) -> str:
    return "" if not math.isfinite(v) else f"{v:.3g}"


def markdown(t: pd.DataFrame) -> str:
    head = "| id | claim | where | paper | model [95% interval] | rule | verdict | fitted | note |"
    lines = [head, "|---|---|---|---|---|---|---|---|---|"]
    for r in t.itertuples(index=False):
        model = (
            "" if not math.isfinite(r.model_value) else f"{_num(r.model_value)} [{_num(r.ci_low)}, {_num(r.ci_high)}]"
        )
        cells = [r.id, r.claim, r.where, r.paper_value, model, r.rule, f"**{r.verdict}**", r.fitted, r.note]
        lines.append("| " + " | ".join(str(x).replace("|", "/") for x in cells) + " |")
    return "\n".join(lines) + "\n"


def load_overrides(path: Path | None) -> dict[str, Any]:
    return calibrate.load_chosen(path) if path is not None else {}


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=RESULTS, help="output folder (default data/results/claims)")
    ap.add_argument("--replicates", type=int, default=100, help="replicates per configuration and policy (>= 4)")
    ap.add_argument(
        "--seed", type=int, default=ROOT_SEED, help=f"root seed (default {ROOT_SEED}, used by nothing else)"
    )
    ap.add_argument(
        "--params-file", type=Path, default=None, help="TOML of overrides, e.g. the calibration's chosen.toml"
    )
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a further override")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (1: in this process)")
    ap.add_argument("--quiet", action="store_true", help="no progress and no table on stdout")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    from acr_des.design import parse_sets
    from acr_des.errors import CliError

    a = parse_args(argv)
    try:
        if a.replicates < 4:
            raise CliError(f"--replicates = {a.replicates} must be >= 4 (the ANOVA draws 3 trials from them)")
        if a.seed < 0:
            raise CliError(f"--seed = {a.seed} must be >= 0")
        if a.workers < 1:
            raise CliError(f"--workers = {a.workers} must be >= 1")
        if a.params_file is not None and not a.params_file.is_file():
            raise CliError(f"--params-file {a.params_file}: no such file")
        overrides = {**load_overrides(a.params_file), **parse_sets(a.set)}
        base = load_scenario("paper")
        base = base.with_overrides(overrides) if overrides else base
        a.out.mkdir(parents=True, exist_ok=True)
    except (CliError, ParamError, tomllib.TOMLDecodeError, OSError) as e:
        print(f"claims: error: {e}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    runs = run_all(base, a.replicates, a.seed, a.workers, a.quiet)
    t = table(runs)
    wall = time.perf_counter() - t0
    t.to_csv(a.out / "claims.csv", index=False)
    counts = t.verdict.value_counts().to_dict()
    header = (
        f"# The paper's claims against the model\n\n{a.replicates} replicates per configuration and policy, "
        f"root seed {a.seed}, overrides {overrides or 'none'}. Verdicts: "
        + ", ".join(f"{k} {v}" for k, v in counts.items())
        + ". `fitted` marks what the calibration fitted (docs/calibration.md); everything else is a prediction.\n\n"
    )
    (a.out / "claims.md").write_text(header + markdown(t))
    doc = provenance.record(
        "study:claims",
        params=base,
        seed=a.seed,
        seed_rule="SeedSequence(root_seed, spawn_key=(configuration row, replicate)); every policy shares it",
        command=["studies/claims.py", *(argv if argv is not None else sys.argv[1:])],
        details={
            "replicates": a.replicates,
            "overrides": overrides,
            "configurations": configurations(base),
            "policies": sorted(runs.summary),
            "anova_bin_s": stats.PAPER_BIN_S,
            "wall_s": round(wall, 1),
        },
    )
    provenance.write(a.out / "provenance.json", doc)
    if not a.quiet:
        print(markdown(t))
        print(f"{len(t)} claims in {wall:.0f} s; wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
