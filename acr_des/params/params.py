"""``Params``: everything one replicate needs, frozen and validated on construction.

Its fields are made with :mod:`acr_des.params.fields` (unit, range, meaning, source); the
groups are :mod:`acr_des.params.groups`, the policy's table :mod:`acr_des.params.policy_table`,
the faults :mod:`acr_des.params.faults`; the rules between fields are
:mod:`acr_des.params.checks`. Variants are made with :meth:`Params.with_overrides` (a new
object), never by mutation.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import Field, dataclass, fields
from typing import Any

from acr_des.errors import ParamError, ParamTypeError, brief
from acr_des.params.arrivals import Arrival, joined_at, to_arrivals
from acr_des.params.checks import check_combinations
from acr_des.params.faults import Fault, _to_fault
from acr_des.params.fields import _check_fields, _choice, _is_number, _opaque, _p, _reject_unknown, field_row
from acr_des.params.groups import GROUPS, ContactMapParams, FaultPhysicsParams, SensingParams, map_weights
from acr_des.params.policy_table import (
    DEFAULT_POLICY,
    _move_legacy_policy_keys,
    _override_policy,
    _reject_legacy_policy_key,
    resolve_policy,
)
from acr_des.policies import REGISTRY, PolicyConfig

CONTACT_TRIGGERS = ("robot_sensed", "any")
WAIT_CLOCKS = ("position", "state")  # what the going-home wait bound measures (docs/model.md)
PASSINGS = ("gaps", "squeeze", "compliant")  # how a robot gets past a body (docs/model.md)
TUNNEL_CHOICES = ("uniform", "learned")  # acr_des/core/site.py documents them


def _policy_doc() -> str:
    """Return the ``policy`` field's meaning: the registered names, and which of them no robot could run."""
    doc = "the contact-response policy; its parameters are policy.* (the [policy] table)"
    truth = [n for n, cls in REGISTRY.items() if cls.needs_truth]
    if truth:
        doc += f" ({', '.join(truth)}: reads the true contact type, an upper bound NOT implementable on a robot)"
    return doc


@dataclass(frozen=True)
class Params:
    """Everything one replicate needs. Build with :func:`load_scenario` or ``Params()``.

    Nested groups (``contact_map``, ``sensing``, ``fault_physics``) are addressed with dotted
    names in overrides: ``p.with_overrides({"contact_map.decay": 0.1})``. Every field's
    metadata names its ``source``: ``paper`` (the paper's number), ``calibrated`` (fitted by
    studies/calibrate.py, docs/calibration.md) or ``judgement`` (our estimate or choice).
    """

    policy: str = _choice(DEFAULT_POLICY, tuple(REGISTRY), _policy_doc(), source="paper")
    # the chosen policy's own parameters: the [policy] table's other keys, policy.<name> in
    # overrides (acr_des.policies: each policy's Config); Params(policy={"name": ..., ...}) works too
    policy_config: PolicyConfig = _opaque("the chosen policy's parameters", source="judgement", default=None)
    n_robots: int = _p(
        3,
        "",
        1,
        100_000,
        "active robots at the start (faults present at t = 0 come on top)",
        source="paper",
        unitless=True,
    )
    duration_s: float = _p(1800.0, "s", 0.0, None, "simulated time of one replicate", source="paper", open_lo=True)
    tunnel_length_cm: float = _p(
        300.0, "cm", 0.0, None, "tunnel length L, home at x = 0, face at x = L", source="paper", open_lo=True
    )
    tunnels: int | tuple[float, ...] = _opaque(
        "the site: a number of tunnels of tunnel_length_cm, or a list of their lengths (cm), sharing one home",
        source="judgement",
        allowed="a count in [1, 100000], or a list of lengths > 0 cm",
        unit="tunnels (count) or cm (lengths)",
        default=1,
    )
    tunnel_choice: str = _choice(
        "uniform",
        TUNNEL_CHOICES,
        "how a robot picks a tunnel per trip: uniform | learned (an entrance probability per tunnel, core/site.py)",
        source="judgement",
    )
    failure_rate_per_h: float = _p(
        0.0,
        "1/h",
        0.0,
        None,
        "breakdowns per hour of trip time: each active robot on a trip fails after an exponential time",
        source="judgement",
    )
    tunnel_width_cm: float = _p(
        40.0,
        "cm",
        0.0,
        None,
        "tunnel width: two robots side by side (the paper's two lanes)",
        source="judgement",
        open_lo=True,
    )
    cell_cm: float = _p(4.0, "cm", 0.0, None, "lattice cell size dx", source="judgement", open_lo=True)
    robot_length_cm: float = _p(32.0, "cm", 0.0, None, "robot body length", source="paper", open_lo=True)
    robot_width_cm: float = _p(
        20.0, "cm", 0.0, None, "robot body width (sets a turned body's footprint)", source="judgement", open_lo=True
    )
    speed_cm_s: float = _p(
        10.0, "cm/s", 0.0, None, "cruising speed v; one hop takes dx / v", source="judgement", open_lo=True
    )
    hop_jitter: float = _p(
        0.2, "", 0.0, 0.99, "relative half-width of the uniform jitter of a hop time", source="judgement", unitless=True
    )
    wall_contact_rate: float = _p(
        0.01, "1/cell", 0.0, 1.0, "wall contacts per cell travelled outside the face zone", source="judgement"
    )
    wall_contact_rate_face: float = _p(
        0.05, "1/cell", 0.0, 1.0, "wall contacts per cell travelled in the face zone", source="judgement"
    )
    face_zone_cm: float = _p(
        40.0, "cm", 0.0, None, "length of the face zone at the end of the tunnel", source="judgement"
    )
    face_capacity: int = _p(
        2, "", 1, 2, "robots that can dig at once (one per lane)", source="judgement", unitless=True
    )
    maneuver_min_s: float = _p(2.0, "s", 0.0, None, "shortest default maneuver after a contact", source="judgement")
    maneuver_max_s: float = _p(
        5.0, "s", 0.0, None, "longest default maneuver after a contact", source="judgement", open_lo=True
    )
    turn_s: float = _p(3.0, "s", 0.0, None, "time to turn around (reversal, or at the face)", source="judgement")
    dig_mean_s: float = _p(
        20.0, "s", 0.0, None, "mean of the exponential digging time", source="judgement", open_lo=True
    )
    dig_success_probability: float = _p(0.7, "", 0.0, 1.0, "probability that one dig grabs pellets", source="judgement")
    pellets_per_success: int = _p(
        1, "pellets", 0, 1000, "pellet clumps carried home after a successful dig", source="judgement"
    )
    give_up_s: float = _p(
        120.0, "s", 0.0, None, "T_g: give up a trip if the face is not reached in this time", source="judgement"
    )
    rest_s: float = _p(
        60.0, "s", 0.0, None, "T_r: time spent resting at home in conservative mode", source="judgement", open_lo=True
    )
    wait_limit_s: float | None = _p(
        120.0,
        "s",
        0.0,
        None,
        "bound on waiting: for turning room (then escape_reverse_out), and on standing still going home "
        "(then escape_backoff, or under passing = squeeze a certain squeeze); none: no bound (before issue 17)",
        source="judgement",
        optional=True,
    )
    wait_clock: str = _choice(
        "position",
        WAIT_CLOCKS,
        "what the going-home bound measures: position (time since the robot last changed cell or lane, "
        "whatever its state did) | state (time since its last change of state, so pushing resets it: "
        "the rule before issue 24)",
        source="judgement",
    )
    passing: str = _choice(
        "squeeze",
        PASSINGS,
        "how a robot gets past a body: gaps (only through a free lane, cell by cell; else it waits, nudges or "
        "pushes) | squeeze (a jump past a body that holds both lanes, squeeze_no_gap: the rule before issue 24) | "
        "compliant (the squeeze law's draw, then a pass at the robot's own speed, cell by cell, that the body "
        "feels as one contact: no jump)",
        source="judgement",
    )
    escape_reverse_out: bool = _p(
        True,
        "",
        None,
        None,
        "escape: a robot that waits wait_limit_s for turning room drives home in reverse, unturned",
        source="judgement",
    )
    escape_forward: bool = _p(
        True,
        "",
        None,
        None,
        "escape: a robot that must back up for turning room and finds the way back held moves forward "
        "instead (before issue 24: on exactly when wait_limit_s was set)",
        source="judgement",
    )
    escape_backoff: bool = _p(
        True,
        "",
        None,
        None,
        "escape: a robot going home that has stood still for wait_limit_s backs off toward the face, "
        "cell by cell at cruising speed, up to a body length, then tries again",
        source="judgement",
    )
    room_poll_s: float | None = _p(
        0.1,
        "s",
        0.0,
        None,
        "a robot waiting for turning or digging room looks again this often (a sensing step, a "
        "discretization); none: after a default maneuver (the rule before issue 24)",
        source="judgement",
        open_lo=True,
        optional=True,
    )
    entrance_initial: float = _p(1.0, "", 0.0, 1.0, "P_e(1), entrance probability of the first trip", source="paper")
    entrance_step: float = _p(
        0.1, "", 0.0, 1.0, "dr, change of P_e after a successful or failed trip", source="judgement"
    )
    reversal_probability: float = _p(
        0.36,
        "",
        0.0,
        1.0,
        "P_r, probability of giving up on a triggering contact while going to dig",
        source="paper",
    )
    contact_trigger: str = _choice(
        "robot_sensed",
        CONTACT_TRIGGERS,
        "contacts that can trigger reversal and pushing: robot_sensed (sensed as robot-robot) | any (Algorithm 2)",
        source="judgement",
    )
    faults: tuple[Fault, ...] = _opaque(
        "faulty robots (see Fault; the paper scenario: one, perpendicular at mid-tunnel)",
        source="judgement",
        default=(),
    )
    arrivals: tuple[Arrival, ...] = _opaque(
        "active robots that join during the run ([[arrivals]] at_s, robots): each starts at home with "
        "P_e = entrance_initial and an empty map; ids after the n_robots there from t = 0",
        source="judgement",
        allowed="a list of {at_s < duration_s, each >= 0.001 after the one before (the first after t = 0); "
        "robots: an integer >= 1}; at most 100000 robots in all",
        unit="s (at_s), robots (count)",
        default=(),
    )
    trajectory_dt_s: float | None = _p(
        None,
        "s",
        0.0,
        None,
        "output: sample robot positions this often (none: off)",
        source="judgement",
        open_lo=True,
    )
    map_snapshots_s: tuple[float, ...] = _opaque(
        "output: times at which to copy every map", source="judgement", default=()
    )
    record_timeline: bool = _p(
        False,
        "",
        None,
        None,
        "output: record the timeline table (one row per change of a robot)",
        source="judgement",
    )
    contact_map: ContactMapParams = _opaque("the contact map", source="paper", default_factory=ContactMapParams)
    sensing: SensingParams = _opaque("sensor noise", source="judgement", default_factory=SensingParams)
    fault_physics: FaultPhysicsParams = _opaque(
        "faulty-body physics", source="judgement", default_factory=FaultPhysicsParams
    )

    @property
    def map_weights(self) -> tuple[float, float]:
        """(w_r, w_w) the contact map uses: set values, else the sensor's accuracy."""
        return map_weights(self.contact_map, self.sensing)

    @property
    def n_tunnels(self) -> int:
        """The number of tunnels of the site (``tunnels`` as a count or a list of lengths)."""
        return self.tunnels if isinstance(self.tunnels, int) else len(self.tunnels)

    @property
    def tunnel_lengths_cm(self) -> tuple[float, ...]:
        """Length of each tunnel of the site (a count means all of tunnel_length_cm)."""
        if isinstance(self.tunnels, int):
            return (self.tunnel_length_cm,) * self.tunnels
        return self.tunnels

    @property
    def total_robots(self) -> int:
        """Active robots over the whole run: n_robots from t = 0 and every robot that joins."""
        return self.n_robots + sum(a.robots for a in self.arrivals)

    @property
    def joined_s(self) -> list[float]:
        """When each robot joins, by id (0.0 for those there from t = 0)."""
        return joined_at(self.n_robots, self.arrivals)

    @property
    def lane_change_s(self) -> float:
        """Time of a lane change: sideways travel over one lane width at cruising speed."""
        return self.tunnel_width_cm / 2.0 / self.speed_cm_s

    def __post_init__(self) -> None:
        """Turn tables into parameter groups and Faults, then validate every field and their combinations.

        Raise a one-line ParamError naming the field and what is allowed.
        """
        for name, kind in GROUPS.items():
            group = getattr(self, name)
            if isinstance(group, Mapping):  # Params(sensing={...}) as well as from_dict
                _reject_unknown(group, {f.name for f in fields(kind)}, name + ".")
                object.__setattr__(self, name, kind(**group))
            elif not isinstance(group, kind):
                raise ParamError(f"{name} must be a table of parameters, got {brief(group)}")
        policy, config = resolve_policy(self.policy, self.policy_config)
        object.__setattr__(self, "policy", policy)
        object.__setattr__(self, "policy_config", config)
        if not isinstance(self.faults, (list, tuple)):
            raise ParamError(f"faults = {brief(self.faults)} must be a list of faulty robots (Fault or tables)")
        faults = tuple(_to_fault(f) for f in self.faults)
        object.__setattr__(self, "faults", faults)
        object.__setattr__(self, "arrivals", to_arrivals(self.arrivals))
        snaps = self.map_snapshots_s
        if not isinstance(snaps, (list, tuple)) or not all(_is_number(t) for t in snaps):
            raise ParamError(f"map_snapshots_s = {brief(snaps)} must be a list of times in s, e.g. [300, 900]")
        object.__setattr__(self, "map_snapshots_s", tuple(float(t) for t in snaps))
        object.__setattr__(self, "tunnels", _check_tunnels(self.tunnels))
        _check_fields(self)
        for group in GROUPS:
            _check_fields(getattr(self, group), prefix=group + ".")
        check_combinations(self)  # ranges that depend on other fields, limits, placements

    # --- conversions -------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict (faults as a list of dicts), the form of a scenario TOML file."""
        d = dataclasses.asdict(self)
        d["policy"] = {"name": self.policy, **d.pop("policy_config")}  # the [policy] table
        d["faults"] = [f.to_dict() for f in self.faults]
        # no arrivals: no key, so the parameter hash of every scenario of before stays what it was
        if self.arrivals:
            d["arrivals"] = [a.to_dict() for a in self.arrivals]
        else:
            del d["arrivals"]
        d["map_snapshots_s"] = list(self.map_snapshots_s)
        if not isinstance(self.tunnels, int):
            d["tunnels"] = list(self.tunnels)
        return d

    def flat(self) -> dict[str, Any]:
        """Dotted names to values; faults as a compact string. Used for result columns."""
        out: dict[str, Any] = {}
        d = self.to_dict()
        d.setdefault("arrivals", [])  # a column like any parameter's ("" for none), though not in the hash
        for k, v in d.items():
            if k == "policy":  # the name as "policy", its parameters as "policy.<name>"
                out[k] = v["name"]
                out.update({f"policy.{kk}": vv for kk, vv in v.items() if kk != "name"})
            elif isinstance(v, dict):
                out.update({f"{k}.{kk}": vv for kk, vv in v.items()})
            elif k in ("faults", "arrivals"):
                out[k] = ";".join(",".join(f"{a}={b}" for a, b in f.items()) for f in v)
            elif k == "map_snapshots_s":
                out[k] = ",".join(f"{t:g}" for t in v)
            elif k == "tunnels" and isinstance(v, list):
                out[k] = ",".join(f"{t:g}" for t in v)
            else:
                out[k] = v
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Params:
        """Build from a nested dict as written by :meth:`to_dict` or read from TOML."""
        if not isinstance(d, Mapping):
            raise ParamTypeError(
                f"Params.from_dict: d = {brief(d)} must be a table of parameters (a dict), got {type(d).__name__}"
            )
        d = dict(d)
        _move_legacy_policy_keys(d)
        _reject_unknown(d, {f.name for f in fields(cls)}, "")
        for name, kind in GROUPS.items():
            if name in d:
                sub = d[name]
                if isinstance(sub, kind):
                    continue
                if not isinstance(sub, Mapping):
                    raise ParamError(f"{name} must be a table of parameters, got {brief(sub)}")
                _reject_unknown(sub, {f.name for f in fields(kind)}, name + ".")
                d[name] = kind(**sub)
        if "faults" in d:
            if not isinstance(d["faults"], (list, tuple)):
                raise ParamError(f"faults = {brief(d['faults'])} must be a list of faulty robots (Fault or tables)")
            d["faults"] = tuple(_to_fault(f) for f in d["faults"])
        try:
            return cls(**d)
        except ParamError:  # ParamTypeError is a TypeError too: keep it as it is
            raise
        except TypeError as e:  # wrong shape of a value, e.g. a table where a number belongs
            raise ParamError(str(e)) from None

    def with_overrides(self, overrides: Mapping[str, Any]) -> Params:
        """Return a new Params with ``overrides`` (dotted names for nested groups) applied and validated."""
        if not isinstance(overrides, Mapping):
            raise ParamTypeError(
                f"with_overrides: overrides = {brief(overrides)} must be a mapping of parameter names to values "
                f"(a dict such as {{'n_robots': 3}}), got {type(overrides).__name__}"
            )
        _reject_unknown({k: 0 for k in overrides if not isinstance(k, str)}, (), "with_overrides.")
        d = self.to_dict()
        d.setdefault("arrivals", [])  # left out of to_dict when empty (the hash), yet a parameter
        # a policy's name before its parameters: {"policy.probability": x, "policy": "push_fixed"} works
        for key, value in sorted(overrides.items(), key=lambda kv: kv[0] not in ("policy", "policy.name")):
            head, _, tail = key.partition(".")
            if head == "policy":
                _override_policy(d, tail, value)
                continue
            _reject_legacy_policy_key(head)
            if tail:
                if head not in d or not isinstance(d[head], dict):
                    _reject_unknown({key: 0}, set(self.flat()), "")
                if not isinstance(d[head], dict):  # the group itself was set to a plain value
                    raise ParamError(f"{head} must be a table of parameters, got {brief(d[head])}")
                _reject_unknown({tail: 0}, set(d[head]), head + ".")
                d[head][tail] = value
            else:
                _reject_unknown({head: 0}, set(d), "")
                if head in GROUPS and not isinstance(value, Mapping):
                    raise ParamError(f"{head} must be a table of parameters, got {brief(value)}")
                if isinstance(d[head], dict) and isinstance(value, Mapping):
                    d[head].update(value)
                else:
                    d[head] = value
        return Params.from_dict(d)


MAX_TUNNELS = 100_000


def _check_tunnels(v: Any) -> int | tuple[float, ...]:
    """Return ``tunnels`` checked: a count in [1, MAX_TUNNELS], or a non-empty list of lengths > 0 cm as a tuple."""
    if isinstance(v, (list, tuple)):
        if not 1 <= len(v) <= MAX_TUNNELS or not all(_is_number(x) and math.isfinite(x) and x > 0 for x in v):
            raise ParamError(f"tunnels = {brief(v)} must be a count in [1, {MAX_TUNNELS}] or a list of lengths > 0 cm")
        return tuple(float(x) for x in v)
    if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= MAX_TUNNELS:
        raise ParamError(f"tunnels = {brief(v)} must be a count in [1, {MAX_TUNNELS}] or a list of lengths > 0 cm")
    return v


def parameter_fields() -> list[tuple[str, Field[Any]]]:
    """(dotted name, dataclass field) of every parameter, each policy's knobs as ``policy.<name>``.

    A knob name belongs to one policy (``acr_des.policies.base.KNOBS``); a policy that keeps its
    parent's ``Config`` shares its fields, listed once.
    """
    rows: dict[str, Field[Any]] = {}

    def walk(cls: type, prefix: str) -> None:
        for f in fields(cls):
            if f.name == "policy_config":  # every policy's parameters, named policy.<parameter>
                for pol in REGISTRY.values():
                    walk(pol.Config, "policy.")
                continue
            if f.name in GROUPS:
                walk(GROUPS[f.name], f.name + ".")
                continue
            rows.setdefault(prefix + f.name, f)

    walk(Params, "")
    return list(rows.items())


def describe_fields() -> list[tuple[str, Any, str, str, str, str]]:
    """(dotted name, default, unit, allowed range, meaning, source) for every parameter.

    ``source`` is one of :data:`SOURCES`: ``paper``, ``calibrated`` or ``judgement``.
    """
    return [field_row(f, name.removesuffix(f.name)) for name, f in parameter_fields()]


def calibrated_names() -> list[str]:
    """Return the dotted names of the parameters marked ``source = "calibrated"``."""
    return [row[0] for row in describe_fields() if row[5] == "calibrated"]


# The physics before issue 17 (no bound on waits, a push felt at every attempt, no friction at the
# body): the single-tunnel identity test and the golden corpus pin it, so they keep checking the
# engine bit for bit against the tables computed before; bench scripts compare against it.
LEGACY_PHYSICS: dict[str, object] = {
    "wait_limit_s": None,
    "fault_physics.push_contacts": "per_attempt",
    "fault_physics.friction": 0.0,
    "escape_forward": False,
    **{  # the rules issue 24 replaced, as they were (the same in ISSUE17_PHYSICS)
        "fault_physics.push_law": "attempts",
        "passing": "squeeze",
        "wait_clock": "state",
        "escape_backoff": False,
        "room_poll_s": None,
    },
}
# The settled physics of issue 17 (the defaults until issue 24): bounded waits, pushes felt once,
# friction at the body, and the push attempts, squeeze and state clock it still had.
ISSUE17_PHYSICS: dict[str, object] = {
    "wait_limit_s": 120.0,
    "fault_physics.push_contacts": "episode",
    "fault_physics.friction": 0.5,
    "escape_forward": True,
    "fault_physics.push_law": "attempts",
    "passing": "squeeze",
    "wait_clock": "state",
    "escape_backoff": False,
    "room_poll_s": None,
}
# the calibrated values of issue 17's refit (its defaults): with ISSUE17_PHYSICS, its model as it was
ISSUE17_FIT: dict[str, object] = {
    "fault_physics.squeeze_no_gap": 0.157,
    "fault_physics.nudge_going_to_dig": 0.117,
    "fault_physics.nudge_going_home": 0.265,
    "fault_physics.push_success": 0.523,
}
# The physics of issue 24's refit and issue 25's posterior (the defaults until stop 34): the
# defaults but for the pusher's follow, then 0 (a push ended at the first look that found its
# body out of reach). With ISSUE24_FIT, the least-squares fit as it was found.
# It keeps the squeeze's jump and the Poisson push times, the defaults still (NO_JUMP_PHYSICS).
ISSUE24_PHYSICS: dict[str, object] = {
    "fault_physics.push_follow_cm": 0.0,
    "passing": "squeeze",
    "fault_physics.push_timing": "poisson",
}
# Issue 24's physics without a jump, not yet the defaults (they need the inference rerun and a
# regeneration): a squeeze past a body is motion at the robot's own speed that the body feels
# (passing = compliant), and a pushed body never advances faster than its pusher drives
# (push_timing = stalls). Under it no position changes by more than a cell (tests/test_compliant_pass.py).
NO_JUMP_PHYSICS: dict[str, object] = {"passing": "compliant", "fault_physics.push_timing": "stalls"}
# the calibrated values of issue 24's refit (studies/calibrate.py --search, data/results/calibration/
# chosen.toml; the defaults until issue 25 took the posterior medians): a least-squares fit to two targets
ISSUE24_FIT: dict[str, object] = {
    "fault_physics.squeeze_no_gap": 0.58,
    "fault_physics.nudge_going_to_dig": 0.294,
    "fault_physics.nudge_going_home": 0.675,
    "fault_physics.body_resistance": 0.387,
}
