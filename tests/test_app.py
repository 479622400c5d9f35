"""The live app (acr-des app, Panel) served on 127.0.0.1 and driven in the system Chromium.

Checked: the page answers, and only to its own Host names (a DNS-rebinding page and its
websocket are refused); a trial run starts and ends, its player appears, and its pellets (and
Baseline's for the same seed) are those of run_replicate; the comparison tab runs N pairs and
its means, paired difference and ratio with their 95% intervals are those of the same
replicates run by hand, with a line repeating what ran; the replicate cap holds on the server;
a browser closed mid-compare leaves no traceback and no work behind (the app as a process, its
stderr read); both tabs at 1280 px have no overlapping text. Skipped only without a Chromium
binary or without the [app] extra.
"""

from __future__ import annotations

import io
import os
import re
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image
from scipy import stats

from acr_des import load_scenario, run_replicate
from acr_des.app.comparing import pair_seed, running_result
from acr_des.app.live import trial_params
from acr_des.view.colors import FAULT_COLOR

pytestmark = pytest.mark.slow


def test_trial_params_are_the_scenarios_with_the_choices() -> None:
    p = trial_params("paper", "push_fixed", 4, {"reversal_probability": 0.5}, (120.0, 30.0))
    want = load_scenario("paper").with_overrides(
        {
            "policy": "push_fixed",
            "n_robots": 4,
            "reversal_probability": 0.5,
            "faults": [{"x_cm": 120.0, "theta_deg": 30.0}],
        }
    )
    assert p == want
    assert trial_params("paper", "acr", 3, {}, None).faults == ()


def test_running_result_is_the_paired_t_interval() -> None:
    ref, pol = [3.0, 5.0, 4.0, 6.0], [6.0, 9.0, 4.0, 10.0]
    d = np.subtract(pol, ref)
    half = stats.t.ppf(0.975, 3) * d.std(ddof=1) / 2.0
    r = running_result(ref, pol, "baseline", "acr")
    assert (r["n"], r["mean_ref"], r["mean_policy"], r["diff"]) == (4, 4.5, 7.25, 2.75)
    assert (r["lo"], r["hi"]) == pytest.approx((2.75 - half, 2.75 + half))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def app_url() -> Iterator[str]:
    pytest.importorskip("panel", reason="the [app] extra (Panel) is not installed")
    from test_player_browser import chromium_binary

    if chromium_binary() is None:
        pytest.skip("no Chromium on this machine (.ci/run installs it from the system packages)")
    from acr_des.app.live import serve

    port = _free_port()
    server = serve(port=port, address="127.0.0.1", allow_hosts=["acr.test"], show=False, threaded=True)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                break
        time.sleep(0.1)
    yield f"http://127.0.0.1:{port}/"
    server.stop()


def _port_of(url: str) -> int:
    return int(url.rstrip("/").rsplit(":", 1)[1])


def _answer(port: int, host: str, path: str = "/", websocket: bool = False) -> tuple[int, str]:
    """Send one GET to 127.0.0.1:``port`` with Host ``host`` (and Origin, as a browser does); return status and body.

    Raw bytes on a socket with a timeout: the request is what a DNS-rebinding page's browser
    sends (Host and Origin both its name), and a 101 answer is not read further.
    """
    lines = [f"GET {path} HTTP/1.1", f"Host: {host}", f"Origin: http://{host}", "Connection: close"]
    if websocket:
        lines[3:] = ["Connection: Upgrade", "Upgrade: websocket", "Sec-WebSocket-Version: 13",
                     "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ=="]  # fmt: skip
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        data = b""
        while b"\r\n\r\n" not in data:
            chunk = s.recv(4096)
            if not chunk:
                break
            data += chunk
        head, _, body = data.partition(b"\r\n\r\n")
        status = int(head.split(b" ", 2)[1])
        length = re.search(rb"(?im)^content-length: *(\d+)", head)
        while status != 101 and length and len(body) < int(length[1]) and (chunk := s.recv(65536)):
            body += chunk
    return status, body.decode(errors="replace")


def test_a_foreign_host_is_refused_for_the_page_and_the_websocket(app_url: str) -> None:
    port = _port_of(app_url)
    for host in (f"evil.example:{port}", "evil.example", f"127.0.0.1.evil.example:{port}"):
        status, body = _answer(port, host)
        assert status == 403 and "refused: this app answers only to 127.0.0.1, localhost, acr.test" in body, body
        status, body = _answer(port, host, "/ws", websocket=True)
        assert status == 403 and "refused" in body, (status, body)
    for host in (f"127.0.0.1:{port}", f"localhost:{port}", f"acr.test:{port}"):  # --allow-host acr.test
        assert _answer(port, host)[0] == 200, host
        assert _answer(port, host, "/ws", websocket=True)[0] == 101, host  # the same handshake is good


@pytest.fixture(scope="module")
def page(app_url: str) -> Iterator[Any]:
    from playwright.sync_api import sync_playwright
    from test_player_browser import chromium_binary

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=chromium_binary(), args=["--no-sandbox", "--disable-gpu"])
        pg = b.new_page(viewport={"width": 1400, "height": 1000})
        errors: list[str] = []
        pg.on("pageerror", lambda e: errors.append(str(e)))
        pg.on("requestfailed", lambda r: errors.append(f"request failed {r.url}"))
        pg.goto(app_url)
        pg.errors = errors
        yield pg
        b.close()


def _status(page: Any, prefix: str, timeout_s: float = 60.0) -> str:
    """The text of the first element whose text starts with the regular expression ``prefix``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for text in page.locator(f"text=/^{prefix}/").all_inner_texts():
            return text
        page.wait_for_timeout(200)
    raise AssertionError(f"no status starting {prefix!r}")


def test_the_page_answers_and_a_trial_runs_to_the_end(page: Any) -> None:
    page.get_by_text("Choose a trial and press").wait_for(timeout=30_000)
    page.get_by_role("button", name="Run").click()
    text = _status(page, "done:")
    m = re.search(r"ACR, seed 0: pellets (\d+); Baseline \(same seed\): (\d+); contacts (\d+)", text)
    assert m, text
    p = trial_params("paper", "acr", 3, {}, (150.0, 90.0))
    assert p == load_scenario("paper").with_overrides({"faults": [{"x_cm": 150.0, "theta_deg": 90.0}]})
    res, ref = run_replicate(p, 0), run_replicate(p.with_overrides({"policy": "baseline"}), 0)
    assert int(m[1]) == res.summary["total_pellets"] and int(m[2]) == ref.summary["total_pellets"]
    assert int(m[3]) == len(res.contacts)
    frame = page.frame_locator("iframe").first
    frame.locator("#clock").wait_for(timeout=30_000)
    assert frame.locator("#clock").inner_text() == "t = 00:00 / 30:00"
    frame.locator("#next").click()
    assert frame.locator("#clock").inner_text() != "t = 00:00 / 30:00"
    assert page.errors == []


def test_the_comparison_tab_runs_n_pairs_and_matches_the_replicates(page: Any) -> None:
    page.get_by_text("Compare two policies", exact=True).click()
    box = page.get_by_label("replicates")
    box.fill("5")
    box.press("Enter")
    page.get_by_role("button", name="Compare").click()
    text = _status(page, r"done: \d+ of", timeout_s=120)
    p = load_scenario("paper")
    ref = [float(run_replicate(p.with_overrides({"policy": "baseline"}), pair_seed(0, r)).summary["total_pellets"])
           for r in range(5)]  # fmt: skip
    pol = [float(run_replicate(p, pair_seed(0, r)).summary["total_pellets"]) for r in range(5)]
    want = running_result(ref, pol, "baseline", "acr")
    m = re.search(r"done: 5 of 5 pairs; Baseline mean ([\d.]+), ACR mean ([\d.]+); difference ([-\d.]+) "
                  r"\(95% CI ([-\d.]+) to ([-\d.]+), paired t\); ratio ([\d.]+) \(95% CI ([\d.]+) to ([\d.]+), "
                  r"Fieller, paired\)", text)  # fmt: skip
    assert m, text
    got = [float(v) for v in m.groups()]
    keys = ("mean_ref", "mean_policy", "diff", "lo", "hi", "ratio", "ratio_lo", "ratio_hi")
    assert got == pytest.approx([want[k] for k in keys], rel=1e-3)
    ran = page.get_by_text("ran: scenario paper").inner_text()
    for words in ("3 robots", "faulty robot F0 at x = 150 cm, theta = 90 deg", "ACR against Baseline",
                  "metric total_pellets", "5 pairs", "root seed 0", "spawn_key=(0, r)"):  # fmt: skip
        assert words in ran, (words, ran)
    assert page.errors == []


def test_the_replicate_cap_holds_on_the_server(page: Any) -> None:
    """The page's box stops at 10,000, so a crafted client sets the model's value itself (Bokeh's JS API)."""
    page.get_by_text("Compare two policies", exact=True).click()
    page.get_by_label("replicates").wait_for()
    sent = page.evaluate(
        """() => { for (const m of Bokeh.documents[0].all_models)
                     if (m.title === "replicates") { m.value = 1000000; return m.value; } return null; }"""
    )
    assert sent == 1000000
    page.wait_for_timeout(500)  # the value reaches the server
    page.get_by_role("button", name="Compare").click()
    text = _status(page, "error: replicates")
    assert "replicates 1000000: allowed 2 to 10000" in text, text


def _cpu_s(pid: int) -> float:
    """User plus system CPU time of process ``pid`` so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def test_a_browser_closed_mid_compare_leaves_no_traceback_and_no_work(page: Any, tmp_path: Path) -> None:
    """The app as its user runs it (``acr-des app``), its stderr kept: close the page while pairs run."""
    if not Path("/proc/self/stat").exists():
        pytest.skip("needs Linux /proc")
    port, err = _free_port(), tmp_path / "stderr.txt"
    with err.open("w") as fh:
        srv = subprocess.Popen([sys.executable, "-m", "acr_des.cli", "app", "--no-browser", "--port", str(port)],
                               stdout=subprocess.DEVNULL, stderr=fh)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and srv.poll() is None:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.2)
        context = page.context.browser.new_context(viewport={"width": 1280, "height": 900})
        pg = context.new_page()
        pg.goto(f"http://127.0.0.1:{port}/")
        pg.get_by_text("Compare two policies", exact=True).click()
        box = pg.get_by_label("replicates")
        box.fill("2000")
        box.press("Enter")
        pg.get_by_role("button", name="Compare").click()
        _status(pg, r"running: [1-9]\d* of 2000")
        pg.wait_for_timeout(1000)  # pairs are being sent to the page
        context.close()  # the browser goes away mid-compare
        time.sleep(3)  # the next step sees the closed session and stops
        c0, t0 = _cpu_s(srv.pid), time.monotonic()
        time.sleep(3)
        busy = (_cpu_s(srv.pid) - c0) / (time.monotonic() - t0)
        assert srv.poll() is None, "the server died"
        assert busy < 0.1, f"the server still works for a closed page: {busy:.0%} of a core"
    finally:
        srv.send_signal(signal.SIGINT)
        try:
            srv.wait(timeout=30)
        except subprocess.TimeoutExpired:
            srv.kill()
    text = err.read_text()
    assert "Traceback" not in text and "Task exception was never retrieved" not in text, text


# every visible text box of the page, through the shadow roots Panel's widgets draw in (not inside
# the player's iframe: tests/test_player_browser.py checks the player)
TEXT_BOXES = """() => {
  const out = [];
  const hidden = (el) => {  // the inactive tab is a hidden, transparent host whose shadow content says visible
    for (; el; el = el.parentElement || (el.getRootNode() && el.getRootNode().host)) {
      const cs = getComputedStyle(el);
      if (cs.visibility === "hidden" || cs.display === "none" || Number(cs.opacity) === 0) return true;
    }
    return false;
  };
  const walk = (root) => {
    const tw = document.createTreeWalker(root, NodeFilter.SHOW_ELEMENT | NodeFilter.SHOW_TEXT);
    for (let n = tw.currentNode; n; n = tw.nextNode()) {
      if (n.nodeType === 1 && n.shadowRoot) walk(n.shadowRoot);
      if (n.nodeType !== 3 || !n.textContent.trim() || n.parentElement.closest("option")) continue;
      if (hidden(n.parentElement)) continue;
      const cs = getComputedStyle(n.parentElement);
      const r = document.createRange();
      r.selectNodeContents(n);
      const node = out.length ? out[out.length - 1].node + 1 : 0;
      for (const b of r.getClientRects())
        if (b.width > 0 && b.height > 0)
          out.push({node: node, text: n.textContent.trim().slice(0, 50), x0: b.left, y0: b.top, x1: b.right,
                    y1: b.bottom, px: parseFloat(cs.fontSize)});
    }
  };
  walk(document.body);
  return out;
}"""


def _check_drawn(pg: Any, width: int, timeout_s: float = 15.0) -> None:
    """The player's tunnel shows its floor and the faulty body (not a blank box), within ``timeout_s``."""
    from test_player_browser import _rgb

    deadline, shares = time.monotonic() + timeout_s, {}
    while time.monotonic() < deadline:
        tunnel = pg.frame_locator("iframe").first.locator("#tunnel").screenshot()
        pixels = np.asarray(Image.open(io.BytesIO(tunnel)).convert("RGB")).astype(int)
        shares = {c: np.all(np.abs(pixels - _rgb(c)) <= 3, axis=-1).mean() for c in ("#f4f1ea", FAULT_COLOR)}
        if shares["#f4f1ea"] > 0.1 and shares[FAULT_COLOR] > 0.002:  # the floor and the body
            return
        pg.wait_for_timeout(500)
    raise AssertionError(f"the player's tunnel at {width} px is not drawn: shares of floor and body {shares}")


def _check_text(boxes: list[dict[str, Any]], tab: str) -> None:
    """Every text at least 11 px high and no two texts overlapping (1 px of slack)."""
    assert len(boxes) > 10, (tab, boxes)
    small = [b for b in boxes if b["px"] < 11 or b["y1"] - b["y0"] < 11]
    assert not small, (tab, small)
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            if a["node"] == b["node"]:
                continue  # the lines of one wrapped text
            dx = min(a["x1"], b["x1"]) - max(a["x0"], b["x0"])
            dy = min(a["y1"], b["y1"]) - max(a["y0"], b["y0"])
            assert dx <= 1 or dy <= 1, (tab, a, b)


@pytest.mark.parametrize("width", [800, 1280, 1920])
def test_both_tabs_have_readable_text_that_does_not_overlap(page: Any, tmp_path: Path, width: int) -> None:
    out = Path(os.environ.get("ACR_DES_SCREENSHOTS", tmp_path))  # set it to keep the pictures
    out.mkdir(parents=True, exist_ok=True)
    context = page.context.browser.new_context(viewport={"width": width, "height": 1000})
    pg = context.new_page()
    pg.goto(page.url)
    pg.get_by_role("button", name="Run").click()
    _status(pg, "done:")
    pg.frame_locator("iframe").first.locator("#clock").wait_for(timeout=30_000)
    _check_text(pg.evaluate(TEXT_BOXES), f"trial at {width} px")
    _check_drawn(pg, width)
    pg.screenshot(path=str(out / f"app_trial_{width}.png"), full_page=True)
    pg.get_by_text("Compare two policies", exact=True).click()
    box = pg.get_by_label("replicates")
    box.fill("8")
    box.press("Enter")
    pg.get_by_role("button", name="Compare").click()
    _status(pg, "done: 8 of 8", timeout_s=120)
    pg.wait_for_timeout(500)  # the last figure drawn
    _check_text(pg.evaluate(TEXT_BOXES), f"compare at {width} px")
    pg.screenshot(path=str(out / f"app_compare_{width}.png"), full_page=True)
    context.close()


def test_a_scenario_over_the_robot_cap_is_capped_and_says_so() -> None:
    """The swarm scenario has 10,000 robots: choosing it sets the app's cap and says so (it raised before)."""
    pn = pytest.importorskip("panel", reason="the [app] extra (Panel) is not installed")
    from acr_des.app.live import MAX_ROBOTS, build_app

    app = build_app()
    widgets = {w.name: w for w in app.select(pn.widgets.Widget)}
    widgets["scenario"].value = "swarm"
    assert widgets["robots"].value == MAX_ROBOTS
    said = [str(p.object) for p in app.select(pn.pane.Markdown) if "swarm has" in str(p.object)]
    assert said == [f"swarm has 10000 robots; the app runs at most {MAX_ROBOTS}: robots = {MAX_ROBOTS}"]
