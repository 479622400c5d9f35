"""The Panel page of ``acr-des app`` (see :mod:`acr_des.app`).

Why Panel: it serves Bokeh's JavaScript from the installed package, so the page works with no
network (the player itself is one self-contained iframe), and ``panel.serve`` runs in a thread,
so a test can start it on 127.0.0.1 and drive it with the system Chromium. Solara (Mesa's
choice) would do the same job in a notebook; its server loads some front-end assets from a CDN
unless an extra assets package is installed.
"""

from __future__ import annotations

import asyncio
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from acr_des.app.comparing import (
    MAX_REPLICATES,
    METRICS,
    check_request,
    describe_run,
    figure,
    pair_seed,
    running_result,
    status_line,
)
from acr_des.app.hosts import allowed_hosts, guard
from acr_des.errors import AcrError, ParamError
from acr_des.experiment import run_replicate
from acr_des.params import Params, PlacedFault, load_scenario, scenario_names
from acr_des.params.faults import CONVENTIONS
from acr_des.plots.palette import policy_color, policy_label
from acr_des.policies import REGISTRY
from acr_des.seeds import check_seed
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
MAX_ROBOTS = 50  # the app's cap (the page's and the server's): a larger swarm is a job for a study
ANGLE_NOTE = f"F0 lies against the wall of lane 0. Conventions: {CONVENTIONS}."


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
    return player_div(player_data(res, compare=compare), height=900), numbers


def _session_alive(doc: Any) -> bool:
    """Return whether the browser session of ``doc`` still has a connection (True outside a server)."""
    ctx = getattr(doc, "session_context", None)
    session = getattr(ctx, "session", None)
    return session is None or (not session.destroyed and session.connection_count > 0)


def _or0(seed: Any) -> Any:
    """Return 0 for an emptied seed box (None), as before, and anything else as given, to be checked."""
    return 0 if seed is None else seed


def check_trial(n_robots: Any, seed: Any) -> tuple[int, int]:
    """Return (robots, seed) checked on the server; a one-line ParamError naming the input otherwise.

    The widgets have these bounds too, but the server does not trust what a browser sends: a
    million robots would keep a core busy long after the page is gone.
    """
    if isinstance(n_robots, bool) or not isinstance(n_robots, (int, np.integer)) or not 1 <= n_robots <= MAX_ROBOTS:
        raise ParamError(f"robots {n_robots!r}: allowed: an integer from 1 to {MAX_ROBOTS}")
    return int(n_robots), check_seed(seed, "seed", ParamError)


def build_app() -> Any:
    """Return the app's Panel layout (two tabs), fresh for each browser session."""
    import panel as pn

    doc = pn.state.curdoc  # this session's document: its work stops when the browser goes away
    names = list(REGISTRY)
    base = load_scenario("paper")
    w_scenario = pn.widgets.Select(name="scenario", options=list(scenario_names()), value="paper")
    w_policy = pn.widgets.Select(name="policy", options=names, value="acr")
    # Editable sliders: a slider with a box beside it to type the value in (dragging alone gave 58 cm, not 60)
    w_robots = pn.widgets.EditableIntSlider(name="robots", value=int(base.n_robots), start=1, end=12,
                                            fixed_start=1, fixed_end=MAX_ROBOTS)  # fmt: skip
    w_seed = pn.widgets.IntInput(name="seed", value=0, start=0)
    w_fsm = {}
    for key, (label, inc) in FSM.items():
        lo, hi = FSM_RANGES.get(key, (0.0, max(4.0 * float(getattr(base, key)), 1.0)))
        w_fsm[key] = pn.widgets.EditableFloatSlider(name=label, start=lo, end=hi, step=inc, fixed_start=lo,
                                                    value=float(getattr(base, key)))  # fmt: skip
    w_has_fault = pn.widgets.Checkbox(name="a faulty robot (F0) from t = 0", value=True)
    f0 = next((f for f in base.faults if isinstance(f, PlacedFault)), None)
    length = float(base.tunnel_length_cm)
    w_fx = pn.widgets.EditableFloatSlider(name="F0 at x (cm from home)", start=20.0, end=length - 20.0, step=1.0,
                                          fixed_start=0.0, fixed_end=length,
                                          value=float(f0.x_cm) if f0 else 150.0)  # fmt: skip
    theta0 = float(f0.theta_deg) if f0 and f0.theta_deg is not None else 90.0
    w_fth = pn.widgets.EditableFloatSlider(name="F0 angle (deg)", start=0.0, end=90.0, step=1.0, fixed_start=0.0,
                                           fixed_end=90.0, value=theta0)  # fmt: skip
    conventions = pn.pane.Markdown(ANGLE_NOTE, styles={"font-size": "12px"}, margin=(0, 10))
    w_run = pn.widgets.Button(name="Run", button_type="primary")
    status = pn.pane.Markdown("Choose a trial and press **Run**.", name="status")
    player = pn.pane.HTML("", sizing_mode="stretch_width", min_height=820)

    def chosen(policy: str) -> Params:
        robots, _ = check_trial(w_robots.value, _or0(w_seed.value))
        fault = (w_fx.value, w_fth.value) if w_has_fault.value else None
        return trial_params(w_scenario.value, policy, robots, {k: w.value for k, w in w_fsm.items()}, fault)

    def on_run(_: Any) -> None:
        status.object = "running ..."
        try:
            p = chosen(w_policy.value)
            _, seed = check_trial(w_robots.value, _or0(w_seed.value))
            frame, n = run_trial(p, seed)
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
        w_robots.value = min(int(p.n_robots), MAX_ROBOTS)
        if p.n_robots > MAX_ROBOTS:  # swarm: 10,000 robots is a study's job (studies/scaling.py)
            status.object = (
                f"{event.new} has {p.n_robots} robots; the app runs at most {MAX_ROBOTS}: robots = {MAX_ROBOTS}"
            )
        for key, w in w_fsm.items():
            w.value = min(max(float(getattr(p, key)), w.start), w.end)
        w_fx.end = float(p.tunnel_length_cm) - 20.0
        w_fx.fixed_end = float(p.tunnel_length_cm)

    w_run.on_click(on_run)
    w_scenario.param.watch(on_scenario, "value")
    controls = [w_scenario, w_policy, w_robots, w_seed, *w_fsm.values(), w_has_fault, w_fx, w_fth, conventions]
    trial_tab = pn.Row(
        pn.Column(*controls, w_run, width=340),
        pn.Column(status, player, sizing_mode="stretch_width"),
        sizing_mode="stretch_width",
    )

    # --- tab 2: two policies, N replicates, the paired difference and ratio as the pairs finish
    c_ref = pn.widgets.Select(name="reference", options=names, value="baseline")
    c_pol = pn.widgets.Select(name="policy", options=names, value="acr")
    c_metric = pn.widgets.Select(name="metric (a summary key)", options=list(METRICS), value="total_pellets")
    c_n = pn.widgets.IntInput(name="replicates", value=30, start=2, end=MAX_REPLICATES)
    c_seed = pn.widgets.IntInput(name="root seed", value=0, start=0)
    c_run = pn.widgets.Button(name="Compare", button_type="primary")
    c_status = pn.pane.Markdown("Pick two policies and press **Compare** (the trial tab's scenario and settings).")
    c_ran = pn.pane.Markdown("", styles={"font-size": "12px"})
    c_plot = pn.pane.Matplotlib(None, dpi=96, tight=True, sizing_mode="stretch_width", min_height=300)
    state: dict[str, Any] = {}

    def stop() -> None:
        if "cb" in state and not state.get("done"):
            state["cb"].stop()
            state["done"] = True

    def step() -> None:
        s = state
        if not _session_alive(doc):  # the browser went away: no more work, and nothing to send
            stop()
            return
        r = len(s["ref_vals"])
        if r >= s["n"]:
            stop()
        else:
            seed = pair_seed(s["root"], r)
            s["ref_vals"].append(float(run_replicate(s["p_ref"], seed).summary[s["metric"]]))
            s["pol_vals"].append(float(run_replicate(s["p_pol"], seed).summary[s["metric"]]))
            s["history"].append(running_result(s["ref_vals"], s["pol_vals"], s["ref"], s["pol"]))
        h = s["history"][-1]
        word = "done" if s.get("done") else "running"
        c_status.object = status_line(word, h, len(s["ref_vals"]), s["n"], s["ref"], s["pol"])
        c_plot.object = figure(s["history"], s["ref"], s["pol"], s["metric"])

    def on_compare(_: Any) -> None:
        stop()
        try:
            n, root = check_request(c_ref.value, c_pol.value, c_metric.value, c_n.value, _or0(c_seed.value))
            p_ref, p_pol = chosen(c_ref.value), chosen(c_pol.value)
        except (AcrError, ValueError) as e:
            c_status.object = f"error: {e}"
            return
        state.clear()
        state.update(p_ref=p_ref, p_pol=p_pol, ref=c_ref.value, pol=c_pol.value, n=n, root=root,
                     metric=c_metric.value, ref_vals=[], pol_vals=[], history=[], done=False)  # fmt: skip
        base_p = load_scenario(w_scenario.value)
        c_ran.object = describe_run(w_scenario.value, base_p, p_ref, c_ref.value, c_pol.value, c_metric.value, n, root)
        c_status.object = "running: 0 pairs"
        state["cb"] = pn.state.add_periodic_callback(step, period=30)

    c_run.on_click(on_compare)
    pn.state.on_session_destroyed(lambda _ctx: stop())
    compare_tab = pn.Row(
        pn.Column(c_ref, c_pol, c_metric, c_n, c_seed, c_run, width=340),
        pn.Column(c_status, c_ran, c_plot, sizing_mode="stretch_width"),
        sizing_mode="stretch_width",
    )
    return pn.Tabs(("Run one trial", trial_tab), ("Compare two policies", compare_tab), sizing_mode="stretch_width")


def _quiet_closed_sockets(loop: asyncio.AbstractEventLoop, context: dict[str, Any]) -> None:
    """Drop the error of a write to a websocket the browser has closed; pass on every other one.

    When a browser goes away while the page is being updated, Panel's pending writes fail with
    WebSocketClosedError in tasks nobody awaits, and asyncio printed each as "Task exception was
    never retrieved" with a traceback on the server. Nothing is wrong (Bokeh ends the session;
    the compare stops at its next step), so there is nothing to report.
    """
    from tornado.websocket import WebSocketClosedError

    if isinstance(context.get("exception"), WebSocketClosedError):
        return
    loop.default_exception_handler(context)


class ServerThread(threading.Thread):
    """The app's server on an event loop of its own, in a thread (for tests): ``stop()`` ends it."""

    def __init__(self, make: Callable[[], Any]) -> None:
        super().__init__(daemon=True, name="acr-des app")
        self._make = make
        self.ready = threading.Event()
        self.server: Any = None

    def run(self) -> None:
        """Build the server on a new event loop, start it and run the loop until ``stop``."""
        asyncio.set_event_loop(asyncio.new_event_loop())
        self.server = self._make()
        self.server.start()
        self.ready.set()
        self.server.io_loop.start()

    def stop(self) -> None:
        """Stop the server and its loop, and wait (at most 10 s) for the thread to end."""
        if self.server is not None:
            loop = self.server.io_loop
            loop.add_callback(lambda: (self.server.stop(), loop.stop()))
        self.join(10)


def serve(
    *,
    port: int = 5006,
    address: str = "127.0.0.1",
    allow_hosts: Sequence[str] = (),
    show: bool = True,
    threaded: bool = False,
) -> Any:
    """Serve the app on ``address:port`` (local only by default) until Ctrl-C, or in a thread if ``threaded``.

    Only requests whose Host names 127.0.0.1, localhost, ``address`` or one of ``allow_hosts``
    are answered (:mod:`acr_des.app.hosts`); the websocket's Origin must name one of them too.
    Returns the :class:`ServerThread` when ``threaded``, else Panel's server once it has stopped.
    """
    import panel as pn

    names = allowed_hosts(address, allow_hosts)

    def make() -> Any:
        server = pn.serve(
            {"/": build_app},
            port=port,
            address=address,
            websocket_origin=[f"{h}:{port}" for h in names],
            show=show,
            threaded=False,
            title="acr-des",
            start=False,
        )
        guard(server._tornado, names)  # Bokeh's Tornado application (Panel reads the same attribute)
        server.io_loop.asyncio_loop.set_exception_handler(_quiet_closed_sockets)
        return server

    if threaded:
        thread = ServerThread(make)
        thread.start()
        if not thread.ready.wait(60):
            raise RuntimeError("acr-des app: the server did not start within 60 s")
        return thread
    server = make()
    server.start()
    server.io_loop.start()
    return server
