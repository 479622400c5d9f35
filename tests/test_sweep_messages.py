"""Messages that help (issue 18, item 7, the sweep side): BOMs, CSV line numbers, symlinked and empty --out."""

from __future__ import annotations

import json
import os

import pytest

from acr_des import cli, load_scenario, sweep
from acr_des.sweep.design import read_design

BOM = "\ufeff"


def _err(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_a_bom_in_a_toml_or_csv_design_is_accepted(tmp_path):
    toml = tmp_path / "d.toml"
    toml.write_text(BOM + "replicates = 2\n[grid]\nn_robots = [2, 3]\n", encoding="utf-8")
    assert read_design(toml).design == {"n_robots": [2, 3]}
    csv = tmp_path / "d.csv"
    csv.write_text(BOM + "n_robots,rest_s\n2,1.5\n", encoding="utf-8")
    d = read_design(csv, replicates=1)
    assert list(d.design.columns) == ["n_robots", "rest_s"] and d.design.n_robots.tolist() == [2]


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("n_robots,rest_s\n2,nan\n", "line 2: rest_s = nan"),
        ("n_robots\n\n2\n-3\n", "line 4 (design row 1): n_robots = -3"),
        ('n_robots,policy\n2,acr\n"\n-3",acr\n', "line 3 (design row 1): n_robots = -3"),  # a cell on 2 lines
        ("n_robots,rest_s\n2\n", "line 2 has 1 cells"),
    ],
)
def test_csv_errors_name_the_file_and_its_line(tmp_path, capsys, text, line):
    path = tmp_path / "d.csv"
    path.write_text(text)
    for argv in (["--dry-run"], ["--out", str(tmp_path / "o"), "--quiet"]):
        assert cli.main(["sweep", str(path), "--replicates", "1", *argv]) == 2
        err = _err(capsys)
        assert f"design d.csv: {line}" in err, err
    assert not (tmp_path / "o").exists()


def test_an_out_that_is_a_symlink_is_resolved(tmp_path, capsys):
    design = tmp_path / "d.toml"
    design.write_text("replicates = 1\n[base]\nduration_s = 30.0\n[grid]\nn_robots = [2]\n")
    for target in (tmp_path / "empty", tmp_path / "not-yet"):
        if target.name == "empty":
            target.mkdir()
        link = tmp_path / f"link-{target.name}"
        os.symlink(target, link)
        assert cli.main(["sweep", str(design), "--out", str(link), "--quiet", "--scheduler", "sequential"]) == 0
        assert (target / "sweep.json").exists() and len(sweep.load(link)) == 1
        capsys.readouterr()


def test_an_empty_out_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    design = tmp_path / "d.toml"
    design.write_text("replicates = 1\n[grid]\nn_robots = [2]\n")
    assert cli.main(["sweep", str(design), "--out", "", "--quiet"]) == 2
    assert "--out '' is not a folder" in _err(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.toml"]


def test_rerun_of_a_folder_from_before_the_policy_table_says_so(tmp_path):
    """A manifest with a flat policy name and flat policy keys: its hashes covered every policy's knobs."""
    out = tmp_path / "old"
    base = load_scenario("paper").with_overrides({"duration_s": 20.0})
    sweep.run(base, {"n_robots": [2]}, 1, scheduler="sequential", out=out, progress=False)
    m = json.loads((out / "sweep.json").read_text())
    m["base_params"]["policy"] = "acr"
    m["base_params"]["fixed_push_probability"] = 0.69  # the old flat key of push_fixed
    m["row_hashes"] = ["0" * len(h) for h in m["row_hashes"]]  # hashed over the flat Params
    (out / "sweep.json").write_text(json.dumps(m))
    with pytest.raises(sweep.SweepError, match=r"predates the \[policy\] table") as e:
        sweep.rerun(out, 0, 0)
    assert "\n" not in str(e.value)
