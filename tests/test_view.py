"""The trial view: scenes from a hand-made timeline, robots at the right pixels, a page that plays offline."""

from __future__ import annotations

import io
import re
import shutil
import subprocess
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
        assert abs(w_px - ROBOT_L * px_per_cm) <= 3 and abs(h_px - ROBOT_W * px_per_cm) <= 3


# --- the page ---------------------------------------------------------------------------------


def test_html_is_self_contained(tmp_path: Path) -> None:
    out = animate(fake_result(), tmp_path / "trial.html", fps=1.0, speed=10.0)
    text = out.read_text()
    assert "http" not in " ".join(re.findall(r'(?:src|href)\s*=\s*"([^"]*)"', text))
    assert "<link" not in text and "<script src" not in text
    assert text.count("iVBORw0KGgo") == 8  # PNG signature: the first frame's img, then 7 (t = 0, 10, .. 60 s)
    assert '<button id="play"' in text


def test_gif(tmp_path: Path) -> None:
    out = animate(fake_result(), tmp_path / "trial.gif", fps=2.0, speed=20.0)
    with Image.open(out) as im:
        assert im.n_frames == 7  # t = 0, 10, ..., 60 s


def test_bad_suffix(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="suffixes"):
        animate(fake_result(), tmp_path / "trial.avi")


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if path := shutil.which(name):
            return path
    return None


def _chromium_run(binary: str, tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--window-size=1100,900",
    ]
    return subprocess.run([binary, *flags, *args], capture_output=True, text=True, timeout=120)


def test_html_plays_in_headless_chromium(tmp_path: Path) -> None:
    binary = _chromium()
    if binary is None:
        pytest.skip("no Chromium on this machine (.ci/run installs it from the system packages)")
    page = animate(fake_result(), tmp_path / "trial.html", fps=1.0, speed=10.0)
    shot = tmp_path / "shot.png"
    _chromium_run(binary, tmp_path, f"--screenshot={shot}", page.as_uri())
    assert shot.exists(), "Chromium wrote no screenshot"
    img = np.asarray(Image.open(shot).convert("RGB"))
    assert img.std() > 10 and len(np.unique(img.reshape(-1, 3), axis=0)) > 50, "blank screenshot"
    # the first frame is shown: its tunnel floor colour fills a good part of the page
    floor = np.all(np.abs(img.astype(int) - _rgb("#f4f1ea")) <= 2, axis=-1).sum()
    assert floor > 20_000, floor
    # the play button is visible: its own colour, found nowhere in the frames
    button = np.all(img == _rgb("#123456"), axis=-1)
    assert button.sum() > 500, button.sum()
    dom = _chromium_run(binary, tmp_path, "--dump-dom", page.as_uri()).stdout
    assert re.search(r'<button id="play"[^>]*>\s*▶ Play</button>', dom), dom[:500]
    assert 'id="frame"' in dom and 'src="data:image/png;base64,' in dom


def test_robots_queued_at_the_entrance_are_both_visible() -> None:
    tl = pd.DataFrame(
        [(0.0, 0, 0.0, 1, 1, "going_to_dig"), (0.0, 1, 0.0, 1, 1, "going_to_dig"), (0.0, 2, 0.0, 0, 1, "going_to_dig")],
        columns=["time_s", "robot", "x_cm", "lane", "heading", "state"],
    )
    xs = {r.robot: r.x_cm for r in scene(Tables(fake_result(timeline=tl)), 0.0).robots}
    assert xs == {0: 0.0, 1: -ROBOT_L, 2: 0.0}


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
    args = ["animate", "--seed", "2", "--set", "duration_s=40", "--fps", "1", "--speed", "20", "--out", str(out)]
    assert main(args) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    assert out.read_text().count("iVBORw0KGgo") == 4  # t = 0, 20, 40 s, and the first frame's img


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--fps", "0"], "--fps 0: must be a number > 0"),
        (["--speed", "-1"], "--speed -1: must be a number > 0"),
        (["--robot", "7"], "--robot 7: allowed 0 to 2"),
        (["--out", "trial.avi"], "allowed suffixes .html, .gif, .mp4"),
        (["--set", "duration_s=1800", "--speed", "1", "--fps", "30"], "allowed at most"),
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
