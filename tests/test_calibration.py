"""The fitted headline holds on seeds the search never saw (docs/calibration.md).

The search (studies/calibrate.py --search) fitted the calibrated parameters on root seeds
FIT_ROOT_SEED and FIT_ROOT_SEED + 1e6; these tests run the chosen values on root seed
TEST_ROOT_SEED. Tolerances come from the replicates' own spread: a band passes when the 95 %
bootstrap interval of its figure (pairs of replicates resampled together) reaches it.
"""

import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from acr_des import load_scenario
from acr_des.analysis import headline
from acr_des.params import ISSUE24_FIT, ISSUE24_PHYSICS

# importable by name, so the process pool's workers can unpickle its functions
sys.path.insert(0, str(Path(__file__).parents[1] / "studies"))
import calibrate  # noqa: E402

REPLICATES = 120
FIT = json.loads((calibrate.RESULTS / "fit.json").read_text())["fit_figures_stage2"]
# The search could not bring the early curves into their band on the fit seeds (fit.json,
# docs/calibration.md): the band test is then expected to fail on held-out seeds too, and
# strict, so a calibration that does reach it turns this into a failure to update.
EARLY_MISSED_IN_FIT = FIT["early_distance"] > calibrate.EARLY_TOLERANCE


@pytest.fixture(scope="module")
def chosen():
    return calibrate.load_chosen()


@pytest.fixture(scope="module")
def held_out(chosen):
    # the search fitted under the physics of its time (ISSUE24_PHYSICS), so its values are checked there
    base = load_scenario("paper").with_overrides(ISSUE24_PHYSICS)
    p = base.with_overrides(chosen) if chosen else base
    d = calibrate.evaluate(p, REPLICATES, calibrate.TEST_ROOT_SEED, workers=2)
    return d, calibrate.figures_from(**d), calibrate.bootstrap(d, n_boot=1000, seed=0)


class _Stop(Exception):
    """Raised by the stand-in sweep once it has seen the seed it was given."""


def test_held_out_runs_use_the_test_seed_which_the_search_never_used(monkeypatch):
    """The search recorded the root seeds it fitted on (fit.json); the held-out figures run on another.

    Checked where the seed is used, not on the constants: ``evaluate`` must hand its root seed
    to every sweep it runs (a run on the default or fit seed would not be held out).
    """
    record = json.loads((calibrate.RESULTS / "fit.json").read_text())
    assert record["test_root_seed"] == calibrate.TEST_ROOT_SEED
    assert calibrate.TEST_ROOT_SEED not in record["fit_root_seeds"], record["fit_root_seeds"]
    seen = []

    def sweep_into(folder, base, rows, *, seed, **kw):
        seen.append((base.policy, seed))
        if len(seen) == len(calibrate.POLICIES):
            raise _Stop
        return pd.DataFrame(), {"deposits": pd.DataFrame()}

    monkeypatch.setattr(calibrate.study, "sweep_into", sweep_into)
    with pytest.raises(_Stop):
        calibrate.evaluate(load_scenario("paper"), 3, calibrate.TEST_ROOT_SEED)
    assert sorted(seen) == sorted((pol, calibrate.TEST_ROOT_SEED) for pol in calibrate.POLICIES)


def test_chosen_values_move_only_calibrated_parameters(chosen):
    assert chosen, "data/results/calibration/chosen.toml is missing"
    assert set(chosen) <= set(calibrate.calibrated_names())
    load_scenario("paper").with_overrides(chosen)  # valid values


def test_30min_ratio_reaches_the_band_on_held_out_seeds(held_out):
    _, fig, ci = held_out
    lo, hi = ci["ratio_30min"]
    assert lo <= fig["ratio_30min"] <= hi
    assert lo <= calibrate.RATIO_BAND[1] and hi >= calibrate.RATIO_BAND[0], (fig["ratio_30min"], lo, hi)


@pytest.mark.xfail(EARLY_MISSED_IN_FIT, reason="the fit itself missed the early band", strict=True)
def test_early_curves_alike_on_held_out_seeds(held_out):
    _, fig, ci = held_out
    lo, hi = ci["early_distance"]
    assert lo <= calibrate.EARLY_TOLERANCE, (fig["early_distance"], lo, hi)


@pytest.mark.parametrize("figure", ["ratio_30min", "early_distance"])
def test_held_out_figures_agree_with_the_fit_range(held_out, figure):
    """No overfitting to the fit seeds: the fit-range value lies in the held-out 95 % interval."""
    _, fig, ci = held_out
    lo, hi = ci[figure]
    assert lo <= FIT[figure] <= hi, (figure, FIT[figure], fig[figure], lo, hi)


def test_acr_gain_at_30min_exceeds_the_replicate_noise(held_out):
    d, _, _ = held_out
    diff = d["a30"] - d["b30"]  # paired: replicate k of both policies shares a seed
    assert diff.mean() > 3 * diff.std(ddof=1) / math.sqrt(len(diff))


def test_objective_is_zero_at_the_target_and_one_on_the_band_edges():
    assert headline.objective(calibrate.RATIO_TARGET, 0.0) == 0.0
    assert math.isclose(headline.objective(calibrate.RATIO_BAND[1], 0.0), 1.0)
    assert math.isclose(headline.objective(calibrate.RATIO_TARGET, calibrate.EARLY_TOLERANCE), 1.0)
    assert headline.objective(0.0, 0.0) == math.inf


def test_early_distance_is_scale_free():
    a, b = np.array([1.0, 2.0, 4.0]), np.array([1.0, 3.0, 4.0])
    assert math.isclose(headline.early_distance(a, b), 1.0 / 7.5)
    assert math.isclose(headline.early_distance(10 * a, 10 * b), headline.early_distance(a, b))


def test_calibrated_names_follow_the_source_metadata():
    names = calibrate.calibrated_names()
    assert names and all(n in calibrate.SEARCH_RANGES for n in names)
    marked = [k for k, v in calibrate.parameter_sources().items() if v == "calibrated"]
    assert names == marked


def test_candidates_start_at_the_defaults_and_stay_in_the_box():
    base = load_scenario("paper")
    names = calibrate.calibrated_names()
    c = calibrate.candidates(base, names, 8)
    assert len(c) == 9
    assert c.iloc[0].tolist() == [round(float(base.flat()[n]), calibrate.DECIMALS) for n in names]
    for n in names:
        lo, hi = calibrate.SEARCH_RANGES[n]
        assert c[n].iloc[1:].between(lo, hi).all()


def test_the_least_squares_fit_is_kept_as_issue24_fit(chosen):
    """The search's chosen values stay reachable by name (ISSUE24_FIT), exactly as chosen.toml has them.

    The defaults are the inference's posterior medians since issue 25 (tests/test_infer.py).
    """
    assert ISSUE24_FIT == chosen


def test_quiet_evaluation_writes_what_it_computed(tmp_path, capsys):
    """The common options (README "Studies"): --out always gets the figures, --root-seed is --seed."""
    argv = ["--quiet", "--replicates", "3", "--duration", "120", "--workers", "1"]
    assert calibrate.main([*argv, "--seed", "7", "--out", str(tmp_path / "a")]) == 0
    table = pd.read_csv(tmp_path / "a" / "evaluation.csv")
    first = ["n", "baseline_30min", "acr_30min", "ratio_30min", "early_distance", "objective"]
    assert table.figure.tolist()[:6] == first
    prov = json.loads((tmp_path / "a" / "provenance.json").read_text())
    assert prov["kind"] == "study:calibration" and prov["seed"] == 7 and prov["details"]["mode"] == "evaluate"
    assert "| ratio_30min |" in (tmp_path / "a" / "evaluation.md").read_text()
    # the figures are those of the arrays evaluate() returns on the same seeds
    d = calibrate.evaluate(load_scenario("paper").with_overrides({"duration_s": 120.0}), 3, 7, workers=1)
    fig = calibrate.figures_from(**d)
    got = dict(zip(table.figure, table.value, strict=True))
    assert got["acr_30min"] == fig["acr_30min"] and got["baseline_30min"] == fig["baseline_30min"]
    assert calibrate.main([*argv, "--root-seed", "7", "--out", str(tmp_path / "b")]) == 0
    assert "deprecated" in capsys.readouterr().err
    assert (tmp_path / "b" / "evaluation.csv").read_bytes() == (tmp_path / "a" / "evaluation.csv").read_bytes()


def test_bad_options_exit_2_with_one_line(tmp_path, capsys):
    for argv in (["--candidates", "-1"], ["--chosen", str(tmp_path / "nope.toml")], ["--seed", "-1"]):
        with pytest.raises(SystemExit) as e:
            calibrate.main([*argv, "--quiet", "--out", str(tmp_path)])
        assert e.value.code == 2
        assert capsys.readouterr().err.count("\n") == 1
