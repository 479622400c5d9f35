"""The AUC of acr_des.analysis.discrimination against hand values and scipy's Mann-Whitney U."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy.stats import mannwhitneyu

from acr_des.analysis import auc, discrimination
from acr_des.analysis.discrimination import _pair_counts


def test_auc_hand_values() -> None:
    assert auc([3.0], [1.0, 2.0]) == 1.0
    assert auc([1.0], [2.0]) == 0.0
    assert auc([1.0, 2.0], [2.0, 0.0]) == 0.625  # (0 + 1) + (0.5 + 1) of 4 pairs
    assert auc([0.5, 0.5], [0.5]) == 0.5  # all ties
    assert math.isnan(auc([], [1.0]))


def test_auc_is_mann_whitney_u_over_pairs() -> None:
    rng = np.random.default_rng(4)
    for n1, n2 in ((5, 7), (40, 13), (200, 300)):
        a = np.round(rng.normal(0.3, 1.0, n1), 1)  # rounded: ties
        b = np.round(rng.normal(0.0, 1.0, n2), 1)
        u = mannwhitneyu(a, b, alternative="two-sided").statistic
        assert auc(a, b) == pytest.approx(u / (n1 * n2), abs=1e-12)
        assert auc(b, a) == pytest.approx(1.0 - auc(a, b), abs=1e-12)


def test_auc_refuses_nan() -> None:
    with pytest.raises(ValueError, match="finite"):
        auc([1.0, math.nan], [0.0])


def _contacts(seed: int = 0, units: int = 6) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for pol, shift in (("a", 1.0), ("b", 0.0)):
        for rep in range(units):
            for kind, mu, n in (("fault", shift, 15), ("robot", 0.0, 25), ("wall", 5.0, 4)):
                for v in np.round(rng.normal(mu, 1.0, n), 1):
                    rows.append({"policy": pol, "replicate": rep, "true_type": kind, "r_c": v})
    return pd.DataFrame(rows)


def test_discrimination_pools_each_group() -> None:
    df = _contacts()
    out = discrimination(df, ["policy"], n_boot=300, seed=1)
    assert list(out.policy) == ["a", "b"]
    for r in out.itertuples():
        g = df[df.policy == r.policy]
        want = auc(g.r_c[g.true_type == "fault"], g.r_c[g.true_type == "robot"])
        assert r.auc == pytest.approx(want, abs=1e-12)
        assert (r.n_pos, r.n_neg, r.n_units) == (6 * 15, 6 * 25, 6)
        assert r.auc_lo <= r.auc <= r.auc_hi
        per = [(len(x), len(y), auc(x, y)) for _, h in g.groupby("replicate")
               for x, y in [(h.r_c[h.true_type == "fault"], h.r_c[h.true_type == "robot"])]]  # fmt: skip
        within = sum(a * b * v for a, b, v in per) / sum(a * b for a, b, _ in per)
        assert r.auc_within == pytest.approx(within, abs=1e-12)
        assert r.auc_within_lo <= r.auc_within <= r.auc_within_hi
    a, b = out.set_index("policy").auc
    assert a > 0.65 and abs(b - 0.5) < 0.1  # a real shift discriminates, none does not


def test_a_bootstrap_draw_is_the_auc_of_the_resampled_replicates() -> None:
    """The pair-count matrix gives, for unit weights w, exactly the AUC of the pooled resample."""
    df = _contacts(2, units=4)
    g = df[df.policy == "a"]
    pos = [g.r_c[(g.replicate == k) & (g.true_type == "fault")].to_numpy() for k in range(4)]
    neg = [g.r_c[(g.replicate == k) & (g.true_type == "robot")].to_numpy() for k in range(4)]
    u = _pair_counts(pos, neg)
    w = np.array([2.0, 0.0, 1.0, 1.0])  # replicate 0 drawn twice, 1 never
    n_pos, n_neg = np.array([len(x) for x in pos]), np.array([len(x) for x in neg])
    draw = (w @ u @ w) / ((w @ n_pos) * (w @ n_neg))
    take = [0, 0, 2, 3]
    assert draw == pytest.approx(auc(np.concatenate([pos[k] for k in take]), np.concatenate([neg[k] for k in take])))


def test_discrimination_is_seeded_and_checks_its_input() -> None:
    df = _contacts()
    one, two = discrimination(df, ["policy"], n_boot=200, seed=3), discrimination(df, ["policy"], n_boot=200, seed=3)
    assert one.equals(two)
    with pytest.raises(ValueError, match="missing column"):
        discrimination(df.drop(columns="replicate"))
    bad = df.copy()
    bad.loc[0, "r_c"] = math.nan
    with pytest.raises(ValueError, match="NaN"):
        discrimination(bad)
    single = discrimination(df[df.replicate == 0], ["policy"])
    assert single.auc.notna().all() and single.auc_lo.isna().all()  # one replicate: no interval
