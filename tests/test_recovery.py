"""Recovery time on hand-made deposit series, survival statistics, and the map-sharing rule."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from acr_des.analysis.recovery import kaplan_meier, logrank, moving_rate, recovery_times
from acr_des.core.contact_map import ContactMap, share_maps
from acr_des.params import ContactMapParams


def _deposits(times, pellets=None, run=0):
    pellets = [1] * len(times) if pellets is None else pellets
    return pd.DataFrame({"run": run, "time_s": np.asarray(times, float), "pellets": pellets})


PRE = list(range(60, 601, 60))  # one pellet a minute up to the failure at 600 s: 5 in (300, 600]


def _one(post, *, t_f=600.0, end=1800.0, pre=PRE, **kw):
    dep = _deposits(pre + post)
    fail = pd.DataFrame({"run": [0], "failure_s": [t_f], "end_s": [end]})
    return recovery_times(dep, fail, window_s=300.0, pre_window_s=300.0, fraction=0.8, **kw).iloc[0]


def test_recovery_at_known_time():
    # needs 0.8 * 5 = 4 pellets in a 300 s window; (780, 1080] is the first to hold 900..1080
    r = _one([900.0, 960.0, 1020.0, 1080.0])
    assert r.defined and r.recovered
    assert r.recovery_s == pytest.approx(180.0)
    assert r.pre_rate_min == pytest.approx(1.0)
    assert r.target == pytest.approx(4.0)


def test_no_loss_is_zero_recovery_time():
    r = _one([650.0, 700.0, 750.0, 800.0, 850.0])
    assert r.recovered and r.recovery_s == 0.0


def test_censored_at_last_observable_window():
    r = _one([900.0, 960.0, 1500.0])
    assert r.defined and not r.recovered
    assert r.recovery_s == pytest.approx(1800.0 - 300.0 - 600.0)


def test_window_is_half_open_on_the_left():
    # windows are (s, s + w]: (660, 960] holds 3, (840, 1140] holds 900, 960, 1140 but not 840
    # itself, so 4 in one window never happens and the run is censored (a closed window
    # [840, 1140] would have recovered at 240 s)
    r = _one([840.0, 900.0, 960.0, 1140.0])
    assert r.defined and not r.recovered
    assert r.recovery_s == pytest.approx(1800.0 - 300.0 - 600.0)


def test_pellet_weights_count():
    dep = _deposits(PRE + [1000.0], pellets=[1] * len(PRE) + [4])
    fail = pd.DataFrame({"run": [0], "failure_s": [600.0], "end_s": [1800.0]})
    r = recovery_times(dep, fail, window_s=300.0, pre_window_s=300.0, fraction=0.8).iloc[0]
    assert r.recovered and r.recovery_s == pytest.approx(100.0)


def test_undefined_cases_and_extra_columns_carried():
    dep = pd.concat([_deposits([100.0, 200.0], run=0), _deposits(PRE, run=2)])
    fail = pd.DataFrame(
        {
            "run": [0, 1, 2],
            "failure_s": [600.0, math.nan, 1700.0],  # nothing in (300, 600]; no failure; too late
            "end_s": [1800.0] * 3,
            "policy": ["acr", "acr", "baseline"],
        }
    )
    r = recovery_times(dep, fail)
    assert not r.defined.any()
    assert r.policy.tolist() == ["acr", "acr", "baseline"]


def test_fraction_one_needs_the_full_level():
    # back to 5 a window only once 900..1140 are all in: (840, 1140]
    dep = _deposits(PRE + [900.0, 960.0, 1020.0, 1080.0, 1140.0])
    fail = pd.DataFrame({"run": [0], "failure_s": [600.0], "end_s": [1800.0]})
    r = recovery_times(dep, fail, window_s=300.0, pre_window_s=300.0, fraction=1.0).iloc[0]
    assert r.recovery_s == pytest.approx(240.0)


def test_bad_arguments():
    with pytest.raises(ValueError):
        recovery_times(_deposits([1.0]), pd.DataFrame({"run": [0], "failure_s": [0.0]}))
    with pytest.raises(ValueError):
        recovery_times(_deposits([1.0]), pd.DataFrame({"run": [0], "failure_s": [0.0], "end_s": [9.0]}), fraction=0)


def test_moving_rate():
    rates = moving_rate(_deposits([10.0, 20.0, 70.0]), window_s=60.0, t_end=120.0, step_s=30.0)
    assert rates.time_s.tolist() == [60.0, 90.0, 120.0]
    assert rates.rate_min.tolist() == [2.0, 1.0, 1.0]


def test_kaplan_meier_product_limit_by_hand():
    df = pd.DataFrame(
        {"g": "a", "recovery_s": [1.0, 2.0, 2.0, 3.0], "recovered": [True, False, True, True], "defined": True}
    )
    km = kaplan_meier(df, "g").set_index("time_s")
    # S(1) = 3/4; at 2: 3 at risk, 1 event (the censored one leaves after) -> 3/4 * 2/3; at 3: 1 at risk -> 0
    assert km.survival.loc[1.0] == pytest.approx(0.75)
    assert km.survival.loc[2.0] == pytest.approx(0.5)
    assert km.survival.loc[3.0] == pytest.approx(0.0)
    assert km.median_s.iloc[0] == pytest.approx(2.0)


def test_kaplan_meier_table_and_greenwood_band_by_hand():
    df = pd.DataFrame(
        {
            "g": "a",
            "recovery_s": [1.0, 2.0, 2.0, 3.0, 4.0, 5.0],
            "recovered": [True, False, True, True, False, True],
            "defined": True,
        }
    )
    km = kaplan_meier(df, "g")
    # (at risk, events) at t = 1, 2, 3, 4, 5: (6, 1), (5, 1), (3, 1), (2, 0), (1, 1)
    table = [(6, 1), (5, 1), (3, 1), (2, 0), (1, 1)]
    assert km.time_s.tolist() == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    assert km.at_risk.tolist() == [6, 6, 5, 3, 2, 1]
    s_t, var, z = 1.0, 0.0, 1.959963984540054
    for row, (n, d) in zip(km.iloc[1:].itertuples(), table, strict=True):
        s_t *= 1 - d / n
        assert row.survival == pytest.approx(s_t, rel=1e-12)
        if not 0 < s_t < 1:
            continue
        var += d / (n * (n - d))  # Greenwood's sum
        # exponential Greenwood: a symmetric interval for log(-log S), mapped back
        c, se = math.log(-math.log(s_t)), math.sqrt(var) / abs(math.log(s_t))
        assert row.ci_lower == pytest.approx(math.exp(-math.exp(c + z * se)), rel=1e-9)
        assert row.ci_upper == pytest.approx(math.exp(-math.exp(c - z * se)), rel=1e-9)
    assert km.survival.iloc[-1] == 0.0 and km.median_s.iloc[0] == 3.0 and (km.n == 6).all()


def _logrank_by_hand(t_a, t_b):
    """Two-sample log-rank chi-square with every time an event (no ties across groups)."""
    times = sorted(set(t_a) | set(t_b))
    o_minus_e = var = 0.0
    for t in times:
        n_a, n_b = sum(x >= t for x in t_a), sum(x >= t for x in t_b)
        d_a, d = sum(x == t for x in t_a), sum(x == t for x in t_a) + sum(x == t for x in t_b)
        n = n_a + n_b
        o_minus_e += d_a - d * n_a / n
        var += d * (n_a / n) * (n_b / n) * (n - d) / max(n - 1, 1)
    return o_minus_e**2 / var


def test_logrank_against_hand_formula():
    a, b = [1.0, 3.0, 5.0, 8.0], [2.0, 6.0, 9.0, 10.0, 12.0]
    df = pd.DataFrame(
        {"policy": ["acr"] * 4 + ["baseline"] * 5, "recovery_s": a + b, "recovered": True, "defined": True}
    )
    res = logrank(df, "policy").iloc[0]
    assert res.statistic == pytest.approx(_logrank_by_hand(a, b), rel=1e-9)
    assert res.df == 1 and res.n == 9 and res.events == 9
    assert res.groups == "acr vs baseline"


def test_logrank_strata_and_single_group():
    df = pd.DataFrame(
        {
            "zone": ["home"] * 4 + ["face"] * 2,
            "policy": ["acr", "acr", "baseline", "baseline", "acr", "acr"],
            "recovery_s": [1.0, 2.0, 1.0, 2.0, 3.0, 4.0],
            "recovered": True,
        }
    )
    res = logrank(df, "policy", strata=["zone"]).set_index("zone")
    assert res.loc["home", "statistic"] == pytest.approx(0.0, abs=1e-12)  # identical samples
    assert math.isnan(res.loc["face", "p_value"])  # one group only: nothing to compare


# --- the acr_share rule on two hand-made maps ------------------------------------------------


def _map(decay=0.0):
    return ContactMap(ContactMapParams(decay=decay, decay_interval_s=10.0, bin_cm=4.0), 40.0, 8.0)


def test_share_maps_is_a_symmetric_weighted_average():
    a, b = _map(), _map()
    a.set_bin(0.0, 2, 4.0, 1.0)
    a.set_bin(0.0, 5, 2.0, 0.0)
    b.set_bin(0.0, 5, 0.0, 2.0)
    b.set_bin(0.0, 7, 8.0, 4.0)
    ar, aw = a.dense(0.0)
    br, bw = b.dense(0.0)
    w = 0.25
    share_maps(a, b, 0.0, w)
    for m, (own_r, own_w), (oth_r, oth_w) in ((a, (ar, aw), (br, bw)), (b, (br, bw), (ar, aw))):
        cr, cw = m.dense(0.0)
        np.testing.assert_allclose(cr, (1 - w) * own_r + w * oth_r)
        np.testing.assert_allclose(cw, (1 - w) * own_w + w * oth_w)
    # by hand, a few bins of a: bin 2 only a had; bin 7 only b had; untouched bins stay 0
    cr, cw = a.dense(0.0)
    assert (cr[2], cw[2]) == pytest.approx((3.0, 0.75))
    assert (cr[7], cw[7]) == pytest.approx((2.0, 1.0))
    assert cr[0] == cw[0] == 0.0
    # the total mass of the two maps is conserved by a weighted average
    assert a.dense(0.0)[0].sum() + b.dense(0.0)[0].sum() == pytest.approx(ar.sum() + br.sum())


def test_share_weight_limits():
    a, b = _map(), _map()
    a.set_bin(0.0, 1, 3.0, 1.0)
    b.set_bin(0.0, 1, 1.0, 3.0)
    share_maps(a, b, 0.0, 0.0)
    assert a.dense(0.0)[0][1] == 3.0 and b.dense(0.0)[0][1] == 1.0
    share_maps(a, b, 0.0, 1.0)  # a full swap
    assert a.dense(0.0)[0][1] == 1.0 and b.dense(0.0)[0][1] == 3.0
    share_maps(a, b, 0.0, 0.5)  # equal blend: both the same, R_c the same
    assert a.dense(0.0)[0][1] == b.dense(0.0)[0][1] == 2.0
    assert a.r_c(0.0, 6.0) == b.r_c(0.0, 6.0)


def test_share_blends_decayed_values():
    # written at t = 0, shared at t = 25 s: two decay ticks of 0.5 each have passed
    a, b = _map(decay=0.5), _map(decay=0.5)
    a.set_bin(0.0, 3, 4.0, 2.0)
    b.set_bin(0.0, 3, 2.0, 0.5)
    share_maps(a, b, 25.0, 0.5)
    cr, cw = a.dense(25.0)
    assert (cr[3], cw[3]) == pytest.approx(((3.0 + 1.0) / 2, (1.0 + 0.0) / 2))


def test_logrank_without_any_recovery_is_no_test():
    # nothing recovered in either group: the log-rank variance is 0 (statsmodels' solve is singular)
    df = pd.DataFrame(
        {"policy": ["acr", "acr", "baseline", "baseline"], "recovery_s": [5.0, 6.0, 5.0, 7.0], "recovered": False}
    )
    res = logrank(df, "policy").iloc[0]
    assert res.events == 0 and res.df == 1 and math.isnan(res.statistic) and math.isnan(res.p_value)
