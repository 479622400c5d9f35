"""Bounds that keep every accepted replicate finite: simulated time advances, memory is bounded.

The field ranges in :mod:`acr_des.params` check each value alone. Here are the checks on
products, made before anything is allocated or scheduled:

- progress: each robot's shortest recurring step (a hop, a push attempt, a rest, a maneuver,
  a dig) is bounded below, and ``duration_s * robots / shortest step`` (an upper bound on
  the events one replicate can schedule) must stay under ``MAX_STEPS``;
- memory: lattice cells, map bins, map snapshot rows and trajectory samples are bounded.

Each failure is a one-line ParamError naming the fields and the limit.
"""

from __future__ import annotations

import math
from typing import Any

from acr_des.errors import ParamError
from acr_des.params.faults import PlacedFault

MAX_STEPS = 1e9  # about half an hour of simulation at a million events a second
MAX_CELLS = 2_000_000  # lattice cells per lane (two lists of this many entries)
MAX_SITE_CELLS = 50_000_000  # lattice cells per lane over all tunnels of a site
MAX_BINS = 2_000_000  # contact-map bins per robot
MAX_WINDOW_BINS = 10_000  # bins one R_c evaluation sums over
MAX_TABLE_ROWS = 20_000_000  # trajectory samples, map snapshot rows
MAX_NOISE_RATIO = 1000.0  # position noise at most this many tunnel lengths


def _steps(p: Any) -> list[tuple[str, float]]:
    """Return (description, seconds) of every step a robot can repeat without bound."""
    fp = p.fault_physics
    hop = p.cell_cm / p.speed_cm_s * (1.0 - p.hop_jitter)
    out = [
        ("the shortest hop cell_cm / speed_cm_s * (1 - hop_jitter)", hop),
        ("fault_physics.push_s", fp.push_s),
        ("rest_s", p.rest_s),
        ("the mean maneuver (maneuver_min_s + maneuver_max_s) / 2", (p.maneuver_min_s + p.maneuver_max_s) / 2),
        ("dig_mean_s", p.dig_mean_s),
        # a robot that reverses on the tunnel's first cell turns at home and starts again: a trip of
        # only turn_s (with turn_s = 0, simulated time stood still)
        ("turn_s", p.turn_s),
    ]
    if p.room_poll_s is not None:  # a robot waiting for room looks again this often (1e-300: never advancing)
        out.append(("room_poll_s", p.room_poll_s))
    if fp.push_law == "force" and fp.push_timing == "stalls":
        # a push's stalls are drawn one by one, as often as the load needs: the mean driving time
        # between two, tau (1 - rho) / rho, bounds the draws as a step bounds the events
        hold = fp.body_resistance if fp.robot_hold is None else fp.robot_hold
        for name, rho in (("fault_physics.body_resistance", fp.body_resistance), ("fault_physics.robot_hold", hold)):
            if 0.0 < rho < 1.0:
                out.append(
                    (
                        f"the mean time between stalls push_stall_s * (1 - rho) / rho ({name})",
                        fp.push_stall_s * (1.0 - rho) / rho,
                    )
                )
    return out


def check_limits(p: Any) -> None:
    """Raise ParamError unless one replicate of ``p`` is bounded in events and memory."""
    for f in p.faults:
        if isinstance(f, PlacedFault) and type(f.lane) is not int:
            raise ParamError(f"faults.lane = {f.lane!r} must be the integer 0 or 1")
    longest = max(p.tunnel_lengths_cm)  # a site of several tunnels: each is its own lattice
    cells = longest / p.cell_cm
    if cells > MAX_CELLS:
        raise ParamError(
            f"tunnel_length_cm / cell_cm = {cells:.3g} cells exceeds {MAX_CELLS:,} "
            "(shorten the tunnel or use larger cells)"
        )
    site_cells = sum(p.tunnel_lengths_cm) / p.cell_cm
    if site_cells > MAX_SITE_CELLS:
        raise ParamError(
            f"tunnels: {site_cells:.3g} lattice cells in all exceeds {MAX_SITE_CELLS:,} "
            "(fewer or shorter tunnels, or larger cells)"
        )
    cm = p.contact_map
    bins = longest / cm.bin_cm
    if bins > MAX_BINS:
        raise ParamError(
            f"contact_map.bin_cm = {cm.bin_cm:g} gives {bins:.3g} map bins, more than {MAX_BINS:,} "
            f"(allowed >= {longest / MAX_BINS:.3g} cm for this tunnel)"
        )
    window = p.robot_length_cm / cm.bin_cm
    if window > MAX_WINDOW_BINS:
        raise ParamError(
            f"contact_map.bin_cm = {cm.bin_cm:g} makes R_c sum {window:.3g} bins per contact, more than "
            f"{MAX_WINDOW_BINS:,} (allowed >= {p.robot_length_cm / MAX_WINDOW_BINS:.3g} cm)"
        )
    snapshot_rows = len(p.map_snapshots_s) * p.total_robots * math.ceil(bins)
    if snapshot_rows > MAX_TABLE_ROWS:
        raise ParamError(
            f"map_snapshots_s: {len(p.map_snapshots_s)} snapshots x {p.total_robots} robots x {math.ceil(bins)} bins "
            f"= {snapshot_rows:.3g} rows exceeds {MAX_TABLE_ROWS:,}"
        )
    if p.trajectory_dt_s is not None:
        samples = (p.duration_s / p.trajectory_dt_s + 1) * p.total_robots
        if samples > MAX_TABLE_ROWS:
            raise ParamError(
                f"trajectory_dt_s = {p.trajectory_dt_s:g} gives {samples:.3g} samples over duration_s x n_robots, "
                f"more than {MAX_TABLE_ROWS:,} (allowed >= {p.duration_s * p.total_robots / MAX_TABLE_ROWS:.3g} s)"
            )
    noise = p.sensing.position_noise_cm
    if noise > MAX_NOISE_RATIO * p.tunnel_length_cm:
        raise ParamError(
            f"sensing.position_noise_cm = {noise:g} exceeds {MAX_NOISE_RATIO:g} tunnel lengths "
            f"(allowed <= {MAX_NOISE_RATIO * p.tunnel_length_cm:g} cm)"
        )
    for what, step in _steps(p):
        events = p.duration_s * p.total_robots / step if step > 0 else math.inf
        if events > MAX_STEPS:
            raise ParamError(
                f"{what} = {step:.3g} s is too short for duration_s = {p.duration_s:g} s with {p.total_robots} robots: "
                f"up to {events:.3g} events, more than {MAX_STEPS:.0e}; simulated time would barely advance "
                f"(allowed >= {p.duration_s * p.total_robots / MAX_STEPS:.3g} s, or a shorter duration_s)"
            )
