"""Robots that join during the run: the ``[[arrivals]]`` schedule (``Params.arrivals``).

The design is a schedule, not a rule: a list of ``{at_s, robots}`` tables, each bringing
``robots`` more active robots into the site at ``at_s`` seconds. A schedule says exactly what
happens, hashes and prints as what it is, and a design file can grid over several of them; a
rule ("one more every k s up to N") is one call of :func:`every` away, which writes it out as
a schedule. The robots there from t = 0 are ``n_robots``; joining robots take the ids after
them, in the order of the schedule.

Pure data with its own checks; the checks against other fields (before ``duration_s``, the
number of robots in all) are :func:`check_arrivals`, run with the other rules between fields.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from acr_des.errors import ParamError, brief
from acr_des.params.fields import _is_number, _reject_unknown

if TYPE_CHECKING:
    from acr_des.params.params import Params

ARRIVAL_KEYS = ("at_s", "robots")
MAX_ROBOTS = 100_000  # n_robots' upper bound: robots from t = 0 and robots that join, in all
# entries closer than this are one arrival written twice (say robots = n instead): at 1e-20 s
# apart two times are one float, and a hop takes about 0.4 s
MIN_GAP_S = 1e-3


@dataclass(frozen=True)
class Arrival:
    """``robots`` active robots join at ``at_s`` (s): at home, P_e = entrance_initial, an empty map."""

    at_s: float
    robots: int = 1

    def __post_init__(self) -> None:
        """Check each field alone (at_s a finite time > 0, robots an integer >= 1); a one-line ParamError."""
        if not _is_number(self.at_s) or not 0 < self.at_s < math.inf:
            raise ParamError(
                f"arrivals.at_s = {brief(self.at_s)} must be a time in (0, duration_s) s "
                "(the robots there from t = 0 are n_robots)"
            )
        object.__setattr__(self, "at_s", float(self.at_s))
        r = self.robots
        if isinstance(r, bool) or not isinstance(r, int) or not 1 <= r <= MAX_ROBOTS:
            raise ParamError(f"arrivals.robots = {brief(r)} must be an integer in [1, {MAX_ROBOTS}]")

    def to_dict(self) -> dict[str, Any]:
        """Return the arrival as an ``[[arrivals]]`` TOML table."""
        return {"at_s": self.at_s, "robots": self.robots}


def to_arrivals(v: Any) -> tuple[Arrival, ...]:
    """Return ``v`` (a list of Arrival or ``{at_s, robots}`` tables) as a tuple of Arrival; a one-line ParamError."""
    if not isinstance(v, (list, tuple)):
        raise ParamError(f"arrivals = {brief(v)} must be a list of tables, e.g. [{{at_s = 300, robots = 2}}]")
    out = []
    for a in v:
        if isinstance(a, Arrival):
            out.append(a)
            continue
        if not isinstance(a, Mapping):
            raise ParamError(f"arrivals: {brief(a)} is not a table {{at_s = ..., robots = ...}}")
        _reject_unknown(a, ARRIVAL_KEYS, "arrivals.")
        if "at_s" not in a:
            raise ParamError(f"arrivals: {brief(dict(a))} has no at_s (the time the robots join, s)")
        out.append(Arrival(**a))
    return tuple(out)


def check_arrivals(p: Params) -> None:
    """Raise a one-line ParamError unless the schedule fits the run: in time order, before the end, room for all."""
    prev = 0.0
    for a in p.arrivals:
        if a.at_s >= p.duration_s:
            raise ParamError(
                f"arrivals.at_s = {a.at_s:g} is at or after the end: allowed (0, duration_s = {p.duration_s:g}) s"
            )
        if a.at_s < prev + MIN_GAP_S:
            before = "t = 0" if prev == 0.0 else f"the arrival at {prev!r} s"
            raise ParamError(
                f"arrivals.at_s = {a.at_s!r} is less than {MIN_GAP_S:g} s after {before}: allowed times in "
                f"increasing order at least {MIN_GAP_S:g} s apart (several robots at one time: robots = n)"
            )
        prev = a.at_s
    total = p.total_robots
    if total > MAX_ROBOTS:
        raise ParamError(
            f"arrivals: n_robots = {p.n_robots} plus {total - p.n_robots} joining robots = {total} "
            f"exceeds {MAX_ROBOTS} robots in all"
        )


def joined_at(n_robots: int, arrivals: tuple[Arrival, ...]) -> list[float]:
    """Return each robot's joining time by id: 0.0 for the ``n_robots`` from t = 0, then the schedule's."""
    out = [0.0] * n_robots
    for a in arrivals:
        out += [a.at_s] * a.robots
    return out


def every(every_s: float, count: int, first_s: float | None = None) -> list[dict[str, Any]]:
    """Return the rule "one more robot every ``every_s`` s, ``count`` times" as a schedule.

    The first joins at ``first_s`` (default ``every_s``); Params checks the result like any schedule.
    """
    start = every_s if first_s is None else first_s
    return [{"at_s": start + k * every_s, "robots": 1} for k in range(count)]
