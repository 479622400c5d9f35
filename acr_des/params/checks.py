"""Cross-field validation of ``Params``: ranges that depend on other fields, and where faults can be.

Each field's own range is checked from its metadata (:mod:`acr_des.params.fields`); here are
the rules between fields, run by ``Params.__post_init__`` after those: a cell no longer than a
robot, a tunnel of at least two robots and its face zone, room for two robots side by side,
faulty bodies that fit across the tunnel and lie in it, snapshot times within the run, the
bounds on products of fields (:mod:`acr_des.params.limits`), and bodies present at t = 0 that
can all stand where they are put. Each failure is a one-line ParamError.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from acr_des.core.geometry import EPS_CM, half_across
from acr_des.errors import ParamError
from acr_des.params.faults import Fault, PlacedFault, RobotFailure, StretchFailure
from acr_des.params.limits import check_limits
from acr_des.params.placement import check_initial_placements

if TYPE_CHECKING:
    from acr_des.params.params import Params


def check_combinations(p: Params) -> None:
    """Raise a one-line ParamError unless the fields of ``p`` (each already in its range) fit together."""
    if p.cell_cm > p.robot_length_cm:
        raise ParamError(f"cell_cm = {p.cell_cm:g} must not exceed robot_length_cm = {p.robot_length_cm:g}")
    if p.tunnel_length_cm < 2 * p.robot_length_cm:
        raise ParamError(
            f"tunnel_length_cm = {p.tunnel_length_cm:g} is shorter than two robots "
            f"(allowed >= {2 * p.robot_length_cm:g} cm)"
        )
    if p.maneuver_min_s > p.maneuver_max_s:
        raise ParamError(f"maneuver_min_s = {p.maneuver_min_s:g} exceeds maneuver_max_s = {p.maneuver_max_s:g}")
    if p.face_zone_cm > p.tunnel_length_cm:
        raise ParamError(f"face_zone_cm = {p.face_zone_cm:g} exceeds tunnel_length_cm = {p.tunnel_length_cm:g}")
    for length in p.tunnel_lengths_cm:
        if length < 2 * p.robot_length_cm or length < p.face_zone_cm:
            raise ParamError(
                f"tunnels: a length of {length:g} cm is too short "
                f"(allowed >= {max(2 * p.robot_length_cm, p.face_zone_cm):g} cm: two robots, the face zone)"
            )
    if p.tunnel_width_cm < 2 * p.robot_width_cm:
        raise ParamError(
            f"tunnel_width_cm = {p.tunnel_width_cm:g} must hold two robots side by side "
            f"(allowed >= 2 * robot_width_cm = {2 * p.robot_width_cm:g} cm)"
        )
    for f in p.faults:
        if not isinstance(f, Fault):
            raise ParamError(f"faults: {f!r} is not a Fault")
        # the body's span across the tunnel, as FaultyRobot.fits has it
        across = 2.0 * half_across(p.robot_length_cm, p.robot_width_cm, f.theta_deg or 0.0)
        if across > p.tunnel_width_cm + EPS_CM:
            raise ParamError(
                f"faults.theta_deg = {f.theta_deg:g}: the body would need {across:.1f} cm across a tunnel "
                f"of tunnel_width_cm = {p.tunnel_width_cm:g} (allowed: angles at which it fits)"
            )
        if isinstance(f, RobotFailure):  # a named robot fails in whichever tunnel it is in
            if f.robot >= p.n_robots:
                raise ParamError(f"faults.robot = {f.robot} is not an active robot: allowed 0 to {p.n_robots - 1}")
            continue
        assert isinstance(f, (PlacedFault, StretchFailure))
        if f.tunnel >= p.n_tunnels:
            raise ParamError(f"faults.tunnel = {f.tunnel} is not a tunnel: allowed 0 to {p.n_tunnels - 1}")
        length = p.tunnel_lengths_cm[f.tunnel]
        if isinstance(f, PlacedFault) and not 0.0 < f.x_cm < length:
            raise ParamError(f"faults.x_cm = {f.x_cm!r} is outside the tunnel: allowed (0, {length:g}) cm")
        if isinstance(f, StretchFailure) and (f.x_range_cm[1] <= 0.0 or f.x_range_cm[0] >= length):
            raise ParamError(
                f"faults.x_range_cm = {list(f.x_range_cm)} misses the tunnel: allowed within (0, {length:g}) cm"
            )
    if any(not 0 <= t <= p.duration_s for t in p.map_snapshots_s):
        raise ParamError(
            f"map_snapshots_s = {list(p.map_snapshots_s)}: times must lie in [0, duration_s = {p.duration_s:g}] s"
        )
    check_limits(p)  # progress and memory bounds on products of fields (acr_des.params.limits)
    check_initial_placements(p)  # bodies present at t = 0 must fit where they are put
