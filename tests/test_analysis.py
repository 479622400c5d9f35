"""acr_des.analysis against outside references: scipy's paired t-test and t quantiles, and hand tables."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from acr_des.analysis import (
    fieller_interval,
    gains_over_baseline,
    group_means,
    mean_ci,
    paired_gain,
    paired_ratio,
    peaks,
    tornado_table,
)


def _paired_frame(seed: int = 0, reps: int = 8) -> pd.DataFrame:
    """Two configurations x ``reps`` replicates x three policies; the policies share each replicate's noise."""
    rng = np.random.default_rng(seed)
    rows = []
    for cfg, shift in (("a", 0.0), ("b", 3.0)):
        for rep in range(reps):
            shared = rng.normal(10.0, 3.0)
            for pol, gain in (("baseline", 0.0), ("acr", 1.0 + shift), ("acr_share", -0.5)):
                rows.append({"cfg": cfg, "rep": rep, "policy": pol, "y": shared + gain + rng.normal(0, 0.5)})
    return pd.DataFrame(rows)


def test_paired_gain_by_hand() -> None:
    df = pd.DataFrame(
        {"g": "x", "rep": [0, 1, 2] * 2, "policy": ["baseline"] * 3 + ["acr"] * 3, "v": [10, 12, 14, 12, 15, 16]}
    )
    r = paired_gain(df, ["g"], policy="acr", value="v").iloc[0]
    # differences 2, 3, 2: mean 7/3, sd sqrt(1/3), so the half-width is t(0.975, 2) * sqrt(1/3) / sqrt(3) = t / 3
    half = 4.302652729749464 / 3
    assert r["diff"] == pytest.approx(7 / 3, rel=1e-12)
    assert (r.diff_lo, r.diff_hi) == pytest.approx((7 / 3 - half, 7 / 3 + half), rel=1e-12)
    assert (r.mean_ref, r.mean_policy, r.ratio, r.n) == (12.0, 43 / 3, (43 / 3) / 12.0, 3)
    assert r.verdict == "helps"
    assert list(r.index) == [
        "g", "policy", "mean_ref", "mean_policy", "ratio", "diff", "diff_lo", "diff_hi", "n", "p_value", "verdict",
    ]  # fmt: skip


def test_paired_gain_matches_scipy_paired_t() -> None:
    df = _paired_frame()
    out = paired_gain(df, ["cfg"], policy="acr", value="y").set_index("cfg")
    for cfg, g in df.groupby("cfg"):
        ref = g[g.policy == "baseline"].sort_values("rep").y.to_numpy()
        pol = g[g.policy == "acr"].sort_values("rep").y.to_numpy()
        t = sps.ttest_rel(pol, ref)
        lo, hi = t.confidence_interval(0.95)
        assert out.loc[cfg, "p_value"] == pytest.approx(t.pvalue, rel=1e-10)
        assert (out.loc[cfg, "diff_lo"], out.loc[cfg, "diff_hi"]) == pytest.approx((lo, hi), rel=1e-10)
    # unpaired would be far wider: the shared noise (sd 3) cancels in the pairs (sd 0.5 * sqrt 2)
    assert (out.diff_hi - out.diff_lo).max() < 1.5
    assert out.verdict.tolist() == ["helps", "helps"]


def test_paired_gain_pairs_by_replicate_not_by_row_order() -> None:
    df = _paired_frame()
    shuffled = df.sample(frac=1.0, random_state=3)
    pd.testing.assert_frame_equal(
        paired_gain(df, ["cfg"], policy="acr", value="y"), paired_gain(shuffled, ["cfg"], policy="acr", value="y")
    )
    with pytest.raises(ValueError, match="more than one row"):
        paired_gain(pd.concat([df, df]), ["cfg"], policy="acr", value="y")
    with pytest.raises(ValueError, match="missing column"):
        paired_gain(df.drop(columns="rep"), ["cfg"], policy="acr", value="y")


def test_gains_over_baseline_stacks_every_other_policy() -> None:
    df = _paired_frame()
    out = gains_over_baseline(df, ["cfg"], ["baseline", "acr", "acr_share"], value="y")
    assert out.policy.tolist() == ["acr", "acr", "acr_share", "acr_share"]
    want = paired_gain(df, ["cfg"], policy="acr_share", value="y")
    pd.testing.assert_frame_equal(out.iloc[2:].reset_index(drop=True), want)
    assert gains_over_baseline(df, ["cfg"], ["baseline"]).empty


def test_fieller_bounds_are_where_the_paired_t_test_sits_at_alpha() -> None:
    df = _paired_frame(seed=1, reps=10)
    out = paired_ratio(df, ["cfg"], policy="acr", value="y").set_index("cfg")
    for cfg, g in df.groupby("cfg"):
        ref = g[g.policy == "baseline"].sort_values("rep").y.to_numpy()
        pol = g[g.policy == "acr"].sort_values("rep").y.to_numpy()
        r = out.loc[cfg]
        assert r.ratio == pytest.approx(pol.mean() / ref.mean(), rel=1e-12)
        # Fieller's set: ratios R that a paired t-test of pol - R * ref does not reject at 5%
        for bound in (r.ci_low, r.ci_high):
            assert sps.ttest_1samp(pol - bound * ref, 0.0).pvalue == pytest.approx(0.05, rel=1e-8)
        inside = (r.ci_low + r.ci_high) / 2
        assert sps.ttest_1samp(pol - inside * ref, 0.0).pvalue > 0.05
        assert r.ci_low < r.ratio < r.ci_high and r.n == 10 and r.ci == 0.95


def test_fieller_edge_cases() -> None:
    assert fieller_interval(np.array([2.0, 2.0, 2.0]), np.array([3.0, 3.0, 3.0])) == (1.5, 1.5)  # no spread
    assert all(map(math.isnan, fieller_interval(np.array([-5.0, 0.0, 6.0]), np.array([1.0, 2.0, 3.0]))))
    assert all(map(math.isnan, fieller_interval(np.array([1.0]), np.array([2.0]))))
    # by hand: ref mean 12, var 2.5; pol mean 15.2, var 5.7; covariance 3.75; the quadratic's roots
    ref, pol = np.array([10.0, 11.0, 12.0, 13.0, 14.0]), np.array([12.0, 14.0, 15.0, 17.0, 18.0])
    q2 = sps.t.ppf(0.975, 4) ** 2 / 5
    a, b, c = 12.0**2 - q2 * 2.5, 12.0 * 15.2 - q2 * 3.75, 15.2**2 - q2 * 5.7
    root = math.sqrt(b * b - a * c)
    assert fieller_interval(ref, pol) == pytest.approx(((b - root) / a, (b + root) / a), rel=1e-12)


def test_mean_ci_matches_scipy_t_interval() -> None:
    df = _paired_frame()
    out = mean_ci(df, ["cfg", "policy"], "y", sort=True)
    assert list(out.columns) == ["cfg", "policy", "mean", "sd", "n", "ci"]
    for r in out.itertuples():
        x = df[(df.cfg == r.cfg) & (df.policy == r.policy)].y
        lo, hi = sps.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=sps.sem(x))
        assert (r.mean - r.ci, r.mean + r.ci) == pytest.approx((lo, hi), rel=1e-12)
    one = mean_ci(pd.DataFrame({"g": [1], "y": [3.0]}), ["g"], "y").iloc[0]
    assert one["mean"] == 3.0 and math.isnan(one.sd) and math.isnan(one.ci)


def test_group_means_counts_errors_and_matches_mean_ci() -> None:
    df = _paired_frame().assign(status="ok", z=lambda d: 2 * d.y)
    df.loc[df.index[:3], "status"] = "error"  # cfg a, rep 0: all three policies
    out = group_means(df, ["cfg", "policy"], ["y", "z"])
    assert list(out.columns[:4]) == ["cfg", "policy", "n", "errors"]
    assert out.n.tolist() == [7, 7, 7, 8, 8, 8] and out.errors.tolist() == [1, 1, 1, 0, 0, 0]
    ref = mean_ci(df[df.status == "ok"], ["cfg", "policy"], "y", sort=True)
    np.testing.assert_allclose(out.y_mean, ref["mean"], rtol=1e-12)
    np.testing.assert_allclose(out.y_ci, ref.ci, rtol=1e-12)
    np.testing.assert_allclose(out.z_sd, 2 * ref.sd, rtol=1e-12)


def test_tornado_table_by_hand() -> None:
    oat = pd.DataFrame(
        {
            "parameter": ["p"] * 3 + ["q"] * 2,
            "level": [0.5, 0.1, 0.9, 2.0, 1.0],
            "default": [0.5] * 3 + [1.0] * 2,
            "mean": [10.0, 12.0, 9.0, 10.5, 10.0],
            "ci": [1.0, 2.0, 3.0, 0.5, 0.7],
        }
    )
    out = tornado_table(oat)
    want = pd.DataFrame(
        {
            "parameter": ["p", "q"],
            "low_level": [0.1, 1.0],
            "low": [12.0, 10.0],
            "high_level": [0.9, 2.0],
            "high": [9.0, 10.5],
            "at_default": [10.0, 10.0],
            "min": [9.0, 10.0],
            "max": [12.0, 10.5],
            "span": [3.0, 0.5],
            "ci_typical": [2.0, 0.6],
            "low_ci": [2.0, 0.7],
            "high_ci": [3.0, 0.5],
            "at_default_ci": [1.0, 0.7],
        }
    )
    pd.testing.assert_frame_equal(out, want)


def test_peaks_by_hand() -> None:
    means = pd.DataFrame(
        {
            "policy": ["acr"] * 4 + ["baseline"] * 3,
            "fault": "faulty robot",
            "n_robots": [2, 3, 4, 5, 2, 3, 4],
            "mean": [10.0, 14.0, 13.0, 8.0, 5.0, 6.0, 6.5],
            "ci": [1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0],
        }
    )
    out = peaks(means)
    # acr: best at 3; 3 -> 4 overlaps ([13, 15] vs [12, 14]); 4 -> 5 is apart ([7, 9] below [12, 14])
    assert out.to_dict("records") == [
        {"policy": "acr", "fault": "faulty robot", "best_n": 3, "best_mean": 14.0, "first_clear_drop_at": 5},
        {"policy": "baseline", "fault": "faulty robot", "best_n": 4, "best_mean": 6.5, "first_clear_drop_at": "none"},
    ]


def _sobol_runs(noise_sd: float, reps: int = 4, n: int = 256, seed: int = 2) -> pd.DataFrame:
    """Y = a + b / 2 + noise on [0, 1]^3 in SALib's Saltelli order: S_a = 0.8, S_b = 0.2, S_c = 0 (both orders)."""
    from SALib.sample import sobol as sobol_sample

    problem = {"num_vars": 3, "names": ["a", "b", "c"], "bounds": [[0.0, 1.0]] * 3}
    x = sobol_sample.sample(problem, n, calc_second_order=False, seed=1)
    rng = np.random.default_rng(seed)
    m = np.repeat(x[:, 0] + 0.5 * x[:, 1], reps)
    return pd.DataFrame({"point": np.repeat(np.arange(len(x)), reps), "value": m + rng.normal(0, noise_sd, len(m))})


def test_sobol_of_a_known_model_and_of_its_noisy_version() -> None:
    from acr_des.analysis import sobol_stochastic

    exact, share = sobol_stochastic(_sobol_runs(1e-6), ["a", "b", "c"], n_boot=200)
    got = exact.set_index("parameter")
    assert share < 1e-6
    np.testing.assert_allclose(got.loc[["a", "b", "c"], "S1"], [0.8, 0.2, 0.0], atol=0.03)
    np.testing.assert_allclose(got.loc[["a", "b", "c"], "ST"], [0.8, 0.2, 0.0], atol=0.03)
    # noise as large as the signal: without its correction every total index would be inflated by
    # the noise's share; with it, the true values stay inside the intervals, which stay inside [0, 1]
    noisy, share = sobol_stochastic(_sobol_runs(0.3), ["a", "b", "c"], n_boot=300)
    assert 0.1 < share < 0.5
    for r in noisy.itertuples():
        true = {"a": 0.8, "b": 0.2, "c": 0.0}[r.parameter]
        assert 0.0 <= r.S1_lo <= r.S1 <= r.S1_hi <= 1.0 and 0.0 <= r.ST_lo <= r.ST <= r.ST_hi <= 1.0
        assert r.ST_lo - 0.02 <= true <= r.ST_hi + 0.02, r
    assert noisy.set_index("parameter").ST_raw["c"] < 0.1, "the noise taken out of the total order"
    with pytest.raises(ValueError, match="2 replicates"):
        sobol_stochastic(_sobol_runs(0.3, reps=1), ["a", "b", "c"])
