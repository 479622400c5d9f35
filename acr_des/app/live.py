"""The Panel page of ``acr-des app`` (see :mod:`acr_des.app`).

Why Panel: it serves Bokeh's JavaScript from the installed package, so the page works with no
network (the player itself is one self-contained iframe), and ``panel.serve`` runs in a thread,
so a test can start it on 127.0.0.1 and drive it with the system Chromium. Solara (Mesa's
choice) would do the same job in a notebook; its server loads some front-end assets from a CDN
unless an extra assets package is installed.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from acr_des.analysis.intervals import t_interval
from acr_des.errors import AcrError
from acr_des.experiment import run_replicate
from acr_des.params import Params, PlacedFault, load_scenario, scenario_names
from acr_des.plots.palette import policy_color, policy_label
from acr_des.policies import REGISTRY
from acr_des.view import pellet_series, player_data, player_div, view_params

# the FSM parameters the first tab offers: name -> (label, step)
FSM = {
    "reversal_probability": ("P_r, reversal probability", 0.01),
    "dig_success_probability": ("dig success probability", 0.01),
    "give_up_s": ("give up after (s)", 5.0),
    "rest_s": ("rest at home (s)", 5.0),
    "turn_s": ("turn time (s)", 0.5),
}
FSM_RANGES = {"reversal_probability": (0.0, 1.0), "dig_success_probability": (0.0, 1.0)}


def trial_params(
    scenario: str,
    policy: str,
    n_robots: Any,
    fsm: dict[str, Any],
    fault: tuple[Any, Any] | None,
    duration_s: float | None = None,
) -> Params:
    """Return the Params of one app run: the scenario with the chosen policy, robots, FSM values and fault.

    ``fault`` is (x_cm, theta_deg) of one faulty robot present from t = 0, or None for none.
    """
    over: dict[str, Any] = {"policy": policy, "n_robots": int(n_robots), **{k: float(v) for k, v in fsm.items()}}
    if fault is not None:
        over["faults"] = [{"x_cm": float(fault[0]), "theta_deg": float(fault[1])}]
    else:
        over["faults"] = []
    if duration_s is not None:
        over["duration_s"] = float(duration_s)
    return load_scenario(scenario).with_overrides(over)


def run_trial(p: Params, seed: int) -> tuple[str, dict[str, Any]]:
    """Run ``p`` at ``seed`` (and Baseline under the same seed); return the player's iframe and the numbers."""
    t0 = time.perf_counter()
    res = run_replicate(view_params(p, map_every_s=5.0), int(seed))
    numbers: dict[str, Any] = {"policy": p.policy, "seed": int(seed), "pellets": int(res.summary["total_pellets"])}
    compare = []
    if p.policy != "baseline":
        ref = run_replicate(p.with_overrides({"policy": "baseline"}), int(seed))
        numbers["baseline_pellets"] = int(ref.summary["total_pellets"])
        compare.append(pellet_series(ref, "Baseline (same seed)", policy_color("baseline")))
    numbers["contacts"] = int(len(res.contacts))
    numbers["wall_s"] = round(time.perf_counter() - t0, 2)
    return player_div(player_data(res, compare=compare), height=800), numbers


def pair_seed(root: int, r: int) -> np.random.SeedSequence:
    """Return the seed of replicate ``r`` of both policies (the rule of ``acr-des compare``, ``seed_by=()``)."""
    return np.random.SeedSequence(int(root), spawn_key=(0, int(r)))


def running_difference(ref: list[float], pol: list[float]) -> dict[str, float]:
    """Return both means and the mean paired difference ``pol - ref`` with its 95% t interval (NaN below 2 pairs)."""
    d = np.asarray(pol, float) - np.asarray(ref, float)
    mean, lo, hi = t_interval(d)
    return {
        "n": len(d),
        "mean_ref": float(np.mean(ref)) if ref else math.nan,
        "mean_policy": float(np.mean(pol)) if pol else math.nan,
        "diff": mean,
        "lo": lo,
        "hi": hi,
    }


def _fmt(v: float) -> str:
    return "--" if isinstance(v, float) and math.isnan(v) else f"{v:.4g}"


def build_app() -> Any:
    """Return the app's Panel layout (two tabs), fresh for each browser session."""
    import panel as pn

    names = list(REGISTRY)
    base = load_scenario("paper")
    w_scenario = pn.widgets.Select(name="scenario", options=list(scenario_names()), value="paper")
    w_policy = pn.widgets.Select(name="policy", options=names, value="acr")
    w_robots = pn.widgets.IntInput(name="robots", value=int(base.n_robots), start=1, end=50)
    w_seed = pn.widgets.IntInput(name="seed", value=0, start=0)
    w_fsm = {}
    for key, (label, inc) in FSM.items():
        lo, hi = FSM_RANGES.get(key, (0.0, max(4.0 * float(getattr(base, key)), 1.0)))
        w_fsm[key] = pn.widgets.FloatSlider(name=label, start=lo, end=hi, step=inc, value=float(getattr(base, key)))
    w_has_fault = pn.widgets.Checkbox(name="a faulty robot from t = 0", value=True)
    f0 = next((f for f in base.faults if isinstance(f, PlacedFault)), None)
    w_fx = pn.widgets.FloatSlider(name="faulty robot at x (cm)", start=20.0, end=float(base.tunnel_length_cm) - 20.0,
                                  step=1.0, value=float(f0.x_cm) if f0 else 150.0)  # fmt: skip
    w_fth = pn.widgets.FloatSlider(name="its angle (deg, 0 = along the tunnel)", start=0.0, end=90.0, step=1.0,
                                   value=float(f0.theta_deg) if f0 and f0.theta_deg is not None else 90.0)  # fmt: skip
    w_run = pn.widgets.Button(name="Run", button_type="primary")
    status = pn.pane.Markdown("Choose a trial and press **Run**.", name="status")
    player = pn.pane.HTML("", sizing_mode="stretch_width", min_height=820)

    def on_run(_: Any) -> None:
        status.object = "running ..."
        try:
            p = trial_params(w_scenario.value, w_policy.value, w_robots.value, {k: w.value for k, w in w_fsm.items()},
                             (w_fx.value, w_fth.value) if w_has_fault.value else None)  # fmt: skip
            frame, n = run_trial(p, int(w_seed.value or 0))
        except (AcrError, ValueError) as e:
            status.object = f"error: {e}"
            return
        player.object = frame
        ref = f"; Baseline (same seed): {n['baseline_pellets']}" if "baseline_pellets" in n else ""
        status.object = (
            f"done: {policy_label(n['policy'])}, seed {n['seed']}: pellets {n['pellets']}{ref}; "
            f"contacts {n['contacts']} ({n['wall_s']} s)"
        )

    def on_scenario(event: Any) -> None:
        p = load_scenario(event.new)
        w_robots.value = int(p.n_robots)
        for key, w in w_fsm.items():
            w.value = min(max(float(getattr(p, key)), w.start), w.end)
        w_fx.end = float(p.tunnel_length_cm) - 20.0

    w_run.on_click(on_run)
    w_scenario.param.watch(on_scenario, "value")
    trial_tab = pn.Row(
        pn.Column(w_scenario, w_policy, w_robots, w_seed, *w_fsm.values(), w_has_fault, w_fx, w_fth, w_run, width=320),
        pn.Column(status, player, sizing_mode="stretch_width"),
        sizing_mode="stretch_width",
    )

    # --- tab 2: two policies, N replicates, the paired difference as the pairs finish
    c_ref = pn.widgets.Select(name="reference", options=names, value="baseline")
    c_pol = pn.widgets.Select(name="policy", options=names, value="acr")
    c_n = pn.widgets.IntInput(name="replicates", value=30, start=2, end=10_000)
    c_seed = pn.widgets.IntInput(name="root seed", value=0, start=0)
    c_run = pn.widgets.Button(name="Compare", button_type="primary")
    c_status = pn.pane.Markdown("Pick two policies and press **Compare** (the trial tab's scenario and settings).")
    c_plot = pn.pane.Matplotlib(None, dpi=80, tight=True, sizing_mode="stretch_width", min_height=300)
    state: dict[str, Any] = {}

    def draw(history: list[dict[str, float]], ref: str, pol: str) -> Any:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(7.5, 3.4))
        ax = fig.add_subplot()
        h = [r for r in history if r["n"] >= 2]
        if h:
            n = [r["n"] for r in h]
            ax.plot(n, [r["diff"] for r in h], color=policy_color(pol), lw=2, label=f"{policy_label(pol)} - "
                    f"{policy_label(ref)}")  # fmt: skip
            ax.fill_between(n, [r["lo"] for r in h], [r["hi"] for r in h], color=policy_color(pol), alpha=0.2,
                            label="95% interval (paired t)")  # fmt: skip
        from matplotlib.ticker import MaxNLocator

        ax.axhline(0.0, color="k", lw=0.8)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel("pairs of replicates finished")
        ax.set_ylabel("pellets, paired difference")
        ax.grid(alpha=0.3)
        if h:
            ax.legend(fontsize=9, loc="upper right")
        return fig

    def step() -> None:
        s = state
        r = len(s["ref_vals"])
        if r >= s["n"]:
            s["cb"].stop()
            s["done"] = True
        else:
            seed = pair_seed(s["root"], r)
            s["ref_vals"].append(float(run_replicate(s["p_ref"], seed).summary["total_pellets"]))
            s["pol_vals"].append(float(run_replicate(s["p_pol"], seed).summary["total_pellets"]))
            s["history"].append(running_difference(s["ref_vals"], s["pol_vals"]))
        h = s["history"][-1]
        word = "done" if s.get("done") else "running"
        c_status.object = (
            f"{word}: {h['n']} of {s['n']} pairs; {policy_label(s['ref'])} mean {_fmt(h['mean_ref'])}, "
            f"{policy_label(s['pol'])} mean {_fmt(h['mean_policy'])}; difference {_fmt(h['diff'])} "
            f"(95% CI {_fmt(h['lo'])} to {_fmt(h['hi'])})"
        )
        c_plot.object = draw(s["history"], s["ref"], s["pol"])

    def on_compare(_: Any) -> None:
        if "cb" in state and not state.get("done"):
            state["cb"].stop()
        if c_ref.value == c_pol.value:
            c_status.object = "error: pick two different policies"
            return
        try:
            fsm = {k: w.value for k, w in w_fsm.items()}
            fault = (w_fx.value, w_fth.value) if w_has_fault.value else None
            p_ref = trial_params(w_scenario.value, c_ref.value, w_robots.value, fsm, fault)
            p_pol = trial_params(w_scenario.value, c_pol.value, w_robots.value, fsm, fault)
        except (AcrError, ValueError) as e:
            c_status.object = f"error: {e}"
            return
        state.clear()
        state.update(p_ref=p_ref, p_pol=p_pol, ref=c_ref.value, pol=c_pol.value, n=int(c_n.value or 2),
                     root=int(c_seed.value or 0), ref_vals=[], pol_vals=[], history=[], done=False)  # fmt: skip
        c_status.object = "running: 0 pairs"
        state["cb"] = pn.state.add_periodic_callback(step, period=30)

    c_run.on_click(on_compare)
    compare_tab = pn.Row(
        pn.Column(c_ref, c_pol, c_n, c_seed, c_run, width=320),
        pn.Column(c_status, c_plot, sizing_mode="stretch_width"),
        sizing_mode="stretch_width",
    )
    return pn.Tabs(("Run one trial", trial_tab), ("Compare two policies", compare_tab), sizing_mode="stretch_width")


def serve(*, port: int = 5006, address: str = "127.0.0.1", show: bool = True, threaded: bool = False) -> Any:
    """Serve the app on ``address:port`` (local only by default); return Panel's server (a thread if ``threaded``)."""
    import panel as pn

    return pn.serve(
        {"/": build_app},
        port=port,
        address=address,
        websocket_origin=[f"{address}:{port}", f"localhost:{port}"],
        show=show,
        threaded=threaded,
        title="acr-des",
        start=True,
    )
