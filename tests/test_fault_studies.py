"""Each fault-tolerance study end to end on a tiny configuration, and their bad-input handling."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import matplotlib
import pandas as pd
import pytest

matplotlib.use("Agg")

STUDIES = Path(__file__).resolve().parent.parent / "studies"
sys.path.insert(0, str(STUDIES))

import _runs  # noqa: E402
import crowding  # noqa: E402
import fault_position  # noqa: E402
import recovery  # noqa: E402
import sensing  # noqa: E402

TINY = ["--workers", "1", "--no-progress", "--seed", "3"]


def _provenance(out: Path, reps: int) -> dict:
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["version"] and prov["root_seed"] == 3 and prov["reps"] == reps
    assert prov["base_params"]["tunnel_length_cm"] > 0
    return prov


def test_fault_position_end_to_end(tmp_path):
    out = tmp_path / "fp"
    argv = ["--reps", "2", "--x", "60,280", "--theta", "0,90", "--duration", "300", "--out", str(out), *TINY]
    assert fault_position.main(argv) == 0
    runs = pd.read_parquet(out / "runs.parquet")
    # 1 no-fault + 4 placements, 3 policies, 2 reps
    assert len(runs) == 5 * 3 * 2
    faulty = runs[runs.fault == "faulty"]
    assert set(zip(faulty.fault_x0_cm.round(), faulty.fault_theta0_deg, strict=True)) >= {(60.0, 0.0), (280.0, 90.0)}
    assert runs[runs.fault == "none"].n_faults.eq(0).all()
    gain = pd.read_csv(out / "gain.csv")
    assert len(gain) == 2 * 4 and set(gain.policy) == {"acr", "acr_share"}
    assert gain.verdict.isin(["helps", "hurts", "no detectable difference"]).all()
    for png in ("pellets_heatmap", "ratio_heatmap", "displacement_heatmap", "final_angle_heatmap"):
        assert (out / f"{png}.png").stat().st_size > 10_000
    assert "No faulty robot" in (out / "summary.md").read_text()
    assert _provenance(out, 2)["x_cm"] == [60.0, 280.0]


def test_policies_of_a_configuration_share_seeds():
    # the paired design: every policy of a configuration runs under SeedSequence(root, (config, rep))
    from acr_des import load_scenario

    base = load_scenario("paper").with_overrides({"duration_s": 120.0})
    tasks = _runs.build_tasks(base, [({"c": 0}, {}), ({"c": 1}, {})], ["baseline", "acr"], 2, 5)
    keys = {(t.params.policy, t.config, t.rep): _runs.seed_for(t.root_seed, t.config, t.rep).spawn_key for t in tasks}
    assert keys["baseline", 1, 1] == keys["acr", 1, 1] == (1, 1)
    assert len(set(keys.values())) == 4
    rows = _runs.run_summaries(tasks[:2], workers=1, progress=False)
    again = _runs.run_summaries(tasks[:2], workers=2, progress=False)
    pd.testing.assert_frame_equal(rows, again)  # sequential equals parallel


def test_recovery_end_to_end(tmp_path):
    out = tmp_path / "rec"
    argv = ["--reps", "3", "--times", "200", "--k", "1,2", "--duration", "900", "--out", str(out), *TINY]
    assert recovery.main(argv) == 0
    runs = pd.read_parquet(out / "runs.parquet")
    assert len(runs) == 3 * 2 * 3 * 3  # zones x k x policies x reps
    struck = runs[runs.n_failed > 0]
    assert len(struck) > 0.8 * len(runs)
    # failures strike no earlier than allowed, inside their zone, and never more than k
    assert (struck.failure_s >= struck.at_s).all()
    assert ((struck.failure_x_cm >= struck.zone_lo_cm) & (struck.failure_x_cm <= struck.zone_hi_cm)).all()
    assert (runs.n_failed <= runs.k).all()
    d = runs[runs.defined]
    assert ((d.recovery_s >= 0) & (d.recovery_s <= d.end_s - 300.0 - d.failure_s + 1e-9)).all()
    km = pd.read_csv(out / "km.csv")
    assert km.survival.between(0, 1).all() and set(km.policy) == {"baseline", "acr", "acr_share"}
    lr = pd.read_csv(out / "logrank.csv")
    assert set(lr.pair) == {"all", "baseline-acr", "baseline-acr_share"}
    assert lr.p_value.dropna().between(0, 1).all()
    for png in ("km_curves", "rate_traces"):
        assert (out / f"{png}.png").stat().st_size > 10_000
    assert _provenance(out, 3)["recovery"] == {"window_s": 300.0, "pre_window_s": 300.0, "fraction": 0.8}


def test_sensing_end_to_end(tmp_path):
    out = tmp_path / "sens"
    argv = ["--reps", "2", "--sobol-n", "4", "--sobol-reps", "1", "--duration", "300", "--out", str(out), *TINY]
    assert sensing.main(argv) == 0
    oat = pd.read_csv(out / "oat.csv")
    assert set(oat.parameter) == set(sensing.PARAMS)
    assert set(oat[oat.parameter == "contact_map.decay"].policy) == {"acr"}
    assert set(oat[oat.parameter == "sensing.misread_probability"].policy) == {"acr", "baseline"}
    idx = pd.read_csv(out / "sobol_indices.csv")
    assert set(idx.parameter) == set(sensing.PARAMS) and idx[["S1", "ST"]].notna().all().all()
    design = pd.read_csv(out / "sobol_design.csv")
    assert len(design) == 4 * (len(sensing.PARAMS) + 2)
    for name, (_, _, (lo, hi)) in sensing.PARAMS.items():
        assert design[name].between(lo, hi).all()
    for png in ("oat_curves", "tornado", "sobol_indices"):
        assert (out / f"{png}.png").stat().st_size > 10_000


def test_crowding_end_to_end(tmp_path):
    out = tmp_path / "crowd"
    argv = ["--robots", "2,5", "--reps", "2", "--duration", "300", "--out", str(out), *TINY]
    assert crowding.main(argv) == 0
    runs = pd.read_parquet(out / "runs.parquet")
    assert len(runs) == 2 * 2 * 3 * 2
    assert runs.groupby("fault").n_faults.max().to_dict() == {"faulty robot": 1, "no fault": 0}
    means = pd.read_csv(out / "means.csv")
    assert len(means) == 2 * 3 * 2
    assert len(pd.read_csv(out / "share_vs_acr.csv")) == 4
    assert (out / "crowding.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "script,args,needle",
    [
        ("fault_position.py", ["--x", "299", "--theta", "0"], "faults.x_cm"),
        ("fault_position.py", ["--reps", "0"], "--reps"),
        ("recovery.py", ["--k", "9"], "--k"),
        ("recovery.py", ["--fraction", "1.5"], "--fraction"),
        ("sensing.py", ["--sobol-n", "10"], "power of 2"),
        ("crowding.py", ["--robots", "two"], "--robots"),
        ("crowding.py", ["--scenario", "nope"], "nope"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, script, args, needle):
    proc = subprocess.run(
        [sys.executable, str(STUDIES / script), *args, "--out", str(tmp_path / "x"), "--no-progress"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and needle in proc.stderr
