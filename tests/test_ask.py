"""Asking your own question: a faulty robot placed with --fault, and acr-des compare with intervals."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import stats

from acr_des import Fault, jsonio, load_scenario, run_replicate
from acr_des.cli import build_params, main
from acr_des.cli.faults import fault_fields, parse_fault

FAST = ["--set", "duration_s=120"]


def test_fault_fields_are_those_of_fault() -> None:
    assert fault_fields() == ["x_cm", "theta_deg", "robot", "at_s", "lane", "x_range_cm", "tunnel"]


@pytest.mark.parametrize(
    ("text", "fault"),
    [
        ("x_cm=30,theta_deg=90", Fault(x_cm=30.0, theta_deg=90.0)),
        ("x_cm=120, theta_deg=45, lane=1", Fault(x_cm=120.0, theta_deg=45.0, lane=1)),
        ("robot=0,at_s=600", Fault(robot=0, at_s=600.0)),
        ("at_s=900,x_range_cm=200:260", Fault(at_s=900.0, x_range_cm=(200.0, 260.0))),
    ],
)
def test_a_fault_from_the_command_line_is_the_same_fault(text: str, fault: Fault) -> None:
    p = build_params("paper", None, [], [text])
    assert p.faults == (fault,)
    assert Fault(**parse_fault(text)) == fault


def test_repeated_faults_replace_the_scenarios_and_none_removes_them() -> None:
    p = build_params("paper", None, [], ["x_cm=60,theta_deg=30", "x_cm=200,theta_deg=80"])
    assert p.faults == (Fault(x_cm=60.0, theta_deg=30.0), Fault(x_cm=200.0, theta_deg=80.0))
    assert build_params("paper", None, [], ["none"]).faults == ()
    assert build_params("paper", None, [], []).faults == load_scenario("paper").faults


def test_run_with_a_fault_is_the_run_with_that_fault(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", *FAST, "--fault", "x_cm=100,theta_deg=60", "--seed", "3", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    p = load_scenario("paper").with_overrides({"duration_s": 120.0, "faults": [Fault(x_cm=100.0, theta_deg=60.0)]})
    want = run_replicate(p, 3).summary
    assert got["fault_x0_cm"] == 100.0 and got["fault_theta0_deg"] == 60.0
    assert {k: v for k, v in got.items() if k != "wall_s"} == json.loads(
        jsonio.dumps({k: v for k, v in want.items() if k != "wall_s"})
    )


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("x_cm=30,theta=90", "unknown field 'theta'; allowed: x_cm, theta_deg, robot, at_s, lane, x_range_cm, tunnel"),
        ("x_cm", "expected field=value pairs separated by commas, e.g. --fault x_cm=30,theta_deg=90"),
        ("x_cm=30,x_cm=40", "x_cm given twice"),
        ("at_s=900,x_range_cm=200", "x_range_cm is lo:hi in cm"),
        ("theta_deg=90", "give exactly one of x_cm"),
        ("x_cm=400,theta_deg=90", "faults.x_cm"),
        ("x_cm=30,theta_deg=120", "theta_deg"),
    ],
)
@pytest.mark.parametrize("command", ["run", "animate", "compare"])
def test_a_bad_fault_is_one_line(command: str, value: str, message: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([command, *FAST, "--fault", value]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert out == "" and len(lines) == 1 and lines[0].startswith("acr-des: error: ") and message in lines[0], err


def test_fault_and_set_faults_together_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", *FAST, "--fault", "x_cm=30", "--set", "faults=[]"]) == 2
    assert "give the faults one way" in capsys.readouterr().err


# --- acr-des compare ------------------------------------------------------------------------


def test_compare_matches_replicates_run_by_hand(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["compare", "--set", "duration_s=300", "--replicates", "6", "--seed", "4", "--workers", "1"]
    assert main([*args, "--json", "--quiet", "--fault", "x_cm=60,theta_deg=90"]) == 0
    got = json.loads(capsys.readouterr().out)
    base = load_scenario("paper").with_overrides({"duration_s": 300.0, "faults": [Fault(x_cm=60.0, theta_deg=90.0)]})
    vals = {}
    for pol in ("baseline", "acr"):
        p = base.with_overrides({"policy": pol})
        seeds = [np.random.SeedSequence(4, spawn_key=(0, r)) for r in range(6)]  # both policies, the same seeds
        vals[pol] = np.array([run_replicate(p, s).summary["total_pellets"] for s in seeds], float)
    d = vals["acr"] - vals["baseline"]
    half = stats.t.ppf(0.975, 5) * d.std(ddof=1) / np.sqrt(6)
    assert got["n"] == 6 and got["errors"] == 0 and got["metric"] == "total_pellets"
    for pol in ("baseline", "acr"):
        assert got["policies"][pol]["mean"] == pytest.approx(vals[pol].mean())
    diff = got["difference"]
    assert diff["mean"] == pytest.approx(d.mean())
    assert (diff["ci_low"], diff["ci_high"]) == pytest.approx((d.mean() - half, d.mean() + half))
    assert got["ratio"]["estimate"] == pytest.approx(vals["acr"].mean() / vals["baseline"].mean())


def test_compare_prints_means_difference_and_ratio(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", "--set", "duration_s=300", "--replicates", "4", "--workers", "1", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "baseline" in out and "acr - baseline  mean" in out and "acr / baseline  ratio" in out
    assert out.count("95% CI") == 4 and "paired t over 4 pairs" in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--policies", "acr"], "give two different policies"),
        (["--policies", "acr,acr"], "give two different policies"),
        (["--policies", "baseline,greedy"], "unknown policy 'greedy'; allowed: acr, acr_share"),
        (["--replicates", "1"], "--replicates 1: must be >= 2"),
        (["--metric", "nope"], "--metric 'nope': not a summary key"),
        (["--seed", "-2"], "--seed = -2 must be an integer in [0, 2**64)"),
        (["--workers", "100000000"], "--workers = 100000000 is more than"),
    ],
)
def test_compare_bad_input(args: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", *FAST, *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("command", [[], ["compare"], ["app"], ["animate"], ["run"]])
def test_help_of_every_new_option_prints(command: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        main([*command, "--help"])
    assert e.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    if command == ["compare"]:
        assert "95% CIs" in text and "--policies" in text and "--replicates" in text and "(default: 100)" in text
    if command in (["run"], ["animate"], ["compare"]):
        assert "--fault FIELD=VALUE,..." in text and "x_cm=30,theta_deg=90" in text
    if command == []:
        assert "compare two policies" in text and "serve the live app" in text
