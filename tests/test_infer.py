"""studies/infer.py: its options, its tables on constructed posteriors, a tiny run, a resume after a kill."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from acr_des.params.priors import PRIORS, Prior

STUDIES = Path(__file__).resolve().parents[1] / "studies"
sys.path.insert(0, str(STUDIES))
import infer  # noqa: E402

TINY = ["--workers", "1", "--quiet", "--quick", "--population", "10", "--replicates", "1", "--models", "default"]


def run_main(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    capsys.readouterr()
    try:
        code = infer.main(argv)
    except SystemExit as e:
        code = int(e.code or 0)
    return code, capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["--models", "issue17"], "--models"),
        (["--models", "default,nonsense"], "--models"),
        (["--population", "1"], "--population"),
        (["--generations", "0"], "--generations"),
        (["--max-simulations", "-1"], "--max-simulations"),
        (["--seed", "-3"], "--seed"),
    ],
)
def test_bad_options_end_in_one_line_naming_the_option(argv, names, tmp_path, capsys) -> None:
    code, err = run_main([*argv, "--out", str(tmp_path / "o")], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and names in lines[0], err
    assert "Traceback" not in err


def test_a_particles_seed_depends_on_its_values_not_their_order() -> None:
    a = {"x": 0.25, "y": 3.0}
    assert infer.particle_key(a) == infer.particle_key({"y": 3.0, "x": 0.25})
    assert infer.particle_key(a) != infer.particle_key({"x": 0.25, "y": 3.0000001})
    assert 0 <= infer.particle_key(a) < 2**64


def test_dotted_names_survive_pyabcs_parameter_names() -> None:
    for name in PRIORS:
        assert infer.unflat(infer.flat(name)) == name and "." not in infer.flat(name)


def test_identifiability_says_identified_only_for_a_narrow_posterior() -> None:
    rng = np.random.default_rng(0)
    n = 2000
    priors = {
        "a": Prior("uniform", 0.0, 1.0, "t"),
        "b": Prior("uniform", 0.0, 1.0, "t"),
        "c": Prior("loguniform", 0.1, 10.0, "t"),
    }
    post = pd.DataFrame(
        {
            "a": rng.normal(0.5, 0.05, n),  # 90 % interval 0.16 of the prior's 0.9
            "b": rng.uniform(0.0, 1.0, n),  # the prior itself
            "c": np.exp(rng.uniform(np.log(0.1), np.log(10.0), n)),  # the prior, on its log scale
            "weight": np.full(n, 1.0 / n),
        }
    )
    t = infer.identifiability(post, priors).set_index("parameter")
    assert t.loc["a", "verdict"] == "identified" and t.loc["a", "width_ratio"] == pytest.approx(0.183, abs=0.02)
    assert t.loc["b", "verdict"] == "not identified by the paper's data" and t.loc["b", "width_ratio"] > 0.95
    assert t.loc["c", "width_ratio"] > 0.95  # read in log: a loguniform posterior is as wide as its prior


def test_the_point_estimate_is_the_weighted_median_rounded() -> None:
    post = pd.DataFrame({"a": [0.1, 0.2, 0.9], "b": [1.0, 2.0, 3.0], "weight": [0.1, 0.1, 0.8]})
    point = infer.point_estimate(post, ["a", "b"])
    assert point == {"a": 0.74, "b": 2.78}  # midpoint rule: 0.2 + (0.5 - 0.15) / (0.6 - 0.15) * 0.7, rounded
    post["weight"] = [1 / 3] * 3
    assert infer.point_estimate(post, ["a", "b"]) == {"a": 0.2, "b": 2.0}


def test_the_defaults_are_the_committed_posteriors_point_estimate() -> None:
    """The calibrated defaults (acr_des/params/groups.py) are point.toml, and point.toml is the posterior's median.

    Both checked on the committed files, so neither a hand-edited default nor a stale point.toml passes.
    """
    from acr_des import load_scenario, study

    folder = STUDIES.parent / "data" / "results" / "inference"
    point = study.read_overrides(folder / "point.toml")
    assert point == infer.point_estimate(pd.read_parquet(folder / "posterior.parquet"))
    assert set(point) == set(infer.calibrated_names())
    flat = load_scenario("paper").flat()
    assert {k: flat[k] for k in point} == point


def test_identifiability_reads_the_weights() -> None:
    x = np.linspace(0.0, 1.0, 1001)
    w = np.where(np.abs(x - 0.3) < 0.05, 1.0, 1e-9)
    post = pd.DataFrame({"a": x, "weight": w / w.sum()})
    t = infer.identifiability(post, {"a": Prior("uniform", 0.0, 1.0, "t")})
    assert t.width_ratio.iloc[0] < 0.15 and t["median"].iloc[0] == pytest.approx(0.3, abs=0.02)
    assert t.verdict.iloc[0] == "identified" and t.ess.iloc[0] == pytest.approx(101, abs=2)


def test_a_narrow_posterior_of_a_few_heavy_particles_is_undecided() -> None:
    x = np.linspace(0.0, 1.0, 200)
    w = np.where(np.abs(x - 0.3) < 0.02, 1.0, 1e-9)  # about 8 particles carry all the weight
    t = infer.identifiability(pd.DataFrame({"a": x, "weight": w / w.sum()}), {"a": Prior("uniform", 0.0, 1.0, "t")})
    assert t.verdict.iloc[0].startswith("undecided (effective sample size")
    w[0] = 1.0  # one heavy particle far away: the interval widens, yet still only a few particles carry it
    t = infer.identifiability(pd.DataFrame({"a": x, "weight": w / w.sum()}), {"a": Prior("uniform", 0.0, 1.0, "t")})
    assert t.verdict.iloc[0].startswith("undecided")


def test_held_out_measures_read_the_right_runs() -> None:
    r = {
        (c, p): np.array([v])
        for c, p, v in [
            ("paper", "acr", 10.0),
            ("paper", "baseline", 5.0),
            ("paper", "push_always", 12.0),
            ("paper", "push_fixed", 7.0),
            ("face_perpendicular", "acr", 4.0),
            ("face_perpendicular", "baseline", 3.0),
            ("home_parallel", "acr", 12.0),
            ("home_parallel", "baseline", 11.0),
            ("six_robots", "acr", 12.0),
            ("six_robots", "baseline", 8.0),
            ("midrun_failure", "acr", 14.0),
            ("midrun_failure", "baseline", 12.5),
        ]
    }
    got = {h.claim: h.measure(r) for h in infer.HELDOUT}
    assert got == pytest.approx({"C17": -4.0, "C18": -0.5, "C21": 6.0, "C31": 1.5, "C27": -2.0, "C28": 3.0})


def _generations(db: Path) -> list[int]:
    with sqlite3.connect(db) as con:
        return [int(t) for (t,) in con.execute("select t from populations where t >= 0 order by t")]


@pytest.mark.slow
def test_a_tiny_inference_end_to_end_is_deterministic(tmp_path, capsys) -> None:
    outs = []
    for k in range(2):
        out = tmp_path / f"i{k}"
        code, err = run_main([*TINY, "--generations", "2", "--out", str(out)], capsys)
        assert code == 0, err
        outs.append(out)
    for name in (
        "posterior.parquet",
        "identifiability.csv",
        "ppc.csv",
        "heldout.csv",
        "generations.csv",
        "point.toml",
        "summary.md",
        "marginals.png",
        "pairs.png",
        "provenance.json",
    ):
        assert (outs[0] / name).is_file(), name
    post = pd.read_parquet(outs[0] / "posterior.parquet")
    assert len(post) == 10 and post.weight.sum() == pytest.approx(1.0)
    assert set(pd.read_csv(outs[0] / "identifiability.csv").parameter) == set(post.columns) - {"weight"}
    assert pd.read_csv(outs[0] / "generations.csv").generation.tolist() == [0, 1]
    pd.testing.assert_frame_equal(post, pd.read_parquet(outs[1] / "posterior.parquet"))  # --workers 1: the same


@pytest.mark.slow
def test_a_killed_inference_resumes_without_doubling_a_generation(tmp_path) -> None:
    out = tmp_path / "k"
    db = out / "runs" / "inference.db"
    cmd = [sys.executable, str(STUDIES / "infer.py"), *TINY, "--generations", "3", "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(STUDIES.parent)}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 300
    try:
        while time.monotonic() < deadline and not (db.exists() and _safe_generations(db)):
            assert proc.poll() is None, "the run ended before it could be killed"
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    first = _generations(db)
    assert first and first[-1] < 2, first  # killed after its first generation(s), before the end
    done = subprocess.run([*cmd, "--resume"], env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert _generations(db) == [0, 1, 2]  # continued, none doubled
    assert pd.read_csv(out / "generations.csv").generation.tolist() == [0, 1, 2]


def _safe_generations(db: Path) -> list[int]:
    try:
        return _generations(db)
    except sqlite3.Error:  # the table is not made yet, or the writer holds the lock
        return []


# --- studies/claims.py --posterior: claims with probabilities -------------------------------------------------

import claims  # noqa: E402


def _posterior(path: Path) -> Path:
    pd.DataFrame(
        {"fault_physics.friction": [0.1, 0.9], "wait_limit_s": [100.0, 200.0], "weight": [1.0, 0.0]}
    ).to_parquet(path)
    return path


def test_posterior_draws_follow_the_weights_and_the_seed(tmp_path) -> None:
    path = _posterior(tmp_path / "p.parquet")
    d = claims.posterior_draws(path, 5, 1)
    assert d == [{"fault_physics.friction": 0.1, "wait_limit_s": 100.0}] * 5  # the weightless particle never
    assert claims.posterior_draws(path, 5, 1) == d


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--posterior", "missing.parquet"], "--posterior"),
        (["--draws", "0"], "--draws"),
        (["--draw-replicates", "2"], "--draw-replicates"),
    ],
)
def test_claims_posterior_options_are_checked(extra, needle, tmp_path, capsys) -> None:
    post = _posterior(tmp_path / "p.parquet")
    argv = ["--posterior", str(post), *extra, "--quiet", "--out", str(tmp_path / "o")]
    with pytest.raises(SystemExit) as e:
        claims.parse_args(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert e.value.code == 2 and len(err) == 1 and needle in err[0]


def test_the_claims_table_shows_the_posterior_share_only_when_asked() -> None:
    row = {
        "id": "C01",
        "claim": "c",
        "where": "w",
        "paper_value": "2x",
        "model_value": 1.9,
        "ci_low": 1.8,
        "ci_high": 2.0,
        "rule": "r",
        "verdict": "reproduced",
        "fitted": "yes",
        "note": "n",
    }
    plain = claims.markdown(pd.DataFrame([row]))
    assert "P(holds)" not in plain
    shown = claims.markdown(pd.DataFrame([{**row, "posterior_share": 0.75, "posterior_draws": 20}]))
    assert "P(holds)" in shown and "| 0.75 of 20 |" in shown
    assert shown.splitlines()[0].count("|") == shown.splitlines()[1].count("|")


@pytest.mark.slow
def test_claims_over_posterior_draws_add_a_share_per_claim(tmp_path) -> None:
    out = tmp_path / "c"
    post = _posterior(tmp_path / "p.parquet")
    argv = ["--replicates", "4", "--duration", "1080", "--workers", "1", "--quiet", "--out", str(out)]
    assert claims.main([*argv, "--posterior", str(post), "--draws", "2", "--draw-replicates", "4"]) == 0
    t = pd.read_csv(out / "claims.csv")
    assert list(t.columns[-3:]) == ["posterior_share", "posterior_value_share", "posterior_draws"]
    assert t.posterior_value_share[t.posterior_draws > 0].between(0, 1).all()
    testable = t.posterior_draws > 0
    assert testable.any() and t.posterior_share[testable].between(0, 1).all()
    assert set(t.posterior_share[testable] * 2) <= {0.0, 1.0, 2.0}  # two draws: shares of 0, 1/2, 1


def test_the_summary_names_what_is_identified_and_what_the_paper_lies_outside_of(tmp_path) -> None:
    args = infer.parse_args(["--quick", "--out", str(tmp_path / "s"), "--quiet"])
    t = {
        "identifiability": pd.DataFrame({"parameter": ["a", "b"], "verdict": ["identified", "not identified x"]}),
        "ppc": pd.DataFrame({"statistic": ["s1", "s2"], "paper_inside_90": [False, True]}),
        "heldout": pd.DataFrame({"claim": ["C17"]}),
        "generations": pd.DataFrame({"generation": [0, 1]}),
        "models": pd.DataFrame({"generation": [0, 1], "model": ["default", "issue17"], "probability": [0.5, 0.5]}),
    }
    text = infer.summary(args, t, 100, 50, 12, 6, 60.0)
    assert "identified: a; not identified x: b." in text
    assert "predictive interval: outside: s1; inside: s2." in text
    assert "2 generations" in text and "100 simulated experiments" in text
    assert "Point estimate" not in text
    text = infer.summary(args, t, 100, 50, 12, 6, 60.0, point={"fault_physics.body_resistance": 0.54})
    assert "## Point estimate (point.toml" in text and "`fault_physics.body_resistance` = 0.54" in text


def test_the_proposal_draws_its_prior_share_from_the_unit_box_and_its_density_keeps_that_floor() -> None:
    """A particle far from the last generation is proposed about as often as the prior share says, and weighed by it."""
    rng = np.random.default_rng(7)
    cloud = pd.DataFrame(rng.normal(0.5, 0.01, (50, 3)), columns=list("abc"))  # a last generation bunched at the centre
    kernel = infer.defensive_kernel()
    kernel.fit(cloud, np.full(50, 1 / 50))
    corner = pd.Series({"a": 0.02, "b": 0.98, "c": 0.02})
    # the kernel part is nil at a corner: the density is the prior's share of the unit box's 1
    assert kernel.pdf(corner) == pytest.approx(infer.PRIOR_SHARE, rel=1e-9)
    assert kernel.pdf(cloud.iloc[0]) > 100 * infer.PRIOR_SHARE
    np.random.seed(11)  # pyabc proposes from NumPy's global generator
    n = 4000
    draws = pd.DataFrame([dict(kernel.rvs_single()) for _ in range(n)])
    far = float((draws.sub(0.5).abs() > 0.2).any(axis=1).mean())
    # only prior draws land that far; a uniform draw stays within 0.3-0.7 in all three with chance 0.4^3
    expected = infer.PRIOR_SHARE * (1 - 0.4**3)
    sd = (expected * (1 - expected) / n) ** 0.5
    assert abs(far - expected) < 4 * sd, (far, expected)


def test_an_estimate_is_in_its_rules_region_by_the_rules_own_bounds() -> None:
    t = pd.DataFrame(
        {
            "model_value": [1.9, 2.5, 1.2, 0.8, -0.5, 0.2, np.nan],
            "rule_kind": ["ci_inside", "ci_inside", "ci_above", "ci_above", "ci_below", "ci_below", "ci_above"],
            "rule_lo": [1.6, 1.6, 1.0, 1.0, np.nan, np.nan, 1.0],
            "rule_hi": [2.4, 2.4, np.nan, np.nan, -0.05, -0.05, np.nan],
        }
    )
    assert claims.value_in_region(t).tolist() == [True, False, True, False, True, False, False]


def test_a_second_inference_into_a_busy_folder_stops_in_one_line_and_keeps_the_first_ones_history(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from acr_des.sweep.lock import FolderLock

    runs = tmp_path / "runs"
    runs.mkdir()
    (runs / ".study").write_text('{"study": "inference"}')  # the folder is the inference's (acr_des.study.folder)
    db = runs / "inference.db"
    db.write_bytes(b"the first run's history")
    with FolderLock(runs):  # the first inference, still running
        code, err = run_main([*TINY, "--out", str(tmp_path)], capsys)
    assert code == 2 and "in use" in err and len(err.strip().splitlines()) == 1
    assert db.read_bytes() == b"the first run's history"
