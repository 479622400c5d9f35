"""Sweep designs as a TOML grid, TOML [[rows]] or CSV; --replicates, --seed, --set, --dry-run; strict JSON."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from acr_des import Fault, cli, load_scenario, sweep
from acr_des.jsonio import dumps, loads_strict
from acr_des.sweep.design import read_design

BASE = 'scenario = "paper"\nreplicates = 2\nroot_seed = 4\n[base]\nduration_s = 60.0\n'


def run_design(tmp_path, body: str, name: str, *extra: str) -> pd.DataFrame:
    path = tmp_path / name
    path.write_text(body)
    out = tmp_path / f"out-{name}"
    assert cli.main(["sweep", str(path), "--out", str(out), "--scheduler", "sequential", "--quiet", *extra]) == 0
    return sweep.load(out)


def test_grid_rows_and_csv_designs_give_the_same_sweep(tmp_path, capsys):
    grid = run_design(tmp_path, BASE + '[grid]\npolicy = ["baseline", "acr"]\nn_robots = [2, 3]\n', "g.toml")
    rows = "".join(f'[[rows]]\npolicy = "{p}"\nn_robots = {n}\n' for p in ("baseline", "acr") for n in (2, 3))
    listed = run_design(tmp_path, BASE + rows, "r.toml")
    csv_text = "policy,n_robots\nbaseline,2\nbaseline,3\nacr,2\nacr,3\n"
    from_csv = run_design(
        tmp_path, csv_text, "d.csv", "--replicates", "2", "--seed", "4", "--set", "duration_s=60", "--scenario", "paper"
    )
    out = capsys.readouterr().out
    assert out.count("8 replicates (0 errors) over 4 design rows") == 3
    cols = [c for c in grid.columns if c != "wall_s"]
    for other in (listed, from_csv):
        pd.testing.assert_frame_equal(grid[cols], other[cols], check_dtype=False)


def test_csv_cells_are_toml_values_and_empty_cells_keep_the_base(tmp_path):
    path = tmp_path / "d.csv"
    path.write_text('n_robots,faults,contact_map.decay\n2,,0.1\n,"[{x_cm = 100.0, theta_deg = 90.0}]",\n')
    d = read_design(path, replicates=1)
    df = sweep.run(d.base, d.design, 1, scheduler="sequential", progress=False)
    base = load_scenario("paper")
    assert df.n_robots.tolist() == [2, base.n_robots]
    assert df["contact_map.decay"].tolist() == [0.1, base.contact_map.decay]
    assert df.faults.tolist() == [base.flat()["faults"], "x_cm=100.0,theta_deg=90.0,lane=0"]


@pytest.mark.parametrize(
    ("name", "body", "extra", "message"),
    [
        ("a.toml", "[grid]\nn_robots = [2]\n", [], "replicates is missing: set replicates = N in the file, or pass"),
        ("b.toml", "replicates = 1\n", [], "no design rows"),
        ("c.toml", "replicates = 1\n[grid]\n", [], "[grid] is empty"),
        ("d.toml", "replicates = 1\n[grid]\nn_robots = [2]\n[[rows]]\nn_robots = 3\n", [], "not both"),
        ("e.toml", "replicates = 1\n[grid]\nrest_s = [nan]\n", [], "holds nan"),
        ("f.toml", "replicates = 1\n[[rows]]\nrest_s = nan\n", [], "rest_s = nan"),
        ("g.csv", "n_robots\n2\n", [], "replicates is missing"),
        ("h.csv", "n_robots,n_robots\n2,3\n", ["--replicates", "1"], "name each column once"),
        ("i.csv", "n_robots\n2,3\n", ["--replicates", "1"], "line 2 has 2 cells"),
        ("j.csv", "n_robot\n2\n", ["--replicates", "1"], "unknown parameter 'n_robot'"),
        ("k.toml", 'scenario = "../../etc/hostname"\nreplicates = 1\n[grid]\nn_robots = [2]\n', [], "unknown"),
        ("l.toml", "replicates = 1\n[grid]\nn_robots = [2]\n", ["--set", "rest_s=1e-300"], "rest_s"),
        ("m.toml", "replicates = 1\n[grid]\nn_robots = [2]\n", ["--replicates", "0"], "--replicates = 0"),
    ],
)
def test_design_errors_are_one_line_naming_the_key(tmp_path, capsys, name, body, extra, message):
    path = tmp_path / name
    path.write_text(body)
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "o"), "--quiet", *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err, err
    assert not (tmp_path / "o").exists()


def test_design_file_errors_name_the_file(tmp_path, capsys):
    bad_utf8 = tmp_path / "bad.toml"
    bad_utf8.write_bytes(b"replicates = 1\n\xff\xfe\n")
    for path, message in [(tmp_path, "is a folder"), (bad_utf8, "bad.toml"), (tmp_path / "nope.toml", "nope.toml")]:
        assert cli.main(["sweep", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err, err


def test_dry_run_prints_rows_and_count_and_runs_nothing(tmp_path, capsys):
    path = tmp_path / "d.toml"
    path.write_text(BASE + '[grid]\npolicy = ["baseline", "acr"]\nn_robots = [2, 3, 5]\n')
    assert cli.main(["sweep", str(path), "--dry-run", "--replicates", "7"]) == 0
    out = capsys.readouterr().out
    assert "6 design rows x 7 replicates = 42 replicates" in out and "baseline" in out
    assert not list(tmp_path.glob("out*"))


def test_resumed_progress_counts_from_what_is_on_disk(tmp_path, capsys):
    path = tmp_path / "d.toml"
    path.write_text(BASE + "[grid]\nn_robots = [2, 3]\n")
    out = tmp_path / "o"
    args = ["sweep", str(path), "--out", str(out), "--scheduler", "sequential"]
    assert cli.main([*args, "--quiet"]) == 0
    capsys.readouterr()
    assert cli.main([*args, "--resume"]) == 0
    err = capsys.readouterr().err
    assert "4/4" in err and "0rep" not in err, err


def test_help_shows_defaults_and_sweep_has_a_description(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    top = capsys.readouterr().out
    assert "run a parameter sweep from a design file" in top
    with pytest.raises(SystemExit):
        cli.main(["sweep", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for opt in ("--replicates", "--seed", "--out", "--workers", "--quiet", "--set", "--dry-run"):
        assert opt in text, opt
    assert "(default: 2000)" in text and "(default: processes)" in text


def test_an_empty_grid_in_the_api_is_one_row_of_the_base(tmp_path):
    p = load_scenario("paper").with_overrides({"duration_s": 60.0})
    df = sweep.run(p, {}, 3, scheduler="sequential", progress=False)
    assert len(df) == 3 and (df.params_hash == sweep.params_hash(p)).all()
    with pytest.raises(sweep.SweepError, match="holds nan"):
        sweep.run(p, {"rest_s": [1.0, math.nan]}, 1, scheduler="sequential", progress=False)


# --- strict JSON -----------------------------------------------------------------------------------


def test_jsonio_writes_null_for_nan_and_inf_and_plain_numbers():
    text = dumps({"a": math.nan, "b": [math.inf, -math.inf, 1.5], "c": np.int64(3), "d": np.float64("nan")})
    assert loads_strict(text) == {"a": None, "b": [None, None, 1.5], "c": 3, "d": None}
    with pytest.raises(ValueError, match="NaN is not valid JSON"):
        loads_strict('{"x": NaN}')
    assert loads_strict(dumps(Fault(x_cm=1.0))) == {"x_cm": 1.0, "lane": 0}


def test_sweep_manifest_is_strict_json(tmp_path):
    p = load_scenario("paper").with_overrides({"duration_s": 60.0})
    design = pd.DataFrame({"rest_s": [30.0, np.nan]})  # NaN in a DataFrame cell: keep the base's value
    sweep.run(p, design, 1, scheduler="sequential", out=tmp_path / "o", progress=False)
    m = loads_strict((tmp_path / "o" / "sweep.json").read_text())
    assert m["design"] == [{"rest_s": 30.0}, {"rest_s": None}]
    assert json.loads((tmp_path / "o" / "sweep.json").read_text()) == m
    assert sweep.rerun(tmp_path / "o", 1, 0).params.rest_s == p.rest_s
