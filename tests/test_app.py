"""The live app (acr-des app, Panel) served on 127.0.0.1 and driven in the system Chromium.

Checked: the page answers; a trial run starts and ends, its player appears, and its pellets
(and Baseline's for the same seed) are those of run_replicate; the comparison tab runs N pairs
and its means and paired difference with its 95% interval are those of the same replicates
run by hand. Skipped only without a Chromium binary or without the [app] extra.
"""

from __future__ import annotations

import re
import socket
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from scipy import stats

from acr_des import load_scenario, run_replicate
from acr_des.app.live import pair_seed, running_difference, trial_params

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


def test_running_difference_is_the_paired_t_interval() -> None:
    ref, pol = [3.0, 5.0, 4.0, 6.0], [6.0, 9.0, 4.0, 10.0]
    d = np.subtract(pol, ref)
    half = stats.t.ppf(0.975, 3) * d.std(ddof=1) / 2.0
    r = running_difference(ref, pol)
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
    server = serve(port=port, address="127.0.0.1", show=False, threaded=True)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                break
        time.sleep(0.1)
    yield f"http://127.0.0.1:{port}/"
    server.stop()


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
    want = running_difference(ref, pol)
    m = re.search(r"done: 5 of 5 pairs; Baseline mean ([\d.]+), ACR mean ([\d.]+); difference ([-\d.]+) "
                  r"\(95% CI ([-\d.]+) to ([-\d.]+)\)", text)  # fmt: skip
    assert m, text
    got = [float(v) for v in m.groups()]
    assert got == pytest.approx([want["mean_ref"], want["mean_policy"], want["diff"], want["lo"], want["hi"]], rel=1e-3)
    assert page.errors == []
