"""``acr-des compare``: two policies over N replicates under common random numbers, with intervals.

Replicate ``r`` of both policies runs with the same seed (``sweep.run`` with ``seed_by=()``:
``SeedSequence(root_seed, spawn_key=(0, r))``), so the paired differences cancel the noise
the two share. Printed: each policy's mean with its 95% t interval, the mean paired
difference (second minus first) with its paired t interval and p-value
(:func:`acr_des.analysis.paired.paired_gain`), and the ratio of means with Fieller's paired
interval (:func:`acr_des.analysis.paired.paired_ratio`).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from acr_des import jsonio
from acr_des.cli.options import add_fault_option, build_params, engine_option
from acr_des.errors import CliError
from acr_des.seeds import check_seed

HELP = "compare two policies over N replicates (common random numbers): means, paired difference, ratio, 95%% CIs"
DEFAULT_METRIC = "total_pellets"


def configure(sp: argparse.ArgumentParser) -> None:
    """Add the compare subcommand's options to ``sp``."""
    from acr_des.engines import ENGINES
    from acr_des.help_format import DefaultsHelpFormatter, add_engine_option
    from acr_des.policies import REGISTRY

    sp.description = HELP[0].upper() + HELP[1:].replace("%%", "%") + "."
    sp.formatter_class = DefaultsHelpFormatter
    sp.add_argument("--scenario", default="paper", help="built-in name or a TOML path")
    sp.add_argument("--policies", default="baseline,acr", help=f"two of {', '.join(tuple(REGISTRY))}: reference,policy")
    sp.add_argument("--replicates", type=int, default=100, help="replicates per policy (>= 2)")
    sp.add_argument("--seed", type=int, default=0, help="root seed, an integer in [0, 2**64)")
    sp.add_argument(
        "--metric",
        default=DEFAULT_METRIC,
        help="the summary key compared (see acr-des run --json); a yes/no key as a proportion",
    )
    sp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a parameter (repeatable)")
    add_fault_option(sp)
    sp.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    sp.add_argument("--json", action="store_true", help="print the result as one JSON object")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    add_engine_option(sp, ENGINES)


def parse_policies(text: str) -> tuple[str, str]:
    """``"baseline,acr"`` as (reference, policy); a one-line CliError unless two distinct known policies."""
    from acr_des.policies import REGISTRY

    names = [s.strip() for s in text.split(",") if s.strip()]
    allowed = tuple(REGISTRY)
    if len(names) != 2 or names[0] == names[1]:
        raise CliError(f"--policies {text!r}: give two different policies, e.g. baseline,acr")
    for n in names:
        if n not in allowed:
            raise CliError(f"--policies {text!r}: unknown policy {n!r}; allowed: {', '.join(allowed)}")
    return names[0], names[1]


def _numbers(values: Any, metric: str) -> Any:
    """Return a metric's column as floats: a yes/no metric (``fault_exited``) as 0/1, compared as proportions."""
    import pandas as pd

    if pd.api.types.is_bool_dtype(values) or values.map(lambda v: isinstance(v, bool | np.bool_)).all():
        return values.astype(float)
    try:
        return pd.to_numeric(values).astype(float)
    except (TypeError, ValueError):
        raise CliError(f"--metric {metric}: not a number; compare needs a numeric or yes/no summary key") from None


def _mean_ci(values: np.ndarray) -> dict[str, float]:
    from acr_des.analysis.intervals import t_interval

    mean, lo, hi = t_interval(values)  # the one-sample t interval of the mean
    return {"mean": mean, "ci_low": lo, "ci_high": hi}


def compare(
    base: Any,
    reference: str,
    policy: str,
    replicates: int,
    *,
    root_seed: int = 0,
    metric: str = DEFAULT_METRIC,
    workers: int | None = None,
    progress: bool = True,
    scheduler: str = "processes",
    engine: str = "runs",
) -> dict[str, Any]:
    """Run ``replicates`` of ``reference`` and ``policy`` from ``base`` under common random numbers; return the result.

    ``engine`` runs the replicates (``sweep.run``'s; either engine gives the same result).

    Returns
    -------
    dict with ``metric``, ``replicates``, ``root_seed``, ``seeds`` (the rule), ``errors`` (replicates
    that failed and were left out), ``n`` (pairs), ``policies`` (each policy's ``mean``, ``ci_low``,
    ``ci_high``), ``difference`` (``policy - reference``: ``mean``, ``ci_low``, ``ci_high``,
    ``p_value``) and ``ratio`` (``policy / reference``: ``estimate``, ``ci_low``, ``ci_high``;
    NaN bounds when Fieller's set is unbounded), every interval at 95%.
    """
    from acr_des import sweep
    from acr_des.analysis.paired import paired_gain, paired_ratio

    df = sweep.run(
        base,
        {"policy": [reference, policy]},
        replicates,
        root_seed=root_seed,
        seed_by=(),
        progress=progress,
        workers=workers,
        scheduler=scheduler,
        engine=engine,
    )
    bad = df.status != "ok"
    ok = df[~bad].assign(group=0)
    if metric not in ok.columns:
        raise CliError(f"--metric {metric!r}: not a summary key")
    ok = ok.assign(**{metric: _numbers(ok[metric], metric)})
    if len(ok) and ok[metric].isna().all():
        raise CliError(
            f"--metric {metric}: undefined (NaN) in every replicate of this scenario, so there is nothing to "
            f"compare; choose another metric (acr-des run --json lists them)"
        )
    gain = paired_gain(ok, ["group"], policy=policy, reference=reference, value=metric, pair="replicate")
    ratio = paired_ratio(ok, ["group"], policy=policy, reference=reference, value=metric, pair="replicate")
    if gain.empty:
        raise CliError("compare: no replicate pair finished without an error")
    g, r = gain.iloc[0], ratio.iloc[0]
    return {
        "metric": metric,
        "replicates": int(replicates),
        "root_seed": int(root_seed),
        "seeds": "replicate r of both policies: SeedSequence(root_seed, spawn_key=(0, r))",
        "errors": int(bad.sum()),
        "n": int(g.n),
        "policies": {p: _mean_ci(ok[ok.policy == p][metric].to_numpy(float)) for p in (reference, policy)},
        "difference": {
            "of": f"{policy} - {reference}",
            "mean": float(g["diff"]),
            "ci_low": float(g.diff_lo),
            "ci_high": float(g.diff_hi),
            "p_value": float(g.p_value),
        },
        "ratio": {
            "of": f"{policy} / {reference}",
            "estimate": float(r.ratio),
            "ci_low": float(r.ci_low),
            "ci_high": float(r.ci_high),
        },
    }


def _f(v: float) -> str:
    return "nan" if math.isnan(v) else f"{v:.4g}"


def format_result(res: dict[str, Any], scenario: str) -> str:
    """Return the lines ``acr-des compare`` prints for a result of :func:`compare`."""
    pols = list(res["policies"])
    width = max(len(p) for p in [*pols, res["difference"]["of"], res["ratio"]["of"]])
    lines = [
        f"compare  scenario={scenario}  metric={res['metric']}  replicates={res['replicates']}  "
        f"root seed={res['root_seed']}",
        f"  common random numbers: {res['seeds']}",
    ]
    for p in pols:
        m = res["policies"][p]
        lines.append(f"  {p:<{width}s}  mean {_f(m['mean']):>8s}   95% CI [{_f(m['ci_low'])}, {_f(m['ci_high'])}]")
    d, r = res["difference"], res["ratio"]
    lines.append(
        f"  {d['of']:<{width}s}  mean {_f(d['mean']):>8s}   95% CI [{_f(d['ci_low'])}, {_f(d['ci_high'])}]   "
        f"paired t over {res['n']} pairs, p = {_f(d['p_value'])}"
    )
    ratio_ci = "unbounded" if math.isnan(r["ci_low"]) else f"[{_f(r['ci_low'])}, {_f(r['ci_high'])}]"
    lines.append(f"  {r['of']:<{width}s}  ratio {_f(r['estimate']):>7s}   95% CI {ratio_ci}   Fieller, paired")
    if res["errors"]:
        lines.append(f"  {res['errors']} replicate(s) ended in an error and were left out (their pairs too)")
    return "\n".join(lines)


def handle(a: argparse.Namespace) -> int:
    """Run ``acr-des compare``: check the options, run both policies, print the comparison (or JSON); return 0."""
    reference, policy = parse_policies(a.policies)
    engine = engine_option(a)
    if a.replicates < 2:
        raise CliError(f"--replicates {a.replicates}: must be >= 2 (an interval needs two pairs)")
    check_seed(a.seed, "--seed", CliError)
    if a.workers is not None and a.workers < 1:
        raise CliError(f"--workers {a.workers}: must be >= 1")
    from acr_des.sweep.executors import max_workers

    if a.workers is not None and a.workers > max_workers():
        raise CliError(f"--workers = {a.workers} is more than {max_workers()} (4 per core here): give at most that")
    from acr_des.experiment import SUMMARY_DOC

    if a.metric not in SUMMARY_DOC:
        numeric = [k for k in SUMMARY_DOC if k not in ("policy",)]
        raise CliError(f"--metric {a.metric!r}: not a summary key; e.g. {', '.join(numeric[:6])}, ...")
    base = build_params(a.scenario, None, a.set, a.fault)
    res = compare(
        base,
        reference,
        policy,
        a.replicates,
        root_seed=a.seed,
        metric=a.metric,
        workers=a.workers,
        progress=not a.quiet,
        engine=engine,
    )
    if a.json:
        print(jsonio.dumps({"scenario": a.scenario, **res}))
    else:
        print(format_result(res, a.scenario))
    return 0


__all__ = ["compare", "configure", "format_result", "handle", "parse_policies"]
