"""Verified parts (issue 18, item 1): the part list in parts.json decides what a sweep folder holds.

Each test injects one fault a hostile user (or a bad copy) could leave: a part from another
sweep named earliest, rows outside the design, a truncated or missing table part, tampered
values, a folder that is not a sweep's, a folder made before verified parts. Each is resumed
and compared, row for row, with an uninterrupted run of the same sweep.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from acr_des import cli, load_scenario, sweep

GRID = {"policy": ["baseline", "acr"], "n_robots": [2, 3]}
REPS = 3
SEED = 7
TABLES = ("deposits",)


@pytest.fixture(scope="module")
def base():
    return load_scenario("paper").with_overrides({"duration_s": 100.0})


def _kw(out: Path, **extra):
    kw = {"root_seed": SEED, "tables": TABLES, "scheduler": "sequential", "out": out, "progress": False}
    kw.update({"part_rows": 3, "batch_size": 1, **extra})
    return kw


@pytest.fixture(scope="module")
def finished(base, tmp_path_factory):
    """A finished sweep folder (4 parts), never modified: copy it with :func:`fresh`."""
    out = tmp_path_factory.mktemp("ref") / "o"
    sweep.run(base, GRID, REPS, collect=False, **_kw(out))
    return out


@pytest.fixture()
def fresh(finished, tmp_path):
    out = tmp_path / "o"
    shutil.copytree(finished, out)
    return out


def same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    cols = [c for c in a.columns if c != "wall_s"]
    assert list(a.columns) == list(b.columns)
    pd.testing.assert_frame_equal(a[cols].reset_index(drop=True), b[cols].reset_index(drop=True), check_dtype=False)


def resume_matches(base, finished, out: Path) -> None:
    sweep.run(base, GRID, REPS, resume=True, collect=False, **_kw(out))
    same(sweep.load(finished), sweep.load(out))
    key = ["row", "replicate", "time_s", "robot"]
    a = sweep.load(finished, "deposits").sort_values(key, kind="stable")
    b = sweep.load(out, "deposits").sort_values(key, kind="stable")
    same(a, b)


def test_the_part_list_records_hashes_rows_seed_and_parameter_hashes(finished):
    ledger = json.loads((finished / "parts.json").read_text())["parts"]
    on_disk = sorted(p.name for p in (finished / "summary").iterdir())
    assert sorted(ledger) == on_disk and len(on_disk) == 4
    hashes = set(json.loads((finished / "sweep.json").read_text())["row_hashes"])
    for entry in ledger.values():
        assert entry["root_seed"] == SEED and set(entry["params_hashes"]) <= hashes
        assert len(entry["summary"]["sha256"]) == 64 and entry["summary"]["rows"] == 3
        assert set(entry["tables"]) == {"deposits"}
    assert sum(e["summary"]["rows"] for e in ledger.values()) == len(GRID["policy"]) * 2 * REPS
    assert sum(e["tables"]["deposits"]["rows"] for e in ledger.values()) == len(sweep.load(finished, "deposits"))


def test_a_foreign_part_named_earliest_is_never_preferred(base, finished, fresh, tmp_path, capsys):
    other = tmp_path / "other"
    sweep.run(base, GRID, REPS, collect=False, **_kw(other, root_seed=99, part_rows=100))
    foreign = next((other / "summary").iterdir())
    shutil.copy(foreign, fresh / "summary" / "part-00000000000000000000-aaaaaaaa.parquet")
    shutil.copy(other / "tables" / "deposits" / foreign.name, fresh / "tables" / "deposits" / "part-0.parquet")
    df = sweep.load(fresh)
    assert (df.root_seed == SEED).all() and len(df) == 12
    assert "part-00000000000000000000-aaaaaaaa.parquet: not listed" in capsys.readouterr().err
    resume_matches(base, finished, fresh)
    err = capsys.readouterr().err
    assert "not listed in parts.json" in err and len(list((fresh / "quarantine").iterdir())) == 2


def test_rows_outside_the_design_are_refused(base, finished, fresh, capsys):
    part = sorted((fresh / "summary").iterdir())[0]
    df = pd.read_parquet(part)
    bad = df.assign(replicate=df.replicate + REPS)  # replicates 3.. of a 3-replicate design
    bad.to_parquet(fresh / "summary" / "part-zzz.parquet", index=False)
    assert sweep.report(fresh)["replicates"] == 12  # not 15
    _legacy(fresh)  # in a folder without a part list the rows themselves are checked
    with pytest.raises(sweep.SweepError, match=r"part-zzz.parquet: replicate 3 is outside the design \(replicates 0"):
        sweep.load(fresh)
    resume_matches(base, finished, fresh)
    assert "replicate 3 is outside the design" in capsys.readouterr().err
    assert (fresh / "quarantine" / "summary-part-zzz.parquet").exists()


@pytest.mark.parametrize("fault", ["truncated", "missing"])
def test_a_bad_table_part_is_found_by_resume_and_its_replicates_rerun(base, finished, fresh, fault, capsys):
    tpart = sorted((fresh / "tables" / "deposits").iterdir())[1]
    if fault == "truncated":
        tpart.write_bytes(tpart.read_bytes()[:200])
        match = "its content differs from the SHA-256"
    else:
        tpart.unlink()
        match = "listed in parts.json but missing"
    with pytest.raises(sweep.SweepError, match=f"{tpart.name}: {match}.*resume=True") as e:
        sweep.load(fresh, "deposits")
    assert "\n" not in str(e.value)
    resume_matches(base, finished, fresh)
    err = capsys.readouterr().err
    assert f"summary/{tpart.name}: its table part tables/deposits/{tpart.name}" in err and "run again" in err


def test_tampered_values_are_refused_by_load_and_rerun_by_resume(base, finished, fresh, capsys):
    part = sorted((fresh / "summary").iterdir())[2]
    df = pd.read_parquet(part)
    df.assign(total_pellets=df.total_pellets + 1).to_parquet(part, index=False)
    for read in (sweep.load, sweep.report):
        with pytest.raises(sweep.SweepError, match=f"{part.name}: its content differs"):
            read(fresh)
    resume_matches(base, finished, fresh)
    assert "content differs" in capsys.readouterr().err


def test_a_part_written_but_never_listed_is_dropped_and_rerun(base, finished, fresh, capsys):
    ledger = json.loads((fresh / "parts.json").read_text())
    last = sorted(ledger["parts"])[-1]
    del ledger["parts"][last]  # as if killed between the part's rename and the part list's
    (fresh / "parts.json").write_text(json.dumps(ledger))
    assert sweep.report(fresh)["replicates"] == 9
    resume_matches(base, finished, fresh)
    assert f"summary/{last}: not listed in parts.json" in capsys.readouterr().err


def test_a_corrupt_part_list_is_set_aside_and_everything_reruns(base, finished, fresh, capsys):
    (fresh / "parts.json").write_text("{not json")
    with pytest.raises(sweep.SweepError, match="parts.json: not a sweep part list"):
        sweep.load(fresh)
    resume_matches(base, finished, fresh)
    assert (fresh / "quarantine" / "parts.json").exists()


def test_a_study_folder_or_any_other_is_refused(base, tmp_path, capsys):
    study = tmp_path / "study"
    study.mkdir()
    (study / "provenance.json").write_text('{"kind": "study:scaling"}')
    (study / "results.csv").write_text("a,b\n1,2\n")
    with pytest.raises(sweep.SweepError, match="holds files but no sweep.json"):
        sweep.run(base, GRID, REPS, **_kw(study))
    design = tmp_path / "d.toml"
    design.write_text("replicates = 1\n[base]\nduration_s = 30.0\n[grid]\nn_robots = [2]\n")
    assert cli.main(["sweep", str(design), "--out", str(study), "--quiet"]) == 2
    assert "holds files but no sweep.json" in capsys.readouterr().err
    assert sorted(p.name for p in study.iterdir()) == ["provenance.json", "results.csv"]


def _legacy(out: Path) -> None:
    """Make ``out`` look like a folder made before verified parts."""
    (out / "parts.json").unlink()
    m = json.loads((out / "sweep.json").read_text())
    del m["parts_file"]
    (out / "sweep.json").write_text(json.dumps(m))


def test_a_folder_made_before_verified_parts_loads_and_resume_adopts_it(base, finished, fresh, capsys):
    _legacy(fresh)
    same(sweep.load(finished), sweep.load(fresh))
    assert "made before verified parts" in capsys.readouterr().err
    resume_matches(base, finished, fresh)
    assert "4 parts made before verified parts checked against the design and adopted" in capsys.readouterr().err
    assert json.loads((fresh / "sweep.json").read_text())["parts_file"] == "parts.json"
    ledger = json.loads((fresh / "parts.json").read_text())["parts"]
    assert ledger == json.loads((finished / "parts.json").read_text())["parts"]  # the same hashes recorded
    sweep.load(fresh)
    assert capsys.readouterr().err == ""  # verified from now on: no note
