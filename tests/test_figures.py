"""Every figure function on small synthetic frames (the scaling figures on the committed study tables): nothing
clipped, labels apart, one palette."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import colorsys  # noqa: E402
import os  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.text import Text  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

from acr_des import plots  # noqa: E402
from acr_des.plots.palette import _SPARE_COLORS, POLICY_COLORS, policy_color  # noqa: E402
from acr_des.policies import REGISTRY  # noqa: E402

POLICIES = list(REGISTRY)  # every policy there is: the registry, not a hand-kept list
LONG = "a title long enough to run past the edge of the figure if nobody wrapped it, " * 2


@pytest.fixture(autouse=True)
def _close() -> None:
    yield
    plt.close("all")


def _cum() -> pd.DataFrame:
    t = np.arange(0.0, 1801.0, 300.0)
    return pd.concat(
        [pd.DataFrame({"policy": m, "trial": k, "time_s": t, "pellets": np.arange(len(t)) * (k + f)})
         for f, m in enumerate(["baseline", "acr"], 1) for k in range(3)]
    )  # fmt: skip


def _final() -> pd.DataFrame:
    # five trials of ACR end at the same place (pushed out) and two close together at the wall
    return pd.DataFrame(
        {
            "policy": ["baseline"] * 4 + ["acr"] * 7,
            "trial": [0, 1, 2, 3, 0, 1, 2, 3, 4, 5, 6],
            "x0_cm": 150.0,
            "theta0_deg": 90.0,
            "x_cm": [190.0, 188.0, 150.0, 290.0, -3.0, -3.0, -3.0, -3.0, -3.0, 80.0, 82.0],
            "theta_deg": [85.0, 86.0, 90.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            "exited": [False] * 4 + [True] * 5 + [False] * 2,
        }
    )


def _space_time() -> tuple[pd.DataFrame, pd.DataFrame]:
    t = np.arange(0.0, 61.0, 1.0)
    traj = pd.concat(
        [pd.DataFrame({"policy": m, "time_s": t, "robot": r, "x_cm": (t * (r + 1)) % 300, "state": "going_to_dig"})
         for m in ("baseline", "acr") for r in range(3)]
    )  # fmt: skip
    track = pd.DataFrame({"policy": ["baseline", "acr", "acr"], "time_s": [0.0, 0.0, 30.0], "x_cm": [150.0] * 3})
    return traj, track


def _maps() -> pd.DataFrame:
    x = np.arange(2.0, 300.0, 4.0)
    maps = pd.concat(
        [pd.DataFrame({"time_s": t, "x_cm": x, "c_r": np.exp(-(((x - 150) / 8) ** 2)) * t / 60, "c_w": 0.1})
         for t in (60.0, 120.0)]
    )  # fmt: skip
    return maps.assign(r_c=1 / (1 + np.exp(maps.c_w - maps.c_r)))


def _cells() -> pd.DataFrame:
    rows = []
    for pol in ("acr", "acr_share"):
        for i, x in enumerate((20.0, 150.0, 280.0)):
            for j, th in enumerate((0.0, 45.0, 90.0)):
                ratio = 0.8 + 0.1 * (i + j)
                rows.append({"policy": pol, "x_cm": x, "theta_deg": th, "ratio": ratio, "n": 20 + i,
                             "diff_lo": ratio - 1.05, "diff_hi": ratio - 0.95})  # fmt: skip
    return pd.DataFrame(rows)


def _km() -> pd.DataFrame:
    rows = []
    for zone in ("home", "middle", "face"):
        for k in (1, 2):
            for pol, rate in (("baseline", 1.0), ("acr", 1.5), ("acr_share", 2.0)):
                t = np.array([0.0, 60.0, 120.0, 300.0, 600.0, 900.0])
                s = np.exp(-rate * t / 600)
                rows.append(pd.DataFrame({"zone": zone, "k": k, "policy": pol, "time_s": t, "survival": s,
                                          "ci_lower": s * 0.8, "ci_upper": np.minimum(s * 1.2, 1), "n": 20,
                                          "median_s": 300.0}))  # fmt: skip
    return pd.concat(rows, ignore_index=True)


def _tornado() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "parameter": ["contact-type misread probability", "w_r, robot-contact likelihood", "dC, decay (s)"],
            "low_level": [0.0, 0.5, 2.0],
            "low": [9.9, 9.1, 10.7],
            "high_level": [0.5, 1.0, 60.0],
            "high": [12.9, 11.9, 11.6],
            "at_default": [11.0, 11.6, 11.3],
            "min": [9.9, 9.1, 10.7],
            "max": [12.9, 11.9, 11.7],
            "low_ci": [0.4, 0.5, 0.6],
            "high_ci": [0.3, 0.2, 0.1],
            "at_default_ci": [0.2, 0.2, 0.2],
        }
    )


def _oat() -> pd.DataFrame:
    rows = []
    for name in ("a", "b", "c", "d", "e"):
        for pol in ("baseline", "acr"):
            for lv in (0.0, 0.5, 1.0):
                rows.append({"parameter": name, "level": lv, "policy": pol, "mean": 10 + lv, "ci": 0.5, "default": 0.5})
    return pd.DataFrame(rows)


def _sobol() -> pd.DataFrame:
    names = ["contact-type misread probability", "W, contact weight", "w_r, robot-contact likelihood"]
    return pd.DataFrame({"parameter": names, "S1": [0.1, 0.0, 0.07], "S1_lo": [0.0, 0.0, 0.0],
                         "S1_hi": [0.3, 0.15, 0.24], "ST": [0.97, 0.63, 0.62], "ST_lo": [0.7, 0.4, 0.4],
                         "ST_hi": [1.0, 0.85, 0.84]})  # fmt: skip


def _crowding() -> tuple[pd.DataFrame, pd.DataFrame]:
    means, gains = [], []
    for pol in ("baseline", "acr", "acr_share"):
        for fault in ("faulty robot", "no fault"):
            for n in (2, 4, 8, 12):
                means.append({"n_robots": n, "policy": pol, "fault": fault, "mean": 10 + n, "ci": 1.0})
                if pol != "baseline":
                    gains.append({"n_robots": n, "policy": pol, "fault": fault, "ratio": 1.1, "ratio_lo": 1.0,
                                  "ratio_hi": 1.2})  # fmt: skip
    return pd.DataFrame(means), pd.DataFrame(gains)


def _rates() -> pd.DataFrame:
    t = np.arange(300.0, 1801.0, 30.0)
    return pd.concat(
        [pd.DataFrame({"zone": z, "policy": p, "time_s": t, "rate_min": 0.5 + 0.1 * i})
         for z in ("home", "face") for i, p in enumerate(("baseline", "acr", "push_always"))]
    )  # fmt: skip


def _sensitivity() -> pd.DataFrame:
    # two AUC panels far apart (one above 0.5, one below): they must share a y-scale
    rows = []
    for panel, level in (("A: AUC", 0.72), ("B: AUC", 0.43), ("A - B", -1.0)):
        for rate in (0.0025, 0.005, 0.01, 0.02):
            for misread in (0.0, 0.1, 0.2):
                v = level + 0.01 * misread + (0.3 if panel == "A - B" else 0.0) * np.log2(rate / 0.0025)
                rows.append({"panel": panel, "rate": rate, "misread": misread, "value": v, "lo": v - 0.03,
                             "hi": v + 0.03})  # fmt: skip
    return pd.DataFrame(rows)


def _scaling(name: str) -> pd.DataFrame:
    """A table of the committed scaling study: the figures are checked on the shapes they really get."""
    return pd.read_csv(Path(__file__).resolve().parent.parent / "data" / "results" / "scaling" / f"{name}.csv")


FIGURES: dict[str, Callable[[], Figure]] = {
    "cumulative_pellets": lambda: plots.cumulative_pellets(_cum()),
    "fault_final": lambda: plots.fault_final(_final(), tunnel_length_cm=300.0),
    "space_time": lambda: plots.space_time(*_space_time(), duration_s=60.0),
    "contact_map": lambda: plots.contact_map(_maps(), pd.DataFrame({"time_s": [60.0, 120.0], "x_cm": [150.0] * 2})),
    "p_value_hist": lambda: plots.p_value_hist(
        pd.DataFrame({"policy": np.repeat(["baseline", "acr"], 50), "p": np.linspace(0, 1, 100)})
    ),
    "heatmaps": lambda: plots.heatmaps(
        _cells(),
        x="x_cm",
        y="theta_deg",
        value="ratio",
        facet="policy",
        xlabel="x (cm)",
        ylabel="angle (deg)",
        cbar_label="ratio to Baseline",
        ratio=True,
        fmt="{:.2f}",
        suptitle="Gain",
        interval=("diff_lo", "diff_hi"),
        interval_of="the paired difference",
    ),  # fmt: skip
    "km_curves": lambda: plots.km_curves(_km(), row="k", col="zone"),
    "tornado": lambda: plots.tornado(_tornado(), value_label="pellets at 30 min", title=LONG),
    "oat_curves": lambda: plots.oat_curves(_oat(), value="mean", value_label="pellets", labels={}),
    "sobol_bars": lambda: plots.sobol_bars(_sobol(), title="Sobol indices (N = 128)", note=LONG),
    "crowding": lambda: plots.crowding(*_crowding()),
    "rate_traces": lambda: plots.rate_traces(_rates(), facet="zone", failure_s=600.0),
    "crowding_vs_n": lambda: plots.crowding_vs_n(_scaling("crowding_means")),
    "size_vs_n": lambda: plots.size_vs_n(_scaling("size_means")),
    "failures_vs_rate": lambda: plots.failures_vs_rate(_scaling("failures_means"), _scaling("failures_loss")),
    "failures_over_time": lambda: plots.failures_over_time(_scaling("failures_over_time")),
    "fault_final_summary": lambda: plots.fault_final_summary(_final(), tunnel_length_cm=300.0),
    "sensitivity_curves": lambda: plots.sensitivity_curves(
        _sensitivity(),
        x="rate",
        hue="misread",
        panels=[("A: AUC", "AUC", 0.5), ("B: AUC", "AUC", 0.5), ("A - B", "pellets, paired difference", 0.0)],
        xlabel="rate",
        hue_label="misread probability",
        logx=True,
    ),  # fmt: skip
}


@pytest.fixture(scope="module")
def drawn() -> Callable[[str], Figure]:
    """Each figure of FIGURES built and drawn once for the tests that only read it (up to 1 CPU-s each).

    Each is taken out of pyplot onto an Agg canvas of its own, so the ``plt.close("all")`` after
    every test leaves it measurable.
    """
    cache: dict[str, Figure] = {}

    def get(name: str) -> Figure:
        if name not in cache:
            fig = FIGURES[name]()
            plt.close(fig)
            FigureCanvasAgg(fig).draw()
            cache[name] = fig
        return cache[name]

    return get


def _drawn_texts(fig: Figure) -> list[Text]:
    """Every non-empty visible text the figure draws (tick labels only for ticks in view)."""
    texts = [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]
    hidden = {id(t) for ax in fig.axes if not ax.get_visible() for t in ax.findobj(Text)}
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if not lo - 1e-9 * abs(hi - lo) <= tick.get_loc() <= hi + 1e-9 * abs(hi - lo):
                    hidden |= {id(tick.label1), id(tick.label2)}
    return [t for t in texts if id(t) not in hidden]


def _inside(box: Bbox, frame: Bbox, tol: float = 1.0) -> bool:
    lo_ok = box.x0 >= frame.x0 - tol and box.y0 >= frame.y0 - tol
    return lo_ok and box.x1 <= frame.x1 + tol and box.y1 <= frame.y1 + tol


@pytest.mark.parametrize("name", list(FIGURES))
def test_no_text_is_clipped(name: str, drawn: Callable[[str], Figure]) -> None:
    fig = drawn(name)
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    canvas = fig.bbox
    texts = _drawn_texts(fig)
    assert texts, "a figure with no text at all"
    out = [f"{t.get_text()[:40]!r} at {t.get_window_extent(renderer).bounds}" for t in texts
           if not _inside(t.get_window_extent(renderer), canvas)]  # fmt: skip
    assert not out, f"{name}: text outside the {canvas.bounds} canvas: {out}"


def _overlap(a: Bbox, b: Bbox) -> bool:
    return min(a.x1, b.x1) - max(a.x0, b.x0) > 0.5 and min(a.y1, b.y1) - max(a.y0, b.y0) > 0.5


def test_trial_labels_do_not_overlap_and_name_every_trial(drawn: Callable[[str], Figure]) -> None:
    fig = drawn("fault_final")
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    for ax, n_trials in zip(fig.axes, (4, 7), strict=True):
        labels = [t for t in ax.texts if t.get_text().startswith("trial")]
        named = sorted(int(s) for t in labels for s in t.get_text().split(" ", 1)[1].split(", "))
        assert named == list(range(n_trials))
        boxes = [t.get_window_extent(renderer) for t in labels]
        frame = ax.get_window_extent(renderer)
        for i, a in enumerate(boxes):
            assert _inside(a, frame), labels[i].get_text()
            for j in range(i):
                assert not _overlap(a, boxes[j]), (labels[i].get_text(), labels[j].get_text())
    acr = [t.get_text() for t in fig.axes[1].texts if t.get_text().startswith("trial")]
    assert "trials 0, 1, 2, 3, 4" in acr, "coincident ends share one label"


def test_km_legend_sits_outside_every_panel(drawn: Callable[[str], Figure]) -> None:
    fig = drawn("km_curves")
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    assert all(ax.get_legend() is None for ax in fig.axes)
    (legend,) = fig.legends
    box = legend.get_window_extent(renderer)
    assert not any(_overlap(box, ax.get_window_extent(renderer)) for ax in fig.axes)
    assert [t.get_text() for t in legend.get_texts()] == ["Baseline", "ACR", "ACR + map sharing"]
    assert fig.axes[0].get_title() == "k = 1, zone = home, n = 20 each"
    assert "n = runs behind each curve" in legend.get_title().get_text(), "the n's explained"
    named = plots.km_curves(_km(), row="k", col="zone", facet_names={"k": "{} failing"})
    assert named.axes[0].get_title() == "1 failing, zone = home, n = 20 each"


def _policy_of(label: str) -> str | None:
    """The policy whose display name starts ``label`` (the longest such name), if any."""
    names = {plots.policy_label(p): p for p in POLICIES}
    hits = [n for n in names if label == n or label.startswith(n + ",") or label.startswith(n + " ")]
    return names[max(hits, key=len)] if hits else None


def _line_colors(fig: Figure) -> dict[str, set[str]]:
    """Policy -> colours of the lines and error bars drawn under a label naming it."""
    out: dict[str, set[str]] = {}
    for ax in fig.axes:
        drawn = [(line.get_label(), line.get_color()) for line in ax.get_lines()]
        drawn += [(c.get_label(), c.lines[0].get_color()) for c in ax.containers if hasattr(c, "lines")]
        for label, color in drawn:
            pol = _policy_of(str(label))
            if pol is not None:
                out.setdefault(pol, set()).add(to_hex(color))
    return out


@pytest.mark.parametrize("name", ["km_curves", "crowding", "rate_traces", "oat_curves"])
def test_every_policy_keeps_its_palette_colour(name: str) -> None:
    seen = _line_colors(FIGURES[name]())
    assert len(seen) >= 2, (name, seen)
    for pol, c in seen.items():
        assert c == {policy_color(pol)}, (name, pol, c)


def test_palette_is_one_and_tells_the_policies_apart() -> None:
    # every registered policy has its colour (a named one, or a spare one fixed by its name)
    rgb = {p: np.array(matplotlib.colors.to_rgb(policy_color(p))) for p in POLICIES}
    for i, a in enumerate(POLICIES):
        for b in POLICIES[:i]:
            assert np.linalg.norm(rgb[a] - rgb[b]) > 0.25, (a, b)
    # ACR and its push ablations meet in one panel (failures.png): hues at least 30 degrees apart (three
    # shades of one teal passed the RGB distance above and still could not be told apart)
    hue = {p: 360.0 * colorsys.rgb_to_hsv(*rgb[p])[0] for p in ("acr", "push_always", "push_fixed")}
    for i, a in enumerate(hue):
        for b in list(hue)[:i]:
            d = abs(hue[a] - hue[b]) % 360.0
            assert min(d, 360.0 - d) >= 30.0, (a, b, hue)
    assert policy_color("someone_new") not in POLICY_COLORS.values()
    for spare in _SPARE_COLORS:  # a policy without a named colour is still told apart from those with one
        for named in POLICY_COLORS.values():
            assert np.linalg.norm(np.subtract(matplotlib.colors.to_rgb(spare), matplotlib.colors.to_rgb(named))) > 0.25
    # the same colour in the figures of the paper's experiment
    fig = plots.cumulative_pellets(_cum())
    assert {to_hex(line.get_color()) for line in fig.axes[0].get_lines()[:2]} == {
        POLICY_COLORS["baseline"],
        POLICY_COLORS["acr"],
    }


NEW_POLICIES = ("someone_new", "push_after_k", "x", "acr_v2", "random_walk", "k_contacts", "map_free", "z9")


def test_a_policy_without_a_colour_keeps_its_spare_one_in_every_process() -> None:
    """A spare colour is fixed by the name itself, not by Python's per-process string hash."""
    here = [policy_color(p) for p in NEW_POLICIES]
    assert set(here) <= set(_SPARE_COLORS) and len(set(here)) >= 3, here  # spares, and spread over them
    code = f"from acr_des.plots.palette import policy_color; print(*(policy_color(p) for p in {NEW_POLICIES!r}))"
    for seed in ("1", "2"):  # two other hash seeds: a colour from hash(name) would differ in one of them
        env = {**os.environ, "PYTHONHASHSEED": seed}
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
        assert out.stdout.split() == here, (seed, out.stdout)


def test_heatmap_annotates_n_and_marks_intervals_that_exclude_the_null() -> None:
    fig = FIGURES["heatmaps"]()
    ax = fig.axes[0]
    texts = [t.get_text() for t in ax.texts]
    assert len(texts) == 9 and all("\nn=" in s for s in texts)
    assert texts[0] == "0.80*\nn=20"  # ratio 0.8: its difference interval (-0.25, -0.15) excludes 0
    starred = sorted(s.split("\n")[0] for s in texts if "*" in s)
    # ratios 0.8 + 0.1 (i + j): the interval (r - 1.05, r - 0.95) excludes 0 unless r = 1.0
    assert starred == ["0.80*", "0.90*", "0.90*", "1.10*", "1.10*", "1.20*"]
    assert len(ax.patches) == 6, "one frame per marked cell"
    notes = [" ".join(t.get_text().split()) for t in fig.texts]  # the note is wrapped to the figure's width
    assert any("interval of the paired difference excludes 0 (so the ratio differs from 1)" in t for t in notes), notes


def test_heatmap_says_n_once_and_why_cells_are_blank() -> None:
    cells = _cells().assign(n=20)
    cells.loc[cells.x_cm == 280.0, "ratio"] = np.nan  # 0 / 0: no pellets under either policy
    fig = plots.heatmaps(cells, x="x_cm", y="theta_deg", value="ratio", facet="policy", xlabel="x", ylabel="y",
                         cbar_label="r", ratio=True, blank="no pellets under either policy (0 / 0)")  # fmt: skip
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert len(texts) == 6 and not any("n=" in t for t in texts), texts
    notes = " ".join(" ".join(t.get_text().split()) for t in fig.texts)
    assert "n = 20 replicates per cell" in notes and "blank: no pellets under either policy (0 / 0)" in notes


def test_six_heatmaps_make_a_grid() -> None:
    cells = pd.concat([_cells().assign(policy=f"p{k}") for k in range(6)], ignore_index=True)
    fig = plots.heatmaps(cells, x="x_cm", y="theta_deg", value="ratio", facet="policy", xlabel="x", ylabel="y",
                         cbar_label="r", ratio=True)  # fmt: skip
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>" and ax.get_visible()]
    rows = {round(ax.get_position().y0, 3) for ax in panels}
    assert len(panels) == 6 and len(rows) == 2, "three across, two down: not six in a row"
    assert fig.get_figwidth() <= 11.0
    with pytest.raises(ValueError, match="interval_of"):  # a ratio scale cannot be marked by "excludes 0" alone
        plots.heatmaps(_cells(), x="x_cm", y="theta_deg", value="ratio", facet="policy", xlabel="x", ylabel="y",
                       cbar_label="r", ratio=True, interval=("diff_lo", "diff_hi"))  # fmt: skip


# --- every figure: labels and legends; the defects of issue 19 -------------------------------


def _legend_entries(fig: Figure) -> list[tuple[str, object]]:
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return [(t.get_text(), h) for lg in legends for t, h in zip(lg.get_texts(), lg.legend_handles, strict=True)]


NO_LEGEND = {"heatmaps", "contact_map", "p_value_hist", "space_time", "fault_final"}  # one series, or a colour bar


@pytest.mark.parametrize("name", list(FIGURES))
def test_every_figure_labels_its_axes_and_legends(name: str, drawn: Callable[[str], Figure]) -> None:
    fig = drawn(name)
    axes = [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]
    assert any(ax.get_xlabel().strip() for ax in axes), f"{name}: no x label"

    def named_rows(ax: object) -> bool:  # a categorical y axis: its tick labels name the rows
        return any(not t.get_text().replace(".", "").replace("-", "").replace("\u2212", "").isdigit()
                   and t.get_text().strip() for t in ax.get_yticklabels())  # type: ignore[attr-defined]  # fmt: skip

    assert any(ax.get_ylabel().strip() or named_rows(ax) for ax in axes), f"{name}: no y label"
    for ax in axes:  # a panel without its own x label shares the one of the panel below it
        if not ax.get_xlabel().strip():
            below = [b for b in axes if b is not ax and b.get_position().x0 == pytest.approx(ax.get_position().x0)
                     and b.get_position().y0 < ax.get_position().y0 and b.get_xlabel().strip()]  # fmt: skip
            assert below or ax.get_xticklabels() == [] or not ax.get_xaxis().get_visible() or name in NO_LEGEND, (
                name,
                ax.get_title(),
            )
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    if name not in NO_LEGEND:
        assert legends, f"{name}: no legend"
    for lg in legends:  # each legend: every entry named, once
        labels = [t.get_text() for t in lg.get_texts()]
        assert labels and all(t.strip() for t in labels) and len(labels) == len(set(labels)), (name, labels)


def test_crowding_legend_shows_the_line_styles() -> None:
    fig = FIGURES["crowding"]()
    (legend,) = fig.legends
    styles = {t.get_text(): h.get_linestyle() for t, h in zip(legend.get_texts(), legend.legend_handles, strict=True)}
    assert styles["faulty robot"] == "-" and styles["no fault"] == "--"
    assert legend.handlelength >= 3.5, "long enough to show the dashes"
    assert {"Baseline", "ACR", "ACR + map sharing"} <= set(styles)


def test_policies_of_one_hue_differ_in_marker_and_line_style() -> None:
    fig = FIGURES["crowding_vs_n"]()
    handles = {t: h for t, h in _legend_entries(fig)}
    kin = [plots.policy_label(p) for p in ("acr", "push_always", "push_fixed") if plots.policy_label(p) in handles]
    assert len(kin) == 3, handles
    looks = {(handles[k].get_marker(), handles[k].get_linestyle()) for k in kin}
    assert len(looks) == 3, looks
    drawn = {(c.lines[0].get_marker(), c.lines[0].get_linestyle()) for ax in fig.axes for c in ax.containers}
    assert looks <= drawn


def test_tornado_draws_the_intervals_of_its_means() -> None:
    t = _tornado()
    fig = plots.tornado(t, value_label="pellets at 30 min")
    bars = [c for c in fig.axes[0].containers if type(c).__name__ == "ErrorbarContainer"]
    assert len(bars) == 3
    segs = bars[0].lines[2][0].get_segments()  # the low end's bars, sorted like the rows (by span)
    order = (t["max"] - t["min"]).sort_values().index
    assert [s[1][0] - s[0][0] for s in segs] == pytest.approx(list(2 * t.low_ci[order]))
    assert "95% interval of each mean" in [x for x, _ in _legend_entries(fig)]
    bare = _tornado().drop(columns=["low_ci", "high_ci", "at_default_ci"])
    assert not [c for c in plots.tornado(bare, value_label="v").axes[0].containers
                if type(c).__name__ == "ErrorbarContainer"], "no interval columns, no bars"  # fmt: skip


def test_failures_axis_says_it_is_log_and_no_point_sits_left_of_0() -> None:
    fig = FIGURES["failures_vs_rate"]()
    for ax in fig.axes:
        if not ax.get_xlabel():
            continue
        assert ax.get_xscale() == "symlog" and "log axis, linear below 0.5" in ax.get_xlabel()
        for c in ax.containers:
            assert c.lines[0].get_xdata().min() >= 0.0
        zero = [c.lines[0].get_xdata().min() for c in ax.containers if len(c.lines[0].get_xdata())]
        assert min(zero) == 0.0 or ax.get_title().startswith("loss"), "the rate-0 points sit at 0"


def test_km_curves_start_at_1_and_say_why_they_drop_at_0(drawn: Callable[[str], Figure]) -> None:
    km = _km()
    km.loc[km.time_s == 0.0, ["survival", "ci_lower"]] = [0.7, 0.5]  # 30% recovered at once
    fig = plots.km_curves(km, row="k", col="zone")
    line = fig.axes[0].get_lines()[0]
    assert (line.get_xdata()[0], line.get_ydata()[0]) == (0.0, 1.0) and line.get_ydata()[1] == pytest.approx(0.7)
    (legend,) = fig.legends
    assert "drops at t = 0" in legend.get_title().get_text()
    assert "drops at t = 0" not in drawn("km_curves").legends[0].get_title().get_text(), "no drop, no note"


# --- at a README's width (issue 27): text a reader can read, legends off the data -------------

README_PX = 800.0  # a figure in the README is shown about this wide
MIN_TEXT_PX = 8.0  # the smallest font size, in pixels at that width


@pytest.mark.parametrize("name", list(FIGURES))
def test_text_reads_at_readme_width(name: str) -> None:
    fig = FIGURES[name]()
    fig.canvas.draw()
    scale = README_PX / (fig.get_figwidth() * fig.dpi)  # the figure shrunk (or grown) to the README's width
    small = sorted({(round(t.get_fontsize() * fig.dpi / 72.0 * scale, 1), t.get_text()[:30]) for t in _drawn_texts(fig)
                    if t.get_fontsize() * fig.dpi / 72.0 * scale < MIN_TEXT_PX})  # fmt: skip
    assert not small, (
        f"{name} ({fig.get_figwidth():.1f} in wide): text below {MIN_TEXT_PX} px at {README_PX} px: {small}"
    )


def _data_points(ax: object) -> np.ndarray:
    """Display coordinates of every plotted point of ``ax``: line vertices, markers, scatter offsets."""
    pts = [line.get_transform().transform(line.get_xydata()) for line in ax.get_lines()  # type: ignore[attr-defined]
           if line.get_visible() and len(line.get_xydata())]  # fmt: skip
    for coll in ax.collections:  # type: ignore[attr-defined]
        offsets = coll.get_offsets()
        if len(offsets) and coll.get_visible():
            pts.append(coll.get_offset_transform().transform(offsets))
    return np.vstack(pts) if pts else np.empty((0, 2))


@pytest.mark.parametrize("name", list(FIGURES))
def test_legends_are_not_inside_the_data(name: str) -> None:
    fig = FIGURES[name]()
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    axes = [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]
    for legend in fig.legends:  # a figure legend: off every panel
        box = legend.get_window_extent(renderer)
        assert not any(_overlap(box, ax.get_window_extent(renderer)) for ax in axes), (name, "figure legend on a panel")
    for ax in axes:  # a legend in a panel: no plotted point under it
        if ax.get_legend() is None:
            continue
        box = ax.get_legend().get_window_extent(renderer)
        pts = _data_points(ax)
        inside = (pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1)
        assert not inside.any(), (name, ax.get_title(), int(inside.sum()), "points under the legend")


def test_panels_of_one_quantity_share_their_scale() -> None:
    fig = FIGURES["sensitivity_curves"]()
    by_label: dict[str, set[tuple[float, float]]] = {}
    for ax in fig.axes:
        if ax.get_visible():
            by_label.setdefault(ax.get_ylabel(), set()).add(tuple(round(v, 9) for v in ax.get_ylim()))
    assert len(by_label["AUC"]) == 1, by_label  # the 0.5 line at one height in both AUC panels


def test_sobol_indices_stay_on_their_scale() -> None:
    fig = FIGURES["sobol_bars"]()
    ax = fig.axes[0]
    assert ax.get_xlim() == (0.0, 1.0)
    assert "\n" not in ax.get_title() and not fig._suptitle, "one title line, not a wrapped suptitle"


def test_committed_figures_are_no_wider_than_their_text_allows() -> None:
    # the studies save at 120 dpi: at most 12.5 in (1500 px), the figure functions' 8-pt text (checked
    # above) stays >= 8 px once a README shows the PNG 800 px wide; six panels in a row were 3408-3960 px
    results = Path(__file__).resolve().parent.parent / "data" / "results"
    # a PNG's width: the first field of its IHDR chunk, bytes 16-19
    widths = {str(p.relative_to(results)): int.from_bytes(p.read_bytes()[16:20], "big")
              for p in results.glob("*/*.png")}  # fmt: skip
    assert len(widths) >= 20 and all(w > 0 for w in widths.values())
    wide = {k: w for k, w in widths.items() if w > 1500}
    assert not wide, wide
