"""Frozen, validated parameters and the TOML scenarios that hold them.

Every field carries its unit, its allowed range and a one-line meaning in its metadata;
validation reads the same metadata, so the documentation and the checks cannot drift apart.
Variants are made with :meth:`Params.with_overrides` (a new object), never by mutation.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from acr_des.errors import ParamError  # noqa: F401  (re-exported: acr_des.params.ParamError)
from acr_des.limits import check_limits
from acr_des.policies import REGISTRY, PolicyConfig, policy_class

CONTACT_TRIGGERS = ("robot_sensed", "any")
DECAY_DURING = ("trips", "always")
PUSH_CONTACTS = ("per_attempt", "episode")  # how a push acts on the pushed robot (docs/model.md)
TUNNEL_CHOICES = ("uniform", "learned")  # acr_des/core/site.py documents them
# where a parameter's value comes from: the paper's text, the calibration's fit
# (docs/calibration.md), or our own judgement (a physical estimate or a modelling choice)
SOURCES = ("paper", "calibrated", "judgement")
SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"  # package data: a wheel install has them


def _p(
    default: Any, unit: str, lo: float | None, hi: float | None, doc: str, *, source: str, open_lo: bool = False
) -> Any:
    """Return a dataclass field with its unit, allowed range [lo, hi] (or (lo, hi] if open_lo), meaning, source."""
    assert source in SOURCES, source
    meta = {"unit": unit, "lo": lo, "hi": hi, "open_lo": open_lo, "doc": doc, "source": source}
    return field(default=default, metadata=meta)


def _choice(default: str, choices: tuple[str, ...], doc: str, *, source: str) -> Any:
    """Return a string field that must be one of ``choices``."""
    assert source in SOURCES and default in choices, (source, default)
    return field(default=default, metadata={"choices": choices, "doc": doc, "source": source})


def _opaque(doc: str, *, source: str, allowed: str = "", unit: str = "", **kw: Any) -> Any:
    """Return a field without a numeric range (tables, lists): its meaning, source, allowed values in words."""
    assert source in SOURCES, source
    meta = {"doc": doc, "source": source}
    if allowed:
        meta["allowed"] = allowed
    if unit:
        meta["unit"] = unit
    return field(metadata=meta, **kw)


def _range_text(meta: Mapping[str, Any]) -> str:
    lo, hi = meta["lo"], meta["hi"]
    left = "(" if meta["open_lo"] else "["
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf)" if hi is None else f"{hi:g}]"
    return f"{left}{lo_s}, {hi_s}"


MAX_EXACT_INT = 2**53  # larger integers lose digits as floats (and 10**400 does not fit one at all)


def _is_number(v: Any) -> bool:
    """Return True if ``v`` is a real number as Params takes it.

    That is an int or float, NumPy's included, not a bool, and an integer no larger than 2**53 in
    magnitude (checked before any conversion to float).
    """
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        return False
    return not isinstance(v, (int, np.integer)) or abs(int(v)) <= MAX_EXACT_INT


def _plain_number(v: Any) -> Any:
    """NumPy scalars as the Python int or float they hold (hashes, JSON and TOML need plain values)."""
    return v.item() if isinstance(v, (np.integer, np.floating, np.bool_)) else v


def _short(value: Any) -> str:
    """``repr(value)``, cut to one short line (a 400-digit integer or a long table must not flood)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= 60 else text[:57] + "..."


def _unit(meta: Mapping[str, Any]) -> str:
    return f" {meta['unit']}" if meta["unit"] else ""


def _check_fields(obj: Any, prefix: str = "") -> None:
    """Check every numeric field of a dataclass against the range in its metadata."""
    for f in fields(obj):
        meta = f.metadata
        if "choices" in meta:
            value = getattr(obj, f.name)
            if value not in meta["choices"]:
                allowed = ", ".join(meta["choices"])
                raise ParamError(f"{prefix}{f.name} = {value!r} is unknown: allowed {allowed} ({meta['doc']})")
            continue
        if "lo" not in meta:
            continue
        name, value = prefix + f.name, _plain_number(getattr(obj, f.name))
        if value is None and f.default is None:
            continue
        object.__setattr__(obj, f.name, value)  # np.int64(5) is stored as 5
        want_int = isinstance(f.default, int) and not isinstance(f.default, bool)
        if isinstance(f.default, bool):
            if not isinstance(value, bool):
                raise ParamError(f"{name} = {_short(value)} must be true or false ({meta['doc']})")
            continue
        ok_type = isinstance(value, int) if want_int else isinstance(value, (int, float))
        if isinstance(value, bool) or not ok_type:
            kind = "an integer" if want_int else "a number"
            raise ParamError(
                f"{name} = {_short(value)} must be {kind} in {_range_text(meta)}{_unit(meta)} ({meta['doc']})"
            )
        lo, hi = meta["lo"], meta["hi"]
        if isinstance(value, int) and abs(value) > MAX_EXACT_INT:  # before any float conversion
            raise ParamError(
                f"{name} = {_short(value)} is out of range: allowed {_range_text(meta)}{_unit(meta)} and at most "
                f"2**53 in magnitude ({meta['doc']})"
            )
        if not want_int and isinstance(value, int):  # 60 and 60.0 are one value: one hash, one JSON form
            value = float(value)
            object.__setattr__(obj, f.name, value)
        bad = not math.isfinite(value)
        bad |= lo is not None and (value <= lo if meta["open_lo"] else value < lo)
        bad |= hi is not None and value > hi
        if bad:
            raise ParamError(
                f"{name} = {value!r} is out of range: allowed {_range_text(meta)}{_unit(meta)} ({meta['doc']})"
            )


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


@dataclass(frozen=True)
class ContactMapParams:
    """The per-robot contact map M and its decay (paper Algorithms 1 and 2).

    ``w_robot`` and ``w_wall`` are the sensor's calibrated accuracy (the paper: "obtained
    through the calibration of a contact sensor's sensitivity"); left unset (none) they are
    1 - ``sensing.misread_probability``, resolved in one place, :func:`map_weights`.
    """

    weight: float = _p(1.0, "", 0.0, None, "W, weight of one contact in the map", source="judgement", open_lo=True)
    w_robot: float | None = _p(
        None,
        "",
        0.0,
        1.0,
        "w_r, likelihood that a sensed robot-robot contact is one (none: 1 - misread)",
        source="judgement",
    )
    w_wall: float | None = _p(
        None,
        "",
        0.0,
        1.0,
        "w_w, likelihood that a sensed robot-wall contact is one (none: 1 - misread)",
        source="judgement",
    )
    decay: float = _p(0.05, "", 0.0, None, "beta, amount every map entry loses each decay interval", source="judgement")
    decay_interval_s: float = _p(
        10.0, "s", 0.0, None, "dC, time between two decays of the map", source="judgement", open_lo=True
    )
    decay_during: str = _choice(
        "trips",
        DECAY_DURING,
        "when the map decays: trips (Algorithm 1: only inside the trip loops) | always",
        source="paper",
    )
    bin_cm: float = _p(4.0, "cm", 0.0, None, "width of one map bin along the tunnel", source="judgement", open_lo=True)
    floor_at_zero: bool = _p(
        True, "", None, None, "floor map entries at 0 when decaying (a frequency is >= 0)", source="judgement"
    )


@dataclass(frozen=True)
class SensingParams:
    """Noise of the contact sensors and of odometry."""

    misread_probability: float = _p(
        0.1, "", 0.0, 1.0, "probability that a contact's type is misread", source="judgement"
    )
    position_noise_cm: float = _p(
        8.0, "cm", 0.0, None, "standard deviation of the estimated contact position", source="judgement"
    )


def map_weights(cm: ContactMapParams, sensing: SensingParams) -> tuple[float, float]:
    """(w_r, w_w): the map's weights, each defaulting to the sensor's accuracy 1 - misread.

    The one place where the unset (none) weights are resolved; :attr:`Params.map_weights`
    and :class:`acr_des.core.contact_map.ContactMap` both call it.
    """
    accuracy = 1.0 - sensing.misread_probability
    w_r = accuracy if cm.w_robot is None else float(cm.w_robot)
    w_w = accuracy if cm.w_wall is None else float(cm.w_wall)
    return w_r, w_w


def one_contact_r_c(w_robot: float, weight: float = 1.0) -> float:
    """R_c after one robot-robot contact on an empty map (Algorithm 2, then the R_c formula).

    The contact adds w_r W to c_r and (1 - w_r) W to c_w of one bin; every other bin of the
    window is 0, so R_c = e^{w_r W} / (e^{w_r W} + e^{(1 - w_r) W}) = 1 / (1 + e^{-(2 w_r - 1) W}).
    With the default weights (w_r = 1 - 0.1) this is 0.68997..., the default
    ``policy.probability`` of ``push_fixed``; tests/test_contact_map_paper.py checks it against the map.
    """
    return 1.0 / (1.0 + math.exp(-(2.0 * w_robot - 1.0) * weight))


@dataclass(frozen=True)
class FaultPhysicsParams:
    """How a faulty robot obstructs, and how contacts move it (acr_des/core/fault.py, docs/model.md).

    One geometric rule for every contact (push or nudge): the body is pushed along x where
    the contacting robot's lane meets it and turns by the torque of that force about its
    centre (a quasi-static slider with friction radius ``friction_radius_cm``). Whether a
    contact moves it at all is a draw: ``nudge_*`` for a passive contact, ``push_success``
    per attempt of an active push.
    """

    # the four calibrated values: studies/calibrate.py --search (data/results/calibration/chosen.toml)
    squeeze_no_gap: float = _p(
        0.09,
        "",
        0.0,
        1.0,
        "probability per maneuver of squeezing past a body that leaves no gap; rises linearly to 1 at a robot width",
        source="calibrated",
    )
    nudge_going_to_dig: float = _p(
        0.102,
        "",
        0.0,
        1.0,
        "probability that a contact by a robot going to dig (pressing forward) moves the body",
        source="calibrated",
    )
    nudge_going_home: float = _p(
        0.077,
        "",
        0.0,
        1.0,
        "probability that a passive contact by a robot going home (backing off) moves the body",
        source="calibrated",
    )
    push_s: float = _p(2.0, "s", 0.0, None, "duration of one active push attempt", source="judgement", open_lo=True)
    push_success: float = _p(
        0.686, "", 0.0, 1.0, "probability that one push attempt moves the body", source="calibrated"
    )
    push_contacts: str = _choice(
        "per_attempt",
        PUSH_CONTACTS,
        "how a push is felt: per_attempt (the pushed robot senses every attempt; a push into nothing costs push_s) "
        "| episode (it senses the contact once; a push into nothing costs the wall contact's maneuver)",
        source="judgement",
    )
    friction: float = _p(
        0.0,
        "",
        0.0,
        None,
        "mu, friction coefficient at a robot's contact with the body: lateral push toward the free side (0: none)",
        source="judgement",
    )
    friction_radius_cm: float | None = _p(
        None,
        "cm",
        0.0,
        None,
        "c, torque per unit force at which the body turns (none: mean distance of its footprint from its centre)",
        source="judgement",
        open_lo=True,
    )


# the nested parameter groups, one table: Params' fields of these names hold these types and
# are addressed with dotted names ("contact_map.decay") in overrides, TOML and describe_fields()
GROUPS: dict[str, type] = {
    "contact_map": ContactMapParams,
    "sensing": SensingParams,
    "fault_physics": FaultPhysicsParams,
}


@dataclass(frozen=True)
class Params:
    """Everything one replicate needs. Build with :func:`load_scenario` or ``Params()``.

    Nested groups (``contact_map``, ``sensing``, ``fault_physics``) are addressed with dotted
    names in overrides: ``p.with_overrides({"contact_map.decay": 0.1})``. Every field's
    metadata names its ``source``: ``paper`` (the paper's number), ``calibrated`` (fitted by
    studies/calibrate.py, docs/calibration.md) or ``judgement`` (our estimate or choice).
    """

    policy: str = _choice("acr", tuple(REGISTRY), "controller: " + " | ".join(REGISTRY), source="paper")
    # the chosen policy's own parameters: the [policy] table's other keys, policy.<name> in
    # overrides (acr_des.policies: each policy's Config); Params(policy={"name": ..., ...}) works too
    policy_config: PolicyConfig = _opaque("the chosen policy's parameters", source="judgement", default=None)
    n_robots: int = _p(
        3, "", 1, 100_000, "active robots at the start (faults present at t = 0 come on top)", source="paper"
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
        0.2, "", 0.0, 0.99, "relative half-width of the uniform jitter of a hop time", source="judgement"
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
    face_capacity: int = _p(2, "", 1, 2, "robots that can dig at once (one per lane)", source="judgement")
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
        None,
        "s",
        0.0,
        None,
        "bound on waiting for turning room: after it a robot drives home in reverse (none: no bound, as before)",
        source="judgement",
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
                raise ParamError(f"{name} must be a table of parameters, got {group!r}")
        _resolve_policy(self)
        if not isinstance(self.faults, (list, tuple)):
            raise ParamError(f"faults = {self.faults!r} must be a list of faulty robots (Fault or tables)")
        faults = tuple(_to_fault(f) for f in self.faults)
        object.__setattr__(self, "faults", faults)
        snaps = self.map_snapshots_s
        if not isinstance(snaps, (list, tuple)) or not all(_is_number(t) for t in snaps):
            raise ParamError(f"map_snapshots_s = {snaps!r} must be a list of times in s, e.g. [300, 900]")
        object.__setattr__(self, "map_snapshots_s", tuple(float(t) for t in snaps))
        object.__setattr__(self, "tunnels", _check_tunnels(self.tunnels))
        _check_fields(self)
        for group in GROUPS:
            _check_fields(getattr(self, group), prefix=group + ".")
        if self.cell_cm > self.robot_length_cm:
            raise ParamError(f"cell_cm = {self.cell_cm:g} must not exceed robot_length_cm = {self.robot_length_cm:g}")
        if self.tunnel_length_cm < 2 * self.robot_length_cm:
            raise ParamError(
                f"tunnel_length_cm = {self.tunnel_length_cm:g} is shorter than two robots "
                f"(allowed >= {2 * self.robot_length_cm:g} cm)"
            )
        if self.maneuver_min_s > self.maneuver_max_s:
            raise ParamError(
                f"maneuver_min_s = {self.maneuver_min_s:g} exceeds maneuver_max_s = {self.maneuver_max_s:g}"
            )
        if self.face_zone_cm > self.tunnel_length_cm:
            raise ParamError(
                f"face_zone_cm = {self.face_zone_cm:g} exceeds tunnel_length_cm = {self.tunnel_length_cm:g}"
            )
        for length in self.tunnel_lengths_cm:
            if length < 2 * self.robot_length_cm or length < self.face_zone_cm:
                raise ParamError(
                    f"tunnels: a length of {length:g} cm is too short "
                    f"(allowed >= {max(2 * self.robot_length_cm, self.face_zone_cm):g} cm: two robots, the face zone)"
                )
        if self.tunnel_width_cm < 2 * self.robot_width_cm:
            raise ParamError(
                f"tunnel_width_cm = {self.tunnel_width_cm:g} must hold two robots side by side "
                f"(allowed >= 2 * robot_width_cm = {2 * self.robot_width_cm:g} cm)"
            )
        for f in faults:
            if not isinstance(f, Fault):
                raise ParamError(f"faults: {f!r} is not a Fault")
            across = body_across_cm(self.robot_length_cm, self.robot_width_cm, f.theta_deg or 0.0)
            if across > self.tunnel_width_cm + 1e-9:
                raise ParamError(
                    f"faults.theta_deg = {f.theta_deg:g}: the body would need {across:.1f} cm across a tunnel "
                    f"of tunnel_width_cm = {self.tunnel_width_cm:g} (allowed: angles at which it fits)"
                )
            if f.tunnel >= self.n_tunnels:
                raise ParamError(f"faults.tunnel = {f.tunnel} is not a tunnel: allowed 0 to {self.n_tunnels - 1}")
            length = self.tunnel_lengths_cm[f.tunnel]
            if f.present_at_start and not 0.0 < f.x_cm < length:  # type: ignore[operator]
                raise ParamError(f"faults.x_cm = {f.x_cm!r} is outside the tunnel: allowed (0, {length:g}) cm")
            if f.x_range_cm is not None and (f.x_range_cm[1] <= 0.0 or f.x_range_cm[0] >= length):
                raise ParamError(
                    f"faults.x_range_cm = {list(f.x_range_cm)} misses the tunnel: allowed within (0, {length:g}) cm"
                )
            if f.robot is not None and f.robot >= self.n_robots:
                raise ParamError(f"faults.robot = {f.robot} is not an active robot: allowed 0 to {self.n_robots - 1}")
        if any(not 0 <= t <= self.duration_s for t in self.map_snapshots_s):
            raise ParamError(
                f"map_snapshots_s = {list(self.map_snapshots_s)}: "
                f"times must lie in [0, duration_s = {self.duration_s:g}] s"
            )
        check_limits(self)  # progress and memory bounds on products of fields (acr_des.limits)
        from acr_des.core.fault import check_initial_placements  # fault.py imports this module

        check_initial_placements(self)  # bodies present at t = 0 must fit where they are put

    # --- conversions -------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict (faults as a list of dicts), the form of a scenario TOML file."""
        d = dataclasses.asdict(self)
        d["policy"] = {"name": self.policy, **d.pop("policy_config")}  # the [policy] table
        d["faults"] = [f.to_dict() for f in self.faults]
        d["map_snapshots_s"] = list(self.map_snapshots_s)
        if not isinstance(self.tunnels, int):
            d["tunnels"] = list(self.tunnels)
        return d

    def flat(self) -> dict[str, Any]:
        """Dotted names to values; faults as a compact string. Used for result columns."""
        out: dict[str, Any] = {}
        for k, v in self.to_dict().items():
            if k == "policy":  # the name as "policy", its parameters as "policy.<name>"
                out[k] = v["name"]
                out.update({f"policy.{kk}": vv for kk, vv in v.items() if kk != "name"})
            elif isinstance(v, dict):
                out.update({f"{k}.{kk}": vv for kk, vv in v.items()})
            elif k == "faults":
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
        d = dict(d)
        _move_legacy_policy_keys(d)
        _reject_unknown(d, {f.name for f in fields(cls)}, "")
        for name, kind in GROUPS.items():
            if name in d:
                sub = d[name]
                if isinstance(sub, kind):
                    continue
                if not isinstance(sub, Mapping):
                    raise ParamError(f"{name} must be a table of parameters, got {sub!r}")
                _reject_unknown(sub, {f.name for f in fields(kind)}, name + ".")
                d[name] = kind(**sub)
        if "faults" in d:
            if not isinstance(d["faults"], (list, tuple)):
                raise ParamError(f"faults = {d['faults']!r} must be a list of faulty robots (Fault or tables)")
            d["faults"] = tuple(_to_fault(f) for f in d["faults"])
        try:
            return cls(**d)
        except TypeError as e:  # wrong shape of a value, e.g. a table where a number belongs
            raise ParamError(str(e)) from None

    def with_overrides(self, overrides: Mapping[str, Any]) -> Params:
        """Return a new Params with ``overrides`` (dotted names for nested groups) applied and validated."""
        d = self.to_dict()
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
                    raise ParamError(f"{head} must be a table of parameters, got {d[head]!r}")
                _reject_unknown({tail: 0}, set(d[head]), head + ".")
                d[head][tail] = value
            else:
                _reject_unknown({head: 0}, set(d), "")
                if head in GROUPS and not isinstance(value, Mapping):
                    raise ParamError(f"{head} must be a table of parameters, got {value!r}")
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
            raise ParamError(f"tunnels = {v!r} must be a count in [1, {MAX_TUNNELS}] or a list of lengths > 0 cm")
        return tuple(float(x) for x in v)
    if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= MAX_TUNNELS:
        raise ParamError(f"tunnels = {v!r} must be a count in [1, {MAX_TUNNELS}] or a list of lengths > 0 cm")
    return v


def _resolve_policy(p: Params) -> None:
    """Split ``p.policy`` given as a table into its name and parameters; check both (in place, at construction)."""
    name, config = p.policy, p.policy_config
    if isinstance(name, Mapping):  # {"name": "push_fixed", "probability": 0.3}, the [policy] table
        table = dict(name)
        if "name" not in table:
            raise ParamError(f"policy: the [policy] table needs a name: one of {', '.join(REGISTRY)}")
        if config is not None:
            raise ParamError("policy: give a policy's parameters in its [policy] table or as policy_config, not both")
        name, config = table.pop("name"), table
    try:
        cls = policy_class(name)
    except KeyError as e:
        raise ParamError(e.args[0]) from None
    if config is None:
        config = cls.Config()
    elif isinstance(config, Mapping):
        known = {f.name for f in fields(cls.Config)}
        for key in config:
            owners = [n for n, c in REGISTRY.items() if key in {f.name for f in fields(c.Config)}]
            if key not in known and owners:
                takes = ", ".join(f"policy.{k}" for k in sorted(known)) or "none"
                raise ParamError(
                    f"policy.{key} is a parameter of {', '.join(owners)}, not of policy {name} (which takes {takes})"
                )
        _reject_unknown(config, known, "policy.")
        config = cls.Config(**config)
    elif type(config) is not cls.Config:
        raise ParamError(f"policy_config = {config!r} is not the parameters of policy {name} ({cls.Config.__name__})")
    object.__setattr__(p, "policy", name)
    object.__setattr__(p, "policy_config", config)
    _check_fields(config, prefix="policy.")


def _override_policy(d: dict[str, Any], tail: str, value: Any) -> None:
    """Apply one override of the policy (``policy``, ``policy.name`` or ``policy.<parameter>``) to ``d``."""
    table = d["policy"]
    if tail in ("", "name") and not isinstance(value, Mapping):
        if value != table["name"]:  # another policy: its own parameters, at their defaults
            d["policy"] = {"name": value}
    elif tail == "" and isinstance(value, Mapping):
        d["policy"] = dict(value) if value.get("name", table["name"]) != table["name"] else {**table, **value}
    elif tail:
        table[tail] = value  # Params checks the name against the chosen policy's parameters
    else:
        raise ParamError(f"policy = {value!r} must be a policy name or a [policy] table")


def _legacy_policy_keys() -> dict[str, tuple[str, str]]:
    """Old flat keys of a policy's parameters -> (policy, its parameter now), from the registry."""
    return {old: (cls.name, new) for cls in REGISTRY.values() for old, new in cls.legacy_keys.items()}


def _reject_legacy_policy_key(key: str) -> None:
    """Raise a one-line ParamError saying where an old flat policy parameter went."""
    moved = _legacy_policy_keys().get(key)
    if moved:
        pol, new = moved
        raise ParamError(
            f"{key} is now policy.{new}, a parameter of policy {pol} in its [policy] table "
            f"(set policy.{new}, e.g. --set policy.{new}=...)"
        )


def _move_legacy_policy_keys(d: dict[str, Any]) -> None:
    """Read a scenario or sweep folder written before the [policy] table, in place.

    An old flat key (``fixed_push_probability``, ``share_weight``) becomes the parameter of
    its policy when that policy is chosen and is dropped otherwise (it had no effect then).
    """
    for old, (pol, new) in _legacy_policy_keys().items():
        if old not in d:
            continue
        value = d.pop(old)
        chosen = d.get("policy", Params.__dataclass_fields__["policy"].default)
        name = chosen.get("name") if isinstance(chosen, Mapping) else chosen
        if name == pol:
            table = dict(chosen) if isinstance(chosen, Mapping) else {"name": name}
            table.setdefault(new, value)
            d["policy"] = table


def _to_fault(f: Any) -> Fault:
    if isinstance(f, Fault):
        return f
    if isinstance(f, Mapping):
        _reject_unknown(f, {x.name for x in fields(Fault)}, "faults.")
        return Fault(**f)
    raise ParamError(f"faults: {f!r} is neither a Fault nor a table")


def _reject_unknown(d: Mapping[str, Any], known: Iterable[str], prefix: str) -> None:
    known = set(known)
    for key in d:
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f"; did you mean {prefix}{close[0]}?" if close else ""
            raise ParamError(f"unknown parameter '{prefix}{key}'{hint} (acr-des params lists them all)")


def scenario_names() -> list[str]:
    """Names of the built-in scenarios (TOML files under acr_des/scenarios/)."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def load_scenario(name_or_path: str | Path) -> Params:
    """Return the Params of a built-in scenario by name, or of a TOML file of the same form by path."""
    path = Path(name_or_path)
    if not path.suffix and not path.exists():
        path = SCENARIO_DIR / f"{name_or_path}.toml"
        if not path.exists():
            raise ParamError(
                f"scenario {str(name_or_path)!r} is unknown: built-in {', '.join(scenario_names())}, or a .toml path"
            )
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ParamError(f"scenario file {str(path)!r} does not exist") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as e:
        raise ParamError(f"scenario {str(path)!r} cannot be read as a TOML file ({type(e).__name__})") from None
    except tomllib.TOMLDecodeError as e:
        raise ParamError(f"scenario {path.name}: malformed TOML: {e}") from None
    data.pop("description", None)
    return Params.from_dict(data)


def scenario_description(name: str) -> str:
    """Return the description line of the built-in scenario ``name`` (empty if it has none)."""
    data = tomllib.loads((SCENARIO_DIR / f"{name}.toml").read_text())
    return str(data.get("description", ""))


def describe_fields() -> list[tuple[str, Any, str, str, str, str]]:
    """(dotted name, default, unit, allowed range, meaning, source) for every parameter.

    ``source`` is one of :data:`SOURCES`: ``paper``, ``calibrated`` or ``judgement``.
    """
    rows = []

    def walk(cls: type, prefix: str) -> None:
        for f in fields(cls):
            if f.name == "policy_config":  # every policy's parameters, named policy.<parameter>
                for pol in REGISTRY.values():
                    walk(pol.Config, "policy.")
                continue
            if f.name in GROUPS:
                walk(GROUPS[f.name], f.name + ".")
                continue
            m = f.metadata
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc,operator]
            if "choices" in m:
                rng = " | ".join(m["choices"])
            elif "allowed" in m:
                rng = m["allowed"]
            else:
                rng = _range_text(m) if "lo" in m and m["lo"] is not None or m.get("hi") is not None else ""
            rows.append((prefix + f.name, default, m.get("unit", ""), rng, m.get("doc", ""), m["source"]))

    walk(Params, "")
    return rows
