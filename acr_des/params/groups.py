"""The nested parameter groups: the contact map, the sensors, the physics of faulty bodies.

Each is a frozen dataclass of fields made with :mod:`acr_des.params.fields`; :data:`GROUPS`
names them as ``Params`` holds them (``contact_map``, ``sensing``, ``fault_physics``), the
prefix of their dotted names in overrides, TOML tables and the parameter table. The chosen
policy's own parameters are a fourth table, ``[policy]`` (:mod:`acr_des.params.policy_table`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from acr_des.params.fields import _choice, _p

DECAY_DURING = ("trips", "always")
PUSH_CONTACTS = ("per_attempt", "episode")  # how a push acts on the pushed robot (docs/model.md)
PUSH_LAWS = ("attempts", "force")  # what decides whether a push moves a body (docs/model.md)
PUSH_TIMINGS = ("poisson", "stalls")  # when a pushed body advances under the force law (docs/model.md)


@dataclass(frozen=True)
class ContactMapParams:
    """The per-robot contact map M and its decay (paper Algorithms 1 and 2).

    ``w_robot`` and ``w_wall`` are the sensor's calibrated accuracy (the paper: "obtained
    through the calibration of a contact sensor's sensitivity"); left unset (none) they are
    1 - ``sensing.misread_probability``, resolved in one place, :func:`map_weights`.
    """

    weight: float = _p(
        1.0, "", 0.0, None, "W, weight of one contact in the map", source="judgement", open_lo=True, unitless=True
    )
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
    decay: float = _p(
        0.05, "", 0.0, None, "beta, amount every map entry loses each decay interval", source="judgement", unitless=True
    )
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

    # the calibrated values: the posterior medians of studies/infer.py (data/results/inference/point.toml;
    # issue 25); the least-squares fit of studies/calibrate.py --search is ISSUE24_FIT (its chosen.toml)
    squeeze_no_gap: float = _p(
        0.72,
        "",
        0.0,
        1.0,
        "passing = squeeze only: probability per maneuver of squeezing past a body that leaves no gap; "
        "rises linearly to 1 at a robot width",
        source="calibrated",
    )
    nudge_going_to_dig: float = _p(
        0.50,
        "",
        0.0,
        1.0,
        "probability that a contact by a robot going to dig (pressing forward) moves the body",
        source="calibrated",
    )
    nudge_going_home: float = _p(
        0.33,
        "",
        0.0,
        1.0,
        "probability that a passive contact by a robot going home (backing off) moves the body",
        source="calibrated",
    )
    nudge_cm: float = _p(
        4.0,
        "cm",
        0.0,
        None,
        "how far a nudge (a passive contact that moves the body) advances its contact point: about a cell "
        "at the default lattice (MODEL.md); a distance, so a finer lattice takes more, smaller steps",
        source="judgement",
        open_lo=True,
    )
    push_law: str = _choice(
        "force",
        PUSH_LAWS,
        "what moves a pushed body: force (the pusher's drive against the body's resistance: it moves at "
        "speed_cm_s * (1 - resistance), cell by cell at exponential times; an active robot driving against "
        "the push stalls it) | attempts (the rule before issue 24: one attempt per push_s, success push_success)",
        source="judgement",
    )
    push_timing: str = _choice(
        "poisson",
        PUSH_TIMINGS,
        "push_law = force: when the pushed body advances a cell: poisson (at exponential times of the mean rate, "
        "so a burst may outrun the pusher's own speed: the rule of issue 24's first force law) | stalls (the "
        "pusher drives at its own speed and stalls strike at random, each of push_stall_s on average, as often "
        "as the load needs for the mean rate: never faster than its drive, and the time over a distance does not "
        "depend on the cell)",
        source="judgement",
    )
    push_stall_s: float = _p(
        1.0,
        "s",
        0.0,
        None,
        "push_timing = stalls: mean length of one stall of a push (a wheel slipping, the body catching on the "
        "floor); the stalls come as often as the load needs for the force law's mean speed",
        source="judgement",
        open_lo=True,
    )
    body_resistance: float = _p(
        0.49,
        "",
        0.0,
        1.0,
        "push_law = force: rho_f, the faulty (unpowered) body's resistance to a push as a share of one robot's "
        "drive force; pushed, it moves at speed_cm_s * (1 - rho_f) (1: it cannot be pushed)",
        source="calibrated",
        unitless=True,
    )
    push_follow_cm: float = _p(
        16.0,
        "cm",
        0.0,
        None,
        "push_law = force: how far a pusher drives on, at its own speed, after the body it pushes has moved out "
        "of reach, to meet it again and push on (the same push); it ends sooner where something else is in "
        "front. Half a body length; a length, so a push's reach does not follow the cell (0: the push ends "
        "at once, the rule before)",
        source="judgement",
    )
    robot_hold: float | None = _p(
        None,
        "",
        0.0,
        1.0,
        "push_law = force: rho_r, an active robot's resistance to a push while it drives nothing (digging, "
        "turning, waiting, in a maneuver), as a share of a robot's drive: the cost of pushing an active robot "
        "(none: body_resistance, the law that moves the faulty body; 1: it holds, the push stalls)",
        source="judgement",
        unitless=True,
        optional=True,
    )
    push_s: float = _p(
        2.0, "s", 0.0, None, "push_law = attempts only: duration of one push attempt", source="judgement", open_lo=True
    )
    push_success: float = _p(
        0.523,
        "",
        0.0,
        1.0,
        "push_law = attempts only: probability that one push attempt moves the body",
        source="judgement",
    )
    push_contacts: str = _choice(
        "episode",
        PUSH_CONTACTS,
        "how a push is felt: per_attempt (the pushed robot senses every attempt; a push into nothing costs push_s) "
        "| episode (it senses the contact once; a push into nothing costs the wall contact's maneuver)",
        source="judgement",
    )
    friction: float = _p(
        0.5,
        "",
        0.0,
        None,
        "mu, friction coefficient at a robot's contact with the body: lateral push toward the free side "
        "(0: none; 0.5, plastic on plastic, is a judgement value)",
        source="judgement",
        unitless=True,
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
