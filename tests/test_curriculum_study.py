"""studies/curriculum.py end to end on ``--quick`` (a few seconds), checked against runs of its own cells alone."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

STUDIES = Path(__file__).resolve().parent.parent / "studies"
sys.path.insert(0, str(STUDIES))

import curriculum  # noqa: E402

from acr_des import load_scenario, run_replicate  # noqa: E402
from acr_des.params.arrivals import every  # noqa: E402

ARGV = ["--quick", "--workers", "1", "--quiet", "--seed", "5"]


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("curriculum")
    assert curriculum.main([*ARGV, "--out", str(folder)]) == 0
    return folder


def test_it_writes_its_tables_figures_and_provenance(out: Path) -> None:
    names = {p.name for p in out.iterdir()}
    want = {"runs.parquet", "pellets.csv", "ratios.csv", "schedules.csv", "exits.csv", "curriculum.png"}
    want |= {"clustering_runs.parquet", "clustering.csv", "density.png", "summary.md", "provenance.json"}
    assert want <= names
    text = (out / "summary.md").read_text()
    assert "(claim C30)" in text and "(claim C29)" in text and "--replicates 3 --seed 5 --robots 3,6 --every 5" in text
    assert str(out) not in text  # no path of this machine


def test_every_cell_runs_replicate_k_on_one_seed(out: Path) -> None:
    """A gradual cell's replicate reruns alone from SeedSequence(seed, (0, rep)), as its all-at-once partner does."""
    runs = pd.read_parquet(out / "runs.parquet")
    assert set(runs.schedule) == {"all at once", "every 5 min"} and set(runs.n_robots) == {3, 6}
    assert (
        set(runs.minute) == {30.0, 60.0}
        and runs.groupby(["minute", "n_robots", "schedule", "policy"]).size().eq(3).all()
    )
    paper = load_scenario("paper").with_overrides({"duration_s": 3600.0, "policy": "acr"})
    seed = np.random.SeedSequence(5, spawn_key=(0, 2))
    for schedule, over in (
        ("every 5 min", {"n_robots": 2, "arrivals": every(300.0, 4)}),
        ("all at once", {"n_robots": 6}),
    ):
        alone = run_replicate(paper.with_overrides(over), seed).summary
        row = runs[(runs.n_robots == 6) & (runs.schedule == schedule) & (runs.policy == "acr") & (runs.rep == 2)]
        by_min = row.set_index("minute").pellets
        assert (by_min[30.0], by_min[60.0]) == (alone["pellets_at_30min"], alone["total_pellets"]), schedule
    # robot-hours present by 30 min: 2 robots from 0, then one at 5, 10, 15, 20 min
    gradual = runs[(runs.n_robots == 6) & (runs.schedule == "every 5 min") & (runs.minute == 30.0)]
    assert gradual.robot_h.unique().tolist() == [(2 * 30 + 25 + 20 + 15 + 10) / 60]


def test_the_schedule_table_is_the_paired_difference_of_the_runs(out: Path) -> None:
    runs = pd.read_parquet(out / "runs.parquet")
    sched = pd.read_csv(out / "schedules.csv")
    got = sched[(sched.policy == "acr") & (sched.n_robots == 6) & (sched.minute == 30.0)].iloc[0]
    sel = runs[(runs.policy == "acr") & (runs.n_robots == 6) & (runs.minute == 30.0)]
    wide = sel.pivot(index="rep", columns="schedule", values="pellets")
    assert got["diff"] == pytest.approx((wide["every 5 min"] - wide["all at once"]).mean())
    ratios = pd.read_csv(out / "ratios.csv")
    r = ratios[(ratios.policy == "acr") & (ratios.n_robots == 6) & (ratios.minute == 30.0)]
    base = runs[(runs.policy == "baseline") & (runs.n_robots == 6) & (runs.minute == 30.0)]
    for s, g in r.groupby("schedule"):
        ratio = sel[sel.schedule == s].pellets.mean() / base[base.schedule == s].pellets.mean()
        assert g.ratio.iloc[0] == pytest.approx(ratio)


def test_clustering_rows_are_the_runs_measured(out: Path) -> None:
    per_run = pd.read_parquet(out / "clustering_runs.parquet")
    table = pd.read_csv(out / "clustering.csv").set_index("policy")
    assert sorted(per_run.policy.unique()) == ["acr", "baseline"] and len(per_run) == 2 * 3
    acr = per_run[per_run.policy == "acr"]
    assert table.loc["acr", "share_diff"] == pytest.approx((acr.share_early - acr.share_late).mean())
    assert table.loc["acr", "median_first_pass_min"] == pytest.approx(acr.first_pass_s.median() / 60.0)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--part", "nope"], "--part 'nope' is unknown"),
        (["--robots", "2,3"], "--start = 2"),
        (["--duration", "600"], "--duration = 600 must be >= 1800"),
        (["--every", "0"], "--every"),
        (["--policies", "nope"], "unknown policy 'nope'"),
        (["--duration", "1800", "--every", "10", "--robots", "6"], "arrivals.at_s = 1800"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], argv, needle) -> None:
    with pytest.raises(SystemExit) as e:
        curriculum.main([*argv, "--replicates", "2", "--workers", "1", "--quiet", "--out", str(tmp_path / "x")])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1, err


def test_the_figure_has_a_panel_per_policy_and_reading_and_a_point_per_schedule(out: Path) -> None:
    from acr_des.plots.curriculum import schedule_panels

    means = pd.read_csv(out / "pellets.csv")
    fig = schedule_panels(means)
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in panels[:3]] == [
        "Baseline, at 30 min",
        "ACR, at 30 min",
        "ACR, always push, at 30 min",
    ]
    assert len(panels) == 6
    acr60 = panels[4]
    got = sorted(float(y) for line in acr60.lines for y in line.get_ydata() if line.get_marker() == "o")
    want = sorted(means[(means.policy == "acr") & (means.minute == 60.0)]["mean"].tolist())
    assert got == pytest.approx(want)
    with pytest.raises(ValueError, match="missing column"):
        schedule_panels(means.drop(columns="ci"))


def test_a_second_run_writes_the_same_bytes(out: Path, tmp_path: Path) -> None:
    """Every file but provenance.json (it keeps the wall time) is byte-identical when the study runs again."""
    again = tmp_path / "again"
    assert curriculum.main([*ARGV, "--out", str(again)]) == 0
    for f in sorted(out.iterdir()):
        if f.is_file() and f.name != "provenance.json":
            assert (again / f.name).read_bytes() == f.read_bytes(), f.name
