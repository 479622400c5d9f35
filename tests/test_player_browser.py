"""The trial player in a real browser: the system Chromium driven by Playwright (no browser download).

One paper trial's page (with the Baseline of the same seed in its pellet chart, as
``acr-des animate`` writes it) is opened at 1400 x 1000 px. Checked: it loads with no console
error; Play advances the clock and moves a robot; Step lands on the next event; a click on the
slider seeks; the screenshot's pixels show the floor, each robot in its state colour and the
faulty body; text is at least 12 px; no label lies over a robot; the event text and the state
colours agree; every contact stays on screen at least the hold time of playback at any speed.
At 800, 1280 and 1920 px wide and at 0, 15 and 29 minutes: no two of robot boxes, labels and
marks overlap, the slider's tick labels and the plots' texts keep apart, no event line is
cut, the marks of the moment are drawn, the chosen robot's marker is inside its plot and the
pellet chart draws nothing after the time shown. A contact's mark is gone once its hold is
over; a click on a robot picks it and the inspector shows its state, P_e and trips.
Skipped only when no Chromium binary is installed (.ci/run installs one).
"""

from __future__ import annotations

import io
import json
import math
import re
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from acr_des import load_scenario, run_replicate
from acr_des.plots.palette import policy_color
from acr_des.view import animate, view_params
from acr_des.view.colors import FAULT_COLOR, SENSED_COLORS, STATE_COLORS
from acr_des.view.player import baseline_series

pytestmark = pytest.mark.slow

WIDTH = 1400


def chromium_binary() -> str | None:
    """The system Chromium, if one is installed."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        if path := shutil.which(name):
            return path
    return None


def _rgb(hex_color: str) -> np.ndarray:
    return np.array([int(hex_color[i : i + 2], 16) for i in (1, 3, 5)])


@pytest.fixture(scope="module")
def trial(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any]:
    p = load_scenario("paper")
    res = run_replicate(view_params(p, map_every_s=5.0), seed=0)
    ref = run_replicate(p.with_overrides({"policy": "baseline"}), seed=0)
    out = animate(res, tmp_path_factory.mktemp("player") / "trial.html", speed=60.0, compare=[baseline_series(ref)])
    return out, res


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    binary = chromium_binary()
    if binary is None:
        pytest.skip("no Chromium on this machine (.ci/run installs it from the system packages)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=binary, args=["--no-sandbox", "--disable-gpu"])
        yield b
        b.close()


def open_page(browser: Any, path: Path, width: int = WIDTH) -> Any:
    """The page at ``path`` in a new tab ``width`` px wide; ``.problems`` collects console errors and requests."""
    pg = browser.new_page(viewport={"width": width, "height": 1000})
    problems: list[str] = []
    pg.on(
        "console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type in ("error", "warning") else None
    )
    pg.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    pg.on(
        "request", lambda r: problems.append(f"request {r.url}") if not r.url.startswith(("file:", "data:")) else None
    )
    pg.goto(path.as_uri())
    pg.wait_for_function("window.acrPlayer !== undefined")
    pg.problems = problems
    return pg


@pytest.fixture()
def page(browser: Any, trial: tuple[Path, Any]) -> Iterator[Any]:
    pg = open_page(browser, trial[0])
    yield pg
    pg.close()


def state(pg: Any) -> dict[str, Any]:
    return pg.evaluate("acrPlayer.state()")


def test_the_page_loads_with_no_console_error_and_no_request(page: Any) -> None:
    assert page.locator("#clock").inner_text() == "t = 00:00 / 30:00"
    assert page.locator("#time").inner_text() == "00:00 / 30:00"
    assert page.problems == []
    ticks = page.locator("#ticks span").all_inner_texts()
    assert ticks[0] == "00:00" and ticks[-1] == "30:00" and all(re.fullmatch(r"\d\d:\d\d", t) for t in ticks)


def test_play_advances_the_clock_and_a_robot_moves(page: Any) -> None:
    page.evaluate("acrPlayer.seek(30)")
    before = {r["id"]: r["px"] for r in state(page)["robots"]}
    page.click("#play")
    assert "Pause" in page.locator("#play").inner_text()
    page.wait_for_timeout(1200)
    page.click("#play")
    s = state(page)
    assert 30 + 20 < s["time"] < 30 + 60 * 3, s["time"]  # 60 simulated s per s for about a second
    m, sec = divmod(round(s["time"]), 60)
    assert page.locator("#clock").inner_text() == f"t = {m:02d}:{sec:02d} / 30:00"
    after = {r["id"]: r["px"] for r in s["robots"]}
    moved = [k for k in before if k in after and abs(after[k][0] - before[k][0]) > 5]
    assert moved, (before, after)
    assert page.problems == []


def page_data(path: Path) -> dict[str, Any]:
    text = path.read_text()
    return json.loads(re.search(r'<script id="data" type="application/json">(.*?)</script>', text, re.S)[1])


def next_event(data: dict[str, Any], t: float) -> float:
    """The next step target after t, computed here from the page's tables (not by the page's script)."""
    c = data["contacts"]
    times = set(c["t"]) | {s for s, t0 in zip(c["rs"], c["t"], strict=True) if s > t0}
    times |= {x for f in data["faults"].values() for x in f["t"] if x > 0}
    return min(x for x in times if x > t + 1e-6)


def test_step_lands_on_the_next_event(page: Any, trial: tuple[Path, Any]) -> None:
    path, res = trial
    data = page_data(path)
    contacts = res.contacts.sort_values("time_s")
    page.evaluate("acrPlayer.seek(100)")
    page.click("#next")
    s = state(page)
    expected = next_event(data, 100.0)
    assert s["time"] == pytest.approx(expected, abs=1e-3)
    at = contacts[(contacts.time_s - expected).abs() < 1e-3]
    if len(at):  # a contact: it is on screen and in the event text
        assert any(abs(e["t0"] - expected) < 1e-3 for e in s["events"])
        m, sec = divmod(round(expected), 60)
        shown = page.locator("#events").inner_text()
        assert re.search(rf"{m:02d}:{sec:02d}\s+robot {int(at.robot.iloc[0])} sensed", shown), shown
    page.click("#next")
    assert state(page)["time"] == pytest.approx(next_event(data, expected), abs=1e-3)
    page.click("#prev")
    assert state(page)["time"] == pytest.approx(expected, abs=1e-3)


def test_a_click_on_the_slider_seeks(page: Any) -> None:
    box = page.locator("#slider").bounding_box()
    page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    t = state(page)["time"]
    assert 900 - 60 < t < 900 + 60, t
    m, sec = divmod(round(t), 60)
    assert page.locator("#time").inner_text() == f"{m:02d}:{sec:02d} / 30:00"
    assert page.locator("#slider").get_attribute("aria-valuetext") == f"{m:02d}:{sec:02d}"


def _busy_time(res: Any) -> float:
    """A time with the faulty body in the tunnel and at least two robots inside it."""
    tl = res.timeline
    for t in np.arange(60.0, 600.0, 7.0):
        last = tl[tl.time_s <= t].groupby("robot").tail(1)
        inside = last[(last.x_cm > 40) & ~last.state.isin(["at_home", "resting"])]
        if len(inside) >= 2:
            return float(t)
    raise AssertionError("no busy moment in the trial")


def test_the_screenshot_shows_the_floor_the_robots_and_the_body(page: Any, trial: tuple[Path, Any]) -> None:
    t = _busy_time(trial[1])
    page.evaluate(f"acrPlayer.seek({t})")
    s = state(page)
    img = np.asarray(Image.open(io.BytesIO(page.locator("#tunnel").screenshot())).convert("RGB")).astype(int)
    fx, fy = s["floor"]
    assert np.abs(img[int(fy), int(fx)] - _rgb("#f4f1ea")).max() <= 3, "tunnel floor"
    floor = np.all(np.abs(img - _rgb("#f4f1ea")) <= 3, axis=-1).sum()
    assert floor > 30_000, floor
    inside = [r for r in s["robots"] if not r["home"]]
    assert len(inside) >= 2
    for r in inside:
        b = r["box"]
        # a strip just inside the body's top edge, away from the nose and the number
        patch = img[int(b["y0"]) + 4 : int(b["y0"]) + 7, int(b["x0"]) + 6 : int(b["x1"]) - 6]
        share = np.all(np.abs(patch - _rgb(STATE_COLORS[r["s"]])) <= 3, axis=-1).mean()
        assert share > 0.5, (r, share)
    (f,) = [f for f in s["faults"] if not f["out"]]
    ft = trial[1].fault_track
    row = ft[ft.time_s <= t].iloc[-1]  # the body at its true pose: the track's last row
    assert (f["x"], f["y"], f["th"]) == pytest.approx((row.x_cm, row.y_cm, row.theta_deg), abs=0.051)
    fx, fy = (int(v) for v in f["px"])
    near = img[fy - 25 : fy + 25, fx - 25 : fx + 25]
    assert np.all(np.abs(near - _rgb(FAULT_COLOR)) <= 3, axis=-1).sum() > 300, "the faulty body"


def test_text_is_at_least_12px_and_no_label_covers_a_robot(page: Any, trial: tuple[Path, Any]) -> None:
    sizes = page.evaluate(
        """() => Array.from(document.querySelectorAll('body *')).filter(e => Array.from(e.childNodes)
             .some(n => n.nodeType === 3 && n.textContent.trim())).map(e => parseFloat(getComputedStyle(e).fontSize))"""
    )
    assert sizes and min(sizes) >= 12, sorted(sizes)[:5]
    js = (Path(__file__).parents[1] / "acr_des" / "view" / "player.js").read_text()
    canvas_px = [int(v) for v in re.findall(r'"(?:bold )?(\d+)px', js)]
    assert canvas_px and min(canvas_px) >= 12, canvas_px
    for t in np.linspace(0, 1800, 41):
        page.evaluate(f"acrPlayer.seek({t})")
        s = state(page)
        for lab in s["labels"]:
            for r in s["robots"]:
                if lab.get("robot") == r["id"]:
                    continue  # its own number
                b = r["box"]
                overlap = lab["x0"] < b["x1"] and b["x0"] < lab["x1"] and lab["y0"] < b["y1"] and b["y0"] < lab["y1"]
                assert not overlap, (t, lab, r)


def test_event_text_and_state_colours_agree(page: Any, trial: tuple[Path, Any]) -> None:
    res = trial[1]
    acr = res.contacts[res.contacts.response == "acr"].time_s.to_numpy()
    checked = 0
    for t in sorted({*np.round(acr[:40] + 0.9, 3), *np.round(acr[:40] + 1.9, 3)}):
        page.evaluate(f"acrPlayer.seek({t})")
        s = state(page)
        drawn = {r["id"]: r["s"] for r in s["robots"]}
        for e in s["events"]:
            if e["phase"] == "now":
                want = {"acr": "pushing", "reversal": "turning"}[e["response"]]
                assert drawn.get(e["robot"]) == want, (t, e, drawn)
                assert ("pushing now" in e["text"]) == (e["response"] == "acr")
                checked += 1
        for row in page.locator("#events .ev").all():
            robot = int(re.search(r"robot (\d+) now", row.inner_text())[1])
            assert row.get_attribute("data-state") == drawn.get(robot, "faulty")
            swatch = row.locator(".sw").evaluate("e => getComputedStyle(e).backgroundColor")
            rgb = [int(v) for v in re.findall(r"\d+", swatch)[:3]]
            assert rgb == list(_rgb(STATE_COLORS.get(drawn.get(robot, ""), FAULT_COLOR))), (row.inner_text(), swatch)
    assert checked >= 10, checked


@pytest.mark.parametrize("speed", [1, 60, 300])
def test_every_contact_stays_on_screen_at_any_speed(page: Any, trial: tuple[Path, Any], speed: int) -> None:
    page.evaluate(f"acrPlayer.setSpeed({speed})")
    hold = page.evaluate("acrPlayer.data.hold_wall_s") * speed
    c = page.evaluate("acrPlayer.data.contacts")
    for i in range(0, len(c["t"]), 23):
        end = max(c["t"][i], c["re"][i])
        for t in (c["t"][i], end + 0.9 * hold):
            page.evaluate(f"acrPlayer.seek({t})")
            assert i in [e["i"] for e in state(page)["events"]], (speed, i, t)


# --- at three widths and three times: overlaps, text, marks, the future ---------------------------

WIDTHS = (800, 1280, 1920)
TIMES = (0.0, 900.0, 1740.0)


def overlap(a: dict[str, float], b: dict[str, float], gap: float = 0.0) -> bool:
    """Whether boxes a and b (x0, x1, y0, y1 in px) come closer than ``gap`` px on both axes."""
    return a["x0"] < b["x1"] + gap and b["x0"] < a["x1"] + gap and a["y0"] < b["y1"] + gap and b["y0"] < a["y1"] + gap


def overlaps(s: dict[str, Any]) -> list[tuple[Any, Any]]:
    """Every pair of robot boxes, labels and marks on the tunnel canvas that overlap (a number on its own box aside)."""
    boxes = [
        (("robot", r["id"]), {k: v - (0.5 if k.endswith("1") else -0.5) for k, v in r["box"].items()})
        for r in s["robots"]
    ]
    labels = [(("label", lab["text"], lab.get("robot")), lab) for lab in s["labels"]]
    marks = [(("mark", m["i"]), m) for m in s["marks"]]
    out = []
    items = boxes + labels + marks
    for j, (ka, a) in enumerate(items):
        for kb, b in items[j + 1 :]:
            own = ka[0] == "robot" and kb[0] == "label" and kb[2] == ka[1]
            mark_on_box = {ka[0], kb[0]} == {"robot", "mark"}  # a contact is drawn at the robot's front
            if not own and not mark_on_box and overlap(a, b):
                out.append((ka, kb))
    return out


@pytest.fixture(scope="module", params=WIDTHS)
def sized(request: pytest.FixtureRequest, browser: Any, trial: tuple[Path, Any]) -> Iterator[Any]:
    pg = open_page(browser, trial[0], request.param)
    pg.width = request.param
    yield pg
    pg.close()


def _shot(pg: Any, selector: str) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(pg.locator(selector).screenshot())).convert("RGB")).astype(int)


@pytest.mark.parametrize("t", TIMES)
def test_no_overlap_and_nothing_cut_at_three_widths(sized: Any, t: float, tmp_path: Path) -> None:
    pg = sized
    # at the first contact at or after t, else the last before it: the checks of the moment's
    # events and marks need one (the trial's quiet stretches move with the physics: issue 24's
    # run has none at 900 s, the run at issue 25's defaults none after 1707 s)
    t = pg.evaluate(
        f"(() => {{ const ts = acrPlayer.data.contacts.t; const c = ts.find(x => x >= {t});"
        f" return c ?? (ts.length ? ts[ts.length - 1] : {t}); }})()"
    )
    pg.evaluate(f"acrPlayer.seek({t})")
    s = state(pg)
    pg.screenshot(path=str(tmp_path / f"player_{pg.width}_{int(t)}.png"), full_page=True)
    assert overlaps(s) == [], (pg.width, t)
    assert all(lab["px"] >= 12 for lab in s["labels"]), s["labels"]
    heights = pg.evaluate(  # the font size of every element that holds text
        """() => Array.from(document.querySelectorAll('#player *')).filter(e => Array.from(e.childNodes)
             .some(n => n.nodeType === 3 && n.textContent.trim())).map(e => parseFloat(getComputedStyle(e).fontSize))"""
    )
    assert heights and min(heights) >= 12, sorted(heights)[:3]
    # the slider's tick labels and the plots' texts keep at least 4 px apart (no "00:0005:00")
    ticks = pg.evaluate(
        "Array.from(document.querySelectorAll('#ticks span')).map(e => { const r = e.getBoundingClientRect();"
        " return {x0: r.left, x1: r.right, y0: r.top, y1: r.bottom}; })"
    )
    assert len(ticks) >= 4 and all(not overlap(a, b, 4) for a, b in zip(ticks, ticks[1:], strict=False)), ticks
    for canvas in ("rc", "pchart"):
        texts = [o for o in s["axisText"] if o["canvas"] == canvas]
        touching = [(a["text"], b["text"]) for j, a in enumerate(texts) for b in texts[j + 1 :] if overlap(a, b, 2)]
        assert touching == [], (canvas, touching)
        width = pg.locator(f"#{canvas}").bounding_box()["width"]
        assert all(0 <= o["x0"] and o["x1"] <= width for o in texts), (canvas, texts)
    # no event line is cut: each shows all its text (it wraps instead)
    cut = pg.evaluate(
        "Array.from(document.querySelectorAll('#events .ev')).filter(e => e.scrollWidth > e.clientWidth + 1"
        " || getComputedStyle(e).textOverflow === 'ellipsis').map(e => e.textContent)"
    )
    assert cut == [] and pg.locator("#events .ev").count() >= 1
    # the marks of the moment are drawn, in their sensed colour at their centre
    img = _shot(pg, "#tunnel")
    live = [m for m in s["marks"] if m["alpha"] == 1]
    assert live, s["events"]
    for m in live:
        kind = pg.evaluate(f"acrPlayer.data.kinds[acrPlayer.data.contacts.sensed[{m['i']}]]")
        assert np.abs(img[int(m["cy"]), int(m["cx"])] - _rgb(SENSED_COLORS[kind])).max() <= 40, m
    # the chosen robot's marker is inside the R_c plot, or there is none
    mk = s["rcMarker"]
    assert mk is None or mk["x0"] <= mk["x"] <= mk["x1"], mk
    # the pellet chart: both series drawn up to the time shown, nothing after it
    pc, chart = s["pchart"], _shot(pg, "#pchart")
    for name in ("acr", "baseline"):
        color = np.all(np.abs(chart - _rgb(policy_color(name))) <= 30, axis=-1)
        cols = np.flatnonzero(color.any(axis=0))
        assert len(cols) or t < 60, name
        assert not len(cols) or cols.max() <= pc["now"] + 2, (name, cols.max(), pc["now"])
    assert pc["ymax"] / pc["step"] >= 3, pc  # enough ticks
    assert pg.problems == []


def test_the_boxes_never_overlap_over_the_whole_trial(browser: Any, trial: tuple[Path, Any], tmp_path: Path) -> None:
    # the paper ACR trial of seed 1 had robot boxes overlapping at 03:35 (a robot entering over one at home)
    p = load_scenario("paper")
    res = run_replicate(view_params(p, map_every_s=5.0), seed=1)
    pg = open_page(browser, animate(res, tmp_path / "seed1.html"), 800)
    bad = pg.evaluate(
        """() => { const out = []; const D = acrPlayer.data;
             for (let t = 0; t <= D.duration; t += 2.5) { acrPlayer.seek(t); const s = acrPlayer.state();
               for (let a = 0; a < s.robots.length; a++) for (let b = a + 1; b < s.robots.length; b++) {
                 const p = s.robots[a].box, q = s.robots[b].box;
                 if (p.x0 < q.x1 - 0.5 && q.x0 < p.x1 - 0.5 && p.y0 < q.y1 - 0.5 && q.y0 < p.y1 - 0.5)
                   out.push([t, s.robots[a].id, s.robots[b].id]); } }
             return out; }"""
    )
    assert bad == []
    crossed = []  # and no label or mark over another, every 5 s
    for t in range(0, 1800, 5):
        pg.evaluate(f"acrPlayer.seek({t})")
        crossed += [(t, pair) for pair in overlaps(state(pg))]
    assert crossed == []
    pg.close()


def test_a_mark_fades_and_is_gone_after_its_hold(page: Any) -> None:
    page.evaluate("acrPlayer.setSpeed(60)")
    hold = page.evaluate("acrPlayer.data.hold_wall_s") * 60
    c = page.evaluate("acrPlayer.data.contacts")
    passive = [i for i, r in enumerate(c["resp"]) if page.evaluate(f"acrPlayer.data.responses[{r}]") == "passive"]
    checked = 0
    for i in passive[:15]:
        t0 = c["t"][i]
        page.evaluate(f"acrPlayer.seek({t0})")
        drawn = {m["i"]: m for m in state(page)["marks"]}
        if i not in drawn:  # another newer mark at its place stands for it
            continue
        assert drawn[i]["alpha"] == 1
        page.evaluate(f"acrPlayer.seek({t0 + 0.5 * hold})")
        later = {m["i"]: m for m in state(page)["marks"]}
        assert i not in later or 0 < later[i]["alpha"] < 0.6, later.get(i)
        page.evaluate(f"acrPlayer.seek({t0 + 1.01 * hold})")
        assert i not in {m["i"] for m in state(page)["marks"]}
        checked += 1
    assert checked >= 5, checked


def test_a_click_on_a_robot_picks_it_and_the_inspector_shows_it(page: Any, trial: tuple[Path, Any]) -> None:
    res = trial[1]
    t = _busy_time(res)
    page.evaluate(f"acrPlayer.seek({t})")
    s = state(page)
    target = next(r for r in s["robots"] if not r["home"] and r["id"] != s["chosen"])
    box = page.locator("#tunnel").bounding_box()
    page.mouse.click(box["x"] + target["px"][0] + 3, box["y"] + target["px"][1] + 3)
    page.wait_for_function(f"acrPlayer.state().chosen === {target['id']}")
    after = state(page)
    text = after["inspect"]
    rid = target["id"]
    tl = res.timeline[(res.timeline.robot == rid) & (res.timeline.time_s <= t)]
    begun = int(
        (
            ~tl.state.isin(["at_home", "resting"]) & tl.state.shift(fill_value="at_home").isin(["at_home", "resting"])
        ).sum()
    )
    ends = tl[(tl.state == "at_home") & ~tl.state.shift(fill_value="at_home").isin(["at_home", "resting"])]
    ok = int(res.deposits[(res.deposits.robot == rid) & (res.deposits.time_s <= t)].shape[0])
    pe = min(1.0, max(0.0, 1.0 + 0.1 * (2 * ok - len(ends))))  # P_e(1) = 1, +-0.1 a trip, clamped (paper values)
    assert text.startswith(f"robot {rid}: "), text
    assert tl.state.iloc[-1].replace("_", " ") in text
    assert f"P_e = {pe:.2f}" in text and f"trips begun {begun}, {ok} brought pellets" in text, text
    assert f"R_c along the tunnel of robot {rid}" in page.locator("#rc-title").inner_text()
    assert page.locator("#robot").input_value() == str(rid)
    (f,) = [f for f in after["faults"] if not f["out"]]  # a click on the faulty body: its name, place and angle
    page.mouse.click(box["x"] + f["px"][0], box["y"] + f["px"][1])
    page.wait_for_function("acrPlayer.state().inspect.startsWith('F0 (faulty robot): ')")
    js_round = lambda v: math.floor(v + 0.5)  # noqa: E731  the page rounds as Math.round (half up), not half to even
    assert f"x = {js_round(f['x'])} cm, angle {js_round(f['th'])}\u00b0" in state(page)["inspect"]
    assert page.problems == []
