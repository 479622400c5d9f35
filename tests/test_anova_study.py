"""studies/anova.py end to end with a small --trials, its bad-input exits, and sequential = parallel."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from scipy import stats as sps

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "studies" / "anova.py"


def _load_module():
    spec = importlib.util.spec_from_file_location("anova_study", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["anova_study"] = mod  # worker processes unpickle run_trial by this name
    spec.loader.exec_module(mod)
    return mod


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=120, cwd=ROOT)


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("anova")
    proc = _run("--trials", "6", "--draws", "40", "--boot", "200", "--workers", "2", "--no-progress", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "1. paper design" in proc.stdout and "F = 0.74, P = 0.49" in proc.stdout
    return out


def test_outputs_exist(study: Path) -> None:
    for name in ("results.csv", "results.md", "trials.csv", "bins.csv", "paper_anova.csv", "p_draws.csv", "power.csv"):
        assert (study / name).stat().st_size > 0, name
    figs = sorted(p.name for p in study.glob("*.png"))
    for name in ("fig_cumulative_3trials.png", "fig_fault_final.png", "fig_space_time.png", "fig_contact_map.png"):
        assert name in figs
    prov = json.loads((study / "provenance.json").read_text())
    assert prov["root_seed"] == 0 and prov["params"]["n_robots"] == 3 and prov["version"]
    assert prov["options"]["trials"] == 6


def test_paper_anova_agrees_with_scipy_on_the_written_bins(study: Path) -> None:
    bins = pd.read_csv(study / "bins.csv")
    anova = pd.read_csv(study / "paper_anova.csv").set_index("method")
    assert set(bins.trial) == set(range(6)) and bins.groupby(["method", "trial"]).size().eq(10).all()
    for method in ("baseline", "acr"):
        g = bins[(bins.method == method) & (bins.trial < 3)]
        ref = sps.f_oneway(*[t.pellets.to_numpy(float) for _, t in g.groupby("trial")])
        row = anova.loc[method]
        assert (row.ddof1, row.ddof2) == (2, 27)
        assert row.F == pytest.approx(ref.statistic, rel=1e-9, nan_ok=True)
        assert row.p == pytest.approx(ref.pvalue, rel=1e-9, nan_ok=True)


def test_results_table_is_consistent_with_trials(study: Path) -> None:
    res = pd.read_csv(study / "results.csv")
    trials = pd.read_csv(study / "trials.csv")
    assert list(res.columns) == [
        "part",
        "quantity",
        "method",
        "value",
        "df",
        "p",
        "ci_low",
        "ci_high",
        "detail",
        "paper",
    ]
    ratio = res[res.quantity.str.startswith("ratio") & res.part.str.contains("6 trials")].iloc[0]
    means = trials.groupby("method").pellets_at_30min.mean()
    assert ratio.value == pytest.approx(means["acr"] / means["baseline"])
    assert ratio.ci_low <= ratio.value <= ratio.ci_high
    bins = pd.read_csv(study / "bins.csv")
    totals = bins.groupby(["method", "trial"]).pellets.sum()
    assert (
        totals.to_numpy() == trials.set_index(["method", "trial"]).pellets_at_30min.loc[totals.index].to_numpy()
    ).all()
    draws = pd.read_csv(study / "p_draws.csv")
    assert len(draws) == 2 * 2 * 40 and set(draws.kind) == {"simulated trials", "control: bins shuffled across trials"}


@pytest.mark.parametrize(
    "args, word",
    [
        (["--trials", "2"], "--trials"),
        (["--bin-s", "7"], "--bin-s"),
        (["--workers", "0"], "--workers"),
        (["--scenario", "no_fault"], "faulty robot"),
        (["--scenario", "nope"], "nope"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args: list[str], word: str, tmp_path: Path) -> None:
    proc = _run(*args, "--out", str(tmp_path / "x"))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0], proc.stderr


def test_sequential_equals_parallel() -> None:
    mod = _load_module()
    from acr_des import load_scenario

    base = load_scenario("paper")
    one = mod.run_all(base, 4, 3, workers=1, progress=False)
    two = mod.run_all(base, 4, 3, workers=2, progress=False)
    drop = ["wall_s"]
    s1 = pd.DataFrame([r["summary"] for r in one]).drop(columns=drop)
    s2 = pd.DataFrame([r["summary"] for r in two]).drop(columns=drop)
    pd.testing.assert_frame_equal(s1, s2)
    assert s1.groupby("method").seed_spawn_key.nunique().eq(4).all(), "every trial its own seed"
    for a, b in zip(one, two, strict=True):
        pd.testing.assert_frame_equal(a["deposits"], b["deposits"])
