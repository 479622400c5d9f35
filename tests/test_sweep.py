"""The sweep layer: designs, seeds, executors agreeing, failure isolation, streaming and resume."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from acr_des import Fault, cli, load_scenario, run_replicate, sweep
from acr_des.errors import ParamError
from acr_des.sweep.design import read_design

GRID = {"policy": ["baseline", "acr"], "n_robots": [3, 4]}


@pytest.fixture(scope="module")
def base():
    return load_scenario("paper").with_overrides({"duration_s": 300.0})


@pytest.fixture(scope="module")
def reference(base):
    """The GRID sweep, 3 replicates, run in this process."""
    return sweep.run(base, GRID, 3, root_seed=11, scheduler="sequential", progress=False)


def same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Equal frames except the wall-clock column (the only thing allowed to differ between runs)."""
    cols = [c for c in a.columns if c != "wall_s"]
    assert list(a.columns) == list(b.columns)
    pd.testing.assert_frame_equal(a[cols].reset_index(drop=True), b[cols].reset_index(drop=True), check_dtype=False)


# --- designs and seeds ---------------------------------------------------------------------------


def test_grid_is_cartesian_product_last_name_fastest():
    d = sweep.expand_design({"a": [1, 2], "b": ["x", "y", "z"]})
    assert d.to_dict("records")[:4] == [{"a": 1, "b": "x"}, {"a": 1, "b": "y"}, {"a": 1, "b": "z"}, {"a": 2, "b": "x"}]
    assert len(d) == 6
    assert len(sweep.expand_design({})) == 1


def test_result_columns_rows_and_ids(base, reference):
    df = reference
    assert len(df) == 4 * 3
    assert list(df.columns[: len(sweep.ID_COLUMNS)]) == list(sweep.ID_COLUMNS)
    assert set(base.flat()) <= set(df.columns)
    assert {"total_pellets", "pellets_at_10min", "blocked_fraction", "wall_s"} <= set(df.columns)
    assert (df.status == "ok").all() and (df.error == "").all() and (df.root_seed == 11).all()
    assert df[["row", "replicate"]].drop_duplicates().shape[0] == len(df)
    # the grid's values reach the parameters: row 1 is (baseline, 4 robots), row 2 (acr, 3)
    assert df.loc[df.row == 1, ["policy", "n_robots"]].drop_duplicates().values.tolist() == [["baseline", 4]]
    assert df.loc[df.row == 2, ["policy", "n_robots"]].drop_duplicates().values.tolist() == [["acr", 3]]
    # one hash per row, different rows differ
    assert df.groupby("row").params_hash.nunique().eq(1).all() and df.params_hash.nunique() == 4
    # replicates of one row draw different noise
    assert df.groupby("row").n_events.nunique().gt(1).all()


def test_any_row_reruns_alone_with_the_same_numbers(base, reference):
    r = reference.iloc[7]
    p = base.with_overrides({"policy": r.policy, "n_robots": int(r.n_robots)})
    assert sweep.params_hash(p) == r.params_hash
    res = run_replicate(p, np.random.SeedSequence(11, spawn_key=(int(r.row), int(r.replicate))))
    for k, v in res.summary.items():
        if k != "wall_s":
            assert r[k] == v or (isinstance(v, float) and np.isnan(v) and np.isnan(r[k])), k


def test_hash_does_not_depend_on_how_a_number_is_written(base):
    a = sweep.run(base, {"tunnel_length_cm": [300]}, 1, scheduler="sequential", progress=False)
    b = sweep.run(base, pd.DataFrame({"tunnel_length_cm": [300.0]}), 1, scheduler="sequential", progress=False)
    assert a.params_hash[0] == b.params_hash[0] == sweep.params_hash(base)
    same(a, b)


def test_dataframe_design_with_numpy_values(base):
    design = pd.DataFrame({"n_robots": np.array([3, 5], dtype=np.int64), "reversal_probability": np.array([0.2, 0.6])})
    df = sweep.run(base, design, 2, scheduler="sequential", progress=False)
    assert df.n_robots.tolist() == [3, 3, 5, 5]
    assert df.reversal_probability.tolist() == [0.2, 0.2, 0.6, 0.6]


def test_faults_and_dotted_names_in_a_grid(base):
    grid = {"faults": [[], [Fault(x_cm=100.0, theta_deg=45.0)]], "contact_map.decay": [0.1]}
    df = sweep.run(base, grid, 1, scheduler="sequential", progress=False)
    assert df.n_faults.tolist() == [0, 1] and df["contact_map.decay"].tolist() == [0.1, 0.1]
    assert df.fault_x0_cm.isna().tolist() == [True, False]


def test_seed_by_gives_every_policy_of_a_configuration_the_same_seeds(base):
    grid = {"n_robots": [3, 4], "policy": ["baseline", "acr"]}
    crn = sweep.run(base, grid, 2, root_seed=3, seed_by=["n_robots"], scheduler="sequential", progress=False)
    assert crn.seed_group.tolist() == [0, 0, 0, 0, 1, 1, 1, 1]  # (n_robots=3: rows 0, 1), (4: rows 2, 3)
    # row 1 (3 robots, acr) ran with the seeds of group 0, the seeds row 0 has without seed_by
    p = base.with_overrides({"n_robots": 3, "policy": "acr"})
    for rep in range(2):
        res = run_replicate(p, np.random.SeedSequence(3, spawn_key=(0, rep)))
        assert crn[(crn.row == 1) & (crn.replicate == rep)].n_events.item() == res.summary["n_events"]
    # the default keeps one group per row, bit for bit the seeds of before
    plain = sweep.run(base, grid, 2, root_seed=3, scheduler="sequential", progress=False)
    assert plain.seed_group.tolist() == plain.row.tolist()
    same(plain[plain.row == 0], crn[crn.row == 0])
    shared = sweep.run(base, grid, 1, root_seed=3, seed_by=(), scheduler="sequential", progress=False)
    assert shared.seed_group.tolist() == [0, 0, 0, 0]
    with pytest.raises(sweep.SweepError, match="seed_by: 'n_robot' is not a design column"):
        sweep.run(base, grid, 1, seed_by=["n_robot"], scheduler="sequential", progress=False)


def test_fault_objects_single_or_listed_or_tables_in_a_dataframe_design(base, tmp_path):
    f = Fault(x_cm=100.0, theta_deg=45.0)
    design = pd.DataFrame({"faults": [f, [f], {"x_cm": 100.0, "theta_deg": 45.0}, []]})
    df = sweep.run(base, design, 1, scheduler="sequential", out=tmp_path / "o", progress=False)
    assert df.params_hash.iloc[:3].nunique() == 1 and df.n_faults.tolist() == [1, 1, 1, 0]
    assert sweep.rerun(tmp_path / "o", 0, 0).summary["n_faults"] == 1


def test_bad_design_fails_before_any_work(base, tmp_path):
    with pytest.raises(ParamError, match="design row 1"):
        sweep.run(base, {"reversal_probability": [0.5, 2.0]}, 1, scheduler="sequential", out=tmp_path / "o")
    assert not (tmp_path / "o").exists()
    with pytest.raises(ParamError, match="unknown parameter"):
        sweep.run(base, {"n_robot": [3]}, 1, scheduler="sequential", progress=False)
    for kwargs in ({"replicates": 0}, {"replicates": 1, "root_seed": -1}, {"replicates": 1, "scheduler": "nope"}):
        with pytest.raises(ValueError):
            sweep.run(base, GRID, progress=False, **kwargs)


# --- executors -----------------------------------------------------------------------------------


def test_process_pool_and_dask_local_cluster_equal_sequential(base, reference):
    pytest.importorskip("distributed")
    procs = sweep.run(base, GRID, 3, root_seed=11, scheduler="processes", workers=2, batch_size=2, progress=False)
    same(reference, procs)
    dask = sweep.run(base, GRID, 3, root_seed=11, scheduler="local", workers=2, batch_size=2, progress=False)
    same(reference, dask)


def test_a_replicate_that_raises_is_recorded_and_the_sweep_goes_on(base, reference, monkeypatch, tmp_path):
    real = sweep.runner.run_replicate

    def flaky(p, seed, **kw):
        if tuple(seed.spawn_key) == (2, 1):
            raise RuntimeError("motor on fire")
        return real(p, seed, **kw)

    monkeypatch.setattr(sweep.runner, "run_replicate", flaky)
    df = sweep.run(base, GRID, 3, root_seed=11, scheduler="sequential", out=tmp_path / "o", progress=False)
    bad = df[df.status == "error"]
    assert bad[["row", "replicate"]].values.tolist() == [[2, 1]]
    assert bad.error.iloc[0].startswith("RuntimeError: motor on fire")
    assert np.isnan(bad.total_pellets.iloc[0]) and bad.policy.iloc[0] == "acr"
    ok = df.status == "ok"
    same(df[ok].drop(columns="error"), reference[reference.index.isin(df.index[ok])].drop(columns="error"))


@pytest.mark.parametrize("scheduler", ["sequential", "processes", "local"])
def test_the_engine_reaches_run_replicate_in_every_scheduler(base, scheduler):
    # an engine name that run_replicate refuses, handed to the tasks past sweep.run's own check: every
    # replicate's error row then quotes run_replicate's message, so the name crossed into the worker
    if scheduler == "local":
        pytest.importorskip("distributed")
    plan = sweep.validate(base.with_overrides({"duration_s": 5.0}), {"n_robots": [2]}, 2)
    executor = sweep.make_executor(scheduler, 1)
    try:
        got = sweep.stream(plan, executor, None, progress=False, engine="warp")
    finally:
        executor.close()
    assert len(got) == 2 and all(r["status"] == "error" for r in got)
    assert all("run_replicate: engine = 'warp' is not an engine" in r["error"] for r in got), got[0]["error"]


def test_both_engines_give_the_same_rows_and_hashes(base, reference):
    hops = sweep.run(base, GRID, 3, root_seed=11, scheduler="processes", workers=2, progress=False, engine="hops")
    runs = sweep.run(base, GRID, 3, root_seed=11, scheduler="sequential", progress=False, engine="runs")
    same(reference, hops)  # the default engine is "runs": the reference ran on it
    same(reference, runs)
    assert (hops.params_hash == reference.params_hash).all()  # the engine is in no parameter hash
    assert not {"engine", "engines"} & set(hops.columns)


# --- output folder, resume -------------------------------------------------------------------------


def test_streams_parts_and_load_returns_everything(base, reference, tmp_path):
    out = tmp_path / "o"
    kw = {"scheduler": "sequential", "part_rows": 5, "batch_size": 1, "progress": False}
    df = sweep.run(base, GRID, 3, root_seed=11, out=out, **kw)
    parts = sorted((out / "summary").glob("part-*.parquet"))
    assert len(parts) == 3  # 5 + 5 + 2 rows
    assert not list(out.rglob("*.tmp"))
    same(reference, df)
    same(reference, sweep.load(out))
    m = json.loads((out / "sweep.json").read_text())
    assert m["root_seed"] == 11 and m["replicates"] == 3 and len(m["row_hashes"]) == 4
    # rerun from the folder alone
    res = sweep.rerun(out, 3, 2)
    assert res.summary["total_pellets"] == reference.iloc[-1].total_pellets
    assert sweep.run(base, GRID, 3, root_seed=11, out=out, collect=False, resume=True, progress=False).empty


def test_resume_refills_lost_parts_and_refuses_another_design(base, reference, tmp_path):
    out = tmp_path / "o"
    sweep.run(base, GRID, 3, root_seed=11, scheduler="sequential", out=out, part_rows=4, batch_size=1, progress=False)
    parts = sorted((out / "summary").glob("part-*.parquet"))
    parts[1].unlink()  # as if the sweep died before writing it
    (out / "summary" / ".part-x.parquet.tmp").write_bytes(b"half a file")
    with pytest.raises(sweep.SweepError, match="already holds a sweep"):
        sweep.run(base, GRID, 3, root_seed=11, scheduler="sequential", out=out, progress=False)
    with pytest.raises(sweep.SweepError, match="root_seed"):
        sweep.run(base, GRID, 3, root_seed=12, scheduler="sequential", out=out, resume=True, progress=False)
    with pytest.raises(sweep.SweepError, match="design rows"):
        sweep.run(base, {"n_robots": [3]}, 3, root_seed=11, scheduler="sequential", out=out, resume=True)
    calls = []
    real = sweep.runner.run_replicate
    import acr_des.sweep.runner as mod

    def counting(p, seed, **kw):
        calls.append(tuple(seed.spawn_key))
        return real(p, seed, **kw)

    mod.run_replicate = counting
    try:
        df = sweep.run(base, GRID, 3, root_seed=11, scheduler="sequential", out=out, resume=True, progress=False)
    finally:
        mod.run_replicate = real
    assert len(calls) == 4  # exactly the lost part
    assert not list(out.rglob("*.tmp"))
    same(reference, df)


def test_sweep_killed_with_sigkill_then_resumed_has_every_replicate_once(tmp_path):
    design = tmp_path / "d.toml"
    design.write_text(
        'scenario = "paper"\nreplicates = 150\nroot_seed = 5\n[base]\nduration_s = 300.0\n'
        '[grid]\npolicy = ["baseline", "acr"]\n'
    )
    out = tmp_path / "o"
    # the entry point itself (acr_des.cli:main), as the installed acr-des script calls it
    main = "import sys; from acr_des.cli import main; sys.exit(main())"
    cmd = [sys.executable, "-c", main, "sweep", str(design), "--out", str(out), "--quiet"]
    cmd += ["--part-rows", "10", "--batch-size", "2", "--workers", "2"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 30
    while len(list((out / "summary").glob("part-*.parquet"))) < 3 and time.monotonic() < deadline:
        assert proc.poll() is None, proc.stderr.read().decode()
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its pool workers, mid-write or not
    proc.wait()
    before = sweep.load(out)
    assert 0 < len(before) < 300, "the sweep should have been killed part way"
    d = read_design(design)
    base, grid, reps, seed = d.base, d.design, d.replicates, d.root_seed
    df = sweep.run(base, grid, reps, root_seed=seed, scheduler="processes", workers=2, out=out, resume=True)
    assert len(df) == 300 and not df.duplicated(["row", "replicate"]).any() and (df.status == "ok").all()
    ref = sweep.run(base, grid, reps, root_seed=seed, scheduler="processes", workers=2, progress=False)
    same(ref, df)


def test_tables_are_kept_when_asked(base, reference, tmp_path):
    out = tmp_path / "o"
    sweep.run(base, GRID, 3, root_seed=11, scheduler="sequential", out=out, tables=["deposits"], progress=False)
    dep = sweep.load(out, table="deposits")
    assert {"time_s", "robot", "pellets", "row", "replicate"} <= set(dep.columns)
    per = dep.groupby(["row", "replicate"]).pellets.sum()
    tot = reference.set_index(["row", "replicate"]).total_pellets
    assert per.reindex(tot.index, fill_value=0).tolist() == tot.tolist()
    with pytest.raises(sweep.SweepError):
        sweep.run(base, GRID, 1, tables=["nope"], out=tmp_path / "p")


def test_the_manifest_records_the_engine_and_resume_may_change_it(base, reference, tmp_path):
    out = tmp_path / "o"
    kw = {"root_seed": 11, "scheduler": "sequential", "out": out, "progress": False, "part_rows": 4, "batch_size": 1}
    sweep.run(base, GRID, 3, engine="hops", **kw)
    m = json.loads((out / "sweep.json").read_text())
    assert m["engine"] == "hops" and m["details"]["engines"] == ["hops"]
    sorted((out / "summary").glob("part-*.parquet"))[1].unlink()  # as if lost: resume runs it again
    df = sweep.run(base, GRID, 3, resume=True, engine="runs", **kw)  # another engine: not a mismatch
    same(reference, df)
    m = json.loads((out / "sweep.json").read_text())
    assert m["engine"] == "hops" and m["details"]["engines"] == ["hops", "runs"]
    before = (out / "sweep.json").read_bytes()
    sweep.run(base, GRID, 3, resume=True, engine="hops", **kw)  # nothing new: the manifest is left alone
    assert (out / "sweep.json").read_bytes() == before
    assert sweep.rerun(out, 3, 2, engine="hops").summary["total_pellets"] == reference.iloc[-1].total_pellets
    with pytest.raises(sweep.SweepError, match="engine = 'fast' is not an engine"):
        sweep.rerun(out, 3, 2, engine="fast")


# --- the command -----------------------------------------------------------------------------------


def test_cli_sweep_runs_a_toml_design_and_rejects_bad_ones(tmp_path, capsys, reference):
    d = tmp_path / "d.toml"
    d.write_text(
        'scenario = "paper"\nreplicates = 3\nroot_seed = 11\n[base]\nduration_s = 300.0\n'
        '[grid]\npolicy = ["baseline", "acr"]\nn_robots = [3, 4]\n'
    )
    out = tmp_path / "o"
    assert cli.main(["sweep", str(d), "--out", str(out), "--scheduler", "sequential"]) == 0
    captured = capsys.readouterr()
    assert "12 replicates (0 errors) over 4 design rows" in captured.out
    assert "rep/s" in captured.err  # the progress bar
    same(reference, sweep.load(out))
    assert cli.main(["sweep", str(d), "--out", str(out), "--quiet"]) == 2
    assert "--resume" in capsys.readouterr().err
    for body, msg in [
        ("replicates = 0\n[grid]\nn_robots = [3]\n", "replicates"),
        ("replicates = 2\nbogus = 1\n", "unknown key 'bogus'"),
        ("replicates = 2\n[grid]\nn_robots = 3\n", "grid.n_robots must be a non-empty list"),
        ("[grid]\nn_robots = [3]\n", "replicates is missing"),
        ("replicates = 2\n", "no design rows"),
        ("replicates = 2\n[grid]\n", "[grid] is empty"),
        ("replicates = 2\n[grid]\nn_robots = [3, nan]\n", "holds nan"),
        ("replicates = 2\n[grid]\nn_robot = [3]\n", "unknown parameter"),
        ("replicates = 2\n[grid]\nn_robots = [3]\n[base]\nreversal_probability = 3.0\n", "reversal_probability"),
        ("replicates = [\n", "malformed TOML"),
    ]:
        d.write_text(body)
        assert cli.main(["sweep", str(d), "--out", str(tmp_path / "x"), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1 and "Traceback" not in err, err


def test_finished_work_reaches_disk_when_the_sweep_is_interrupted(base, reference, monkeypatch, tmp_path):
    real = sweep.runner.run_replicate

    def interrupted(p, seed, **kw):
        if tuple(seed.spawn_key) == (2, 0):
            raise KeyboardInterrupt  # not an Exception: it stops the sweep, as Ctrl-C would
        return real(p, seed, **kw)

    monkeypatch.setattr(sweep.runner, "run_replicate", interrupted)
    out = tmp_path / "o"
    kw = {"root_seed": 11, "scheduler": "sequential", "out": out, "batch_size": 1, "progress": False}
    with pytest.raises(KeyboardInterrupt):
        sweep.run(base, GRID, 3, **kw)
    assert len(sweep.load(out)) == 6  # rows 0 and 1 were kept although no part was due yet
    monkeypatch.setattr(sweep.runner, "run_replicate", real)
    same(reference, sweep.run(base, GRID, 3, resume=True, **kw))


def test_works_without_dask(base, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed now fails
    with pytest.raises(ImportError, match=r"\[dask\]"):
        sweep.run(base, GRID, 1, scheduler="local", progress=False)
    assert len(sweep.run(base, GRID, 1, scheduler="sequential", progress=False)) == 4
