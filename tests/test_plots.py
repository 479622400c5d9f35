"""Every plot function draws a labelled figure from a tiny DataFrame."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from acr_des import plots  # noqa: E402


@pytest.fixture(autouse=True)
def _close() -> None:
    yield
    plt.close("all")


def _legend_texts(fig: Figure) -> list[str]:
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return [t.get_text() for lg in legends for t in lg.get_texts()]


def test_cumulative_pellets() -> None:
    t = np.array([0.0, 600.0, 1200.0, 1800.0])
    cum = pd.concat(
        [
            pd.DataFrame({"policy": m, "trial": k, "time_s": t, "pellets": np.array([0, 1, 2, 3]) * (k + 1) * f})
            for m, f in (("baseline", 1), ("acr", 2))
            for k in range(2)
        ]
    )
    fig = plots.cumulative_pellets(cum)
    (ax,) = fig.axes
    assert ax.get_xlabel() == "time (min)"
    assert "pellets" in ax.get_ylabel()
    assert ax.get_xlim() == (0.0, 30.0)
    texts = _legend_texts(fig)
    assert any(s.startswith("Baseline") and "n = 2" in s for s in texts)
    assert any(s.startswith("ACR") for s in texts)
    assert len(ax.collections) >= 2, "one shaded sd band per policy"
    with pytest.raises(ValueError, match="missing column"):
        plots.cumulative_pellets(cum.drop(columns="trial"))


def test_fault_final() -> None:
    final = pd.DataFrame(
        {
            "policy": ["baseline", "baseline", "acr", "acr"],
            "trial": [0, 1, 0, 1],
            "x0_cm": 150.0,
            "theta0_deg": 90.0,
            "x_cm": [190.0, 170.0, -3.0, 80.0],
            "theta_deg": [85.0, 80.0, 0.0, 10.0],
            "exited": [False, False, True, False],
        }
    )
    fig = plots.fault_final(final, tunnel_length_cm=300.0)
    assert len(fig.axes) == 2
    assert [ax.get_title() for ax in fig.axes] == ["Baseline (2 trials)", "ACR (2 trials)"]
    for ax in fig.axes:
        assert "(cm" in ax.get_xlabel() and ax.get_xlim()[1] > 300
    assert "(deg" in fig.axes[0].get_ylabel()
    assert "pushed out of the tunnel" in _legend_texts(fig)


def test_space_time() -> None:
    t = np.arange(0.0, 61.0, 1.0)
    traj = pd.concat(
        [
            pd.DataFrame({"policy": m, "time_s": t, "robot": r, "x_cm": (t * (r + 1)) % 300, "state": "going_to_dig"})
            for m in ("baseline", "acr")
            for r in range(3)
        ]
    )
    track = pd.DataFrame(
        {"policy": ["baseline", "acr", "acr"], "time_s": [0.0, 0.0, 30.0], "x_cm": [150.0, 150.0, 140.0]}
    )
    fig = plots.space_time(traj, track, duration_s=60.0)
    assert len(fig.axes) == 2
    assert fig.axes[-1].get_xlabel() == "time (min)"
    assert all("(cm" in ax.get_ylabel() for ax in fig.axes)
    assert "faulty robot" in _legend_texts(fig)
    # 3 robots plus the faulty robot's step line in each panel
    assert [len(ax.lines) for ax in fig.axes] == [4, 4]


def test_contact_map() -> None:
    x = np.arange(2.0, 300.0, 4.0)
    maps = pd.concat(
        [
            pd.DataFrame({"time_s": t, "x_cm": x, "c_r": np.exp(-(((x - 150) / 8) ** 2)) * t / 60, "c_w": 0.1})
            for t in (60.0, 120.0)
        ]
    )
    maps["r_c"] = 1 / (1 + np.exp(maps.c_w - maps.c_r))
    fig = plots.contact_map(maps, pd.DataFrame({"time_s": [60.0, 120.0], "x_cm": [150.0, 150.0]}))
    assert len(fig.axes) == 3
    assert "(cm" in fig.axes[-1].get_xlabel()
    assert "R_c" in fig.axes[-1].get_ylabel() and fig.axes[-1].get_ylim() == (0.0, 1.0)
    texts = _legend_texts(fig)
    assert "t = 1 min" in texts and "faulty robot's centre" in texts
    peak = fig.axes[0].lines[1].get_xydata()
    assert peak[np.argmax(peak[:, 1]), 0] == pytest.approx(150.0, abs=4.0)


def test_p_value_hist() -> None:
    rng = np.random.default_rng(0)
    draws = pd.DataFrame({"policy": np.repeat(["baseline", "acr"], 200), "p": rng.uniform(size=400)})
    draws["kind"] = np.tile(np.repeat(["real", "control"], 100), 2)
    fig = plots.p_value_hist(draws)
    assert len(fig.axes) == 2
    assert fig.axes[0].get_ylabel() == "density" and "p-value" in fig.axes[0].get_xlabel()
    texts = _legend_texts(fig)
    assert any(s.startswith("real:") for s in texts) and any(s.startswith("control:") for s in texts)
