"""studies/discrimination.py end to end on a tiny grid and cost axis, checked against its own runs and contacts."""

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

ARGV = ["--part", "grid", "--replicates", "3", "--wall-rates", "0.005,0.01", "--misread", "0.1,0.3",
        "--duration", "600", "--boot", "200", "--workers", "1", "--quiet", "--seed", "3"]  # fmt: skip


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


COST_ARGV = ["--part", "cost", "--cost-replicates", "4", "--duration", "600", "--robot-hold", "none,0,1",
             "--workers", "1", "--quiet", "--seed", "3"]  # fmt: skip
COST_COLUMNS = ["scenario", "robot_hold", "default", "comparison", "policy", "reference", "mean_policy", "mean_ref",
                "diff", "diff_lo", "diff_hi", "n", "p_value", "verdict"]  # fmt: skip


@pytest.fixture(scope="module")
def cost_out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("discrimination_cost")
    assert discrimination.main([*COST_ARGV, "--out", str(folder)]) == 0
    return folder


def test_cost_table_has_its_columns_and_the_paired_differences(cost_out: Path) -> None:
    table = pd.read_csv(cost_out / "cost_region.csv")
    assert list(table.columns) == COST_COLUMNS
    hold = load_scenario("paper").fault_physics.body_resistance  # none resolves to it
    levels = sorted({0.0, 1.0, hold})
    assert list(dict.fromkeys(table.scenario)) == ["paper", "no_fault"]
    assert len(table) == 2 * len(levels) * len(discrimination.COST_PAIRS)
    assert sorted(set(table.robot_hold)) == levels and set(table.n) == {4}
    assert set(table[table.default].robot_hold) == {hold}
    assert list(dict.fromkeys(table.comparison)) == [f"{a} - {b}" for a, b in discrimination.COST_PAIRS]
    runs = pd.read_parquet(cost_out / "cost_runs.parquet")
    assert len(runs) == 2 * len(levels) * len(discrimination.COST_POLICIES) * 4
    wide = runs.pivot_table(index=["scenario", "robot_hold", "rep"], columns="policy", values="pellets_at_30min")
    want = (wide["acr"] - wide["push_always"]).groupby(level=["scenario", "robot_hold"]).mean()
    got = table[table.comparison == "acr - push_always"].set_index(["scenario", "robot_hold"])["diff"]
    np.testing.assert_allclose(got.sort_index().to_numpy(), want.sort_index().to_numpy(), atol=1e-12)


def test_cost_part_pairs_policies_and_levels_on_one_seed(cost_out: Path) -> None:
    """Replicate 2 of push_always at robot_hold 0 without the fault reruns alone from seed (3, (0, 2))."""
    runs = pd.read_parquet(cost_out / "cost_runs.parquet")
    row = runs[(runs.scenario == "no_fault") & (runs.robot_hold == 0.0) & (runs.policy == "push_always")
               & (runs.rep == 2)].iloc[0]  # fmt: skip
    p = load_scenario("no_fault").with_overrides(
        {"duration_s": 600.0, "policy": "push_always", "fault_physics.robot_hold": 0.0}
    )
    alone = run_replicate(p, np.random.SeedSequence(3, spawn_key=(0, 2)))
    assert row.pellets_at_30min == alone.summary["pellets_at_30min"]
    assert row.acr_activations == alone.summary["acr_activations"]


def test_cost_figure_summary_and_provenance(cost_out: Path) -> None:
    img = mpimg.imread(cost_out / "cost_region.png")
    assert img.ndim == 3 and float(img[..., :3].std()) > 0.01
    text = (cost_out / "summary.md").read_text()
    table = pd.read_csv(cost_out / "cost_region.csv")
    for line in discrimination.verdicts(table):  # the paragraph is the table's, read back from the CSV
        assert f"- {line}" in text
    assert "At the defaults" not in text  # the grid part did not run
    prov = json.loads((cost_out / "provenance.json").read_text())
    assert prov["details"]["parts"] == ["cost"] and prov["details"]["scenarios"] == ["paper", "no_fault"]


def _hand_table(rows: list[tuple[float, float, float]]) -> pd.DataFrame:
    """A cost_region table of ACR - push_always and oracle - push_always from (robot_hold, lo, hi) rows."""
    out = []
    for comparison in ("acr - push_always", "oracle - push_always"):
        for h, lo, hi in rows:
            out.append({"scenario": "s", "robot_hold": h, "default": h == 0.5, "comparison": comparison,
                        "diff": (lo + hi) / 2, "diff_lo": lo, "diff_hi": hi})  # fmt: skip
    return pd.DataFrame(out)


def test_verdict_follows_the_interval_on_each_side_of_zero() -> None:
    # just above 0, just containing it (both ends), just below: pays, neither, neither, costs
    table = _hand_table([(0.0, 0.01, 1.0), (0.25, -0.01, 1.0), (0.5, -1.0, 0.0), (1.0, -1.0, -0.01)])
    assert discrimination.region(table, "s", "acr - push_always") == {
        "above": [0.0],
        "below": [1.0],
        "neither": [0.25, 0.5],
    }
    (line,) = discrimination.verdicts(table)
    assert "the map pays (ACR - push_always above 0) at robot_hold 0;" in line
    assert "it costs (below 0) at robot_hold 1;" in line
    assert "not distinguishable from pushing always at robot_hold 0.25, 0.5 (default)." in line
    flipped = table.assign(diff_lo=-table.diff_hi, diff_hi=-table.diff_lo)
    (line,) = discrimination.verdicts(flipped)
    assert "pays (ACR - push_always above 0) at robot_hold 1;" in line and "costs (below 0) at robot_hold 0;" in line
    none = _hand_table([(0.0, -1.0, 1.0)])
    assert "pays (ACR - push_always above 0) at no level;" in discrimination.verdicts(none)[0]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--robot-hold", "0,1.5"], "--robot-hold"),
        (["--robot-hold", "half"], "--robot-hold"),
        (["--robot-hold", ","], "--robot-hold"),
        (["--scenarios", "nope"], "nope"),
        (["--scenarios", ","], "--scenarios"),
        (["--part", "both-ways"], "--part"),
        (["--cost-replicates", "1"], "--cost-replicates"),
    ],
)
def test_bad_cost_option_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], needle: str
) -> None:
    with pytest.raises(SystemExit) as e:
        discrimination.main([*args, "--part", "cost", "--out", str(tmp_path / "x"), "--quiet"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0 and needle in err, err
    assert not (tmp_path / "x" / "cost_region.csv").exists()
