"""The public sweep API misused (issue 18, item 6): every door gives an acr_des error, one line naming the argument."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acr_des import load_scenario, sweep
from acr_des.errors import AcrError

GRID = {"n_robots": [2]}


@pytest.fixture(scope="module")
def base():
    return load_scenario("paper").with_overrides({"duration_s": 30.0})


@pytest.fixture(scope="module")
def folder(base, tmp_path_factory):
    out = tmp_path_factory.mktemp("f") / "o"
    sweep.run(base, {"n_robots": [2, 3]}, 2, scheduler="sequential", out=out, progress=False, root_seed=4)
    return out


def one_line(excinfo, *words: str) -> None:
    text = str(excinfo.value)
    assert isinstance(excinfo.value, AcrError) and "\n" not in text, text
    for w in words:
        assert w in text, text


RUN_MISUSE = [
    ({"design": {1: [2]}}, "column names must be parameter names"),
    ({"design": pd.DataFrame([[2, 3]], columns=["n_robots", "n_robots"])}, "'n_robots' appears twice"),
    ({"design": pd.DataFrame({0: [2]})}, "column names must be parameter names"),
    ({"tables": None}, "tables = None"),
    ({"tables": [1]}, "tables = [1]"),
    ({"seed_by": [1]}, "seed_by = [1]"),
    ({"part_seconds": "x"}, "part_seconds = 'x'"),
    ({"part_seconds": float("nan")}, "part_seconds = nan"),
    ({"out": 123}, "out = 123"),
    ({"out": ""}, "out = ''"),
    ({"out": b"o"}, "out = b'o'"),
    ({"progress": "x"}, "progress = 'x'"),
    ({"resume": 1.5}, "resume = 1.5"),
    ({"collect": None}, "collect = None"),
    ({"scheduler": None}, "scheduler = None"),
    ({"workers": 0}, "workers = 0"),
    ({"root_seed": 2**64}, "root_seed = 18446744073709551616"),
    ({"engine": "fast"}, "engine = 'fast' is not an engine"),
    ({"engine": None}, "engine = None"),
    ({"engine": pd.DataFrame({"e": ["runs"]})}, "engine = "),  # a repr of several lines, named on one
]


@pytest.mark.parametrize(("kw", "words"), RUN_MISUSE, ids=[w for _, w in RUN_MISUSE])
def test_sweep_run_misuse_is_one_acr_error_naming_the_argument(base, kw, words, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # out='' must not write into the current folder
    args = {"design": GRID, "scheduler": "sequential", "progress": False, **kw}
    design = args.pop("design")
    with pytest.raises(AcrError) as e:
        sweep.run(base, design, 1, **args)
    one_line(e, words)
    assert list(tmp_path.iterdir()) == []  # refused before anything was written


@pytest.mark.parametrize(
    ("row", "rep", "words"),
    [(99, 0, "row = 99"), (0, -1, "replicate = -1"), (-1, 0, "row = -1"), (0, 2, "replicate = 2"), ("0", 0, "'0'")],
)
def test_rerun_refuses_indices_outside_the_sweep(folder, row, rep, words):
    with pytest.raises(AcrError) as e:
        sweep.rerun(folder, row, rep)
    one_line(e, words, "0..")


def test_rerun_inside_the_sweep_gives_its_row(folder):
    df = sweep.load(folder)
    r = sweep.rerun(folder, 1, 1)
    assert r.summary["total_pellets"] == df.set_index(["row", "replicate"]).loc[(1, 1), "total_pellets"]


def test_a_manifest_without_base_params_is_one_line(folder, tmp_path):
    out = tmp_path / "o"
    shutil.copytree(folder, out)
    m = json.loads((out / "sweep.json").read_text())
    del m["base_params"]
    (out / "sweep.json").write_text(json.dumps(m))
    for call in (lambda: sweep.rerun(out, 0, 0), lambda: sweep.load(out), lambda: sweep.manifest(out)):
        with pytest.raises(AcrError) as e:
            call()
        one_line(e, "base_params is missing")


@pytest.mark.parametrize("bad", [None, 123, "", b"x", ["o"], 1.5])
def test_load_report_rerun_refuse_a_folder_that_is_not_a_path(bad):
    for call in (lambda: sweep.load(bad), lambda: sweep.report(bad), lambda: sweep.rerun(bad, 0, 0)):
        with pytest.raises(AcrError) as e:
            call()
        one_line(e, "folder = ")


# --- random values at every door -----------------------------------------------------------------

junk = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.binary(max_size=4),
    st.lists(st.one_of(st.integers(-3, 3), st.text(max_size=3), st.none()), max_size=3),
    st.dictionaries(st.one_of(st.text(max_size=4), st.integers(-2, 2)), st.one_of(st.integers(-3, 3), st.none())),
    st.tuples(st.integers(-2, 2)),
    st.just(np.int64(3)),
    st.just(np.array([1, 2])),
    st.just(object()),
    st.just(pd.DataFrame({"n_robots": [2]})),
)


def _ok_or_acr_error(call) -> None:
    try:
        call()
    except AcrError as e:
        assert "\n" not in str(e), str(e)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    which=st.sampled_from(["design", "replicates", "root_seed", "seed_by", "tables", "scheduler", "out", "resume",
                           "progress", "workers", "batch_size", "part_rows", "part_seconds", "time_limit_s",
                           "collect", "engine"]),
    value=junk,
)  # fmt: skip
def test_sweep_run_takes_random_values_and_gives_a_result_or_an_acr_error(base, tmp_path, which, value):
    kw = {"design": {"n_robots": [2]}, "replicates": 1, "scheduler": "sequential", "progress": False}
    if which == "out" and isinstance(value, str):
        value = str(tmp_path / "runs" / (value.replace("/", "_").replace("\0", "") or "x"))
    if which == "replicates" and isinstance(value, (int, np.integer)) and value > 2:
        value = 2  # a valid count: keep the example fast
    if which == "scheduler" and isinstance(value, str) and "://" in value:
        value = "sequential"  # an address would try to reach a Dask scheduler
    kw[which] = value
    if which == "resume" and kw.get("out") is None:
        kw["out"] = str(tmp_path / "runs" / "resume")
    design, reps = kw.pop("design"), kw.pop("replicates")
    _ok_or_acr_error(lambda: sweep.run(base, design, reps, **kw))


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(folder_value=junk, row=junk, rep=junk, table=junk)
def test_load_report_rerun_take_random_values(folder, folder_value, row, rep, table):
    f = folder_value if not isinstance(folder_value, str) else str(folder / folder_value.replace("\0", ""))
    _ok_or_acr_error(lambda: sweep.load(f))
    _ok_or_acr_error(lambda: sweep.report(f))
    _ok_or_acr_error(lambda: sweep.load(folder, table))
    _ok_or_acr_error(lambda: sweep.rerun(folder, row, rep))
    _ok_or_acr_error(lambda: sweep.rerun(f, 0, 0))


def test_a_path_inside_the_sweep_folder_is_not_a_sweep(folder):
    with pytest.raises(AcrError) as e:
        sweep.load(Path(folder) / "summary")
    one_line(e, "holds no sweep")
