"""The paper's experiment as data (acr_des/analysis/paper_data.py): the observed vector and the statistics."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from acr_des.analysis import paper_data as pd_
from acr_des.analysis.stats import one_way_anova, pellets_per_bin


def test_the_observed_vector_holds_the_papers_numbers() -> None:
    obs = pd_.observed()
    assert obs["anova_f_baseline"] == 0.74 and obs["anova_f_acr"] == 0.31
    assert math.exp(obs["log_ratio_30min"]) == pytest.approx(1.9)
    assert obs["acr_less_obstructive"] == pytest.approx(2 / 3)
    assert (obs["drift_baseline"], obs["drift_acr"]) == (1.0, -1.0)
    assert obs["baseline_less_obstructive"] == 0.0 and obs["acr_obstructed"] == 0.0
    assert all(s.scale > 0 and s.sentence and s.how for s in pd_.OBSERVED)


def test_distance_counts_each_statistic_in_its_scale() -> None:
    obs = pd_.observed()
    assert pd_.distance(obs, obs) == 0.0
    one_trial_off = {**obs, "acr_less_obstructive": 1.0}
    assert pd_.distance(one_trial_off, obs) == pytest.approx(1.0)
    two_off = {**one_trial_off, "early_distance": 0.2}
    assert pd_.distance(two_off, obs) == pytest.approx(math.sqrt(2.0))
    assert pd_.distance({**obs, "anova_f_acr": math.nan}, obs) == math.inf


def test_anova_f_is_the_studies_one_way_anova() -> None:
    rng = np.random.default_rng(3)
    bins = pd.DataFrame({"trial": np.repeat([0, 1, 2], 10), "bin": np.tile(np.arange(10), 3)})
    bins["pellets"] = rng.poisson([1.0] * 10 + [2.0] * 10 + [0.5] * 10)
    assert pd_.anova_f(bins) == pytest.approx(one_way_anova(bins, "pellets", "trial").F.iloc[0])
    assert math.isnan(pd_.anova_f(bins.assign(pellets=1)))


def _experiment() -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """3 Baseline trials of 5 pellets, 3 ACR trials of 10, ACR's first 10 minutes as the Baseline's."""
    trials, deposits, track = [], [], []
    for pol, n, drift, exited in (("baseline", 5, 30.0, False), ("acr", 10, -100.0, False)):
        for i in range(3):
            trials.append(
                {
                    "policy": pol,
                    "trial": i,
                    "pellets_at_30min": n,
                    "fault_x0_cm": 150.0,
                    "fault_x_cm": 150.0 + drift,
                    "fault_exited": exited,
                }
            )
            early = [100.0, 300.0, 500.0]  # every trial: 3 deposits in the first 10 minutes
            late = list(np.linspace(700.0, 1100.0 if pol == "baseline" else 1700.0, n - 3))
            deposits += [{"policy": pol, "trial": i, "time_s": t, "pellets": 1} for t in early + late]
            lanes_end = 1 if (pol == "acr" and i < 2) else 2  # ACR frees a lane in two of three trials
            track += [
                {"policy": pol, "trial": i, "time_s": 0.0, "lanes": 2},
                {"policy": pol, "trial": i, "time_s": 900.0, "lanes": lanes_end},
            ]
    return pd.DataFrame(trials), pd.DataFrame(deposits), pd.DataFrame(track)


def test_statistics_of_a_constructed_experiment() -> None:
    trials, deposits, track = _experiment()
    s = pd_.experiment_statistics(trials, deposits, track, 1800.0)
    assert s["log_ratio_30min"] == pytest.approx(math.log(2.0))
    assert s["early_distance"] == 0.0  # the same curves over 0-10 min
    assert s["drift_baseline"] == 1.0  # 30 cm deeper: more than a body width, cut to 1
    assert s["drift_acr"] == -1.0
    assert s["acr_less_obstructive"] == pytest.approx(2 / 3) and s["baseline_less_obstructive"] == 0.0
    # the Baseline's last deposit is at 1100 s: none in the last 10 minutes with the body in: obstructed
    assert s["baseline_obstructed"] == 1.0 and s["acr_obstructed"] == 0.0
    assert s["anova_f_baseline"] == pytest.approx(0.0)  # identical trials: nothing between them
    bins = pellets_per_bin(
        deposits[deposits.policy == "acr"], trials[trials.policy == "acr"][["trial"]], 180.0, 1800.0, by=("trial",)
    )
    assert bins.pellets.sum() == 30
    small = {**pd_.observed(), **{k: s[k] for k in pd_.NAMES if math.isfinite(s[k])}}
    assert pd_.distance(small, pd_.observed()) > 0


def test_drift_is_a_mean_in_body_widths_and_a_body_pushed_out_counts() -> None:
    trials, deposits, track = _experiment()
    trials.loc[trials.policy == "acr", "fault_x_cm"] = [140.0, 150.0, 150.0]  # 10 cm toward home in one trial
    s = pd_.experiment_statistics(trials, deposits, track, 1800.0)
    assert s["drift_acr"] == pytest.approx(-10.0 / 3 / 20.0)
    gone = track.copy()
    gone.loc[(gone.policy == "baseline") & (gone.time_s > 0), "lanes"] = 0  # out of the tunnel
    assert pd_.experiment_statistics(trials, deposits, gone, 1800.0)["baseline_less_obstructive"] == 1.0


def test_a_baseline_without_pellets_is_ten_times_fewer_not_infinitely() -> None:
    trials, deposits, track = _experiment()
    trials.loc[trials.policy == "baseline", "pellets_at_30min"] = 0
    assert pd_.experiment_statistics(trials, deposits, track, 1800.0)["log_ratio_30min"] == pytest.approx(math.log(10))


def test_missing_columns_and_policies_are_refused() -> None:
    trials, deposits, track = _experiment()
    with pytest.raises(ValueError):
        pd_.experiment_statistics(trials.drop(columns=["fault_x_cm"]), deposits, track, 1800.0)
    with pytest.raises(ValueError, match="no acr trial"):
        pd_.experiment_statistics(trials[trials.policy == "baseline"], deposits, track, 1800.0)
