"""Fault specs: the faulty robots of a scenario (``[[faults]]`` tables, ``Params.faults``).

Pure data with field checks; where a body can stand in a tunnel is checked with the other
fields of ``Params`` (:mod:`acr_des.params.checks`), the mechanics live in the core.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from acr_des.errors import ParamError, brief
from acr_des.params.fields import _is_number, _reject_unknown

# the keywords of Fault(...), in the order of its positional arguments (the one type of before)
FAULT_KEYS = ("x_cm", "theta_deg", "robot", "at_s", "lane", "x_range_cm", "tunnel")
_NEED_ONE = (
    "faults: give exactly one of x_cm (present from t = 0), robot and at_s (a named robot fails), "
    "or x_range_cm and at_s (the first robot in that stretch fails)"
)


class _MakeFault(type):
    """Metaclass of :class:`Fault`: calling ``Fault(...)`` builds the one of its three kinds the keywords name."""

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        if cls is Fault:
            return make_fault(*args, **kwargs)
        return super().__call__(*args, **kwargs)


class Fault(metaclass=_MakeFault):
    """One faulty (stopped, powered-off) robot: the base of three small frozen types.

    ``Fault(...)`` is the public constructor; its keywords say which kind it returns:

    - ``Fault(x_cm=150.0, theta_deg=90.0)``: a :class:`PlacedFault`, present from t = 0, centre
      at ``x_cm``, against the wall of ``lane`` (0 or 1) of ``tunnel``.
    - ``Fault(robot=0, at_s=600.0)``: a :class:`RobotFailure`; active robot 0 fails at the first
      moment at or after ``at_s`` when it is wholly inside the tunnel (whichever tunnel it is in).
    - ``Fault(at_s=600.0, x_range_cm=(100.0, 200.0))``: a :class:`StretchFailure`; the first
      active robot to hop with its centre in [lo, hi) of ``tunnel`` at or after ``at_s`` fails
      there (a failure at a chosen place; give several for several failures).

    ``tunnel`` (default 0) is the tunnel of a site of several (``Params.tunnels``). A robot that
    fails stops where it is, in its lane, parallel (``theta_deg=None``) or at ``theta_deg`` (a
    failure mid-turn). Angles are in [0, 90] degrees, 0 = parallel to the axis. Each kind takes
    only its own keywords: ``at_s`` for a placed body, or ``lane = 1`` or another ``tunnel`` for
    a named robot, is a one-line ParamError (those values used to be kept and ignored).
    """

    __slots__ = ()
    present_at_start: ClassVar[bool] = False  # True for a body present from t = 0 (given by x_cm)
    theta_deg: float | None

    if TYPE_CHECKING:  # the signature of Fault(...) for type checkers; _MakeFault.__call__ does the work

        def __init__(
            self,
            x_cm: float | None = None,
            theta_deg: float | None = None,
            robot: int | None = None,
            at_s: float | None = None,
            lane: int = 0,
            x_range_cm: tuple[float, float] | list[float] | None = None,
            tunnel: int = 0,
        ) -> None: ...

    def to_dict(self) -> dict[str, Any]:
        """Return the fault as a ``[[faults]]`` TOML table, as ``Fault(**table)`` reads it back.

        Unset fields and the default ``tunnel = 0`` are left out; the keys and their order are
        those of the one type of before (a mid-run failure keeps ``lane = 0``), so a scenario's
        parameter hash is what it was.
        """
        d: dict[str, Any] = {}
        for key in FAULT_KEYS:
            v = getattr(self, key, 0 if key == "lane" else None)
            if v is None or (key == "tunnel" and v == 0):
                continue
            d[key] = list(v) if isinstance(v, tuple) else v  # x_range_cm as a TOML array
        return d


@dataclass(frozen=True)
class PlacedFault(Fault):
    """A faulty body present from t = 0: centre at ``x_cm`` of ``tunnel``, against the wall of ``lane``."""

    x_cm: float
    theta_deg: float | None = None
    lane: int = 0
    tunnel: int = 0
    present_at_start: ClassVar[bool] = True

    def __post_init__(self) -> None:
        """Check the fields; raise a one-line ParamError naming the field."""
        if not _is_number(self.x_cm) or not math.isfinite(self.x_cm):
            raise ParamError(f"faults.x_cm = {brief(self.x_cm)} must be a number in (0, tunnel_length_cm) cm")
        _check_theta(self.theta_deg)
        _check_tunnel(self.tunnel)
        _check_lane(self.lane)


@dataclass(frozen=True)
class RobotFailure(Fault):
    """Active robot ``robot`` fails at the first moment at or after ``at_s`` when it is wholly in a tunnel."""

    robot: int
    at_s: float
    theta_deg: float | None = None

    def __post_init__(self) -> None:
        """Check the fields; raise a one-line ParamError naming the field."""
        _check_at(self.at_s)
        if isinstance(self.robot, bool) or not isinstance(self.robot, int) or self.robot < 0:
            raise ParamError(f"faults.robot = {brief(self.robot)} must be an active robot's index (an integer >= 0)")
        _check_theta(self.theta_deg)


@dataclass(frozen=True)
class StretchFailure(Fault):
    """The first active robot to hop with its centre in [lo, hi) of ``tunnel`` at or after ``at_s`` fails there."""

    at_s: float
    x_range_cm: tuple[float, float]
    theta_deg: float | None = None
    tunnel: int = 0

    def __post_init__(self) -> None:
        """Check the fields (``x_range_cm`` stored as a tuple of floats); raise a one-line ParamError."""
        rng = self.x_range_cm
        if (
            not isinstance(rng, (list, tuple))
            or len(rng) != 2
            or not all(_is_number(v) and math.isfinite(v) for v in rng)
            or not rng[0] < rng[1]
        ):
            raise ParamError(f"faults.x_range_cm = {brief(rng)} must be [lo, hi] in cm with lo < hi")
        object.__setattr__(self, "x_range_cm", (float(rng[0]), float(rng[1])))
        _check_at(self.at_s)
        _check_theta(self.theta_deg)
        _check_tunnel(self.tunnel)


def make_fault(*args: Any, **kwargs: Any) -> PlacedFault | RobotFailure | StretchFailure:
    """Return the fault the keywords describe (what ``Fault(...)`` calls); a one-line ParamError if none.

    Positional arguments are read in the order of :data:`FAULT_KEYS`. The checks run in the
    order of the one type of before (kind, range, time, robot or place, angle, tunnel, lane),
    so a bad fault gets the message it got then; a keyword its kind does not take comes last.
    """
    if len(args) > len(FAULT_KEYS):
        raise ParamError(f"faults: Fault takes at most {len(FAULT_KEYS)} positional arguments: {', '.join(FAULT_KEYS)}")
    for key, v in zip(FAULT_KEYS, args, strict=False):
        if key in kwargs:
            raise ParamError(f"faults.{key} is given twice (positionally and by name)")
        kwargs[key] = v
    _reject_unknown(kwargs, FAULT_KEYS, "faults.")
    k: dict[str, Any] = {**dict.fromkeys(FAULT_KEYS), "lane": 0, "tunnel": 0, **kwargs}
    if (k["x_cm"] is not None) + (k["robot"] is not None) + (k["x_range_cm"] is not None) != 1:
        raise ParamError(_NEED_ONE)
    if k["x_cm"] is not None:
        placed = PlacedFault(k["x_cm"], k["theta_deg"], k["lane"], k["tunnel"])
        if k["at_s"] is not None:
            raise ParamError(
                f"faults.at_s = {brief(k['at_s'])}: a body present from t = 0 (x_cm) takes no time "
                "(a mid-run failure is robot and at_s, or x_range_cm and at_s)"
            )
        return placed
    failure: RobotFailure | StretchFailure
    if k["robot"] is not None:
        failure = RobotFailure(k["robot"], k["at_s"], k["theta_deg"])
        _check_tunnel(k["tunnel"])
    else:
        failure = StretchFailure(k["at_s"], k["x_range_cm"], k["theta_deg"], k["tunnel"])
    _check_lane(k["lane"])
    if isinstance(failure, RobotFailure) and k["tunnel"] != 0:
        raise ParamError(
            f"faults.tunnel = {k['tunnel']!r}: a named robot fails in whichever tunnel it is in "
            "(tunnel is for x_cm or x_range_cm)"
        )
    if k["lane"] != 0:
        raise ParamError(
            f"faults.lane = {k['lane']!r}: a robot that fails stays in the lane it is in "
            "(lane is for a body present from t = 0, given by x_cm)"
        )
    return failure


def _check_at(at_s: Any) -> None:
    if not _is_number(at_s) or not 0 <= at_s < math.inf:
        raise ParamError(f"faults.at_s = {brief(at_s)} must be a time >= 0 s for a mid-run failure")


def _check_theta(theta_deg: Any) -> None:
    if theta_deg is not None and (not _is_number(theta_deg) or not 0.0 <= theta_deg <= 90.0):
        raise ParamError(f"faults.theta_deg = {brief(theta_deg)} is out of range: allowed [0, 90] deg or none")


def _check_tunnel(tunnel: Any) -> None:
    if isinstance(tunnel, bool) or not isinstance(tunnel, int) or tunnel < 0:
        raise ParamError(f"faults.tunnel = {brief(tunnel)} must be a tunnel's index (an integer >= 0)")


def _check_lane(lane: Any) -> None:
    if not _is_number(lane) or lane not in (0, 1):
        raise ParamError(f"faults.lane = {brief(lane)} must be 0 or 1 (the lane a near-parallel body blocks)")


def _to_fault(f: Any) -> Fault:
    """Return ``f`` as a fault: a Fault as it is, a ``[[faults]]`` table through ``Fault(**table)``."""
    if isinstance(f, Fault):
        return f
    if isinstance(f, Mapping):
        return make_fault(**_string_keys(f))
    raise ParamError(f"faults: {brief(f)} is neither a Fault nor a table")


def _string_keys(table: Mapping[Any, Any]) -> dict[str, Any]:
    """``table`` as a dict, after checking that its keys are names (strings)."""
    for key in table:
        if not isinstance(key, str):
            keys = ", ".join(FAULT_KEYS)
            raise ParamError(f"faults: {brief(key)} is not a parameter name (a fault's keys are {keys})")
    return dict(table)
