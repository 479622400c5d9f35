"""The scalability study script and its figures, run small."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from scipy import stats as sps  # noqa: E402

from acr_des.plots import scaling as plots_scaling  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "studies" / "scaling.py"


def _study():
    spec = importlib.util.spec_from_file_location("scaling_study", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def small_args(out: Path) -> list[str]:
    """A small study: two swarm sizes, three replicates, 10 simulated minutes, in process."""
    return f"--n 3 12 --replicates 3 --duration 600 --scheduler sequential --quiet --out {out}".split()


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("scaling")
    study = _study()
    assert study.main(small_args(out)) == 0
    return study, out


def test_design_grows_the_tunnel_and_scales_give_up(small_run):
    study, _ = small_run
    rows, labels = study.design([3, 12], 0.5)
    assert len(rows) == len(labels) == 2 * 2 * 2
    grown = rows[labels.tunnel == "grown"]
    assert grown.tunnel_length_cm.tolist() == [300.0, 600.0, 300.0, 600.0]  # 300 * sqrt(12 / 3)
    assert grown.give_up_s.tolist() == [120.0, 240.0, 120.0, 240.0]
    assert (rows[labels.tunnel == "fixed"].tunnel_length_cm == 300.0).all()
    with_fault = rows[labels.fault]
    assert all(
        f[0].x_cm == length / 2 and f[0].theta_deg == 90.0
        for f, length in zip(with_fault.faults, with_fault.tunnel_length_cm, strict=True)
    )
    assert all(f == [] for f in rows[~labels.fault].faults)


def test_study_writes_tidy_tables_figures_and_provenance(small_run):
    _, out = small_run
    for name in ("pellets_vs_n", "gain_vs_n", "blocked_vs_n"):
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "timing" / "wall_time_vs_n.png").exists() and not (out / "wall_time_vs_n.png").exists()
    reps = pd.read_csv(out / "replicates.csv")
    assert len(reps) == 2 * 8 * 3 and (reps.status == "ok").all()
    assert "wall_s" not in reps  # wall time changes from run to run: timing/, not the committed table
    assert not reps.duplicated(["policy", "row", "replicate"]).any()
    # common random numbers: both policies ran every (row, replicate) under the same seed
    pairs = reps.groupby(["row", "replicate"]).policy.nunique()
    assert (pairs == 2).all()
    assert (reps.pellets_per_min * reps.duration_s / 60 - reps.total_pellets).abs().max() < 1e-9
    assert (reps.pellets_per_min_per_robot * reps.n_robots - reps.pellets_per_min).abs().max() < 1e-9
    # conditions.csv: mean, sd and 95% t half-width of every metric, recomputed from replicates.csv
    cond = pd.read_csv(out / "conditions.csv")
    assert len(cond) == 2 * 2 * 2 * 2 and (cond.n == 3).all()
    keys = ["tunnel", "fault", "policy", "n_robots"]
    g = reps.groupby(keys)
    c = cond.set_index(keys)
    for m in ("pellets_per_min", "blocked_fraction_active", "n_events"):
        mean, sd = g[m].mean(), g[m].std(ddof=1)
        np.testing.assert_allclose(c[f"{m}_mean"].loc[mean.index], mean, rtol=1e-12)
        np.testing.assert_allclose(c[f"{m}_sd"].loc[mean.index], sd, rtol=1e-12)
        np.testing.assert_allclose(c[f"{m}_ci"].loc[mean.index], sps.t.ppf(0.975, 2) * sd / np.sqrt(3), rtol=1e-12)
    # gain.csv: the ratio of mean total pellets ACR / Baseline per condition
    gain = pd.read_csv(out / "gain.csv")
    assert len(gain) == 2 * 2 * 2
    assert gain.policy.eq("acr").all() and gain.reference.eq("baseline").all() and (gain.n == 3).all()
    # the interval is paired (Fieller): at each bound the paired t-test of acr - R * baseline
    # over the replicates of that row sits exactly at p = 0.05
    bounded = 0
    for r in gain.itertuples():
        g = reps[(reps.tunnel == r.tunnel) & (reps.fault == r.fault) & (reps.n_robots == r.n_robots)]
        ref = g[g.policy == "baseline"].sort_values("replicate").total_pellets.to_numpy(float)
        pol = g[g.policy == "acr"].sort_values("replicate").total_pellets.to_numpy(float)
        assert r.ratio == pytest.approx(pol.mean() / ref.mean(), rel=1e-12)
        if np.isfinite(r.ci_low) and r.ci_low < r.ci_high:
            bounded += 1
            for bound in (r.ci_low, r.ci_high):
                assert sps.ttest_1samp(pol - bound * ref, 0.0).pvalue == pytest.approx(0.05, rel=1e-6)
    assert bounded > 0
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["kind"] == "study:scaling" and prov["seed"] == 0
    assert prov["details"]["n_robots"] == [3, 12] and len(prov["details"]["design"]) == 8
    assert prov["details"]["wall_s_total"] > 0


def test_rerunning_the_study_resumes_without_new_work(small_run):
    study, out = small_run
    before = pd.read_csv(out / "replicates.csv")
    timing = pd.read_csv(out / "timing" / "wall_time.csv")
    assert study.main([*small_args(out), "--resume"]) == 0
    pd.testing.assert_frame_equal(before, pd.read_csv(out / "replicates.csv"))
    # the wall times too: nothing was rerun, everything was read back from the sweeps on disk
    pd.testing.assert_frame_equal(timing, pd.read_csv(out / "timing" / "wall_time.csv"))


def test_bad_input_is_one_line_and_exit_2(small_run, tmp_path, capsys):
    study, _ = small_run
    for args in (
        ["--replicates", "1"],
        ["--n", "0"],
        ["--grow-exponent", "2"],
        ["--duration", "0"],
        ["--duration", "inf"],
        ["--scheduler", "nope"],
    ):
        with pytest.raises(SystemExit) as e:
            study.main([*args, "--n", "3", "--out", str(tmp_path), "--quiet"] if "--n" not in args else [*args])
        err = capsys.readouterr().err
        assert e.value.code == 2 and err.count("\n") == 1 and ": error: " in err, (args, err)
    r = subprocess.run([sys.executable, str(SCRIPT), "--replicates", "0"], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr


def test_plots_are_labelled(small_run):
    _, out = small_run
    cond = pd.read_csv(out / "conditions.csv")
    gain = pd.read_csv(out / "gain.csv")
    timing = pd.read_csv(out / "timing" / "wall_time.csv")
    for fig in (
        plots_scaling.pellets_vs_n(cond),
        plots_scaling.blocked_vs_n(cond),
        plots_scaling.wall_time_vs_n(timing),
    ):
        for ax in fig.axes:
            assert ax.get_ylabel() and ax.get_xscale() == "log"
        assert fig.axes[-1].get_xlabel().startswith("active robots N")
        assert {t.get_text() for t in fig.legends[0].get_texts()} >= {"Baseline", "ACR", "with a faulty robot"}
    fig = plots_scaling.gain_vs_n(gain)
    assert "ACR / Baseline" in fig.axes[0].get_ylabel()
    with pytest.raises(ValueError, match="missing column"):
        plots_scaling.pellets_vs_n(cond.drop(columns="policy"))
