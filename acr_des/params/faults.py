"""Fault specs: the faulty robots of a scenario (``[[faults]]`` tables, ``Params.faults``).

Pure data with field checks; where a body can stand in a tunnel is checked with the other
fields of ``Params`` (:mod:`acr_des.params.checks`), the mechanics live in the core.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from acr_des.errors import ParamError
from acr_des.params.fields import _is_number, _reject_unknown


def body_across_cm(length_cm: float, width_cm: float, theta_deg: float) -> float:
    """Width a length x width rectangle at angle theta (0 = along the axis) takes across the tunnel."""
    t = math.radians(theta_deg)
    return length_cm * abs(math.sin(t)) + width_cm * abs(math.cos(t))


@dataclass(frozen=True)
class Fault:
    """One faulty (stopped, powered-off) robot.

    Three kinds, one mechanism:

    - ``Fault(x_cm=150.0, theta_deg=90.0)``: present from t = 0, centre at ``x_cm``.
    - ``Fault(robot=0, at_s=600.0)``: active robot 0 fails at the first moment at or after
      ``at_s`` when it is wholly inside the tunnel.
    - ``Fault(at_s=600.0, x_range_cm=(100.0, 200.0))``: the first active robot to hop with its
      centre in [lo, hi) at or after ``at_s`` fails there (a failure at a chosen place; give
      several for several failures).

    ``tunnel`` (default 0) is the tunnel of a site of several (``Params.tunnels``) where a body
    present from t = 0 lies, or where a stretch ``x_range_cm`` is watched; a named robot
    (``robot=``) fails in whichever tunnel it is in.

    A robot that fails stops where it is, in its lane, parallel (``theta_deg=None``) or at
    ``theta_deg`` (a failure mid-turn). Angles are in [0, 90] degrees, 0 = parallel to the axis.
    """

    x_cm: float | None = None
    theta_deg: float | None = None
    robot: int | None = None
    at_s: float | None = None
    lane: int = 0
    x_range_cm: tuple[float, float] | None = None
    tunnel: int = 0

    def __post_init__(self) -> None:
        """Check the fault's kind and fields; raise a one-line ParamError naming the field."""
        kinds = (self.x_cm is not None) + (self.robot is not None) + (self.x_range_cm is not None)
        if kinds != 1:
            raise ParamError(
                "faults: give exactly one of x_cm (present from t = 0), robot and at_s (a named robot fails), "
                "or x_range_cm and at_s (the first robot in that stretch fails)"
            )
        if self.x_range_cm is not None:
            rng = self.x_range_cm
            if (
                not isinstance(rng, (list, tuple))
                or len(rng) != 2
                or not all(_is_number(v) and math.isfinite(v) for v in rng)
                or not rng[0] < rng[1]
            ):
                raise ParamError(f"faults.x_range_cm = {rng!r} must be [lo, hi] in cm with lo < hi")
            object.__setattr__(self, "x_range_cm", (float(rng[0]), float(rng[1])))
        if self.robot is not None or self.x_range_cm is not None:
            if not _is_number(self.at_s) or not 0 <= self.at_s < math.inf:  # type: ignore[operator]
                raise ParamError(f"faults.at_s = {self.at_s!r} must be a time >= 0 s for a mid-run failure")
        if self.robot is not None:
            if isinstance(self.robot, bool) or not isinstance(self.robot, int) or self.robot < 0:
                raise ParamError(f"faults.robot = {self.robot!r} must be an active robot's index (an integer >= 0)")
        elif self.x_cm is not None and (not _is_number(self.x_cm) or not math.isfinite(self.x_cm)):
            raise ParamError(f"faults.x_cm = {self.x_cm!r} must be a number in (0, tunnel_length_cm) cm")
        if self.theta_deg is not None and (not _is_number(self.theta_deg) or not 0.0 <= self.theta_deg <= 90.0):
            raise ParamError(f"faults.theta_deg = {self.theta_deg!r} is out of range: allowed [0, 90] deg or none")
        if isinstance(self.tunnel, bool) or not isinstance(self.tunnel, int) or self.tunnel < 0:
            raise ParamError(f"faults.tunnel = {self.tunnel!r} must be a tunnel's index (an integer >= 0)")
        if isinstance(self.lane, bool) or self.lane not in (0, 1):
            raise ParamError(f"faults.lane = {self.lane!r} must be 0 or 1 (the lane a near-parallel body blocks)")

    @property
    def present_at_start(self) -> bool:
        """True for a body present from t = 0 (given by ``x_cm``), False for a mid-run failure."""
        return self.x_cm is not None

    def to_dict(self) -> dict[str, Any]:
        """Return the fault as a TOML table: unset fields and the default ``tunnel = 0`` left out."""
        d = {k: v for k, v in dataclasses.asdict(self).items() if v is not None}
        if d.get("tunnel") == 0:  # the default: left out, so one-tunnel scenarios read as before
            del d["tunnel"]
        if "x_range_cm" in d:
            d["x_range_cm"] = list(d["x_range_cm"])
        return d


def _to_fault(f: Any) -> Fault:
    if isinstance(f, Fault):
        return f
    if isinstance(f, Mapping):
        _reject_unknown(f, {x.name for x in fields(Fault)}, "faults.")
        return Fault(**f)
    raise ParamError(f"faults: {f!r} is neither a Fault nor a table")
