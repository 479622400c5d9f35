"""`acr-des run`'s human-readable summary: every faulty body, and no zeros for times the run never reached."""

from __future__ import annotations

import re

import pytest

from acr_des.cli import main


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    assert main(["run", "--seed", "3", *args]) == 0
    return capsys.readouterr().out


def test_every_faulty_body_is_reported(capsys: pytest.CaptureFixture[str]) -> None:
    faults = "[{x_cm = 100.0, theta_deg = 60.0}, {x_cm = 220.0, theta_deg = 10.0}, {robot = 1, at_s = 30.0}]"
    out = _run(capsys, "--set", "duration_s=300", "--set", f"faults={faults}")
    lines = [ln for ln in out.splitlines() if ln.startswith("faulty robot ")]
    assert len(lines) == 3, out
    assert "start x = 100 cm, theta = 60 deg;" in lines[0] and "start x = 220 cm, theta = 10 deg;" in lines[1]
    assert re.search(r"\(failed at \d+ s\)", lines[2]), lines[2]
    assert all(re.search(r"end (x = -?[\d.]+ cm, theta = [\d.]+ deg|left the tunnel)$", ln) for ln in lines), lines


def test_short_run_says_so_instead_of_zeros(capsys: pytest.CaptureFixture[str]) -> None:
    out = _run(capsys, "--set", "duration_s=60")
    (pellets,) = [ln for ln in out.splitlines() if ln.startswith("pellets")]
    assert "at 10 min -- (run shorter)" in pellets and "at 30 min -- (run shorter)" in pellets
    assert "in 60 s" in pellets
    out = _run(capsys, "--set", "duration_s=900")
    (pellets,) = [ln for ln in out.splitlines() if ln.startswith("pellets")]
    assert re.search(r"at 10 min \d+ ", pellets) and "at 30 min -- (run shorter)" in pellets
    out = _run(capsys, "--set", "duration_s=1800")
    assert "(run shorter)" not in out


def test_no_fault(capsys: pytest.CaptureFixture[str]) -> None:
    out = _run(capsys, "--scenario", "no_fault", "--set", "duration_s=60")
    assert "faulty robot      none" in out


def test_faulty_robots_are_named_f0_f1_never_like_an_active_robot(capsys: pytest.CaptureFixture[str]) -> None:
    faults = "[{x_cm = 100.0, theta_deg = 60.0}, {robot = 1, at_s = 30.0}]"
    out = _run(capsys, "--set", "duration_s=300", "--set", f"faults={faults}")
    names = [ln.split()[2] for ln in out.splitlines() if ln.startswith("faulty robot ")]
    assert names == ["F0", "F1"], out
    assert not re.search(r"faulty robot \d", out), out  # the words of before: "faulty robot 0"


def test_every_summary_line_says_what_it_counts(capsys: pytest.CaptureFixture[str]) -> None:
    out = _run(capsys, "--set", "duration_s=120")
    lines = {ln[:18].strip(): ln[18:] for ln in out.splitlines() if not ln.startswith(("acr-des", " "))}
    assert "blocked" not in out and "handling contacts" in lines, out
    assert re.match(r"[\d.]+% of robot-time \(maneuvers, pushes", lines["handling contacts"]), out
    assert "chance of leaving home for a trip" in lines["final P_e"], out
    assert "with active robots" in lines["contacts"] and "with faulty robots" in lines["contacts"], out
    assert "theta 0 = parallel to the tunnel, 90 = across it" in out, out


def test_the_fault_help_gives_the_angle_and_lane_conventions(capsys: pytest.CaptureFixture[str]) -> None:
    for cmd in ("run", "animate", "compare"):
        with pytest.raises(SystemExit):
            main([cmd, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert "theta_deg 0 = parallel to the tunnel (the default), 90 = across it" in text, cmd
        assert "lane 0 (the default) or 1" in text, cmd
