"""acr_des.analysis.stats against outside references (scipy, hand-computed sums of squares, textbook power)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from acr_des import load_scenario, run_replicate
from acr_des.analysis import stats as st


def _groups(df: pd.DataFrame, dv: str, by: str) -> list[np.ndarray]:
    return [g[dv].to_numpy(float) for _, g in df.groupby(by)]


@pytest.fixture(scope="module")
def sim_bins() -> pd.DataFrame:
    """Pellets per paper bin of 3 trials per policy of the paper scenario (the paper's design)."""
    base = load_scenario("paper")
    deps, keys = [], []
    for method in ("baseline", "acr"):
        for trial in range(3):
            res = run_replicate(base.with_overrides({"policy": method}), 100 + trial)
            deps.append(res.deposits.assign(policy=method, trial=trial))
            keys.append({"policy": method, "trial": trial})
    return st.pellets_per_bin(pd.concat(deps), pd.DataFrame(keys), st.PAPER_BIN_S, base.duration_s)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_way_anova_matches_scipy_on_random_data(seed: int) -> None:
    rng = np.random.default_rng(seed)
    df = pd.DataFrame({"g": np.repeat(["a", "b", "c", "d"], [5, 7, 6, 9])})
    df["y"] = rng.normal(size=len(df)) + df.g.map({"a": 0, "b": 0.5, "c": 0, "d": 1})
    got = st.one_way_anova(df, "y", "g").iloc[0]
    ref = sps.f_oneway(*_groups(df, "y", "g"))
    assert got.F == pytest.approx(ref.statistic, rel=1e-10)
    assert got.p == pytest.approx(ref.pvalue, rel=1e-10)
    assert (got.ddof1, got.ddof2, got.k, got.n) == (3, len(df) - 4, 4, len(df))


def test_paper_anova_matches_scipy_on_simulated_bins(sim_bins: pd.DataFrame) -> None:
    for method, g in sim_bins.groupby("policy"):
        got = st.one_way_anova(g, "pellets", "trial").iloc[0]
        assert (got.ddof1, got.ddof2) == (2, 27), "3-minute bins give the paper's F(2, 27)"
        ref = sps.f_oneway(*_groups(g, "pellets", "trial"))
        if math.isnan(got.F):  # every trial constant: scipy warns and returns nan too
            assert np.isnan(ref.statistic)
        else:
            assert got.F == pytest.approx(ref.statistic, rel=1e-9), method
            assert got.p == pytest.approx(ref.pvalue, rel=1e-9), method
        vals = g.sort_values(["trial", "bin"]).pellets.to_numpy().reshape(1, 3, 10)
        assert st.f_oneway_p(vals)[0] == pytest.approx(ref.pvalue, rel=1e-9, nan_ok=True)


def test_vectorised_f_oneway_matches_scipy() -> None:
    rng = np.random.default_rng(3)
    vals = rng.poisson(1.5, size=(50, 3, 10)).astype(float)
    want = [sps.f_oneway(*v).pvalue for v in vals]
    np.testing.assert_allclose(st.f_oneway_p(vals), want, rtol=1e-9)
    vals[0] = 2.0  # no variance at all: undefined, not 0 or 1
    assert np.isnan(st.f_oneway_p(vals)[0])


def test_icc_and_effect_size_by_hand() -> None:
    # groups (1, 3), (4, 6), (8, 10): means 2, 5, 9, grand mean 16/3
    # SS_between = 2 * (100 + 1 + 121) / 9 = 148/3 on 2 df -> MS_b = 74/3; SS_within = 6 on 3 df -> MS_w = 2
    df = pd.DataFrame({"t": [0, 0, 1, 1, 2, 2], "y": [1.0, 3.0, 4.0, 6.0, 8.0, 10.0]})
    r = st.one_way_anova(df, "y", "t").iloc[0]
    assert (r.ss_between, r.ss_within) == pytest.approx((148 / 3, 6.0), rel=1e-12)
    assert r.F == pytest.approx(37 / 3, rel=1e-12)
    assert r.np2 == pytest.approx((148 / 3) / (148 / 3 + 6), rel=1e-12)
    # ICC(1) = (MS_b - MS_w) / (MS_b + (n0 - 1) MS_w) with n0 = 2: (68/3) / (80/3)
    assert r.icc1 == pytest.approx(0.85, rel=1e-12)


def test_pellets_per_bin_counts_every_deposit_and_empty_trials() -> None:
    deposits = pd.DataFrame(
        {
            "policy": ["a", "a", "a", "b"],
            "trial": [0, 0, 0, 0],
            "time_s": [0.0, 179.9, 1800.0, 500.0],
            "pellets": [1, 2, 1, 3],
        }
    )
    keys = pd.DataFrame({"policy": ["a", "b", "b"], "trial": [0, 0, 1]})
    out = st.pellets_per_bin(deposits, keys, 180.0, 1800.0)
    assert len(out) == 3 * 10
    assert out.pellets.sum() == deposits.pellets.sum()
    a = out[out.policy == "a"].set_index("bin").pellets
    assert a[0] == 3 and a[9] == 1, "t = duration belongs to the last bin"
    assert out[(out.policy == "b") & (out.trial == 1)].pellets.sum() == 0
    assert out[(out.policy == "b") & (out.trial == 0)].set_index("bin").pellets[2] == 3
    with pytest.raises(ValueError, match="whole bins"):
        st.pellets_per_bin(deposits, keys, 700.0, 1800.0)
    with pytest.raises(ValueError, match="missing column"):
        st.pellets_per_bin(deposits.drop(columns="pellets"), keys, 180.0, 1800.0)


def test_cumulative_pellets_is_a_sampled_step_function() -> None:
    deposits = pd.DataFrame({"policy": "a", "trial": [0, 0, 0], "time_s": [10.0, 20.0, 20.0], "pellets": [1, 1, 2]})
    keys = pd.DataFrame({"policy": ["a", "a"], "trial": [0, 1]})
    out = st.cumulative_pellets(deposits, keys, [0.0, 10.0, 15.0, 20.0, 30.0])
    assert out[out.trial == 0].pellets.tolist() == [0, 1, 1, 4, 4]
    assert out[out.trial == 1].pellets.tolist() == [0] * 5
    assert list(out.columns) == ["policy", "trial", "time_s", "pellets"]


def test_welch_matches_scipy_and_effect_sizes() -> None:
    rng = np.random.default_rng(5)
    df = pd.DataFrame({"m": ["a"] * 8 + ["b"] * 13, "y": np.r_[rng.normal(0, 1, 8), rng.normal(1, 3, 13)]})
    got = st.welch_ttest(df, "y", "m", "a", "b").iloc[0]
    xa, xb = df.y[df.m == "a"], df.y[df.m == "b"]
    ref = sps.ttest_ind(xb, xa, equal_var=False)
    assert got["T"] == pytest.approx(ref.statistic, rel=1e-10)
    assert got.p == pytest.approx(ref.pvalue, rel=1e-10)
    assert got.dof == pytest.approx(ref.df, rel=1e-10)
    pooled = math.sqrt((7 * xa.var() + 12 * xb.var()) / 19)
    assert got.cohen_d == pytest.approx((xb.mean() - xa.mean()) / pooled, rel=1e-10)
    assert got.hedges_g == pytest.approx(got.cohen_d * (1 - 3 / (4 * 21 - 9)), rel=1e-12)


def test_cohen_d_and_hedges_g_exact() -> None:
    # a = 1..4 (mean 2.5, var 5/3), b = 3, 5, 7, 9 (mean 6, var 20/3): pooled var 25/6, so
    # d = 3.5 / (5 / sqrt 6) = 0.7 sqrt 6 and g = d (1 - 3 / (4 * 8 - 9)) = 14 sqrt 6 / 23
    df = pd.DataFrame({"m": ["a"] * 4 + ["b"] * 4, "y": [1.0, 2, 3, 4, 3, 5, 7, 9]})
    got = st.welch_ttest(df, "y", "m", "a", "b").iloc[0]
    assert got.cohen_d == pytest.approx(0.7 * math.sqrt(6), rel=1e-12)
    assert got.hedges_g == pytest.approx(14 * math.sqrt(6) / 23, rel=1e-12)
    # Welch by hand: se^2 = 5/12 + 20/12 = 25/12, T = 3.5 / sqrt(25/12); df = (25/12)^2 / ((5/12)^2 + (20/12)^2) / 3
    assert got["T"] == pytest.approx(3.5 / math.sqrt(25 / 12), rel=1e-12)
    assert got.dof == pytest.approx(3 * 625 / 425, rel=1e-12)


def test_two_way_anova_balanced_sums_of_squares() -> None:
    rng = np.random.default_rng(6)
    a, b, n = 2, 4, 5
    df = pd.DataFrame([(i, j) for i in range(a) for j in range(b) for _ in range(n)], columns=["A", "B"])
    df["y"] = rng.normal(size=len(df)) + 0.8 * df.A + 0.3 * df.B
    out = st.two_way_anova(df, "y", "A", "B").set_index("source")
    grand = df.y.mean()
    ss_a = b * n * ((df.groupby("A").y.mean() - grand) ** 2).sum()
    ss_b = a * n * ((df.groupby("B").y.mean() - grand) ** 2).sum()
    cell = df.groupby(["A", "B"]).y.transform("mean")
    ss_res = ((df.y - cell) ** 2).sum()
    ss_ab = ((cell - grand) ** 2).sum() - ss_a - ss_b
    assert out.loc["A", "ss"] == pytest.approx(ss_a)
    assert out.loc["B", "ss"] == pytest.approx(ss_b)
    assert out.loc["A:B", "ss"] == pytest.approx(ss_ab)
    assert out.loc["Residual", "ss"] == pytest.approx(ss_res)
    df_res = a * b * (n - 1)
    assert out.loc["A", "F"] == pytest.approx(ss_a / (ss_res / df_res))
    assert out.loc["A", "p"] == pytest.approx(sps.f.sf(out.loc["A", "F"], 1, df_res))
    assert out.ddof.tolist() == [1, 3, 3, df_res]


def test_bootstrap_ratio_exact_percentiles() -> None:
    # numerator (0, 3, 9) over a constant 3: a resampled mean is 0 or 9 with probability 1/27
    # each (3.7% > 2.5%), so the percentile bounds are exactly 0 / 3 and 9 / 3
    df = pd.DataFrame({"m": ["x"] * 3 + ["y"] * 2, "v": [0.0, 3.0, 9.0, 3.0, 3.0]})
    one = st.bootstrap_ratio(df, "v", "m", "x", "y", n_boot=4000, seed=1).iloc[0]
    assert (one.ratio, one.ci_low, one.ci_high, one.n_boot) == (4 / 3, 0.0, 3.0, 4000)
    assert (one.n_num, one.n_den) == (3, 2)
    # the denominator is resampled too: (1, 3) gives means 1, 2, 3 with probability 1/4, 1/2, 1/4
    den = pd.DataFrame({"m": ["x", "x", "y", "y"], "v": [6.0, 6.0, 1.0, 3.0]})
    two = st.bootstrap_ratio(den, "v", "m", "x", "y", n_boot=4000, seed=2).iloc[0]
    assert (two.ratio, two.ci_low, two.ci_high) == (3.0, 2.0, 6.0)
    assert one.equals(st.bootstrap_ratio(df, "v", "m", "x", "y", n_boot=4000, seed=1).iloc[0])
    flat = pd.DataFrame({"m": ["x", "x", "y", "y"], "v": [6, 6, 3, 3]})
    f = st.bootstrap_ratio(flat, "v", "m", "x", "y", n_boot=200).iloc[0]
    assert (f.ratio, f.ci_low, f.ci_high) == (2.0, 2.0, 2.0)


def test_power_matches_textbook() -> None:
    # Cohen (1988): d = 0.5, two-sided alpha 0.05 needs 64 per group for power 0.8
    out = st.power_table(0.5, powers=(0.8, 0.95))
    assert out.n_needed.tolist() == [64, 105]
    assert st.achieved_power(0.5, 64) == pytest.approx(0.80, abs=0.01)
    assert st.power_table(-0.5).n_needed.tolist() == st.power_table(0.5).n_needed.tolist()
    with pytest.raises(ValueError):
        st.power_table(0.0)


def test_power_of_a_huge_effect_needs_the_minimum_and_warns_nothing() -> None:
    # the paper's three trials give d = 7: 2 per group already reach power 0.8 (statsmodels' solver,
    # asked anyway, printed a ConvergenceWarning and returned NaN)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = st.power_table(7.0, powers=(0.8, 0.95))
    assert not caught, [str(w.message) for w in caught]
    assert out.n_needed.tolist() == [2, 3]
    assert math.isnan(out.n_per_group.iloc[0]) and out.n_per_group.iloc[1] == pytest.approx(2.089, abs=1e-3)
    assert st.achieved_power(7.0, 2) >= 0.8


def test_p_draws_uniform_under_a_true_null() -> None:
    # many more trials than draws x 3, so draws rarely share a trial and are nearly independent
    # (draws from a small pool share trials and scatter more than independent p-values)
    rng = np.random.default_rng(7)
    df = pd.DataFrame({"trial": np.repeat(np.arange(4000), 10), "bin": np.tile(np.arange(10), 4000)})
    df["y"] = rng.normal(size=len(df))
    draws = st.anova_p_draws(df, "y", "trial", n_draws=500, seed=2)
    assert len(draws) == 500 and draws.trials.str.count(",").eq(2).all()
    assert draws.equals(st.anova_p_draws(df, "y", "trial", n_draws=500, seed=2))
    u = st.uniformity(draws.p).iloc[0]
    assert abs(u.frac_below_alpha - 0.05) < 4 * math.sqrt(0.05 * 0.95 / 500)
    assert abs(u.mean_p - 0.5) < 4 * math.sqrt(1 / 12 / 500)
    assert u.ks_p > 0.001


def test_p_draws_detect_a_trial_effect_and_shuffling_removes_it() -> None:
    rng = np.random.default_rng(8)
    df = pd.DataFrame({"trial": np.repeat(np.arange(2000), 10), "bin": np.tile(np.arange(10), 2000)})
    df["y"] = rng.normal(size=len(df)) + rng.normal(size=2000)[df.trial]
    real = st.uniformity(st.anova_p_draws(df, "y", "trial", n_draws=400).p).iloc[0]
    assert real.frac_below_alpha > 0.5
    null = st.shuffle_trials(df, "y", "trial", "bin", seed=1)
    pd.testing.assert_series_equal(
        null.groupby("bin").y.apply(sorted), df.groupby("bin").y.apply(sorted), check_names=False
    )
    shuffled = st.uniformity(st.anova_p_draws(null, "y", "trial", n_draws=400).p).iloc[0]
    assert abs(shuffled.frac_below_alpha - 0.05) < 4 * math.sqrt(0.05 * 0.95 / 400)
