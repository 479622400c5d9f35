"""acr_des.analysis.intervals against outside references (scipy, statsmodels) and by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps
from statsmodels.stats.proportion import proportion_confint
from statsmodels.stats.weightstats import CompareMeans, DescrStatsW

from acr_des.analysis import intervals as iv


@pytest.mark.parametrize(("seed", "n"), [(0, 2), (1, 7), (2, 40), (3, 300)])
@pytest.mark.parametrize("level", [0.9, 0.95, 0.99])
def test_t_interval_matches_scipy(seed: int, n: int, level: float) -> None:
    x = np.random.default_rng(seed).normal(3.0, 2.0, n)
    want = sps.t.interval(level, n - 1, loc=x.mean(), scale=sps.sem(x))
    for se_first in (False, True):
        m, lo, hi = iv.t_interval(x, level, se_first=se_first)
        assert m == pytest.approx(x.mean(), rel=1e-14)
        assert (lo, hi) == pytest.approx(want, rel=1e-12)


def test_t_interval_edges_and_the_two_orders_differ_in_the_last_bit_only() -> None:
    assert all(math.isnan(v) for v in iv.t_interval([]))
    m, lo, hi = iv.t_interval([4.0])
    assert m == 4.0 and math.isnan(lo) and math.isnan(hi)
    assert iv.t_interval([1.0, np.nan, 3.0, np.inf]) == iv.t_interval([1.0, 3.0])  # non-finite dropped
    assert iv.t_interval([2.0, 2.0, 2.0]) == (2.0, 2.0, 2.0)  # no spread: the point
    rng = np.random.default_rng(9)
    for _ in range(200):
        x = rng.poisson(4, int(rng.integers(3, 60))) - rng.poisson(4)
        a, b = iv.t_interval(x), iv.t_interval(x, se_first=True)
        assert a[0] == b[0]
        np.testing.assert_allclose(a[1:], b[1:], rtol=4e-16 * 8, atol=1e-14)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_welch_interval_matches_statsmodels(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b = rng.normal(5.0, 1.0, 12), rng.normal(4.0, 3.0, 30)
    d, lo, hi = iv.welch_interval(a, b)
    want = CompareMeans(DescrStatsW(a), DescrStatsW(b)).tconfint_diff(alpha=0.05, usevar="unequal")
    assert d == pytest.approx(a.mean() - b.mean(), rel=1e-14)
    assert (lo, hi) == pytest.approx(want, rel=1e-12)
    ci = sps.ttest_ind(a, b, equal_var=False).confidence_interval(0.99)
    assert iv.welch_interval(a, b, 0.99)[1:] == pytest.approx((ci.low, ci.high), rel=1e-12)


def test_welch_interval_edges() -> None:
    assert iv.welch_interval([3.0, 3.0], [1.0, 1.0, 1.0]) == (2.0, 2.0, 2.0)  # no spread anywhere
    d, lo, hi = iv.welch_interval([3.0], [1.0, 2.0])
    assert d == 1.5 and math.isnan(lo) and math.isnan(hi)
    assert all(math.isnan(v) for v in iv.welch_interval([], [1.0, 2.0]))


@pytest.mark.parametrize(("k", "n"), [(0, 10), (3, 10), (10, 10), (37, 100), (1, 3)])
def test_wilson_interval_matches_statsmodels(k: int, n: int) -> None:
    lo_ref, hi_ref = proportion_confint(k, n, alpha=0.05, method="wilson")
    p, lo, hi = iv.wilson_interval(k, n, z=sps.norm.ppf(0.975))
    assert p == k / n and (lo, hi) == pytest.approx((lo_ref, hi_ref), rel=1e-12, abs=1e-15)
    # the default z is the 95% quantile to 7 digits: within 1e-7 of the exact bounds
    assert iv.wilson_interval(k, n)[1:] == pytest.approx((lo_ref, hi_ref), abs=1e-7)
    assert all(math.isnan(v) for v in iv.wilson_interval(0, 0))


def test_wilson_upper_bound_for_none_of_ten() -> None:
    p, lo, hi = iv.wilson_interval(0, 10)
    assert p == 0 and lo == 0 and math.isclose(hi, 0.27753, abs_tol=1e-5)  # k = 0: z^2 / (n + z^2) = 3.8415 / 13.8415


def test_resample_indices_are_successive_draws() -> None:
    a, b = np.random.default_rng(4), np.random.default_rng(4)
    k = iv.resample_indices(a, 9, 50)
    assert k.shape == (50, 9)
    np.testing.assert_array_equal(k, np.stack([b.integers(0, 9, 9) for _ in range(50)]))


def test_bootstrap_ratio_draws_by_hand() -> None:
    num, den = np.array([4.0, 6.0, 8.0, 2.0]), np.array([2.0, 0.0, 4.0, 1.0])
    draws = iv.bootstrap_ratio_draws(num, den, np.random.default_rng(1), 300)
    k = np.random.default_rng(1).integers(0, 4, (300, 4))
    md = den[k].mean(axis=1)
    want = np.where(md > 0, num[k].mean(axis=1) / np.where(md > 0, md, 1.0), np.nan)
    np.testing.assert_array_equal(draws, want)
    # independent: num resampled first, then den, each with its own indices
    ind = iv.bootstrap_ratio_draws(num, den[:3], np.random.default_rng(2), 100, paired=False)
    rng = np.random.default_rng(2)
    mn = num[rng.integers(0, 4, (100, 4))].mean(axis=1)
    md = den[:3][rng.integers(0, 3, (100, 3))].mean(axis=1)
    np.testing.assert_array_equal(ind, np.where(md > 0, mn / np.where(md > 0, md, 1.0), np.nan))


def test_percentile_interval_and_ratio_interval() -> None:
    draws = np.r_[np.arange(1.0, 101.0), np.nan]
    assert iv.percentile_interval(draws) == tuple(np.percentile(np.arange(1.0, 101.0), [2.5, 97.5]))
    assert all(math.isnan(v) for v in iv.percentile_interval([np.nan, np.nan]))
    assert iv.ratio_interval(np.full(5, 4.0), np.full(5, 2.0), np.random.default_rng(0)) == (2.0, 2.0, 2.0)
    r, lo, hi = iv.ratio_interval(np.ones(4), np.zeros(4), np.random.default_rng(0))
    assert math.isnan(r) and math.isnan(lo) and math.isnan(hi)
    # a known ratio inside a wide interval of a noisy pair of samples
    rng = np.random.default_rng(5)
    b = rng.poisson(10, 400).astype(float)
    r, lo, hi = iv.ratio_interval(2 * b + rng.normal(0, 1, 400), b, np.random.default_rng(6))
    assert lo < 2.0 < hi and hi - lo < 0.05
