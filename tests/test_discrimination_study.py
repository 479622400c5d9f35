"""studies/discrimination.py end to end on a tiny grid, checked against its own runs and contacts."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
import pytest

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402

STUDIES = Path(__file__).resolve().parent.parent / "studies"
sys.path.insert(0, str(STUDIES))

import discrimination  # noqa: E402

from acr_des import load_scenario, provenance, run_replicate  # noqa: E402
from acr_des.analysis import auc  # noqa: E402

ARGV = ["--replicates", "3", "--wall-rates", "0.005,0.01", "--misread", "0.1,0.3", "--duration", "600",
        "--boot", "200", "--workers", "1", "--quiet", "--seed", "3"]  # fmt: skip


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("discrimination")
    assert discrimination.main([*ARGV, "--out", str(folder)]) == 0
    return folder


def test_runs_pair_every_policy_of_a_cell_on_one_seed(out: Path) -> None:
    runs = pd.read_parquet(out / "runs.parquet")
    assert len(runs) == 4 * 4 * 3 and set(runs.policy) == set(discrimination.POLICIES)
    # cell (0.01, 0.3) is configuration 3; its replicate 2 of oracle reruns alone from seed (3, 2)
    row = runs[(runs.config == 3) & (runs.policy == "oracle") & (runs.rep == 2)].iloc[0]
    assert (row.wall_contact_rate, row.misread_probability) == (0.01, 0.3)
    p = load_scenario("paper").with_overrides(
        {"duration_s": 600.0, "policy": "oracle", "wall_contact_rate": 0.01, "sensing.misread_probability": 0.3}
    )
    alone = run_replicate(p, np.random.SeedSequence(3, spawn_key=(3, 2)))
    assert row.pellets_at_30min == alone.summary["pellets_at_30min"]
    assert row.acr_activations == alone.summary["acr_activations"]


def test_auc_rows_are_the_auc_of_the_contacts(out: Path) -> None:
    """The default cell's ACR row, recomputed from the contacts of its three replicates run alone."""
    table = pd.read_csv(out / "auc.csv")
    assert set(table.policy) == {"acr", "acr_trips"} and set(table.contacts) == {"triggering", "all"}
    assert len(table) == 4 * 2 * 2
    got = table[(table.wall_contact_rate == 0.01) & (table.misread_probability == 0.1) & (table.policy == "acr")]
    base = load_scenario("paper").with_overrides({"duration_s": 600.0, "policy": "acr"})
    parts = [run_replicate(base, np.random.SeedSequence(3, spawn_key=(2, r))).contacts for r in range(3)]
    c = pd.concat(parts)
    c = c[(c.state == "going_home") & c.true_type.isin(["fault", "robot"])]
    for name, sel in (("triggering", c[c.sensed_type == "robot"]), ("all", c)):
        r = got[got.contacts == name].iloc[0]
        want = auc(sel.r_c[sel.true_type == "fault"], sel.r_c[sel.true_type == "robot"])
        assert r.auc == pytest.approx(want, abs=1e-12)
        assert (r.n_pos, r.n_neg) == ((sel.true_type == "fault").sum(), (sel.true_type == "robot").sum())
        assert r.push_at_fault == pytest.approx((sel[sel.true_type == "fault"].response == "acr").mean())


def test_paired_differences_and_outputs(out: Path) -> None:
    runs = pd.read_parquet(out / "runs.parquet")
    paired = pd.read_csv(out / "paired.csv")
    assert len(paired) == 4 * len(discrimination.PAIRS)
    wide = runs.pivot_table(index=["config", "rep"], columns="policy", values="pellets_at_30min")
    d = (wide["oracle"] - wide["push_always"]).groupby(level="config").mean()
    got = paired[(paired.policy == "oracle") & (paired.reference == "push_always")]
    np.testing.assert_allclose(got["diff"].to_numpy(), d.sort_index().to_numpy(), atol=1e-12)
    text = (out / "summary.md").read_text()
    assert "At the defaults" in text and "NOT" in text and "acr_trips - acr" in text
    img = mpimg.imread(out / "sensitivity.png")
    assert img.ndim == 3 and float(img[..., :3].std()) > 0.01
    prov = json.loads((out / "provenance.json").read_text())
    assert tuple(prov) == provenance.KEYS and prov["kind"] == "study:discrimination"
    assert prov["details"]["wall_contact_rate"] == [0.005, 0.01] and prov["command"][1:] == [*ARGV, "--out", str(out)]


def test_bad_grid_is_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        discrimination.main(["--misread", "1.5", "--out", str(tmp_path / "x"), "--quiet"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0 and "--misread" in err
