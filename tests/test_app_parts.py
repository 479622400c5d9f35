"""The live app's parts that need no server: the Host check, the caps, the Compare tab's numbers and words.

The browser tests (tests/test_app.py, slow) drive the same parts through a served page.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from acr_des import load_scenario, run_replicate
from acr_des.analysis.paired import fieller_interval
from acr_des.app.comparing import (
    MAX_REPLICATES,
    METRICS,
    check_request,
    describe_run,
    figure,
    fitted_limits,
    running_result,
    status_line,
)
from acr_des.app.hosts import allowed_hosts, check_host, host_name, refusal
from acr_des.app.live import check_trial, trial_params
from acr_des.cli import main
from acr_des.errors import CliError, ParamError


@pytest.mark.parametrize(
    ("header", "name"),
    [
        ("evil.example:5006", "evil.example"),
        ("LocalHost:80", "localhost"),
        ("127.0.0.1", "127.0.0.1"),
        ("[::1]:5006", "::1"),
    ],  # fmt: skip
)
def test_host_name_is_the_header_without_port(header: str, name: str) -> None:
    assert host_name(header) == name


def test_only_the_apps_own_names_are_answered() -> None:
    names = allowed_hosts("127.0.0.1")
    assert names == ("127.0.0.1", "localhost")
    assert refusal("127.0.0.1:5006", names) is None and refusal("localhost:5006", names) is None
    why = refusal("evil.example:5006", names)
    assert why is not None and "evil.example:5006" in why and "--allow-host" in why
    more = allowed_hosts("0.0.0.0", ["Lab-PC.lan", "192.168.1.20"])
    assert more == ("127.0.0.1", "localhost", "0.0.0.0", "lab-pc.lan", "192.168.1.20")
    assert refusal("lab-pc.lan:5006", more) is None and refusal("evil.example", more) is not None


@pytest.mark.parametrize("bad", ["*", "evil.example:80", "http://x", "a b", "", "x/y", "-x.lan"])
def test_a_bad_allow_host_is_one_line_naming_the_option(bad: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(CliError, match="--allow-host"):
        check_host(bad)
    assert main(["app", "--no-browser", f"--allow-host={bad}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--allow-host" in err and "Traceback" not in err, err


@pytest.mark.parametrize("n", [10**6, MAX_REPLICATES + 1, 1, 0, -3, 2.5, True, None])
def test_the_replicate_cap_is_the_servers(n: object) -> None:
    with pytest.raises(ParamError, match="replicates"):
        check_request("baseline", "acr", "total_pellets", n, 0)
    assert check_request("baseline", "acr", "total_pellets", MAX_REPLICATES, 2**64 - 1) == (MAX_REPLICATES, 2**64 - 1)


def test_the_other_compare_inputs_are_checked_on_the_server() -> None:
    for args, word in [(("acr", "acr", "total_pellets", 5, 0), "different"), (("baseline", "acr", "wall_s", 5, 0),
                       "metric"), (("baseline", "acr", "total_pellets", 5, -1), "root seed")]:  # fmt: skip
        with pytest.raises(ParamError, match=word):
            check_request(*args)
    with pytest.raises(ParamError, match="robots"):
        check_trial(10**6, 0)
    with pytest.raises(ParamError, match="seed"):
        check_trial(3, 2**64)
    assert check_trial(50, 0) == (50, 0)


def test_every_metric_is_a_numeric_summary_key() -> None:
    s = run_replicate(trial_params("paper", "acr", 3, {}, (150.0, 90.0), duration_s=60.0), 0).summary
    assert set(METRICS) <= set(s) and "total_pellets" in METRICS
    assert all(isinstance(s[k], (int, float)) and not isinstance(s[k], bool) for k in METRICS), s
    assert "fault_exited" not in METRICS and "wall_s" not in METRICS


def test_the_running_result_is_acr_des_compares() -> None:
    rng = np.random.default_rng(3)
    ref = list(rng.poisson(5.0, 12).astype(float))
    pol = [r + d for r, d in zip(ref, rng.poisson(4.0, 12), strict=True)]
    h = running_result(ref, pol, "baseline", "acr")
    assert h["n"] == 12 and h["ratio"] == pytest.approx(np.mean(pol) / np.mean(ref))
    assert (h["ratio_lo"], h["ratio_hi"]) == pytest.approx(fieller_interval(np.array(ref), np.array(pol)))
    assert h["lo"] < h["diff"] < h["hi"] and h["ratio_lo"] < h["ratio"] < h["ratio_hi"]
    line = status_line("done", h, 12, 12, "baseline", "acr")
    assert f"ratio {h['ratio']:.4g} (95% CI {h['ratio_lo']:.4g} to {h['ratio_hi']:.4g}, Fieller, paired)" in line
    empty = running_result([math.nan, math.nan], [1.0, 2.0], "baseline", "acr")  # a metric still NaN
    assert empty["n"] == 0 and math.isnan(empty["diff"])


def test_the_y_axis_is_fitted_to_the_latest_interval() -> None:
    history = [running_result([3.0, 9.0][:k] + [5.0] * (k - 2), [40.0, -30.0][:k] + [9.0] * (k - 2), "baseline",
                              "acr") for k in range(2, 40)]  # fmt: skip
    assert history[0]["hi"] - history[0]["lo"] > 20 * (history[-1]["hi"] - history[-1]["lo"])
    ax = figure(history, "baseline", "acr", "total_pellets").axes[0]
    lo, hi = ax.get_ylim()
    assert (lo, hi) == pytest.approx(fitted_limits(history[-1]))
    width = history[-1]["hi"] - history[-1]["lo"]
    assert lo < history[-1]["lo"] and hi > history[-1]["hi"] and hi - lo == pytest.approx(2 * width)
    assert ax.get_ylabel() == "total_pellets,\npaired difference"
    legend = ax.get_legend()
    assert legend is not None and legend.get_bbox_to_anchor().y0 >= ax.bbox.y1 - 1  # above the data, not on it


def test_the_run_is_repeated_in_one_line() -> None:
    base = load_scenario("paper")
    p = trial_params("paper", "baseline", 4, {"reversal_probability": 0.5}, (60.0, 0.0))
    line = describe_run("paper", base, p, "baseline", "push_fixed", "pellets_at_10min", 20, 7)
    for words in ("scenario paper", "4 robots", "faulty robot F0 at x = 60 cm, theta = 0 deg", "0 = parallel",
                  "reversal_probability = 0.5", "n_robots = 4", "against Baseline", "metric pellets_at_10min",
                  "20 pairs", "root seed 7", "SeedSequence(root seed, spawn_key=(0, r))"):  # fmt: skip
        assert words in line, (words, line)
    assert "no faulty robot" in describe_run("paper", base, trial_params("paper", "acr", 3, {}, None), "baseline",
                                             "acr", "total_pellets", 2, 0)  # fmt: skip
