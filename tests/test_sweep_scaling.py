"""The scaling study (studies/scaling.py), each part run tiny in process; every written number recomputed
from the written replicate tables."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from scipy import stats as sps  # noqa: E402

from acr_des import load_scenario, run_replicate, sweep  # noqa: E402
from acr_des.plots import scaling as plots_scaling  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "studies" / "scaling.py"
TINY = ["--scheduler", "sequential", "--quiet"]
CROWDING = ["--part", "crowding", "--robots", "1,3", "--replicates", "3", "--duration", "300", *TINY]
# 301 robots: above 300, so at most 5 replicates (the others get 6); 100 tunnels
SIZE = ["--part", "size", "--sizes", "3,6,301,5000", "--max-n", "400", "--replicates", "6", "--duration", "90", *TINY]
FAILURES = ["--part", "failures", "--failure-robots", "9", "--rates", "0,4,8", "--failure-replicates", "3",
            "--duration", "300", *TINY]  # fmt: skip
COMMITTED_SKIP = {"provenance.json"}


def _study():
    spec = importlib.util.spec_from_file_location("scaling_study", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _committed(out: Path) -> dict[str, bytes]:
    return {
        p.relative_to(out).as_posix(): p.read_bytes()
        for p in sorted(out.rglob("*"))
        if p.is_file() and p.name not in COMMITTED_SKIP and p.relative_to(out).parts[0] not in ("runs", "timing")
    }


def _t_half(x: np.ndarray) -> float:
    return sps.t.ppf(0.975, len(x) - 1) * np.std(x, ddof=1) / np.sqrt(len(x))


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The three parts run one after the other into one folder, as three commands."""
    out = tmp_path_factory.mktemp("scaling")
    study = _study()
    for argv in (CROWDING, SIZE, FAILURES):
        assert study.main([*argv, "--out", str(out)]) == 0
    return study, out


def test_summary_keeps_every_part_and_provenance_names_each(run):
    _, out = run
    text = (out / "summary.md").read_text()
    heads = ["## 1. Crowding in one tunnel", "## 2. Swarm size", "## 3. Failures at a rate"]
    assert all(h in text for h in heads) and [text.index(h) for h in heads] == sorted(text.index(h) for h in heads)
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["kind"] == "study:scaling" and set(prov["details"]["parts"]) == {"crowding", "size", "failures"}
    assert "--part" in prov["details"]["parts"]["size"]["command"]
    for name in ("crowding", "size", "failures", "failures_over_time"):
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not any((out / n).exists() for n in ("replicates.csv", "conditions.csv"))  # the old design is gone


def test_crowding_means_and_onset_from_the_replicates(run):
    _, out = run
    runs = pd.read_csv(out / "crowding_runs.csv")
    assert len(runs) == 2 * 2 * 4 * 3 and set(runs.policy) == {"baseline", "acr", "push_always", "push_fixed"}
    # n_robots counts the active robots: the faulty robot comes on top and is the only fault
    assert (runs.n_faults == (runs.fault == "faulty robot")).all()
    np.testing.assert_allclose(runs.per_robot, runs.pellets_at_30min / runs.n_robots)
    means = pd.read_csv(out / "crowding_means.csv").set_index(["fault", "policy", "n_robots"])
    for key, g in runs.groupby(["fault", "policy", "n_robots"]):
        for col, value in (("mean", "pellets_at_30min"), ("per_robot_mean", "per_robot")):
            x = g[value].to_numpy(float)
            ci = "ci" if col == "mean" else "per_robot_ci"
            assert means.loc[key, col] == pytest.approx(x.mean(), rel=1e-12)
            if np.std(x) > 0:
                assert means.loc[key, ci] == pytest.approx(_t_half(x), rel=1e-12)
            else:
                assert means.loc[key, ci] == 0
    onset = pd.read_csv(out / "crowding_onset.csv")
    assert len(onset) == 8
    m = means.reset_index()
    for r in onset.itertuples():
        g = m[(m.policy == r.policy) & (m.fault == r.fault)].sort_values("n_robots").reset_index(drop=True)
        assert r.best_n == g.n_robots[g["mean"].idxmax()]
        drops = [g.n_robots[i] for i in range(1, len(g)) if g["mean"][i] + g.ci[i] < g["mean"][i - 1] - g.ci[i - 1]]
        assert str(r.first_clear_drop_at) == (str(drops[0]) if drops else "none")
        b = int(g.per_robot_mean.idxmax())
        assert r.per_robot_best_n == g.n_robots[b]
        below = [
            g.n_robots[i]
            for i in range(b + 1, len(g))
            if g.per_robot_mean[i] + g.per_robot_ci[i] < g.per_robot_mean[b] - g.per_robot_ci[b]
        ]
        assert str(r.per_robot_clear_drop_at) == (str(below[0]) if below else "none")
    # seeds: all policies of a configuration (robot count, fault) share its group, numbered in design order
    s = sweep.load(out / "runs" / "crowding")
    cfg = s.groupby(["n_robots", "seed_group"]).policy.nunique()
    assert (cfg == 4).all() and sorted(s.seed_group.unique()) == [0, 1, 2, 3]
    assert s[s.n_robots == 1].seed_group.isin([0, 1]).all() and s[s.n_robots == 3].seed_group.isin([2, 3]).all()


def test_size_design_means_and_welch_test(run):
    study, out = run
    runs = pd.read_csv(out / "size_runs.csv")
    assert sorted(runs.n_robots.unique()) == [3, 6, 301]  # --max-n 400 drops 5000
    assert (runs.tunnels == (runs.n_robots / 3).round()).all() and set(runs.tunnels) == {1, 2, 100}
    reps = runs.groupby(["n_robots", "policy"]).rep.nunique()
    assert reps.loc[(3, "acr")] == reps.loc[(6, "baseline")] == 6 and reps.loc[(301, "acr")] == 5
    assert [study.size_replicates(n, 20) for n in (300, 1000, 3000, 10000)] == [20, 5, 5, 3]
    np.testing.assert_allclose(runs.per_robot_min, runs.total_pellets / (runs.n_robots * 1.5))
    np.testing.assert_allclose(runs.share_failed, runs.n_faults / runs.n_robots)
    assert runs.share_failed.between(0, 1).all()
    means = pd.read_csv(out / "size_means.csv")
    assert (means.reference == 301).all()  # the largest size run up to 3000
    for r in means.itertuples():
        x = runs[(runs.policy == r.policy) & (runs.n_robots == r.n_robots)].per_robot_min.to_numpy(float)
        y = runs[(runs.policy == r.policy) & (runs.n_robots == 301)].per_robot_min.to_numpy(float)
        assert r.n == len(x) and r.mean == pytest.approx(x.mean(), rel=1e-12)
        assert r.ci == pytest.approx(_t_half(x), rel=1e-12, abs=1e-15)
        assert r.diff == pytest.approx(x.mean() - y.mean(), abs=1e-15)
        if r.n_robots == 301:
            assert r.verdict == "reference" and np.isnan(r.diff_lo)
        elif np.var(x) + np.var(y) > 0:
            ci = sps.ttest_ind(x, y, equal_var=False).confidence_interval(0.95)
            assert (r.diff_lo, r.diff_hi) == pytest.approx((ci.low, ci.high), rel=1e-9)
            verdict = "above" if ci.low > 0 else "below" if ci.high < 0 else "no detectable difference"
            assert r.verdict == verdict
    # seeds: one sweep per N, Baseline and ACR share group 0 (replicate rep: spawn key (0, rep))
    for n in (3, 6, 301):
        s = sweep.load(out / "runs" / f"size_n{n}")
        assert (s.seed_group == 0).all() and s.groupby("replicate").policy.nunique().eq(2).all()
    # and the documented seed and design reproduce a row of the table exactly
    r = runs[(runs.n_robots == 6) & (runs.policy == "acr")].iloc[-1]
    p = load_scenario("swarm").with_overrides({"n_robots": 6, "tunnels": 2, "policy": "acr", "duration_s": 90.0})
    got = run_replicate(p, np.random.SeedSequence(0, spawn_key=(0, int(r.rep)))).summary
    assert (got["total_pellets"], got["n_faults"]) == (r.total_pellets, r.n_faults)


def test_failures_loss_paired_on_the_replicate(run):
    _, out = run
    runs = pd.read_csv(out / "failures_runs.csv")
    assert len(runs) == 3 * 4 * 3 and (runs.n_robots == 9).all() and (runs.tunnels == 3).all()
    np.testing.assert_allclose(runs.share_failed, runs.n_faults / 9)
    assert runs.share_failed.between(0, 1).all() and (runs[runs.failure_rate_per_h == 0].n_faults == 0).all()
    means = pd.read_csv(out / "failures_means.csv").set_index(["policy", "failure_rate_per_h"])
    for key, g in runs.groupby(["policy", "failure_rate_per_h"]):
        for v in ("pellets_at_30min", "share_failed"):
            x = g[v].to_numpy(float)
            assert means.loc[key, f"{v}_mean"] == pytest.approx(x.mean(), rel=1e-12, abs=1e-15)
            assert means.loc[key, f"{v}_ci"] == pytest.approx(_t_half(x), rel=1e-12, abs=1e-15)
    loss = pd.read_csv(out / "failures_loss.csv")
    assert len(loss) == 4 * 2 and 0.0 not in set(loss.failure_rate_per_h)
    bounded = 0
    for r in loss.itertuples():
        ref = runs[(runs.policy == r.policy) & (runs.failure_rate_per_h == 0)].sort_values("rep")
        cur = runs[(runs.policy == r.policy) & (runs.failure_rate_per_h == r.failure_rate_per_h)].sort_values("rep")
        a, b = ref.pellets_at_30min.to_numpy(float), cur.pellets_at_30min.to_numpy(float)
        assert r.ratio == pytest.approx(b.mean() / a.mean(), rel=1e-12)
        assert r.loss == pytest.approx(1 - b.mean() / a.mean(), rel=1e-12, abs=1e-15)
        if np.std(b - a) > 0:
            ci = sps.ttest_rel(b, a).confidence_interval(0.95)
            assert (r.diff_lo, r.diff_hi) == pytest.approx((ci.low, ci.high), rel=1e-9)
        if np.isfinite(r.ratio_lo) and r.ratio_lo < r.ratio_hi:  # Fieller: the paired t-test sits at p = 0.05
            bounded += 1
            for bound in (r.ratio_lo, r.ratio_hi):
                assert sps.ttest_1samp(b - bound * a, 0.0).pvalue == pytest.approx(0.05, rel=1e-6)
    assert bounded > 0
    # each policy against Baseline at the same rate, paired on the replicate (the same seed)
    gain = pd.read_csv(out / "failures_gain.csv")
    assert len(gain) == 3 * 3 and "baseline" not in set(gain.policy)
    for r in gain.itertuples():
        at = runs[runs.failure_rate_per_h == r.failure_rate_per_h]
        a = at[at.policy == "baseline"].sort_values("rep").pellets_at_30min.to_numpy(float)
        b = at[at.policy == r.policy].sort_values("rep").pellets_at_30min.to_numpy(float)
        assert r.diff == pytest.approx((b - a).mean(), abs=1e-12)
        if np.std(b - a) > 0:
            ci = sps.ttest_rel(b, a).confidence_interval(0.95)
            assert (r.diff_lo, r.diff_hi) == pytest.approx((ci.low, ci.high), rel=1e-9)
    # cumulative pellets over time: a curve per replicate that ends at its total, and their means
    curves = pd.read_csv(out / "failures_curves.csv")
    assert sorted(curves.minute.unique()) == list(range(6))
    assert (curves.groupby(["policy", "failure_rate_per_h", "rep"]).pellets.diff().dropna() >= 0).all()
    last = curves[curves.minute == 5].merge(runs, on=["policy", "failure_rate_per_h", "rep"])
    assert (last.pellets == last.total_pellets).all() and (curves[curves.minute == 0].pellets == 0).all()
    over = pd.read_csv(out / "failures_over_time.csv")
    want = curves.groupby(["policy", "failure_rate_per_h", "minute"]).pellets.mean()
    np.testing.assert_allclose(over.set_index(["policy", "failure_rate_per_h", "minute"])["mean"].loc[want.index], want)
    # seeds: one group at every rate and policy, so replicate rep ran under spawn key (0, rep) throughout
    s = sweep.load(out / "runs" / "failures")
    assert (s.seed_group == 0).all()
    r = runs[(runs.policy == "push_fixed") & (runs.failure_rate_per_h == 8)].iloc[1]
    p = load_scenario("swarm").with_overrides(
        {"n_robots": 9, "tunnels": 3, "failure_rate_per_h": 8.0, "policy": "push_fixed", "duration_s": 300.0}
    )
    got = run_replicate(p, np.random.SeedSequence(0, spawn_key=(0, int(r.rep)))).summary
    assert (got["pellets_at_30min"], got["n_faults"]) == (r.pellets_at_30min, r.n_faults)


def test_a_rerun_writes_the_same_bytes_and_keeps_the_other_sections(run):
    study, out = run
    before = _committed(out)
    assert study.main([*CROWDING, "--out", str(out)]) == 0  # starts the crowding sweep afresh
    assert study.main([*FAILURES, "--out", str(out)]) == 0
    assert _committed(out) == before


def test_expected_cost_is_printed(run, capsys, tmp_path):
    study, _ = run
    assert study.main([*CROWDING, "--robots", "1", "--out", str(tmp_path)]) == 0
    assert "expected cost about" in capsys.readouterr().out


def test_bad_input_is_one_line_and_exit_2(run, tmp_path, capsys):
    study, _ = run
    for args in (
        ["--part", "nope"],
        ["--part", "size,nope"],
        ["--robots", "0"],
        ["--sizes", "1,3"],
        ["--max-n", "2"],
        ["--rates", "1,2"],
        ["--rates", "0,-1"],
        ["--failure-robots", "1"],
        ["--failure-replicates", "1"],
        ["--replicates", "1"],
        ["--duration", "0"],
        ["--scheduler", "nope"],
    ):
        with pytest.raises(SystemExit) as e:
            study.main([*args, "--out", str(tmp_path), "--quiet"])
        err = capsys.readouterr().err
        assert e.value.code == 2 and err.count("\n") == 1 and ": error: " in err, (args, err)
    with pytest.raises(SystemExit) as e:
        study.main(["--max-n", "1", "--out", str(tmp_path), "--quiet"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and "--max-n" in err, err


def test_plots_are_labelled_and_check_columns(run):
    _, out = run
    crowd = pd.read_csv(out / "crowding_means.csv")
    size = pd.read_csv(out / "size_means.csv")
    fmeans, floss = pd.read_csv(out / "failures_means.csv"), pd.read_csv(out / "failures_loss.csv")
    over = pd.read_csv(out / "failures_over_time.csv")
    figs = [
        plots_scaling.crowding_vs_n(crowd),
        plots_scaling.size_vs_n(size),
        plots_scaling.failures_vs_rate(fmeans, floss),
        plots_scaling.failures_over_time(over),
    ]
    for fig in figs:
        assert all(ax.get_xlabel() for ax in fig.axes if ax.get_visible() and ax.get_subplotspec().is_last_row())
        assert fig.axes[0].get_ylabel()
        assert {t.get_text() for leg in fig.legends for t in leg.get_texts()}
    assert {t.get_text() for t in figs[2].legends[0].get_texts()} == {
        "Baseline",
        "ACR",
        "ACR, always push",
        "ACR, fixed push probability",
    }
    assert figs[1].axes[0].get_xscale() == "log"
    with pytest.raises(ValueError, match="missing column"):
        plots_scaling.size_vs_n(size.drop(columns="reference"))
    with pytest.raises(ValueError, match="missing column"):
        plots_scaling.failures_over_time(over.drop(columns="minute"))
