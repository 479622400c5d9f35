"""The trial view: scenes from a hand-made timeline, robots at the right pixels, a page that plays offline."""

from __future__ import annotations

import io
import json
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from acr_des import load_scenario, run_replicate
from acr_des.cli import main
from acr_des.view import STATE_COLORS, TrialView, animate, view_params
from acr_des.view.frames import Tables, frame_times, scene, timeline_from_trajectory
from acr_des.view.player import data_json, player_data, trips_of

W = 50.0  # tunnel width (cm) of the hand-made trial
ROBOT_L, ROBOT_W = 32.0, 20.0


def fake_result(timeline: pd.DataFrame | None = None, **extra: object) -> SimpleNamespace:
    """A Result-like object: params, seed and the tables the view reads, all written by hand."""
    params = SimpleNamespace(
        policy="acr",
        n_robots=3,
        duration_s=60.0,
        tunnel_length_cm=300.0,
        tunnel_width_cm=W,
        robot_length_cm=ROBOT_L,
        robot_width_cm=ROBOT_W,
        face_zone_cm=40.0,
        entrance_initial=1.0,
        entrance_step=0.1,
    )
    if timeline is None:
        timeline = pd.DataFrame(
            [
                (0.0, 0, 100.0, 1, 1, "going_to_dig"),
                (0.0, 1, 200.0, 0, -1, "going_home"),
                (0.0, 2, 0.0, 0, 1, "resting"),
                (20.0, 0, 120.0, 1, 1, "going_to_dig"),  # a lane change begins (old lane)
                (22.0, 0, 120.0, 0, 1, "going_to_dig"),  # and ends
            ],
            columns=["time_s", "robot", "x_cm", "lane", "heading", "state"],
        )
    fault_track = pd.DataFrame(
        [(0.0, 0, 150.0, 90.0, 2, 25.0), (30.0, 0, 146.0, 85.0, 2, 25.0)],
        columns=["time_s", "fault", "x_cm", "theta_deg", "lanes", "y_cm"],
    )
    contacts = pd.DataFrame(
        [(9.0, 0, "going_to_dig", "robot", "wall", 116.0, 118.0, 0.3, "passive")],
        columns=["time_s", "robot", "state", "true_type", "sensed_type", "x_cm", "est_x_cm", "r_c", "response"],
    )
    deposits = pd.DataFrame([(5.0, 1, 1), (30.0, 1, 2)], columns=["time_s", "robot", "pellets"])
    maps = pd.DataFrame(
        [(t, 0, b, (b + 0.5) * 4.0, 0.0, 0.0, 0.5) for t in (0.0, 30.0) for b in range(75)],
        columns=["time_s", "robot", "bin", "x_cm", "c_r", "c_w", "r_c"],
    )
    res = SimpleNamespace(
        params=params,
        seed=0,
        timeline=timeline,
        fault_track=fault_track,
        contacts=contacts,
        deposits=deposits,
        maps=maps,
        trajectory=None,
    )
    for k, v in extra.items():
        setattr(res, k, v)
    return res


# --- scenes in cm -----------------------------------------------------------------------------


def test_scene_places_robots_faults_contacts_and_pellets() -> None:
    sc = scene(Tables(fake_result()), 10.0, flash_s=2.0)
    by_id = {r.robot: r for r in sc.robots}
    r0, r1, r2 = by_id[0], by_id[1], by_id[2]
    assert (r0.x_cm, r0.y_cm, r0.heading) == (100.0, 0.75 * W, 1)
    np.testing.assert_allclose(r0.body[:, 0].min(), 100.0 - ROBOT_L / 2)
    np.testing.assert_allclose(r0.body[:, 1].max(), 0.75 * W + ROBOT_W / 2)
    assert r0.nose[:, 0].max() == 100.0 + ROBOT_L / 2  # the nose points at the face
    assert (r1.y_cm, r1.heading) == (0.25 * W, -1) and r1.nose[:, 0].min() == 200.0 - ROBOT_L / 2
    assert r2.at_home and r2.body[:, 0].max() < 0.0  # resting robots are drawn in the home area
    (f,) = sc.faults
    assert (f.x_cm, f.y_cm, f.theta_deg) == (150.0, 25.0, 90.0)
    # a perpendicular body: its width along x, its length across the tunnel
    np.testing.assert_allclose(sorted(f.body[:, 0]), [140.0, 140.0, 160.0, 160.0], atol=1e-9)
    np.testing.assert_allclose(sorted(f.body[:, 1]), [9.0, 9.0, 41.0, 41.0], atol=1e-9)
    (c,) = sc.contacts
    assert (c.x_cm, c.y_cm, c.sensed_type, c.true_type) == (116.0, 0.75 * W, "wall", "robot")
    assert sc.pellets == 1
    assert scene(Tables(fake_result()), 12.0, flash_s=2.0).contacts == []
    assert scene(Tables(fake_result()), 30.0).pellets == 3


def test_lane_change_is_interpolated_and_the_fault_pose_follows_its_track() -> None:
    tables = Tables(fake_result())
    mid = {r.robot: r for r in scene(tables, 21.0).robots}[0]
    assert mid.x_cm == 120.0 and mid.y_cm == pytest.approx(0.5 * W)
    end = {r.robot: r for r in scene(tables, 22.0).robots}[0]
    assert end.y_cm == pytest.approx(0.25 * W)
    (f,) = scene(tables, 31.0).faults
    assert (f.x_cm, f.theta_deg) == (146.0, 85.0)


def test_fallback_converts_the_sampled_trajectory() -> None:
    traj = pd.DataFrame(
        [(0.0, 0, 0.0, "at_home"), (1.0, 0, 40.0, "going_to_dig"), (2.0, 0, 36.0, "going_home")],
        columns=["time_s", "robot", "x_cm", "state"],
    )
    tl = timeline_from_trajectory(traj)
    assert tl.lane.tolist() == [0, 0, 0] and tl.heading.tolist() == [1, 1, -1]
    res = fake_result()
    res.timeline, res.trajectory = None, traj
    tables = Tables(res)
    assert tables.fallback
    (r,) = scene(tables, 2.5).robots
    assert (r.x_cm, r.y_cm, r.heading) == (36.0, 0.25 * W, -1)


def test_frame_times() -> None:
    np.testing.assert_allclose(frame_times(60.0, 5.0, 10.0), np.arange(31) * 2.0)
    with pytest.raises(ValueError, match="speed"):
        frame_times(60.0, 5.0, 0.0)
    with pytest.raises(ValueError, match="at most"):
        frame_times(1800.0, 30.0, 1.0)


# --- pixels ---------------------------------------------------------------------------------


def _rgb(hex_color: str) -> np.ndarray:
    return np.array([int(hex_color[i : i + 2], 16) for i in (1, 3, 5)])


def _blob_centre(img: np.ndarray, color: str, box: tuple[int, int, int, int]) -> tuple[float, float, int, int]:
    """Centre (column, row) and size of the box of pixels of exactly ``color`` inside ``box``."""
    x0, y0, x1, y1 = box
    sub = img[y0:y1, x0:x1, :3]
    rows, cols = np.nonzero(np.all(sub == _rgb(color), axis=-1))
    assert len(rows), f"no {color} pixels"
    return (
        x0 + (cols.min() + cols.max() + 1) / 2,
        y0 + (rows.min() + rows.max() + 1) / 2,
        cols.max() - cols.min() + 1,
        rows.max() - rows.min() + 1,
    )


def test_robots_are_drawn_at_their_pixels() -> None:
    view = TrialView(fake_result(), robot=0, dpi=80)
    img = np.asarray(Image.open(io.BytesIO(view.png(10.0))))
    height = img.shape[0]
    bb = view.ax.bbox  # the tunnel panel in display pixels, origin bottom left
    box = (int(bb.x0), int(height - bb.y1), int(bb.x1), int(height - bb.y0))
    px_per_cm = bb.width / (view.xlim[1] - view.xlim[0])
    assert bb.height / (view.ylim[1] - view.ylim[0]) == pytest.approx(px_per_cm, rel=1e-6)  # to scale
    for color, (x_cm, y_cm) in (
        (STATE_COLORS["going_to_dig"], (100.0, 0.75 * W)),
        (STATE_COLORS["going_home"], (200.0, 0.25 * W)),
    ):
        col, row, w_px, h_px = _blob_centre(img, color, box)
        ex, ey = view.ax.transData.transform((x_cm, y_cm))
        assert abs(col - ex) <= 1.0 and abs(row - (height - ey)) <= 1.0, (color, col, row, ex, height - ey)
        # the filled inside of the body: its size less the edge line
        assert abs(w_px - ROBOT_L * px_per_cm) <= 4 and abs(h_px - ROBOT_W * px_per_cm) <= 4


# --- the page ---------------------------------------------------------------------------------


def _page_data(text: str) -> dict:
    m = re.search(r'<script id="data" type="application/json">(.*?)</script>', text, re.S)
    assert m, "the page holds its data"
    return json.loads(m.group(1))


def test_html_is_self_contained(tmp_path: Path) -> None:
    out = animate(fake_result(), tmp_path / "trial.html", fps=1.0, speed=10.0)
    text = out.read_text()
    refs = re.findall(r'(?:src|href)\s*=\s*"([^"]*)"', text)
    assert all(r.startswith("data:") for r in refs), refs  # nothing to fetch
    assert "<script src" not in text and "stylesheet" not in text and "@import" not in text
    assert '<button id="play"' in text and '<input id="slider"' in text and '<canvas id="tunnel"' in text
    data = _page_data(text)
    assert data["duration"] == 60.0 and data["speed"] == 10.0
    assert data["robots"]["0"]["x"] == [100.0, 120.0, 120.0] and data["robots"]["0"]["lane"] == [1, 1, 0]
    assert data["contacts"]["t"] == [9.0] and data["faults"]["0"]["th"] == [90.0, 85.0]
    assert data["series"][0]["cum"] == [1, 3]
    # the two identical map snapshots (t = 0 and 30 s) are kept once
    assert data["maps"]["robots"]["0"]["t"] == [0.0] and data["maps"]["robots"]["0"]["rc"][0][:2] == [500, 500]
    assert not list(tmp_path.glob(".*tmp*")), "no temporary file left"


def test_a_push_is_linked_to_the_pushing_stretch_that_follows_its_contact() -> None:
    tl = pd.DataFrame(
        [
            (0.0, 0, 100.0, 0, 1, "going_to_dig"),
            (10.0, 0, 100.0, 0, 1, "going_to_dig"),
            (11.5, 0, 100.0, 0, 1, "pushing"),  # the push begins after the contact, at the next decision
            (13.5, 0, 100.0, 0, 1, "going_to_dig"),
            (20.0, 0, 104.0, 0, 1, "turning"),
            (23.0, 0, 104.0, 0, -1, "going_home"),
        ],
        columns=["time_s", "robot", "x_cm", "lane", "heading", "state"],
    )
    contacts = pd.DataFrame(
        [
            (10.0, 0, "going_to_dig", "fault", "robot", 116.0, 116.0, 0.8, "acr"),
            (20.0, 0, "going_to_dig", "robot", "robot", 120.0, 120.0, 0.3, "reversal"),
            (25.0, 0, "going_home", "wall", "wall", 88.0, 88.0, 0.3, "passive"),
        ],
        columns=["time_s", "robot", "state", "true_type", "sensed_type", "x_cm", "est_x_cm", "r_c", "response"],
    )
    data = player_data(fake_result(timeline=tl, contacts=contacts))
    c = data["contacts"]
    assert c["rs"] == [11.5, 20.0, 25.0] and c["re"] == [13.5, 23.0, 25.0]
    assert [data["responses"][k] for k in c["resp"]] == ["acr", "reversal", "passive"]


def test_page_data_cannot_close_its_script_element() -> None:
    assert "</script>" not in data_json({"title": "</script><script>alert(1)</script>"})


def test_the_paper_trial_page_is_small(tmp_path: Path) -> None:
    out = tmp_path / "trial.html"
    assert main(["animate", "--out", str(out)]) == 0
    # 0.20 MB with the Baseline series and the trips; 0.30 MB under issue 24 (twice the trips: 16 pellets for ACR)
    assert out.stat().st_size <= 360_000, out.stat().st_size
    data = _page_data(out.read_text())
    assert data["duration"] == 1800.0 and len(data["robots"]) == 3 and data["maps"]["robots"]


def test_gif(tmp_path: Path) -> None:
    out = animate(fake_result(), tmp_path / "trial.gif", fps=2.0, speed=20.0)
    with Image.open(out) as im:
        assert im.n_frames == 7  # t = 0, 10, ..., 60 s


def test_bad_suffix(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="suffixes"):
        animate(fake_result(), tmp_path / "trial.avi")


def test_robots_queued_at_the_entrance_are_both_visible() -> None:
    tl = pd.DataFrame(
        [(0.0, 0, 0.0, 1, 1, "going_to_dig"), (0.0, 1, 0.0, 1, 1, "going_to_dig"), (0.0, 2, 0.0, 0, 1, "going_to_dig")],
        columns=["time_s", "robot", "x_cm", "lane", "heading", "state"],
    )
    xs = {r.robot: r.x_cm for r in scene(Tables(fake_result(timeline=tl)), 0.0).robots}
    assert xs == {0: -ROBOT_L / 2, 1: -1.5 * ROBOT_L, 2: -ROBOT_L / 2}  # fronts at the mouth, one queued behind


def test_no_box_overlaps_another_at_the_entrance_or_at_home() -> None:
    # robot 0 has just entered lane 0 (its rear still outside), 1 waits behind it, 2 is at home
    tl = pd.DataFrame(
        [(0.0, 0, 4.0, 0, 1, "going_to_dig"), (0.0, 1, 0.0, 0, 1, "going_to_dig"), (0.0, 2, 0.0, 0, 1, "at_home")],
        columns=["time_s", "robot", "x_cm", "lane", "heading", "state"],
    )
    robots = scene(Tables(fake_result(timeline=tl)), 0.0).robots
    assert {r.robot: r.x_cm for r in robots}[1] == 4.0 - ROBOT_L  # behind robot 0, not on it
    for j, a in enumerate(robots):
        for b in robots[j + 1 :]:
            (ax0, ay0), (ax1, ay1) = a.body.min(axis=0), a.body.max(axis=0)
            (bx0, by0), (bx1, by1) = b.body.min(axis=0), b.body.max(axis=0)
            assert not (ax0 < bx1 - 1e-9 and bx0 < ax1 - 1e-9 and ay0 < by1 - 1e-9 and by0 < ay1 - 1e-9), (a, b)


def test_a_robot_that_broke_down_is_drawn_only_as_the_faulty_body_it_became() -> None:
    # the engine writes no timeline row at a breakdown: robot 0 (at 600 s) stayed drawn on its body
    p = view_params(load_scenario("midrun_failure"), map_every_s=5.0)
    res = run_replicate(p, 0)
    tables = Tables(res)
    born = float(res.fault_track.time_s.min())
    assert 0 in {r.robot for r in scene(tables, born - 1.0).robots} and not scene(tables, born - 1.0).faults
    later = scene(tables, born + 60.0)
    assert 0 not in {r.robot for r in later.robots} and [f.fault for f in later.faults] == [0]
    data = player_data(res)
    assert data["states"][data["robots"]["0"]["s"][-1]] == "faulty"


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_trips_and_p_e_read_from_the_timeline_match_the_robots_table(seed: int) -> None:
    p = view_params(load_scenario("paper"), map_every_s=5.0)
    res = run_replicate(p, seed)
    trips = trips_of(res.timeline, res.deposits, p.entrance_initial, p.entrance_step)
    for row in res.robots.itertuples():
        mine = trips[str(row.robot)]
        assert len(mine["begin"]) == row.trips and sum(mine["ok"]) == row.successes
        assert (mine["pe"][-1] if mine["pe"] else p.entrance_initial) == pytest.approx(row.p_e_final, abs=1e-6)


# --- a real trial and the command -------------------------------------------------------------


def test_a_real_trial_is_drawn_from_its_timeline() -> None:
    p = view_params(load_scenario("paper").with_overrides({"duration_s": 120.0}), fps=1.0, speed=10.0)
    res = run_replicate(p, 1)
    tables = Tables(res)
    assert not tables.fallback
    tl = res.timeline
    for t in (15.0, 60.0, 110.0):
        sc = scene(tables, t)
        for r in sc.robots:
            last = tl[(tl.robot == r.robot) & (tl.time_s <= t)].iloc[-1]
            assert r.state == last.state and r.heading == last.heading
            if not r.at_home and last.x_cm > 0:
                assert r.x_cm == last.x_cm
        (f,) = sc.faults
        row = res.fault_track[res.fault_track.time_s <= t].iloc[-1]
        assert (f.x_cm, f.y_cm, f.theta_deg) == (row.x_cm, row.y_cm, row.theta_deg)
    # map snapshots at the frame times: the R_c panel has a profile for every frame
    assert sorted(res.maps.time_s.unique()) == [float(x) for x in frame_times(120.0, 1.0, 10.0)]


def test_animate_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "trial.html"
    args = ["animate", "--seed", "2", "--set", "duration_s=300", "--fps", "1", "--speed", "20", "--out", str(out)]
    assert main(args) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    data = _page_data(out.read_text())
    assert data["duration"] == 300.0 and data["speed"] == 20.0 and data["title"] == "acr, 3 robots, seed 2"
    # the pellet chart has the Baseline of the same seed beside the run's
    base = run_replicate(load_scenario("paper").with_overrides({"policy": "baseline", "duration_s": 300.0}), 2)
    assert [s["label"] for s in data["series"]] == ["this run (ACR)", "Baseline (same seed)"]
    assert data["series"][1]["cum"] == np.cumsum(base.deposits.sort_values("time_s").pellets).tolist() != []


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--fps", "0"], "--fps 0: must be a number > 0"),
        (["--speed", "-1"], "--speed -1: must be a number > 0"),
        (["--robot", "7"], "--robot 7: allowed 0 to 2"),
        (["--out", "trial.avi"], "allowed suffixes .html, .gif, .mp4"),
        (["--set", "duration_s=1800", "--speed", "1", "--fps", "30", "--out", "t.gif"], "allowed at most"),
        (["--fps", "1e308", "--out", "t.gif"], "makes about 3.33e+307 frames"),
        (["--fps", "1e308", "--set", "duration_s=1800", "--out", "t.gif"], "makes over 1e308 frames"),
        (["--fps", "1e-308", "--out", "t.gif"], "the time between frames is infinite"),
        (["--out", "."], "is a folder"),
        (["--fault", "x_cm=30,theta=90"], "unknown field 'theta'; allowed: x_cm, theta_deg"),
    ],
)
def test_animate_bad_input(args: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["animate", "--set", "duration_s=20", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("policy", ["baseline", "acr_share"])
def test_recording_for_the_view_does_not_change_the_trial(policy: str) -> None:
    p = load_scenario("paper").with_overrides({"policy": policy, "duration_s": 300.0})
    plain, viewed = run_replicate(p, 4), run_replicate(view_params(p, fps=1.0, speed=10.0), 4)
    pd.testing.assert_frame_equal(plain.contacts, viewed.contacts)
    pd.testing.assert_frame_equal(plain.fault_track, viewed.fault_track)
    assert {k: v for k, v in plain.summary.items() if k != "wall_s"} == {
        k: v for k, v in viewed.summary.items() if k != "wall_s"
    }


def test_animate_refuses_an_out_under_a_file_before_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "notes.txt").write_text("x")
    out = tmp_path / "notes.txt" / "trial.html"
    assert main(["animate", "--set", "duration_s=20", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "notes.txt' is a file, not a folder" in err and len(err.strip().splitlines()) == 1, err


def test_a_failed_write_leaves_no_file_under_the_final_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from acr_des.view import output

    out = tmp_path / "trial.html"

    real = output.write_atomic

    def dying(path: Path, write: object) -> Path:
        def inner(tmp: Path) -> None:
            tmp.write_text("<!DOCTYPE html><html><body>half")
            raise KeyboardInterrupt

        return real(path, inner)

    monkeypatch.setattr(output, "write_atomic", dying)
    with pytest.raises(KeyboardInterrupt):
        animate(fake_result(), out, speed=10.0)
    assert not out.exists() and list(tmp_path.iterdir()) == []
