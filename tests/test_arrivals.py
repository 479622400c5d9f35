"""Robots that join during the run (``Params.arrivals``): the schedule's checks, hashes, inputs, tables, frames.

Both engines on an arrivals scenario: tests/test_engines.py (test_robots_that_join).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from acr_des import ParamError, Params, load_scenario, run_replicate
from acr_des.cli import main
from acr_des.params.arrivals import every
from acr_des.sweep.design import read_design
from acr_des.sweep.plan import expand_design, params_hash, row_params
from acr_des.view.frames import Tables, scene
from acr_des.view.player import player_data

SHORT = {"duration_s": 600.0, "record_timeline": True}
BIG = str(10**400)


@pytest.mark.parametrize(
    ("arrivals", "named"),
    [
        ([{"at_s": -1.0}], "arrivals.at_s = -1.0"),
        ([{"at_s": 0.0}], "arrivals.at_s = 0.0"),
        ([{"at_s": 600.0}], "arrivals.at_s = 600 is at or after the end: allowed (0, duration_s = 600) s"),
        ([{"at_s": 900.0}], "arrivals.at_s = 900"),
        ([{"at_s": 100.0, "robots": 99_998}], "n_robots = 3 plus 99998 joining robots = 100001 exceeds 100000"),
        ([{"at_s": 100.0, "robots": 2.0}], "arrivals.robots = 2.0 must be an integer"),
        ([{"at_s": 100.0, "robots": 0}], "arrivals.robots = 0 must be an integer in [1, 100000]"),
        ([{"at_s": 100.0, "robots": True}], "arrivals.robots = True"),
        ([{"at_s": 10**400}], "arrivals.at_s = 1000000"),
        ([{"at_s": 100.0, "robots": 10**400}], "arrivals.robots = 1000000"),
        ([{"at_s": 100.0}, {"at_s": 100.0 + 1e-20}], "arrivals.at_s = 100.0 is less than 0.001 s after the arrival"),
        ([{"at_s": 1e-20}], "arrivals.at_s = 1e-20 is less than 0.001 s after t = 0"),
        ([{"at_s": 200.0}, {"at_s": 100.0}], "arrivals.at_s = 100.0 is less than 0.001 s after the arrival at 200.0"),
        ([{"robots": 2}], "has no at_s"),
        ([{"at_s": 100.0, "robot": 2}], "unknown parameter 'arrivals.robot'; did you mean arrivals.robots?"),
        ({"at_s": 100.0}, "arrivals = {'at_s': 100.0} must be a list of tables"),
        ([3], "arrivals: 3 is not a table"),
    ],
)
def test_a_bad_schedule_is_one_line_naming_the_field(arrivals: object, named: str) -> None:
    with pytest.raises(ParamError) as e:
        load_scenario("paper").with_overrides({**SHORT, "arrivals": arrivals})
    msg = str(e.value)
    assert named in msg and "\n" not in msg and len(msg) < 240, msg


def test_a_bad_schedule_on_the_command_line_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    for bad in ("arrivals=[{at_s=-5}]", f"arrivals=[{{at_s={BIG}}}]", "arrivals=[{at_s=300, robots=1.5}]"):
        assert main(["run", "--set", "duration_s=600", "--set", bad]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "arrivals." in err and "Traceback" not in err, err


def test_no_arrivals_keeps_every_scenario_hash() -> None:
    # the hashes of the built-in scenarios: the arrivals field left them as they were (ee91a904...,
    # bafe3f5c..., 819b7320..., b3aad6a4..., 03c62c88...); issue 24's new physics parameters and refit
    # changed every scenario's parameters (863526f3... the paper), and so did issue 25's defaults from
    # the posterior (b3a41b05...) and the pusher's follow with the posterior rerun under it (these; old
    # sweep folders ran another model)
    before = {
        "midrun_failure": "6d2d939d221803e0",
        "network": "08b48c3328152484",
        "no_fault": "67c58a93f4f523a2",
        "paper": "7a9b12e1c42eaf64",
        "swarm": "4665e7abb510810e",
    }
    assert {name: params_hash(load_scenario(name)) for name in before} == before
    p = load_scenario("paper")
    assert "arrivals" not in p.to_dict() and p.flat()["arrivals"] == ""
    with_them = p.with_overrides({"arrivals": [{"at_s": 300.0, "robots": 2}]})
    assert params_hash(with_them) != params_hash(p)
    assert Params.from_dict(with_them.to_dict()) == with_them
    assert with_them.flat()["arrivals"] == "at_s=300.0,robots=2"
    assert with_them.with_overrides({"arrivals": []}) == p


def test_from_a_scenario_file_and_from_set(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "joining.toml"
    path.write_text(
        'policy = "acr"\nn_robots = 3\nduration_s = 600.0\n'
        "[[faults]]\nx_cm = 150.0\ntheta_deg = 90.0\n"
        "[[arrivals]]\nat_s = 300\nrobots = 2\n[[arrivals]]\nat_s = 400.5\n"
    )
    from_file = load_scenario(path)
    assert [(a.at_s, a.robots) for a in from_file.arrivals] == [(300.0, 2), (400.5, 1)]
    assert from_file.total_robots == 6 and from_file.joined_s == [0.0, 0.0, 0.0, 300.0, 300.0, 400.5]
    assert main(["run", "--scenario", str(path), "--json"]) == 0
    assert main(["run", "--set", "duration_s=600", "--set", "arrivals=[{at_s=300, robots=2}]"]) == 0
    out = capsys.readouterr().out
    assert "robots=3+2 joining" in out


def test_a_design_grids_over_schedules_or_sets_one_in_base(tmp_path: Path) -> None:
    grid = tmp_path / "grid.toml"
    grid.write_text(
        "replicates = 1\n[base]\nduration_s = 600.0\n"
        "[grid]\narrivals = [[], [{at_s = 100, robots = 3}], [{at_s = 100}, {at_s = 200}, {at_s = 300}]]\n"
    )
    d = read_design(grid)
    rows = [row_params(d.base, r) for r in expand_design(d.design).to_dict("records")]
    assert [p.total_robots for p in rows] == [3, 6, 6]
    assert len({params_hash(p) for p in rows}) == 3
    base = tmp_path / "base.toml"
    base.write_text("replicates = 1\n[base]\narrivals = [{at_s = 100, robots = 2}]\n[grid]\npolicy = ['acr']\n")
    assert read_design(base).base.total_robots == 5


def test_every_writes_the_rule_out_as_a_schedule() -> None:
    assert every(300.0, 3) == [{"at_s": 300.0, "robots": 1}, {"at_s": 600.0, "robots": 1}, {"at_s": 900.0, "robots": 1}]
    assert every(60.0, 2, first_s=10.0) == [{"at_s": 10.0, "robots": 1}, {"at_s": 70.0, "robots": 1}]


@pytest.fixture(scope="module")
def joined() -> object:
    p = load_scenario("paper").with_overrides(
        {
            **SHORT,
            "arrivals": [{"at_s": 200.0, "robots": 2}, {"at_s": 400.0}],
            "trajectory_dt_s": 25.0,
            "map_snapshots_s": [200.0, 400.0],
        }
    )
    return run_replicate(p, 3)


def test_the_robots_table_says_when_each_joined_and_rates_count_the_time_present(joined: object) -> None:
    res = joined
    assert res.robots.joined_s.tolist() == [0.0, 0.0, 0.0, 200.0, 200.0, 400.0]  # type: ignore[attr-defined]
    present = (600.0 - res.robots.joined_s).sum()  # type: ignore[attr-defined]
    assert res.summary["blocked_fraction"] == pytest.approx(res.robots.blocked_s.sum() / present)  # type: ignore[attr-defined]
    assert (res.robots.active_s <= 600.0 - res.robots.joined_s + 1e-9).all()  # type: ignore[attr-defined]
    # absent before joining: no timeline row, no trajectory sample, no map snapshot
    for table in ("timeline", "trajectory", "maps"):
        df = getattr(res, table)
        first = df.groupby("robot").time_s.min()
        assert first.loc[3:].tolist() == [200.0, 200.0, 400.0], table
    # a robot that joins starts at home with P_e(1) and an empty map
    tl = res.timeline  # type: ignore[attr-defined]
    assert tl[tl.robot == 5].iloc[0][["x_cm", "state"]].tolist() == [0.0, "at_home"]
    maps = res.maps  # type: ignore[attr-defined]
    at_join = maps[(maps.robot == 5) & (maps.time_s == 400.0)]
    # empty but for what it sensed at the instant it joined (each contact adds weight 1 to c_r + c_w)
    own = res.contacts[(res.contacts.robot == 5) & (res.contacts.time_s <= 400.0)]  # type: ignore[attr-defined]
    assert len(at_join) > 0 and (at_join.c_r + at_join.c_w).sum() == pytest.approx(len(own))
    assert (maps[maps.time_s == 400.0].c_r > 0).any()  # the others have learned something by then


def test_the_player_gets_no_robot_before_it_joins(joined: object) -> None:
    data = player_data(joined)
    assert [data["robots"][str(i)]["t"][0] for i in range(6)] == [0.0, 0.0, 0.0, 200.0, 200.0, 400.0]
    assert "3 robots + 3 joining" in data["title"]
    tables = Tables(joined)
    before = {r.robot for r in scene(tables, 399.0).robots}
    after = {r.robot for r in scene(tables, 400.0).robots}
    assert 5 not in before and 5 in after


def test_a_sweep_runs_schedules_as_design_values(tmp_path: Path) -> None:
    from acr_des import sweep

    base = load_scenario("paper").with_overrides({"duration_s": 400.0})
    design = {"arrivals": [[], [{"at_s": 100.0, "robots": 3}]], "policy": ["baseline", "acr"]}
    df = sweep.run(base, design, 2, scheduler="sequential", progress=False, out=tmp_path / "s", tables=["robots"])
    assert df.arrivals.tolist() == [""] * 4 + ["at_s=100.0,robots=3"] * 4
    assert df.params_hash.nunique() == 4
    robots = sweep.load(tmp_path / "s", "robots")
    joined = robots.groupby("row").joined_s.apply(lambda s: sorted(s.unique()))
    assert joined.tolist() == [[0.0], [0.0], [0.0, 100.0], [0.0, 100.0]]
    # the rows without arrivals are the base's own replicates: the numbers of a sweep of the base alone
    again = sweep.run(base, {"policy": ["baseline"]}, 2, scheduler="sequential", progress=False)
    assert again.total_pellets.tolist() == df.total_pellets.iloc[:2].tolist()


@pytest.mark.slow
def test_the_page_draws_a_robot_from_when_it_joins(joined: object, tmp_path: Path) -> None:
    """Headless Chromium: the page's own scene (window.acrPlayer.state) has robot 5 from 400 s on, not before."""
    import shutil

    from acr_des.view import animate

    binary = shutil.which("chromium") or shutil.which("chromium-browser")
    if binary is None:
        pytest.skip("no Chromium on this machine")
    from playwright.sync_api import sync_playwright

    page_file = animate(joined, tmp_path / "trial.html")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=binary, args=["--no-sandbox", "--disable-gpu"])
        pg = b.new_page()
        pg.goto(page_file.as_uri())
        pg.wait_for_function("window.acrPlayer !== undefined")
        seen = {}
        for t in (100.0, 199.9, 200.0, 399.9, 400.0):
            pg.evaluate(f"window.acrPlayer.seek({t})")
            seen[t] = sorted(pg.evaluate("window.acrPlayer.state().robots.map(r => r.id)"))
        b.close()
    assert seen == {100.0: [0, 1, 2], 199.9: [0, 1, 2], 200.0: [0, 1, 2, 3, 4], 399.9: [0, 1, 2, 3, 4],
                    400.0: [0, 1, 2, 3, 4, 5]}  # fmt: skip


@pytest.mark.parametrize(
    ("table", "named"),
    [
        ("[[arrivals]]\nat_s = -60\n", "arrivals.at_s = -60 must be a time in (0, duration_s) s"),
        ("[[arrivals]]\nat_s = 600\n", "arrivals.at_s = 600 is at or after the end: allowed (0, duration_s = 600) s"),
        ("[[arrivals]]\nat_s = 60\nrobots = 99998\n", "joining robots = 100001 exceeds 100000 robots in all"),
    ],
)
def test_the_issue_s_three_bad_schedules_from_a_file_and_from_set_are_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], table: str, named: str
) -> None:
    """Issue 26's "done when": negative time, arrivals after the end, more robots than room; a file and --set."""
    path = tmp_path / "bad.toml"
    path.write_text('policy = "acr"\nn_robots = 3\nduration_s = 600.0\n' + table)
    at_s, _, rest = table.partition("at_s = ")[2].partition("\n")
    robots = rest.partition("robots = ")[2].strip()
    inline = f"arrivals=[{{at_s={at_s}{', robots=' + robots if robots else ''}}}]"
    for argv in (["run", "--scenario", str(path)], ["run", "--set", "duration_s=600", "--set", inline]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and named in err and "Traceback" not in err, (argv, err)
