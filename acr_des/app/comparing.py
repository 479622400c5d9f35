"""The Compare tab's numbers, words and figure: N pairs of replicates, one pair at a time.

Pair ``r`` runs both policies under ``SeedSequence(root, spawn_key=(0, r))``, the rule of
``acr-des compare``, and after each pair the tab shows what ``acr-des compare`` would print for
the pairs so far: both means, the paired difference with its t interval and the ratio of means
with Fieller's paired interval, computed by the same functions (:mod:`acr_des.analysis.paired`).
No Panel here, so all of it is tested without a server.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from acr_des.analysis.paired import paired_gain, paired_ratio
from acr_des.errors import ParamError
from acr_des.experiment import SUMMARY_DOC
from acr_des.params import Params, PlacedFault
from acr_des.plots.palette import policy_color, policy_label
from acr_des.seeds import check_seed

MAX_REPLICATES = 10_000  # a compare of more pairs is a sweep's job (acr-des sweep), not a page's
# every summary key with a number a comparison can average: not the boolean fault_exited, and not
# wall_s, the run's wall-clock time (it measures the machine, not the model)
METRICS = tuple(k for k in SUMMARY_DOC if k not in ("fault_exited", "wall_s"))
SEED_RULE = "replicate r of both policies: SeedSequence(root seed, spawn_key=(0, r)), as acr-des compare"


def pair_seed(root: int, r: int) -> np.random.SeedSequence:
    """Return the seed of replicate ``r`` of both policies (the rule of ``acr-des compare``, ``seed_by=()``)."""
    return np.random.SeedSequence(int(root), spawn_key=(0, int(r)))


def check_request(reference: str, policy: str, metric: str, replicates: Any, root_seed: Any) -> tuple[int, int]:
    """Return (replicates, root seed) checked on the server; a one-line ParamError naming the input otherwise.

    The page's widgets have the same bounds, but a browser (or a script on the websocket) may send
    any value, so the server does not trust them.
    """
    if reference == policy:
        raise ParamError(f"policies {reference!r} and {policy!r}: pick two different policies")
    if metric not in METRICS:
        raise ParamError(f"metric {metric!r}: allowed: {', '.join(METRICS)}")
    if isinstance(replicates, bool) or not isinstance(replicates, (int, np.integer)):
        raise ParamError(f"replicates {replicates!r}: allowed: an integer from 2 to {MAX_REPLICATES}")
    if not 2 <= replicates <= MAX_REPLICATES:
        raise ParamError(f"replicates {replicates}: allowed 2 to {MAX_REPLICATES} (more is a job for acr-des sweep)")
    return int(replicates), check_seed(root_seed, "root seed", ParamError)


def running_result(ref: list[float], pol: list[float], reference: str, policy: str) -> dict[str, float]:
    """Return the comparison of the pairs so far, as ``acr-des compare`` computes it (NaN below 2 pairs).

    Keys: ``n`` (pairs with a value under both), ``mean_ref``, ``mean_policy``, ``diff``, ``lo``,
    ``hi`` (mean paired difference ``policy - reference`` and its 95% t interval), ``ratio``,
    ``ratio_lo``, ``ratio_hi`` (ratio of means and Fieller's paired 95% interval; NaN bounds when
    the interval is unbounded).
    """
    n = len(ref)
    df = pd.DataFrame(
        {
            "group": 0,
            "replicate": np.tile(np.arange(n), 2),
            "policy": [reference] * n + [policy] * n,
            "value": np.asarray([*ref, *pol], float),
        }
    )
    args: dict[str, Any] = {"policy": policy, "reference": reference, "value": "value", "pair": "replicate"}
    gain, ratio = paired_gain(df, ["group"], **args), paired_ratio(df, ["group"], **args)
    if gain.empty:  # no pair has a value under both (a metric that is NaN so far)
        return dict.fromkeys(("mean_ref", "mean_policy", "diff", "lo", "hi", "ratio", "ratio_lo", "ratio_hi"),
                             math.nan) | {"n": 0}  # fmt: skip
    g, r = gain.iloc[0], ratio.iloc[0]
    return {
        "n": int(g.n),
        "mean_ref": float(g.mean_ref),
        "mean_policy": float(g.mean_policy),
        "diff": float(g["diff"]),
        "lo": float(g.diff_lo),
        "hi": float(g.diff_hi),
        "ratio": float(r.ratio),
        "ratio_lo": float(r.ci_low),
        "ratio_hi": float(r.ci_high),
    }


def fmt(v: float) -> str:
    """Return a number as the tab shows it: 4 significant digits, ``--`` for NaN."""
    return "--" if isinstance(v, float) and math.isnan(v) else f"{v:.4g}"


def status_line(word: str, h: Mapping[str, float], done: int, total: int, reference: str, policy: str) -> str:
    """Return the tab's status: pairs done, both means, the paired difference and the ratio with intervals."""
    ratio_ci = (
        "unbounded" if math.isnan(h["ratio_lo"]) else f"{fmt(h['ratio_lo'])} to {fmt(h['ratio_hi'])}"
    )  # fmt: skip
    return (
        f"{word}: {done} of {total} pairs; {policy_label(reference)} mean {fmt(h['mean_ref'])}, "
        f"{policy_label(policy)} mean {fmt(h['mean_policy'])}; difference {fmt(h['diff'])} "
        f"(95% CI {fmt(h['lo'])} to {fmt(h['hi'])}, paired t); ratio {fmt(h['ratio'])} "
        f"(95% CI {ratio_ci}, Fieller, paired)"
    )


def describe_run(
    scenario: str, base: Params, p: Params, reference: str, policy: str, metric: str, n: int, root: int
) -> str:
    """Return the line that repeats what a compare ran: scenario, robots, fault, changed settings, policies, seeds.

    ``base`` is the scenario as loaded, ``p`` the reference's parameters, so the settings the
    page changed are named with their values.
    """
    placed = [f for f in p.faults if isinstance(f, PlacedFault)]
    if not p.faults:
        fault = "no faulty robot"
    elif placed and len(placed) == len(p.faults):
        fault = "; ".join(
            f"faulty robot F{k} at x = {f.x_cm:g} cm, theta = {f.theta_deg or 0.0:g} deg" for k, f in enumerate(placed)
        )
    else:
        fault = f"the scenario's {len(p.faults)} faulty robot(s)"
    changed = [
        f"{k} = {v:g}" for k, v in p.to_dict().items() if k != "faults" and k != "policy"
        and isinstance(v, (int, float)) and base.to_dict().get(k) != v
    ]  # fmt: skip
    settings = f"; changed: {', '.join(changed)}" if changed else ""
    return (
        f"ran: scenario {scenario}, {p.n_robots} robots, {fault} (theta 0 = parallel to the tunnel, 90 = across)"
        f"{settings}; {policy_label(policy)} against {policy_label(reference)}, metric {metric}; {n} pairs, "
        f"root seed {root}: {SEED_RULE}"
    )


def figure(history: list[dict[str, float]], reference: str, policy: str, metric: str) -> Any:
    """Return the running paired difference with its 95% band, the y-axis fitted to the latest interval.

    The first intervals (two or three pairs) are wide; scaling to them would squash the one
    that matters, the current one, so the band of earlier pairs may run off the plot.
    """
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    fig = Figure(figsize=(7.5, 3.4))
    ax = fig.add_subplot()
    h = [r for r in history if r["n"] >= 2 and math.isfinite(r["lo"])]
    if h:
        n = [r["n"] for r in h]
        color = policy_color(policy)
        ax.plot(n, [r["diff"] for r in h], color=color, lw=2,
                label=f"{policy_label(policy)} - {policy_label(reference)}")  # fmt: skip
        ax.fill_between(n, [r["lo"] for r in h], [r["hi"] for r in h], color=color, alpha=0.2,
                        label="95% interval (paired t)")  # fmt: skip
        ax.set_ylim(*fitted_limits(h[-1]))
        # above the axes, not over the band: the band of the first pairs fills the plot's corners
        ax.legend(fontsize=9, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=2, frameon=False)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("pairs of replicates finished")
    ax.set_ylabel(f"{metric},\npaired difference", fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def fitted_limits(last: Mapping[str, float]) -> tuple[float, float]:
    """Return y limits around the latest interval: it fills the middle half of the axis."""
    lo, hi = float(last["lo"]), float(last["hi"])
    pad = (hi - lo) / 2 if hi > lo else max(abs(float(last["diff"])), 1.0) / 2
    return lo - pad, hi + pad
