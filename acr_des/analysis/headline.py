"""The paper's headline as the calibration fits it and the claims report reads it (docs/calibration.md).

(a) the 30-minute ratio of mean cumulative pellets, ACR / Baseline: "nearly twice", aimed at
    RATIO_TARGET = 1.9 and accepted in RATIO_BAND = [1.7, 2.1];
(b) the 0-10 minute curves alike: the relative L1 distance of the mean cumulative curves read
    every 30 s (EARLY_GRID_S), accepted at D <= EARLY_TOLERANCE = 0.2.

The objective J adds both in band half-widths. Arrays in, numbers out: per-replicate arrays of
the two policies, replicate ``k`` of both sharing a seed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from acr_des.analysis.intervals import percentile_interval, resample_indices

RATIO_TARGET = 1.9
RATIO_BAND = (1.7, 2.1)
EARLY_TOLERANCE = 0.2
EARLY_GRID_S = tuple(float(t) for t in range(30, 601, 30))  # where the curve distance is read
REPORT_TIMES_S = (180.0, 300.0, 450.0, 600.0)  # 3, 5, 7.5, 10 min


def early_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Return the relative L1 distance of two mean curves read on the same grid.

    ``D = sum_t |a(t) - b(t)| / sum_t (a(t) + b(t)) / 2``: 0 for identical curves, NaN if both are 0.

    Parameters
    ----------
    a, b
        The two curves.
    """
    denom = float(np.sum((a + b) / 2.0))
    return float(np.sum(np.abs(a - b)) / denom) if denom > 0 else math.nan


def objective(ratio_30: float, distance: float) -> float:
    """Return J: the squared log-distance of the ratio to its target in band half-widths, plus (D / tolerance)^2.

    Parameters
    ----------
    ratio_30
        The 30-minute ratio ACR / Baseline.
    distance
        The early-curve distance D.

    Returns
    -------
    float
        J (below 1 per term inside its band); infinite when either figure is undefined.
    """
    if not (ratio_30 > 0 and math.isfinite(ratio_30) and math.isfinite(distance)):
        return math.inf
    half = math.log(RATIO_BAND[1] / RATIO_TARGET)
    return (math.log(ratio_30 / RATIO_TARGET) / half) ** 2 + (distance / EARLY_TOLERANCE) ** 2


def figures_from(a30: np.ndarray, b30: np.ndarray, a_early: np.ndarray, b_early: np.ndarray) -> dict[str, float]:
    """Return the fitted figures from per-replicate arrays of ACR (``a``) and Baseline (``b``).

    Parameters
    ----------
    a30, b30
        Pellets at 30 min, shape (n,).
    a_early, b_early
        Cumulative pellets on EARLY_GRID_S, shape (n, len(EARLY_GRID_S)).

    Returns
    -------
    dict
        ``n``, ``baseline_30min``, ``acr_30min``, ``ratio_30min``, ``early_distance``,
        ``objective`` and ``ratio_<m>min`` at each of REPORT_TIMES_S.
    """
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


def bootstrap_figures(d: Mapping[str, np.ndarray], n_boot: int = 2000, seed: int = 0) -> dict[str, tuple[float, float]]:
    """Return 95% percentile intervals of the 30-minute ratio and the early distance.

    Replicates are resampled in pairs (replicate ``k`` of both policies shares a seed, so it is
    one unit); both figures are read from the same resample.

    Parameters
    ----------
    d
        The arrays of :func:`figures_from` by name (``a30``, ``b30``, ``a_early``, ``b_early``).
    n_boot
        Resamples.
    seed
        Seed of the resampling generator.

    Returns
    -------
    dict
        ``ratio_30min`` and ``early_distance`` -> (lo, hi).
    """
    rng = np.random.default_rng(seed)
    ratios, dists = np.empty(n_boot), np.empty(n_boot)
    for i, k in enumerate(resample_indices(rng, len(d["a30"]), n_boot)):
        mb = d["b30"][k].mean()
        ratios[i] = d["a30"][k].mean() / mb if mb > 0 else np.nan
        dists[i] = early_distance(d["a_early"][k].mean(axis=0), d["b_early"][k].mean(axis=0))
    return {"ratio_30min": percentile_interval(ratios), "early_distance": percentile_interval(dists)}
