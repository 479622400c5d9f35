"""The acr-des command: bad input exits 2 with one line on stderr, --json, --out, scenarios."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from acr_des import jsonio, load_scenario, run_replicate
from acr_des.cli import main
from acr_des.jsonio import loads_strict

FAST = ["--set", "duration_s=120"]

BAD_RUNS = [
    (["--set", "reversal_probability=1.5"], "reversal_probability"),
    (["--set", "sensing.misread_probability=-0.2"], "sensing.misread_probability"),
    (["--set", "robot_length_cm=-3"], "robot_length_cm"),
    (["--set", "tunnel_length_cm=-300"], "tunnel_length_cm"),
    (["--set", "cell_cm=0"], "cell_cm"),
    (["--set", "tunnel_length_cm=20"], "tunnel_length_cm"),
    (["--set", "faults=[{x_cm=400.0,theta_deg=90.0}]"], "faults.x_cm"),
    (["--set", "faults=[{x_cm=299.0,theta_deg=0.0}]"], "faults.x_cm"),
    (["--set", "faults=3"], "faults"),
    (["--policy", "greedy"], "policy"),
    (["--scenario", "nope"], "nope"),
    (["--set", "nope=1"], "nope"),
    (["--set", "contact_map.nope=1"], "nope"),
    (["--set", "nope.deeper=1"], "nope"),
    (["--set", "policy"], "--set"),
    (["--seed", "-1"], "seed"),
    (["--set", "n_robots=2.5"], "n_robots"),
    (["--set", "map_snapshots_s=5"], "map_snapshots_s"),
    # issue 10: once tracebacks or hangs, now one line each
    (["--set", f"n_robots={10**400}"], "n_robots"),
    (["--set", f"cell_cm={10**400}"], "cell_cm"),
    (["--set", "faults=[{x_cm=150.0,lane=1.0}]"], "faults.lane"),
    (["--set", "tunnel_length_cm=1e9"], "tunnel_length_cm / cell_cm"),
    (["--set", "sensing.position_noise_cm=1e308"], "sensing.position_noise_cm"),
    (["--set", "fault_physics.push_s=1e-20"], "fault_physics.push_s"),
    (["--set", "rest_s=1e-300", "--set", "entrance_initial=0"], "rest_s"),
    (["--set", "contact_map.bin_cm=1e-6"], "contact_map.bin_cm"),
    (["--set", "trajectory_dt_s=1e-6"], "trajectory_dt_s"),
    (["--set", "duration_s=1e12"], "duration_s = 1e+12"),
    (["--scenario", "../../../etc/hostname"], "../../../etc/hostname"),
    (["--out", ""], "--out ''"),  # not a silent run that writes nothing
    (["--engine", "fast"], "--engine = 'fast' is not an engine"),
    (["--engine", "HOPS"], "--engine = 'HOPS'"),
]


@pytest.mark.parametrize(("args", "named"), BAD_RUNS, ids=[" ".join(a) for a, _ in BAD_RUNS])
def test_bad_input_one_line_exit_2(args: list[str], named: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", *args]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("acr-des: error: ") and named in lines[0], err
    assert "Traceback" not in err


def bad_tomls(tmp: Path) -> list[tuple[Path, str]]:
    cases = {
        "malformed.toml": ('policy = "acr"\nn_robots = [\n', "malformed TOML"),
        "range.toml": ('policy = "acr"\n[sensing]\nmisread_probability = 2.0\n', "sensing.misread_probability"),
        "faults.toml": ('policy = "acr"\nfaults = "x"\n', "faults"),
        "unknown.toml": ('policy = "acr"\nrobots = 3\n', "robots"),
        "fault_out.toml": ("[[faults]]\nx_cm = 500.0\ntheta_deg = 90.0\n", "faults.x_cm"),
    }
    out = []
    for name, (text, named) in cases.items():
        (tmp / name).write_text(text)
        out.append((tmp / name, named))
    out.append((tmp / "missing.toml", "missing.toml"))
    out.append((tmp, "scenario"))  # a directory
    return out


def test_bad_scenario_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for path, named in bad_tomls(tmp_path):
        assert main(["run", "--scenario", str(path)]) == 2, path
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and named in err, err


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    """The installed ``acr-des`` command (the script beside this Python), else ``python -m acr_des.cli``."""
    script = Path(sys.executable).with_name("acr-des")
    cmd = [str(script)] if script.is_file() else [sys.executable, "-m", "acr_des.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=60)


def test_real_process_exit_code_and_stderr() -> None:
    """One bad input through the real entry point (a true subprocess): exit 2, one stderr line, no traceback."""
    r = run_cli("run", "--set", "reversal_probability=1.5")
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and "reversal_probability" in r.stderr


def test_json_matches_the_api(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "--scenario", "paper", "--policy", "baseline", "--seed", "4", "--json", *FAST]) == 0
    out = capsys.readouterr().out.strip()
    assert len(out.splitlines()) == 1
    got = loads_strict(out)  # NaN would not parse: "none" is null
    want = run_replicate(load_scenario("paper").with_overrides({"policy": "baseline", "duration_s": 120.0}), 4).summary
    for key in ("total_pellets", "pellets_at_10min", "pellets_at_30min", "fault_x0_cm", "fault_theta0_deg",
                "fault_x_cm", "fault_theta_deg", "fault_exited", "contacts_robot", "contacts_wall",
                "acr_activations", "n_events", "wall_s"):  # fmt: skip
        assert key in got, key

    def comparable(d: dict) -> dict:  # NaN marks "none" in the summary, null in JSON
        return {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in d.items() if k != "wall_s"}

    assert got["first_failure_s"] is None and math.isnan(want["first_failure_s"])
    assert comparable(got) == comparable(want)


def test_human_summary(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "--seed", "1", *FAST]) == 0
    out = capsys.readouterr().out
    words = ("at 10 min", "at 30 min", "faulty robot F0", "start x = 150", "contacts", "ACR pushes", "wall time")
    for word in words:
        assert word in out, word


def test_out_writes_parquet_and_provenance(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run1"
    args = ["run", "--policy", "acr", "--seed", "2", "--out", str(out), *FAST, "--set", "contact_map.decay=0.1"]
    assert main(args) == 0
    capsys.readouterr()
    prov = loads_strict((out / "provenance.json").read_text())
    summary = loads_strict((out / "summary.json").read_text())
    assert summary["first_failure_s"] is None and summary["n_faults"] == 1
    assert prov["seed"] == 2 and prov["version"]
    assert prov["params"]["contact_map"]["decay"] == 0.1 and prov["params"]["duration_s"] == 120.0
    p = load_scenario("paper").with_overrides({"policy": "acr", "duration_s": 120.0, "contact_map.decay": 0.1})
    res = run_replicate(p, 2)
    assert prov["params"] == p.to_dict()
    for name in ("deposits", "contacts", "fault_track", "robots"):
        df = pd.read_parquet(out / f"{name}.parquet")
        pd.testing.assert_frame_equal(df, res.tables()[name].reset_index(drop=True), check_dtype=False)


def test_scenarios_lists_the_builtins(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenarios"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.strip().splitlines()]
    assert {"paper", "no_fault"} <= set(names)


def test_params_lists_every_parameter(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["params"]) == 0
    names = {line.split()[0] for line in capsys.readouterr().out.strip().splitlines()}
    assert set(load_scenario("paper").flat()) <= names


def test_scenario_from_toml_path(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "short.toml"
    path.write_text('policy = "baseline"\nn_robots = 2\nduration_s = 60.0\n')
    assert main(["run", "--scenario", str(path), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["n_faults"] == 0 and got["trips"] >= 2


def test_argparse_errors_are_one_line_too(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        main(["run", "--seed", "abc"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--seed" in err, err


def test_run_out_refuses_a_file_or_a_used_folder_and_writes_whole_folders(tmp_path: Path, capsys) -> None:
    a_file = tmp_path / "f"
    a_file.write_text("x")
    assert main(["run", *FAST, "--out", str(a_file)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a file" in err and "Traceback" not in err, err
    out = tmp_path / "run"
    assert main(["run", *FAST, "--seed", "1", "--out", str(out)]) == 0
    before = sorted(p.name for p in out.iterdir())
    assert main(["run", *FAST, "--seed", "2", "--out", str(out)]) == 2  # would mix two seeds
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not empty" in err, err
    assert sorted(p.name for p in out.iterdir()) == before
    assert loads_strict((out / "provenance.json").read_text())["seed"] == 1
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary folder left
    (tmp_path / "empty").mkdir()
    assert main(["run", *FAST, "--out", str(tmp_path / "empty")]) == 0


@pytest.mark.parametrize("width", [60, 100, 160, 240])
def test_params_columns_line_up_at_any_width(width: int) -> None:
    from acr_des.cli.commands import params_table
    from acr_des.params import describe_fields

    lines = params_table(width)
    head = lines[0]
    starts = [head.index(w) for w in ("unit", "range", "source", "prior", "meaning")]
    end = head.index("default") + len("default")  # the default column is right-aligned
    names = [row[0] for row in describe_fields()]
    printed = []
    for line in lines[1:]:
        first = line.split(" ", 1)[0]
        if first in names:
            printed.append(first)
            assert line[end - 1] != " " and line[end : end + 2] == "  ", (width, line)
        for s in starts:  # every left-aligned column starts where its heading does
            assert len(line) <= s or line[s - 2 : s] == "  ", (width, line)
    assert printed == names, width  # each parameter on one row of its own, in order
    meaning = starts[-1]
    assert all(len(line) <= max(width, meaning + 24) for line in lines), width


def test_engine_option_reaches_the_run_and_its_provenance(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``--engine hops`` and ``--engine runs`` give the same summary (an execution option), recorded in provenance."""
    got = {}
    for engine in ("hops", "runs"):
        out = tmp_path / engine
        assert main(["run", "--seed", "3", "--json", "--engine", engine, "--out", str(out), *FAST]) == 0
        got[engine] = {k: v for k, v in loads_strict(capsys.readouterr().out).items() if k != "wall_s"}
        prov = loads_strict((out / "provenance.json").read_text())
        assert prov["engine"] == engine and "engine" not in prov["params"]
    want = run_replicate(load_scenario("paper").with_overrides({"duration_s": 120.0}), 3, engine="hops").summary
    assert got["hops"] == got["runs"] == {k: v for k, v in loads_strict(jsonio.dumps(want)).items() if k != "wall_s"}


@pytest.mark.parametrize(
    "args",
    [
        ["sweep", "design.toml", "--out", "o"],  # refused before the design file is read
        ["compare", "--replicates", "2"],
        ["animate", "--out", "x.html"],
    ],
    ids=["sweep", "compare", "animate"],
)
def test_a_bad_engine_is_one_line_at_every_command(args: list[str], tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main([*args, "--engine", "warp"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "--engine = 'warp' is not an engine" in err, err
    assert list(tmp_path.iterdir()) == []
