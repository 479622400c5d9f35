"""Each fault-tolerance study end to end on a tiny configuration, checked against its own tables,
and their bad-input handling."""

from __future__ import annotations

import importlib
import json
import math
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402

STUDIES = Path(__file__).resolve().parent.parent / "studies"
sys.path.insert(0, str(STUDIES))

import crowding  # noqa: E402
import fault_position  # noqa: E402
import recovery  # noqa: E402
import sensing  # noqa: E402

from acr_des import Fault, load_scenario, provenance, run_replicate, study  # noqa: E402

TINY = ["--workers", "1", "--quiet", "--seed", "3"]


def _provenance(out: Path, study: str, argv: list[str]) -> dict:
    prov = json.loads((out / "provenance.json").read_text())
    assert tuple(prov) == provenance.KEYS
    assert prov["kind"] == f"study:{study}" and prov["seed"] == 3
    assert prov["command"][1:] == argv
    assert prov["details"]["options"]["replicates"] == int(argv[argv.index("--replicates") + 1])
    return prov


def _paired(
    runs: pd.DataFrame, by: list[str], policy: str, value: str = "pellets_at_30min", reference: str = "baseline"
) -> pd.DataFrame:
    """Mean paired difference policy - reference per group and its 95% t interval, by hand."""
    wide = runs.pivot_table(index=[*by, "rep"], columns="policy", values=value)
    d = (wide[policy] - wide[reference]).groupby(level=by)
    n = d.size()
    half = sps.t.ppf(0.975, n - 1) * d.std(ddof=1) / np.sqrt(n)
    return pd.DataFrame({"diff": d.mean(), "lo": d.mean() - half, "hi": d.mean() + half, "n": n}).reset_index()


def _png_ok(path: Path) -> None:
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert float(img[..., :3].std()) > 0.01, f"{path.name} is blank"


def test_fault_position_end_to_end(tmp_path):
    out = tmp_path / "fp"
    argv = ["--replicates", "2", "--x", "60,280", "--theta", "0,90", "--duration", "300", "--out", str(out), *TINY]
    assert fault_position.main(argv) == 0
    runs = pd.read_parquet(out / "runs.parquet")
    # 1 no-fault + 4 placements, 7 policies (baseline, acr, acr_share, 2 ablations, oracle, acr_trips), 2 replicates
    assert len(runs) == 5 * 7 * 2
    faulty = runs[runs.fault == "faulty"]
    assert sorted(set(zip(faulty.fault_x0_cm, faulty.fault_theta0_deg, strict=True))) == sorted(
        set(zip(faulty.x_cm, faulty.theta_deg, strict=True))
    )
    assert runs[runs.fault == "none"].n_faults.eq(0).all() and faulty.n_faults.eq(1).all()
    # the rows reproduce alone: placement (280, 90) is configuration 4, replicate 1, seed (4, 1)
    one = runs[(runs.x_cm == 280) & (runs.theta_deg == 90) & (runs.policy == "acr") & (runs.rep == 1)].iloc[0]
    assert one.config == 4
    p = load_scenario("paper").with_overrides(
        {"duration_s": 300.0, "policy": "acr", "faults": [Fault(x_cm=280.0, theta_deg=90.0)]}
    )
    alone = run_replicate(p, np.random.SeedSequence(3, spawn_key=(4, 1))).summary
    assert one.pellets_at_30min == alone["pellets_at_30min"] and one.fault_x_cm == alone["fault_x_cm"]
    # --replot redraws the heatmaps from the tables alone, byte for byte what the run drew
    drawn = {png.name: png.read_bytes() for png in out.glob("*_heatmap.png")}
    for png in out.glob("*_heatmap.png"):
        png.unlink()
    assert fault_position.main([*argv, "--replot"]) == 0
    assert {png.name: png.read_bytes() for png in out.glob("*_heatmap.png")} == drawn and len(drawn) == 4
    # gain.csv: the paired differences and their verdicts, recomputed from runs.parquet
    gain = pd.read_csv(out / "gain.csv")
    pols = ("acr", "acr_share", "push_always", "push_fixed", "oracle", "acr_trips")
    assert len(gain) == 4 * 6 and set(gain.policy) == set(pols)
    for pol in pols:
        ref = _paired(faulty, ["x_cm", "theta_deg"], pol).sort_values(["x_cm", "theta_deg"]).reset_index(drop=True)
        got = gain[gain.policy == pol].sort_values(["x_cm", "theta_deg"]).reset_index(drop=True)
        np.testing.assert_allclose(got["diff"], ref["diff"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.diff_lo, ref.lo, rtol=1e-12, atol=1e-12, equal_nan=True)
        want = np.where(ref.lo > 0, "helps", np.where(ref.hi < 0, "hurts", "no detectable difference"))
        assert list(got.verdict) == list(want)
    # ablation.csv: ACR - ablation per placement, paired on seeds, recomputed by hand
    ab = pd.read_csv(out / "ablation.csv")
    for ctl in ("push_always", "push_fixed", "oracle", "acr_trips"):
        ref = _paired(faulty, ["x_cm", "theta_deg"], "acr", reference=ctl).sort_values(["x_cm", "theta_deg"])
        got = ab[(ab.reference == ctl) & (ab.scope == "placement")].sort_values(["x_cm", "theta_deg"])
        np.testing.assert_allclose(got["diff"], ref["diff"], rtol=0, atol=1e-12)
        pooled = ab[(ab.reference == ctl) & (ab.scope == "all placements")].iloc[0]
        assert pooled.n == 4 * 2 and pooled["diff"] == pytest.approx(ref["diff"].mean(), abs=1e-12)
    assert "ACR against its ablations" in (out / "summary.md").read_text()
    cells = pd.read_csv(out / "cells.csv")
    mean = faulty.groupby(["policy", "x_cm", "theta_deg"]).pellets_at_30min.mean()
    np.testing.assert_allclose(cells.set_index(["policy", "x_cm", "theta_deg"]).pellets.loc[mean.index], mean)
    for png in ("pellets_heatmap", "ratio_heatmap", "displacement_heatmap", "final_angle_heatmap"):
        _png_ok(out / f"{png}.png")
    assert "No faulty robot" in (out / "summary.md").read_text()
    assert _provenance(out, "fault_position", argv)["details"]["x_cm"] == [60.0, 280.0]


def test_policies_of_a_configuration_share_seeds(tmp_path):
    # the paired design: every policy of a configuration runs under SeedSequence(root, (config, rep))
    base = load_scenario("paper").with_overrides({"duration_s": 120.0})
    configs = [({"c": 0}, {"n_robots": 3}), ({"c": 1}, {"n_robots": 4})]
    rows, labels, seed_by = study.design(configs, ["baseline", "acr"])
    assert seed_by == ["n_robots"] and labels.config.tolist() == [0, 0, 1, 1]
    ns = study.parse(study.parser("x"), ["--replicates", "2", "--seed", "5", "--out", str(tmp_path), "--quiet",
                                        "--workers", "1"], study="x", replicates=2)  # fmt: skip
    df, _ = study.run("t", base, rows, ns, seed_by=seed_by)
    assert df.seed_group.tolist() == [0, 0, 0, 0, 1, 1, 1, 1]
    want = run_replicate(
        base.with_overrides({"policy": "acr", "n_robots": 4}), np.random.SeedSequence(5, spawn_key=(1, 1))
    )
    got = df[(df.policy == "acr") & (df.n_robots == 4) & (df.replicate == 1)].iloc[0]
    assert got.total_pellets == want.summary["total_pellets"] and got.contacts_robot == want.summary["contacts_robot"]
    ns.workers, ns.scheduler = 2, "processes"
    again, _ = study.run("t", base, rows, ns, seed_by=seed_by)  # sequential equals parallel
    cols = [c for c in df.columns if c != "wall_s"]
    pd.testing.assert_frame_equal(df[cols], again[cols])


def test_the_engine_option_reaches_the_sweeps_and_the_provenance(tmp_path):
    base = load_scenario("paper").with_overrides({"duration_s": 30.0})
    rows, _, seed_by = study.design([({"c": 0}, {"n_robots": 2})], ["baseline"])
    argv = ["--replicates", "1", "--out", str(tmp_path), "--quiet", "--workers", "1"]
    assert study.parse(study.parser("x"), argv, study="x", replicates=1).engine == "runs"  # the default
    ns = study.parse(study.parser("x"), [*argv, "--engine", "hops"], study="x", replicates=1)
    study.run("t", base, rows, ns, seed_by=seed_by)
    manifest = json.loads((tmp_path / "runs" / "t" / "sweep.json").read_text())
    assert manifest["engine"] == "hops" and manifest["details"]["engines"] == ["hops"]
    study.write_provenance(tmp_path, "x", ns, base, {})
    prov = json.loads((tmp_path / "provenance.json").read_text())
    assert prov["engine"] == "hops" and prov["details"]["options"]["engine"] == "hops"
    ns.engine, ns.resume = "runs", True  # a resumed study may run on another engine
    study.run("t", base, rows, ns, seed_by=seed_by)
    manifest = json.loads((tmp_path / "runs" / "t" / "sweep.json").read_text())
    assert manifest["details"]["engines"] == ["hops", "runs"]


def _km(durations: np.ndarray, events: np.ndarray) -> dict[float, float]:
    """Product-limit estimate S(t) at each distinct time, by hand."""
    s, out = 1.0, {}
    for t in np.unique(durations):
        at_risk = (durations >= t).sum()
        d = ((durations == t) & events).sum()
        s *= 1 - d / at_risk
        out[float(t)] = s
    return out


def _logrank_two(t1, e1, t2, e2) -> float:
    """The two-sample log-rank chi-square statistic, by hand."""
    t = np.concatenate([t1, t2])
    e = np.concatenate([e1, e2]).astype(bool)
    g = np.concatenate([np.zeros(len(t1)), np.ones(len(t2))])
    o_minus_e = var = 0.0
    for u in np.unique(t[e]):
        n = (t >= u).sum()
        n1 = ((t >= u) & (g == 0)).sum()
        d = ((t == u) & e).sum()
        d1 = ((t == u) & e & (g == 0)).sum()
        o_minus_e += d1 - d * n1 / n
        var += d * (n1 / n) * (1 - n1 / n) * (n - d) / (n - 1) if n > 1 else 0.0
    return o_minus_e**2 / var if var > 0 else math.nan


def test_recovery_end_to_end(tmp_path):
    out = tmp_path / "rec"
    argv = ["--replicates", "3", "--times", "200", "--k", "1,2", "--duration", "900", "--out", str(out), *TINY]
    assert recovery.main(argv) == 0
    runs = pd.read_parquet(out / "runs.parquet")
    assert len(runs) == 3 * 2 * 3 * 3  # zones x k x policies x replicates
    struck = runs[runs.n_failed > 0]
    assert len(struck) > 0.8 * len(runs)
    # failures strike no earlier than allowed, inside their zone, and never more than k
    assert (struck.failure_s >= struck.at_s).all()
    assert ((struck.failure_x_cm >= struck.zone_lo_cm) & (struck.failure_x_cm <= struck.zone_hi_cm)).all()
    assert (runs.n_failed <= runs.k).all()
    deposits = pd.read_parquet(out / "deposits.parquet")
    totals = deposits.groupby("run").pellets.sum().reindex(runs.run, fill_value=0.0)
    np.testing.assert_array_equal(totals.to_numpy(), runs.total_pellets.to_numpy(float))
    # km.csv is the product-limit estimate of the defined runs, group by group
    km = pd.read_csv(out / "km.csv")
    d = runs[runs.defined]
    checked = 0
    for (k, zone, pol), g in d.groupby(["k", "zone", "policy"]):
        want = _km(g.recovery_s.to_numpy(float), g.recovered.to_numpy(bool))
        got = km[(km.k == k) & (km.zone == zone) & (km.policy == pol)]
        for t, s in want.items():
            row = got[np.isclose(got.time_s, t)]
            assert len(row) == 1 and row.survival.iloc[0] == pytest.approx(s, abs=1e-12), (k, zone, pol, t)
            checked += 1
    assert checked >= 10
    # logrank.csv: the baseline-acr statistic per stratum, by hand
    lr = pd.read_csv(out / "logrank.csv")
    assert set(lr.pair) == {"all", "baseline-acr", "baseline-acr_share"}
    pairs = lr[lr.pair == "baseline-acr"]
    for r in pairs.itertuples():
        g = d[(d.k == r.k) & (d.zone == r.zone)]
        a, b = g[g.policy == "acr"], g[g.policy == "baseline"]
        want = _logrank_two(a.recovery_s.to_numpy(float), a.recovered.to_numpy(), b.recovery_s.to_numpy(float),
                            b.recovered.to_numpy())  # fmt: skip
        if math.isfinite(want):
            assert r.statistic == pytest.approx(want, rel=1e-9)
            assert r.p_value == pytest.approx(sps.chi2.sf(want, 1), rel=1e-9)
    for png in ("km_curves", "rate_traces"):
        _png_ok(out / f"{png}.png")
    prov = _provenance(out, "recovery", argv)
    assert prov["details"]["recovery"] == {"window_s": 300.0, "pre_window_s": 300.0, "fraction": 0.8}


def test_sensing_end_to_end(tmp_path):
    out = tmp_path / "sens"
    argv = ["--replicates", "2", "--sobol-n", "4", "--sobol-replicates", "2", "--duration", "300", "--out", str(out)]
    assert sensing.main([*argv, *TINY]) == 0
    oat_runs = pd.read_parquet(out / "oat_runs.parquet")
    oat = pd.read_csv(out / "oat.csv")
    assert set(oat.parameter) == set(sensing.PARAMS)
    assert set(oat[oat.parameter == "contact_map.decay"].policy) == {"acr"}
    assert set(oat[oat.parameter == "sensing.misread_probability"].policy) == {"acr", "baseline"}
    # oat.csv: mean and 95% t half-width of the runs of each level, by hand
    g = oat_runs.groupby(["parameter", "level", "policy"]).pellets_at_30min
    mean, sd, n = g.mean(), g.std(ddof=1), g.size()
    got = oat.set_index(["parameter", "level", "policy"]).loc[mean.index]
    np.testing.assert_allclose(got["mean"], mean)
    np.testing.assert_allclose(got.ci, sps.t.ppf(0.975, n - 1) * sd / np.sqrt(n), equal_nan=True)
    torn = pd.read_csv(out / "tornado.csv")
    acr = oat[oat.policy == "acr"]
    span = acr.groupby("parameter")["mean"].agg(lambda m: m.max() - m.min())
    np.testing.assert_allclose(torn.set_index("parameter").span.loc[span.index], span)
    assert torn.span.is_monotonic_decreasing
    idx = pd.read_csv(out / "sobol_indices.csv")
    assert set(idx.parameter) == set(sensing.PARAMS)
    # the indices are defined exactly when the averages' variance exceeds the replicate noise left
    # in them (V_m > 0, by hand from the raw sweep); a design this small may be all noise
    from acr_des import sweep

    g = sweep.load(out / "runs" / "sobol").groupby("row").pellets_at_30min
    f = g.mean().to_numpy(float).reshape(-1, len(sensing.PARAMS) + 2)
    v_m = np.var(np.concatenate([f[:, 0], f[:, -1]]), ddof=1) - (g.var(ddof=1) / g.size()).mean()
    if v_m > 0:
        assert idx[["S1", "ST"]].notna().all().all()
        cols = ["S1", "S1_lo", "S1_hi", "ST", "ST_lo", "ST_hi"]
        assert ((idx[cols] >= 0) & (idx[cols] <= 1)).all().all(), "indices and intervals on [0, 1]"
        assert (idx.S1_lo <= idx.S1).all() and (idx.ST <= idx.ST_hi).all()
    else:
        assert idx[["S1", "ST"]].isna().all().all(), (v_m, idx)
    design = pd.read_csv(out / "sobol_design.csv")
    assert len(design) == 4 * (len(sensing.PARAMS) + 2)
    for name, (_, _, (lo, hi)) in sensing.PARAMS.items():
        assert design[name].between(lo, hi).all()
    # each design point's output is the mean of its replicates in the raw sweep
    raw = sweep.load(out / "runs" / "sobol")
    per_point = raw.groupby("row").pellets_at_30min.mean().to_numpy()
    np.testing.assert_allclose(design.pellets_at_30min.to_numpy(), per_point)
    for png in ("oat_curves", "tornado", "sobol_indices"):
        _png_ok(out / f"{png}.png")


def test_crowding_end_to_end(tmp_path):
    out = tmp_path / "crowd"
    argv = ["--robots", "2,5", "--replicates", "2", "--duration", "300", "--out", str(out), *TINY]
    assert crowding.main(argv) == 0
    runs = pd.read_parquet(out / "runs.parquet")
    assert len(runs) == 2 * 2 * 3 * 2
    assert runs.n_robots.tolist() == sorted(runs.n_robots, reverse=True)
    assert runs.groupby("fault").n_faults.max().to_dict() == {"faulty robot": 1, "no fault": 0}
    means = pd.read_csv(out / "means.csv")
    assert len(means) == 2 * 3 * 2
    want = runs.groupby(["n_robots", "policy", "fault"]).pellets_at_30min.mean()
    got = means.set_index(["n_robots", "policy", "fault"])
    np.testing.assert_allclose(got["mean"].loc[want.index], want)
    np.testing.assert_allclose(got.per_robot.loc[want.index], want / want.index.get_level_values("n_robots"))
    gain = pd.read_csv(out / "gain.csv")
    np.testing.assert_allclose(
        gain.ratio, (gain.mean_policy / gain.mean_ref).where(gain.mean_ref > 0)
    )  # NaN: no reference
    np.testing.assert_allclose(gain.ratio_lo, (gain.mean_ref + gain.diff_lo) / gain.mean_ref)
    share = pd.read_csv(out / "share_vs_acr.csv")
    assert len(share) == 4
    wide = runs.pivot_table(index=["n_robots", "fault", "rep"], columns="policy", values="pellets_at_30min")
    diff = (wide.acr_share - wide.acr).groupby(level=["n_robots", "fault"]).mean()
    np.testing.assert_allclose(share.set_index(["n_robots", "fault"])["diff"].loc[diff.index], diff)
    _png_ok(out / "crowding.png")


STABLE_SKIP = {"provenance.json"}


def _committed_files(out: Path) -> dict[str, bytes]:
    """Every file a study commits: all but provenance.json and the runs/ and timing/ folders."""
    return {
        p.relative_to(out).as_posix(): p.read_bytes()
        for p in sorted(out.rglob("*"))
        if p.is_file() and p.name not in STABLE_SKIP and p.relative_to(out).parts[0] not in ("runs", "timing")
    }


def test_a_study_run_twice_writes_the_same_bytes(tmp_path):
    out = tmp_path / "crowd"
    argv = ["--robots", "2,3", "--replicates", "2", "--duration", "240", "--out", str(out), *TINY]
    assert crowding.main(argv) == 0
    first = _committed_files(out)
    assert {"runs.parquet", "means.csv", "gain.csv", "crowding.png", "summary.md"} <= set(first)
    assert crowding.main(argv) == 0  # starts afresh: the sweep reruns
    assert _committed_files(out) == first


def _study_main(script: str, argv: list[str], monkeypatch, capsys) -> tuple[int, str, str]:
    """Run ``studies/<script>``'s ``main(argv)`` in this process as if from the command line.

    ``sys.argv[0]`` is the script (the studies name themselves from it in --help and errors) and
    the help text is 80 columns wide, as in a terminal-less subprocess. Returns (exit code, stdout,
    stderr), the code from a ``SystemExit`` (argparse, one-line errors) or from ``main``'s return.
    """
    module = importlib.import_module(Path(script).stem)  # studies/ is on sys.path
    monkeypatch.setattr(sys, "argv", [str(STUDIES / script), *argv])
    monkeypatch.setenv("COLUMNS", "80")
    capsys.readouterr()
    try:
        code = module.main(argv)
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(
    "script,args,needle",
    [
        ("fault_position.py", ["--x", "299", "--theta", "0"], "faults.x_cm"),
        ("fault_position.py", ["--theta", "100"], "--theta"),
        ("fault_position.py", ["--replicates", "0"], "--replicates"),
        ("recovery.py", ["--k", "9"], "--k"),
        ("recovery.py", ["--fraction", "1.5"], "--fraction"),
        ("recovery.py", ["--zones", "500,600"], "--zones"),
        ("sensing.py", ["--sobol-n", "10"], "power of 2"),
        ("fault_position.py", ["--replot"], "cells.csv, gain.csv not under --out"),
        ("scaling.py", ["--replot", "--part", "size"], "size_means.csv not under --out"),
        ("sensing.py", ["--duration", "inf"], "--duration"),
        ("crowding.py", ["--robots", "two"], "--robots"),
        ("crowding.py", ["--scenario", "nope"], "nope"),
        ("crowding.py", ["--replicates", "x"], "--replicates"),
        ("scaling.py", ["--duration", "inf"], "--duration"),
        ("anova.py", ["--scheduler", "nope"], "--scheduler"),
        ("anova.py", ["--engine", "warp"], "--engine = 'warp' is not an engine"),
        ("scaling.py", ["--engine", "hop"], "--engine = 'hop' is not an engine"),
        ("calibrate.py", ["--engine", ""], "--engine = '' is not an engine"),
        ("discrimination.py", ["--wall-rates", "2"], "--wall-rates"),
        ("discrimination.py", ["--boot", "0"], "--boot"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, script, args, needle, monkeypatch, capsys):
    code, _, err = _study_main(script, [*args, "--out", str(tmp_path / "x"), "--quiet"], monkeypatch, capsys)
    assert code == 2, err
    assert err.strip().count("\n") == 0 and needle in err, err
    assert err.startswith(f"{Path(script).stem}: error: ")


@pytest.mark.parametrize("script", ["anova.py", "scaling.py", "fault_position.py", "recovery.py", "sensing.py",
                                    "crowding.py", "claims.py", "calibrate.py", "early_phase.py",
                                    "discrimination.py", "curriculum.py", "infer.py"])  # fmt: skip
def test_out_as_a_file_is_one_line_and_exit_2(tmp_path, script, monkeypatch, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    code, _, err = _study_main(script, ["--out", str(f), "--quiet"], monkeypatch, capsys)
    assert code == 2 and err.count("\n") == 1 and "is a file" in err, err


# claims and calibrate keep seed ranges of their own (fresh seeds; the fit's seeds), README "Studies"
SEED_DEFAULT = {"claims.py": 303, "calibrate.py": 101, "early_phase.py": 404, "infer.py": 2500}


@pytest.mark.parametrize("script", ["anova.py", "scaling.py", "fault_position.py", "recovery.py", "sensing.py",
                                    "crowding.py", "claims.py", "calibrate.py", "early_phase.py",
                                    "discrimination.py", "curriculum.py", "infer.py"])  # fmt: skip
def test_one_vocabulary_with_defaults_in_help(script, monkeypatch, capsys):
    code, text, _ = _study_main(script, ["--help"], monkeypatch, capsys)
    assert code == 0
    for option in ("--replicates", "--seed", "--out", "--workers", "--quiet", "--resume", "--scheduler", "--engine"):
        assert option in text, (script, option)
    for old in ("--reps", "--trials", "--no-progress", "--fresh"):
        assert old not in text, (script, old)
    assert f"(default: {SEED_DEFAULT.get(script, 0)})" in text and "(default: processes)" in text
    assert "{runs,hops}" in text and "(default: runs)" in text
