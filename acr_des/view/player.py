"""The trial as data for the browser player: change points, contacts, body poses and map snapshots.

:func:`player_data` packs one replicate into a small JSON-ready dict (columns as lists,
times in ms-rounded seconds, R_c as integers in thousandths, a map snapshot kept only when
it differs from the one before); :func:`player_page` wraps it with the hand-written canvas
renderer (``player.js``) and its page (``player.html``) into one self-contained HTML
document: no network, no external file. The renderer draws from the same tables as
:mod:`acr_des.view.frames` (the same home slots, entrance queue and lane interpolation).

Each contact carries the interval of the response it started, read from the robot's own
timeline: the next ``pushing`` (ACR) or ``turning`` (reversal) stretch that begins before
the robot's next contact. The player writes "pushing now" only inside that stretch, where
the robot is drawn in the pushing colour, so the event text and the colours agree.
"""

from __future__ import annotations

import html
import json
import re
from importlib import resources
from typing import Any

import numpy as np
import pandas as pd

from acr_des.core.site import stepped
from acr_des.view.colors import FAULT_COLOR, SENSED_COLORS, STATE_COLORS
from acr_des.view.frames import HOME_STATES, Geometry, default_robot, timeline_of

# the state a response puts the robot in, and how the player names it
RESPONSE_STATE = {"acr": "pushing", "reversal": "turning"}
HOLD_WALL_S = 0.6  # every contact and push stays on screen at least this long in playback (s)


def _r(a: Any, nd: int) -> list[Any]:
    out = np.round(np.asarray(a, dtype=float), nd)
    return [int(v) if nd == 0 else float(v) for v in out]


def _codes(values: Any, names: list[str]) -> list[int]:
    index = {n: i for i, n in enumerate(names)}
    out = []
    for v in values:
        s = str(v)
        if s not in index:
            index[s] = len(names)
            names.append(s)
        out.append(index[s])
    return out


def _intervals(g: pd.DataFrame, state: str) -> list[tuple[float, float]]:
    """Return the (start, end) of each stretch of ``state`` in one robot's timeline rows (end: the next other state)."""
    t = g.time_s.to_numpy(float)
    s = (g.state.to_numpy(object) == state).astype(int)
    out = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], s, [0]])))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        out.append((float(t[a]), float(t[b]) if b < len(t) else float("inf")))
    return out


def _response_spans(
    timeline: pd.DataFrame, contacts: pd.DataFrame, duration_s: float
) -> tuple[list[float], list[float]]:
    """For each contact (in order), the start and end of the response it started; (t, t) when none shows."""
    starts = contacts.time_s.to_numpy(float).copy()
    ends = starts.copy()
    by_robot = {int(r): g for r, g in timeline.groupby("robot", sort=False)}
    for rid, cg in contacts.groupby("robot", sort=False):
        g = by_robot.get(int(rid))
        if g is None:
            continue
        spans = {st: _intervals(g, st) for st in set(RESPONSE_STATE.values())}
        times = cg.time_s.to_numpy(float)
        used: dict[str, int] = {st: 0 for st in spans}
        for k, (i, row) in enumerate(cg.iterrows()):
            state = RESPONSE_STATE.get(str(row.response))
            if state is None:
                continue
            nxt = times[k + 1] if k + 1 < len(times) else float("inf")
            lst, j = spans[state], used[state]
            while j < len(lst) and lst[j][0] < times[k] - 1e-9:
                j += 1
            if j < len(lst) and lst[j][0] <= nxt + 1e-9:
                a, b = lst[j]
                pos = contacts.index.get_loc(i)
                starts[pos], ends[pos] = a, min(b, duration_s)
                used[state] = j + 1
            else:
                used[state] = j
    return [float(v) for v in starts], [float(v) for v in ends]


def trips_of(timeline: pd.DataFrame, deposits: pd.DataFrame, initial: float, step: float) -> dict[str, Any]:
    """Each robot's trips read from its timeline, for the player's inspector: when they began and ended, and P_e.

    A trip begins where a robot leaves home and ends where it is back at home (success if it
    deposited pellets then); P_e moves by ``step`` after each ended trip (the engine's rule,
    :func:`acr_des.core.site.stepped`), so the page can show P_e at any time.
    ``{robot: {"begin": [t...], "end": [t...], "ok": [0|1...], "pe": [P_e after each end...]}}``.
    """
    dep = {int(r): set(np.round(g.time_s.to_numpy(float), 9)) for r, g in deposits.groupby("robot")}
    out: dict[str, Any] = {}
    for rid, g in timeline.groupby("robot", sort=True):
        home = g.state.isin(list(HOME_STATES)).to_numpy()
        was_home = np.concatenate([[True], home[:-1]])
        t = g.time_s.to_numpy(float)
        tunnel = ~home & (g.state != "faulty").to_numpy()
        begin = t[tunnel & was_home]
        ends = t[(g.state == "at_home").to_numpy() & ~was_home]
        ok = [int(round(e, 9) in dep.get(int(rid), ())) for e in ends]
        pe, v = [], initial
        for k in ok:
            v = stepped(v, step if k else -step)
            pe.append(round(v, 6))
        out[str(int(rid))] = {"begin": _r(begin, 3), "end": _r(ends, 3), "ok": ok, "pe": pe}
    return out


def _lane_at(timeline: pd.DataFrame, robot: np.ndarray, t: np.ndarray) -> list[float]:
    """Each contact's lane: its robot's lane at the contact time (0 when unknown)."""
    out = np.zeros(len(t))
    for rid, g in timeline.groupby("robot", sort=False):
        mask = robot == int(rid)
        if not mask.any():
            continue
        i = np.searchsorted(g.time_s.to_numpy(float), t[mask], side="right") - 1
        lanes = g.lane.to_numpy(float)
        out[mask] = np.where(i >= 0, lanes[np.clip(i, 0, None)], 0.0)
    return [float(v) for v in out]


def _maps(result: Any, tunnel: int | None) -> dict[str, Any] | None:
    maps = getattr(result, "maps", None)
    if not isinstance(maps, pd.DataFrame) or len(maps) == 0:
        return None
    if tunnel is not None and "tunnel" in maps.columns:
        maps = maps[maps.tunnel == tunnel]
    xs = np.unique(maps.x_cm.to_numpy(float))
    col = np.searchsorted(xs, maps.x_cm.to_numpy(float))
    rc = np.rint(1000 * maps.r_c.to_numpy(float)).astype(int)
    robots: dict[str, Any] = {}
    rid_all = maps.robot.to_numpy(int)
    t_all = maps.time_s.to_numpy(float)
    for rid in np.unique(rid_all):
        mine = rid_all == rid
        times, inv = np.unique(t_all[mine], return_inverse=True)
        grid = np.zeros((len(times), len(xs)), dtype=int)
        grid[inv, col[mine]] = rc[mine]
        # the map changes only at contacts and decay steps: keep a snapshot only when it differs
        keep = np.ones(len(times), dtype=bool)
        keep[1:] = np.any(grid[1:] != grid[:-1], axis=1)
        robots[str(int(rid))] = {"t": _r(times[keep], 3), "rc": grid[keep].tolist()}
    return {"x": [round(float(x), 2) for x in xs], "robots": robots}


def _joining(p: Any) -> str:
    """`` + 3 joining`` when robots join during the run (they appear in the frames from their arrival on)."""
    k = sum(a.robots for a in getattr(p, "arrivals", ()))
    return f" + {k} joining" if k else ""


def pellet_series(result: Any, label: str, color: str) -> dict[str, Any]:
    """One run's cumulative pellets as a series for the player's chart: times (s) and running totals."""
    dep = result.deposits.sort_values("time_s", kind="stable")
    return {
        "label": label,
        "color": color,
        "t": _r(dep.time_s, 3),
        "cum": [int(v) for v in np.cumsum(dep.pellets.to_numpy(int))],
    }


def baseline_series(reference: Any) -> dict[str, Any]:
    """Return the pellet series of the Baseline run of the same seed (``reference``), drawn dashed beside this run's."""
    from acr_des.plots.palette import policy_color

    return pellet_series(reference, "Baseline (same seed)", policy_color("baseline"))


def player_data(
    result: Any,
    *,
    robot: int | None = None,
    speed: float = 60.0,
    compare: list[dict[str, Any]] | None = None,
    tunnel: int | None = 0,
) -> dict[str, Any]:
    """Return the replicate ``result`` as the player's data (JSON-ready; see the module docstring).

    ``robot`` is whose R_c strip is shown first (default: the one that touched a faulty body
    most); ``speed`` the initial playback speed (simulated seconds per second); ``compare``
    more cumulative-pellet series (:func:`pellet_series`) drawn beside this run's; ``tunnel``
    the tunnel drawn (a network run has several; None draws every row as one tunnel).
    """
    from acr_des.plots.palette import policy_color, policy_label

    p = result.params
    geo = Geometry.of(p)
    tl, fallback = timeline_of(result)
    contacts = result.contacts.sort_values("time_s", kind="stable").reset_index(drop=True)
    faults = result.fault_track.sort_values("time_s", kind="stable").reset_index(drop=True)
    trips = trips_of(tl, result.deposits, float(p.entrance_initial), float(p.entrance_step))
    note = ""
    if tunnel is not None and "tunnel" in tl.columns and tl.tunnel.nunique() > 1:
        site = getattr(result, "tunnels", None)
        count = len(site) if isinstance(site, pd.DataFrame) else tl.tunnel.nunique()
        note = f"tunnel {tunnel} of {count} shown (home is shared)"
        # a robot in another tunnel is not drawn in this one (at home it is: home is shared)
        away = (tl.tunnel != tunnel) & ~tl.state.isin(list(HOME_STATES))
        tl = tl.assign(state=tl.state.where(~away, "elsewhere"))
        contacts = contacts[contacts.tunnel == tunnel].reset_index(drop=True)
        faults = faults[faults.tunnel == tunnel].reset_index(drop=True)
    duration = float(p.duration_s)
    states = [*STATE_COLORS, "faulty"]
    robots = {}
    for rid, g in tl.groupby("robot", sort=True):
        robots[str(int(rid))] = {
            "t": _r(g.time_s, 3),
            "x": _r(g.x_cm, 2),
            "lane": _r(g.lane, 0),
            "h": _r(g.heading, 0),
            "s": _codes(g.state, states),
        }
    kinds: list[str] = ["robot", "wall", "fault"]
    responses: list[str] = ["passive", "acr", "reversal"]
    starts, ends = _response_spans(tl, contacts, duration)
    cdata = {
        "t": _r(contacts.time_s, 3),
        "r": _r(contacts.robot, 0),
        "x": _r(contacts.x_cm, 2),
        "lane": _lane_at(tl, contacts.robot.to_numpy(int), contacts.time_s.to_numpy(float)),
        "sensed": _codes(contacts.sensed_type, kinds),
        "truth": _codes(contacts.true_type, kinds),
        "resp": _codes(contacts.response, responses),
        "rs": _r(starts, 3),
        "re": _r(ends, 3),
    }
    fdata = {}
    for k, g in faults.groupby("fault", sort=True):
        y = g.y_cm if "y_cm" in g.columns else pd.Series(np.nan, index=g.index)
        fallback_y = np.where(g.lanes.to_numpy(int) == 2, geo.width_cm / 2.0, geo.lane_y(0))
        fdata[str(int(k))] = {
            "t": _r(g.time_s, 3),
            "x": _r(g.x_cm, 2),
            "y": _r(np.where(y.isna(), fallback_y, y), 2),
            "th": _r(g.theta_deg, 1),
            "lanes": _r(g.lanes, 0),
        }
    if robot is None:
        robot = default_robot(result)
    series = [pellet_series(result, f"this run ({policy_label(p.policy)})", policy_color(p.policy))]
    return {
        "version": 1,
        "title": f"{p.policy}, {p.n_robots} robots{_joining(p)}, seed {result.seed}",
        "policy": str(p.policy),
        "duration": duration,
        "speed": float(speed),
        "hold_wall_s": HOLD_WALL_S,
        "fallback": bool(fallback),
        "note": note,
        "geo": {
            "L": geo.length_cm,
            "W": geo.width_cm,
            "rl": geo.robot_length_cm,
            "rw": geo.robot_width_cm,
            "face": geo.face_zone_cm,
            "home": geo.home_cm,
            "hx": geo.home_x_cm,
            "cell": float(getattr(p, "cell_cm", 4.0)),
            "hop_s": float(getattr(p, "cell_cm", 4.0)) / float(getattr(p, "speed_cm_s", 10.0)),
        },
        "states": states,
        "colors": {**STATE_COLORS, "faulty": FAULT_COLOR},
        "sensed_colors": {**SENSED_COLORS, "fault": FAULT_COLOR},
        "kinds": kinds,
        "responses": responses,
        "robots": robots,
        "contacts": cdata,
        "faults": fdata,
        "series": series + list(compare or []),
        "maps": _maps(result, tunnel),
        "trips": trips,
        "pe0": float(p.entrance_initial),
        "robot": int(robot),
    }


def _asset(name: str) -> str:
    return resources.files("acr_des.view").joinpath(name).read_text(encoding="utf-8")


# Inside <script>, "</script" ends the element and "<!--" can make the parser skip the real end
# tag; JSON's \u escapes keep every <, > and & of a label out of the markup and read back the same.
_SCRIPT_SAFE = str.maketrans({"<": "\\u003c", ">": "\\u003e", "&": "\\u0026"})


def data_json(data: dict[str, Any]) -> str:
    """Return ``data`` as compact JSON, safe inside a ``<script>`` element (no ``<``, ``>`` or ``&``)."""
    return json.dumps(data, separators=(",", ":"), allow_nan=False).translate(_SCRIPT_SAFE)


def player_page(data: dict[str, Any], *, title: str | None = None, caption: str = "") -> str:
    """Return the self-contained HTML page that plays ``data`` (from :func:`player_data`)."""
    title = title or f"acr-des trial: {data['title']}"
    parts = {
        "title": html.escape(title),
        "caption": html.escape(caption),
        "style": _asset("player.css"),
        "data": data_json(data),
        "script": _asset("player.js"),
    }
    # one pass: a label holding "{{script}}" is data, not a place for the script
    return re.sub(r"\{\{(title|caption|style|data|script)\}\}", lambda m: parts[m.group(1)], _asset("player.html"))


def player_div(data: dict[str, Any], *, height: int = 720) -> str:
    """Return the player as one ``<iframe srcdoc=...>`` element, for a notebook cell or an app page.

    An iframe keeps the player's element ids and script apart from the page around it, so
    several players can sit in one notebook.
    """
    doc = player_page(data)
    return (
        f'<iframe srcdoc="{html.escape(doc, quote=True)}" style="width:100%;height:{int(height)}px;border:0" '
        'sandbox="allow-scripts"></iframe>'
    )
