"""The defaults reproduce the paper's figures from the mechanics (issue 2, Calibration).

Seeds 0..29 per policy, the replicates studies/calibrate.py scores. Bands are the issue's;
beside each band we check the difference is larger than the replicates' own noise, so a
pass is not a fluke of these 30 seeds.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from acr_des import load_scenario

# importable by name, so the process pool's workers can unpickle its functions
sys.path.insert(0, str(Path(__file__).parents[1] / "studies"))
import calibrate  # noqa: E402


@pytest.fixture(scope="module")
def paper_runs():
    return calibrate.replicates(load_scenario("paper"), workers=2)


def test_pellet_ratios_in_the_paper_bands(paper_runs):
    t = calibrate.targets(paper_runs)
    assert 1.6 <= t["ratio_30min"] <= 2.5
    assert 0.75 <= t["ratio_10min"] <= 1.33


def test_acr_gain_at_30min_exceeds_the_replicate_noise(paper_runs):
    a = paper_runs[paper_runs.policy == "acr"].pellets_at_30min.to_numpy()
    b = paper_runs[paper_runs.policy == "baseline"].pellets_at_30min.to_numpy()
    se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    assert a.mean() - b.mean() > 3 * se


def test_faulty_robot_moves_home_under_acr_and_deeper_under_baseline(paper_runs):
    t = calibrate.targets(paper_runs)
    assert t["acr_displacement_cm"] < 0
    assert t["baseline_displacement_cm"] > 0
    assert t["acr_theta_deg"] < t["baseline_theta_deg"]
    assert t["acr_less_obstructive"] >= 0.6


def test_acr_costs_nothing_measurable_without_a_fault():
    df = calibrate.replicates(load_scenario("no_fault"), workers=2)
    a = df[df.policy == "acr"].pellets_at_30min.to_numpy()
    b = df[df.policy == "baseline"].pellets_at_30min.to_numpy()
    se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    assert abs(a.mean() - b.mean()) < 3 * se
