"""The 95% intervals every study reads: t, Welch, Wilson and the bootstrap ratio. Arrays in, tuples out.

Each returns ``(estimate, lo, hi)``. A bound that cannot be computed (too few values, nothing
to resample) is NaN, never an exception, so a report row can say "not testable".

Functions
---------
t_interval             mean of a sample (or of paired differences) with its t interval
welch_interval         difference of the means of two independent samples, Welch-Satterthwaite t
wilson_interval        a share k / n with Wilson's score interval
resample_indices       the bootstrap's replicate indices, one row per draw
bootstrap_ratio_draws  bootstrap draws of mean(num) / mean(den), paired or independent
ratio_interval         mean(num) / mean(den) with a percentile bootstrap interval
percentile_interval    the central ``level`` percentiles of bootstrap draws (NaN draws ignored)
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

# The claims report's 95% normal quantile, to 7 digits (scipy: 1.959963984540054); kept so that
# the committed report's Wilson bounds regenerate bit for bit.
Z95 = 1.959964


def _finite(x: ArrayLike) -> np.ndarray:
    a = np.asarray(x, float)
    return a[np.isfinite(a)]


def t_interval(x: ArrayLike, level: float = 0.95, *, se_first: bool = False) -> tuple[float, float, float]:
    """Return (mean, lo, hi): the mean of ``x`` and its t interval at ``level``.

    ``mean -+ t((1 + level) / 2, n - 1) * sd / sqrt(n)`` with the sample sd (ddof 1). For paired
    samples pass the differences (the paired t interval). Non-finite values are dropped.

    Parameters
    ----------
    x
        The sample.
    level
        Coverage of the interval.
    se_first
        Round the standard error ``sd / sqrt(n)`` before multiplying by t: the claims report's
        order of operations, kept so that its committed numbers regenerate bit for bit (the two
        orders differ in the last bit only). Drop it when data/results/claims is next regenerated.

    Returns
    -------
    tuple of float
        (mean, lo, hi); the bounds are NaN with fewer than 2 values, all three with none.
    """
    d = _finite(x)
    n = len(d)
    if n == 0:
        return math.nan, math.nan, math.nan
    mean = d.mean()
    if n < 2:
        half = math.nan
    elif se_first:
        half = float(stats.t.ppf((1 + level) / 2, n - 1)) * float(d.std(ddof=1) / math.sqrt(n))
    else:
        half = stats.t.ppf((1 + level) / 2, n - 1) * d.std(ddof=1) / math.sqrt(n)
    return float(mean), float(mean - half), float(mean + half)


def welch_interval(a: ArrayLike, b: ArrayLike, level: float = 0.95) -> tuple[float, float, float]:
    """Return (diff, lo, hi): mean(a) - mean(b) with Welch's t interval (independent samples).

    The half-width is ``t((1 + level) / 2, dof) * sqrt(va + vb)`` with ``va = var(a) / n_a``
    (ddof 1) and the Welch-Satterthwaite ``dof = (va + vb)^2 / (va^2 / (n_a - 1) + vb^2 / (n_b - 1))``.
    Non-finite values are dropped.

    Parameters
    ----------
    a, b
        The two samples.
    level
        Coverage of the interval.

    Returns
    -------
    tuple of float
        (diff, lo, hi); with no spread in either sample the interval is the point (diff, diff,
        diff); with fewer than 2 values on either side the bounds are NaN.
    """
    x, y = _finite(a), _finite(b)
    if len(x) == 0 or len(y) == 0:
        return math.nan, math.nan, math.nan
    d = float(x.mean() - y.mean())
    if len(x) < 2 or len(y) < 2:
        return d, math.nan, math.nan
    va, vb = x.var(ddof=1) / len(x), y.var(ddof=1) / len(y)
    se = math.sqrt(va + vb)
    if se == 0:
        return d, d, d
    dof = (va + vb) ** 2 / (va**2 / (len(x) - 1) + vb**2 / (len(y) - 1))
    h = float(stats.t.ppf((1 + level) / 2, dof)) * se
    return d, d - h, d + h


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float, float]:
    """Return (k / n, lo, hi): a share with Wilson's score interval.

    Parameters
    ----------
    k
        Successes.
    n
        Trials.
    z
        The normal quantile of the level (default: 95%, to 7 digits).

    Returns
    -------
    tuple of float
        (share, lo, hi), the bounds clipped to [0, 1]; all NaN when ``n`` is 0.
    """
    if n == 0:
        return math.nan, math.nan, math.nan
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return p, max(0.0, mid - half), min(1.0, mid + half)


def resample_indices(rng: np.random.Generator, n: int, n_boot: int) -> np.ndarray:
    """Return an ``(n_boot, n)`` array of indices into ``n`` replicates, drawn with replacement.

    Row ``i`` is draw ``i``; it equals the ``i``-th of ``n_boot`` successive ``rng.integers(0, n, n)``.

    Parameters
    ----------
    rng
        The generator (advanced by the draws).
    n
        Replicates.
    n_boot
        Draws.
    """
    return rng.integers(0, n, (n_boot, n))


def bootstrap_ratio_draws(
    num: ArrayLike, den: ArrayLike, rng: np.random.Generator, n_boot: int = 2000, *, paired: bool = True
) -> np.ndarray:
    """Return ``n_boot`` bootstrap draws of mean(num) / mean(den); NaN where the draw's mean(den) <= 0.

    Parameters
    ----------
    num, den
        The samples.
    rng
        The generator (advanced by the draws).
    n_boot
        Draws.
    paired
        Resample the pairs (num[k], den[k]) together (they share a seed); otherwise each sample
        on its own, ``num`` first.
    """
    a, b = np.asarray(num, float), np.asarray(den, float)
    if paired:
        k = resample_indices(rng, len(a), n_boot)
        ma, mb = a[k].mean(axis=1), b[k].mean(axis=1)
    else:
        ma = a[resample_indices(rng, len(a), n_boot)].mean(axis=1)
        mb = b[resample_indices(rng, len(b), n_boot)].mean(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(mb > 0, ma / mb, np.nan)


def percentile_interval(draws: ArrayLike, level: float = 0.95) -> tuple[float, float]:
    """Return the ``(1 - level) / 2`` and ``(1 + level) / 2`` percentiles of ``draws``, NaN draws ignored.

    Parameters
    ----------
    draws
        Bootstrap draws.
    level
        Coverage of the interval.

    Returns
    -------
    tuple of float
        (lo, hi); NaN when no draw is finite.
    """
    d = np.asarray(draws, float)
    if not np.isfinite(d).any():
        return math.nan, math.nan
    q = 100 * level
    return float(np.nanpercentile(d, (100 - q) / 2)), float(np.nanpercentile(d, (100 + q) / 2))


def ratio_interval(
    num: ArrayLike,
    den: ArrayLike,
    rng: np.random.Generator,
    n_boot: int = 2000,
    *,
    paired: bool = True,
    level: float = 0.95,
) -> tuple[float, float, float]:
    """Return (ratio, lo, hi): mean(num) / mean(den) with a percentile bootstrap interval.

    Parameters
    ----------
    num, den
        The samples (paired: the same length, pair ``k`` sharing a seed).
    rng
        The generator (advanced by the draws).
    n_boot
        Draws.
    paired
        As in :func:`bootstrap_ratio_draws`.
    level
        Coverage of the interval.

    Returns
    -------
    tuple of float
        (ratio, lo, hi); the ratio is NaN when mean(den) <= 0, the bounds when no draw is finite.
    """
    a, b = np.asarray(num, float), np.asarray(den, float)
    mb = float(np.mean(b))
    r = float(np.mean(a)) / mb if mb > 0 else math.nan
    lo, hi = percentile_interval(bootstrap_ratio_draws(a, b, rng, n_boot, paired=paired), level)
    return r, lo, hi
