"""Bounded work and seeds (issue 18, items 2 and 4): a design is counted before it is built, the
workers are capped, and a root seed outside [0, 2**64) is one line before any work, for
``acr-des run``, ``acr-des sweep``, ``sweep.run`` and the studies alike."""

from __future__ import annotations

import time
import tracemalloc

import pandas as pd
import pytest

from acr_des import cli, load_scenario, sweep
from acr_des.errors import AcrError
from acr_des.seeds import MAX_SEED, check_seed
from acr_des.sweep.executors import max_workers


def _values(start: float, n: int) -> str:
    return "[" + ", ".join(str(start + i) for i in range(n)) + "]"


def test_a_grid_is_counted_without_being_built():
    grid = {f"k{i}": list(range(1000)) for i in range(3)}  # 10^9 rows: building it would take hours
    t0 = time.perf_counter()
    with pytest.raises(sweep.SweepError, match=r"1000 x 1000 x 1000 = 1e\+09 rows, more than the limit of 10,000,000"):
        sweep.count_design(grid)
    assert time.perf_counter() - t0 < 1.0
    assert sweep.count_design({"a": [1, 2], "b": [1, 2, 3]}) == 6 and sweep.count_design({}) == 1
    assert sweep.count_design(pd.DataFrame({"n_robots": [2, 3]})) == 2


def test_a_design_over_the_limit_is_one_line_saying_how_to_split_it(tmp_path, capsys):
    base = load_scenario("paper")
    grid = {"n_robots": list(range(2, 22)), **{f"x{i}": list(range(20)) for i in range(6)}}
    with pytest.raises(sweep.SweepError, match="split it into several sweeps, e.g. one per value of 'n_robots'"):
        sweep.run(base, grid, 1, scheduler="sequential", progress=False)
    design = tmp_path / "d.toml"
    lines = [f"{k} = {_values(1, 20)}" for k in ("n_robots", "rest_s", "dig_mean_s", "duration_s", "cell_cm")]
    design.write_text("replicates = 1\n[grid]\n" + "\n".join(lines) + f"\ntunnel_length_cm = {_values(300, 20)}\n"
                      f"reversal_probability = [{', '.join(str(i / 100) for i in range(20))}]\n")  # fmt: skip
    assert cli.main(["sweep", str(design), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "1.28e+09 rows" in err and "split it" in err


def test_a_dry_run_builds_only_the_rows_it_prints(tmp_path, capsys):
    design = tmp_path / "d.toml"
    lines = [f"{k} = {_values(2, 16)}" for k in ("n_robots", "rest_s", "dig_mean_s", "duration_s")]
    design.write_text("replicates = 2\n[grid]\n" + "\n".join(lines) + f"\ntunnel_length_cm = {_values(300, 16)}\n")
    tracemalloc.start()
    try:
        t0 = time.perf_counter()
        assert cli.main(["sweep", str(design), "--dry-run"]) == 0
        elapsed = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    out = capsys.readouterr().out
    assert "1048576 design rows x 2 replicates = 2097152 replicates" in out and "1048526 more rows" in out
    assert peak < 30e6 and elapsed < 20, (peak, elapsed)  # before: minutes and gigabytes


def test_the_grid_frame_is_the_product_with_the_last_name_fastest():
    grid = {"a": [1, 2], "b": ["x", "y", "z"], "faults": [[], [{"x_cm": 1.0}]]}
    df = sweep.expand_design(grid)
    assert df.a.tolist() == [1] * 6 + [2] * 6 and df.b.tolist() == ["x", "x", "y", "y", "z", "z"] * 2
    assert df.faults.tolist() == [[], [{"x_cm": 1.0}]] * 6
    pd.testing.assert_frame_equal(sweep.head_design(grid, 5), df.iloc[:5])


def test_workers_are_capped_with_one_line(capsys, tmp_path):
    cap = max_workers()
    with pytest.raises(sweep.SweepError, match=f"workers = {cap + 1} is more than {cap}"):
        sweep.run(load_scenario("paper"), {}, 1, workers=cap + 1, progress=False)
    design = tmp_path / "d.toml"
    design.write_text("replicates = 1\n[grid]\nn_robots = [2]\n")
    assert cli.main(["sweep", str(design), "--out", str(tmp_path / "o"), "--workers", "100000000"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"is more than {cap}" in err and not (tmp_path / "o").exists()


BAD_SEEDS = [2**64, 2**64 + 5, 10**400, -1, True, 3.0, "7", None]


@pytest.mark.parametrize("seed", BAD_SEEDS, ids=[type(s).__name__ + str(s)[:8] for s in BAD_SEEDS])
def test_a_bad_root_seed_is_refused_before_any_work(seed, tmp_path):
    with pytest.raises(AcrError, match=r"root_seed = .* must be an integer in \[0, 2\*\*64\)") as e:
        sweep.run(load_scenario("paper"), {"n_robots": [2]}, 1, root_seed=seed, out=tmp_path / "o", progress=False)
    assert "\n" not in str(e.value) and not (tmp_path / "o").exists()
    with pytest.raises(AcrError):
        check_seed(seed)


@pytest.mark.parametrize("seed", [str(2**64), str(10**400), "-1"])
def test_the_commands_refuse_the_same_seeds_in_one_line(seed, tmp_path, capsys):
    design = tmp_path / "d.toml"
    design.write_text("replicates = 1\n[base]\nduration_s = 30.0\n[grid]\nn_robots = [2]\n")
    assert cli.main(["run", "--seed", seed, "--set", "duration_s=30"]) == 2
    assert cli.main(["sweep", str(design), "--seed", seed, "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all("--seed = " in line and "[0, 2**64)" in line for line in err), err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("seed", [str(2**64), "-1"])
def test_animate_and_compare_follow_the_same_seed_rule(seed, tmp_path, capsys):
    out = tmp_path / "t.html"
    assert cli.main(["animate", "--seed", seed, "--set", "duration_s=30", "--out", str(out)]) == 2
    assert cli.main(["compare", "--seed", seed, "--replicates", "2", "--set", "duration_s=30", "--quiet"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all("--seed = " in line and "[0, 2**64)" in line for line in err), err
    assert not out.exists()


def test_the_largest_seed_runs_resumes_and_reruns(tmp_path):
    base = load_scenario("paper").with_overrides({"duration_s": 30.0})
    out = tmp_path / "o"
    df = sweep.run(base, {"n_robots": [2]}, 2, root_seed=MAX_SEED, scheduler="sequential", out=out, progress=False)
    assert (df.root_seed == MAX_SEED).all()
    again = sweep.run(base, {"n_robots": [2]}, 2, root_seed=MAX_SEED, scheduler="sequential", out=out, resume=True,
                      progress=False)  # fmt: skip
    assert len(again) == 2
    assert sweep.rerun(out, 0, 1).summary["n_events"] == df.n_events.iloc[1]
