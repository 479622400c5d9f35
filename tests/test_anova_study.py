"""studies/anova.py end to end with a small --replicates, its bad-input exits, and sequential = parallel.

The study runs in this process (its ``main(argv)``); the rerun that must leave every committed file
byte-identical runs the script as a command, in parallel, and is marked slow.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from acr_des import load_scenario, provenance, run_replicate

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


def _main(mod, argv: list[str]) -> tuple[int, str, str]:
    """``mod.main(argv)`` in this process, as ``python studies/anova.py ARGV`` would run it: (code, stdout, stderr).

    ``sys.argv`` is the script and ``argv`` (the study names itself and records its command from it);
    the code comes from ``main``'s return or a ``SystemExit``.
    """
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sys, "argv", [str(SCRIPT), *argv])
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = mod.main(argv)
            except SystemExit as e:
                code = e.code
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def anova():
    return _load_module()


STUDY_ARGS = ["--replicates", "6", "--draws", "40", "--boot", "200", "--quiet"]


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory, anova) -> Path:
    out = tmp_path_factory.mktemp("anova")
    code, stdout, stderr = _main(anova, [*STUDY_ARGS, "--workers", "1", "--out", str(out)])
    assert code == 0, stderr
    assert "1. paper design" in stdout and "F = 0.74, P = 0.49" in stdout
    return out


def _committed(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file() and p.name != "provenance.json"}


def test_outputs_and_their_provenance(study: Path) -> None:
    res = pd.read_csv(study / "results.csv")
    md = (study / "results.md").read_text()
    assert all(q.replace("|", "/") in md for q in res.quantity)  # the Markdown holds every row of the table
    figs = sorted(p.name for p in study.glob("*.png"))
    assert figs == sorted(
        ["fig_contact_map.png", "fig_cumulative_3trials.png", "fig_cumulative_all.png", "fig_fault_final.png",
         "fig_fault_final_all.png", "fig_p_values.png", "fig_space_time.png"]
    )  # fmt: skip
    prov = json.loads((study / "provenance.json").read_text())
    assert tuple(prov) == provenance.KEYS and prov["kind"] == "study:anova"
    assert prov["seed"] == 0 and prov["params"]["n_robots"] == 3 and prov["version"]
    assert prov["details"]["options"]["replicates"] == 6
    assert prov["command"][:3] == ["studies/anova.py", "--replicates", "6"]


def test_trials_rerun_alone_from_their_seed(study: Path) -> None:
    trials = pd.read_csv(study / "trials.csv", float_precision="round_trip")  # the floats exactly as written
    # 6 trials of the paper's two policies, of the two ablations, of oracle and acr_trips
    assert len(trials) == 36 and "wall_s" not in trials  # wall time never reaches a committed table
    for m, policy in enumerate(("baseline", "acr", "push_always", "push_fixed", "oracle", "acr_trips")):
        t = trials[trials.policy == policy].sort_values("trial")
        assert t.seed_spawn_key.tolist() == [f"{m}/{i}" for i in range(6)]
    row = trials[(trials.policy == "acr") & (trials.trial == 4)].iloc[0]
    p = load_scenario("paper").with_overrides({"policy": "acr"})
    alone = run_replicate(p, np.random.SeedSequence(0, spawn_key=(1, 4))).summary
    assert (row.pellets_at_30min, row.contacts_fault, row.fault_x_cm) == (
        alone["pellets_at_30min"],
        alone["contacts_fault"],
        alone["fault_x_cm"],
    )


@pytest.mark.slow
def test_rerun_leaves_committed_files_byte_identical(study: Path) -> None:
    """The script as a command, on two workers, rewrites what the in-process sequential run wrote, byte for byte."""
    before = _committed(study)
    proc = _run(*STUDY_ARGS, "--workers", "2", "--out", str(study))
    assert proc.returncode == 0, proc.stderr
    after = _committed(study)
    assert sorted(after) == sorted(before)
    changed = [name for name in before if before[name] != after[name]]
    assert changed == [], changed


def test_paper_anova_agrees_with_scipy_on_the_written_bins(study: Path) -> None:
    bins = pd.read_csv(study / "bins.csv")
    anova = pd.read_csv(study / "paper_anova.csv").set_index("policy")
    assert set(bins.trial) == set(range(6)) and bins.groupby(["policy", "trial"]).size().eq(10).all()
    for policy in ("baseline", "acr"):
        g = bins[(bins.policy == policy) & (bins.trial < 3)]
        ref = sps.f_oneway(*[t.pellets.to_numpy(float) for _, t in g.groupby("trial")])
        row = anova.loc[policy]
        assert (row.ddof1, row.ddof2) == (2, 27)
        assert row.F == pytest.approx(ref.statistic, rel=1e-9, nan_ok=True)
        assert row.p == pytest.approx(ref.pvalue, rel=1e-9, nan_ok=True)


def test_results_table_is_consistent_with_trials(study: Path) -> None:
    res = pd.read_csv(study / "results.csv")
    trials = pd.read_csv(study / "trials.csv", float_precision="round_trip")  # the floats exactly as written
    assert list(res.columns) == [
        "part",
        "quantity",
        "policy",
        "value",
        "df",
        "p",
        "ci_low",
        "ci_high",
        "detail",
        "paper",
    ]
    ratio = res[res.quantity.str.startswith("ratio") & res.part.str.contains("6 trials")].iloc[0]
    means = trials.groupby("policy").pellets_at_30min.mean()
    assert ratio.value == pytest.approx(means["acr"] / means["baseline"])
    assert ratio.ci_low <= ratio.value <= ratio.ci_high
    bins = pd.read_csv(study / "bins.csv")
    totals = bins.groupby(["policy", "trial"]).pellets.sum()
    assert (
        totals.to_numpy() == trials.set_index(["policy", "trial"]).pellets_at_30min.loc[totals.index].to_numpy()
    ).all()
    draws = pd.read_csv(study / "p_draws.csv")
    assert len(draws) == 2 * 2 * 40 and set(draws.kind) == {"simulated trials", "control: bins shuffled across trials"}


@pytest.mark.parametrize(
    "args, word",
    [
        (["--replicates", "2"], "--replicates"),
        (["--bin-s", "7"], "--bin-s"),
        (["--workers", "0"], "--workers"),
        (["--scenario", "no_fault"], "faulty robot"),
        (["--scenario", "nope"], "nope"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args: list[str], word: str, tmp_path: Path, anova) -> None:
    code, _, err = _main(anova, [*args, "--out", str(tmp_path / "x")])
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and word in lines[0], err


def test_sequential_equals_parallel(tmp_path: Path, anova) -> None:
    mod = anova
    base = load_scenario("paper")
    runs = []
    for workers in ("1", "2"):
        args = mod.parse_args(["--replicates", "4", "--seed", "3", "--workers", workers, "--quiet", "--out",
                               str(tmp_path / workers)])  # fmt: skip
        runs.append(mod.run_all(base, args))
    (s1, d1, x1), (s2, d2, x2) = runs
    pd.testing.assert_frame_equal(s1, s2)
    assert s1.groupby("policy").seed_spawn_key.nunique().eq(4).all(), "every trial its own seed"
    pd.testing.assert_frame_equal(d1, d2)
    for name in x1:
        pd.testing.assert_frame_equal(x1[name], x2[name])
