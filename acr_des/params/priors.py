"""Priors of the unknowns: every parameter the paper does not give and a result moves with.

One table, dotted parameter name -> :class:`Prior` (family, bounds, why these bounds), read by
``acr-des params`` (the prior column), by the inference (studies/infer.py, docs/calibration.md,
"Inference") and by tests/test_priors.py (every prior lies inside its parameter's allowed range,
every ``calibrated`` parameter has one). A prior that only means something under one rule (the
force law's resistance, the attempt rule's success) names that rule in ``when``:
:func:`priors_for` keeps the priors that apply to a set of parameters.

Parameters left fixed on purpose are in :data:`FIXED`, each with its reason (the Sobol and
one-at-a-time study of the contact map and the sensors, data/results/sensing/, or why the
paper's data cannot see them). This module holds data only: it imports nothing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

FAMILIES = ("uniform", "loguniform")


@dataclass(frozen=True)
class Prior:
    """A prior over one parameter: ``family`` on [``lo``, ``hi``], and why.

    ``when`` lists (dotted name, value) settings under which the parameter acts (a tuple value:
    any of its values); elsewhere it is ignored by the model and gets no prior.
    """

    family: str
    lo: float
    hi: float
    reason: str
    when: tuple[tuple[str, object], ...] = ()

    def __post_init__(self) -> None:
        """Check the family and that the bounds make a proper prior (loguniform: lo > 0)."""
        assert self.family in FAMILIES, self.family
        assert math.isfinite(self.lo) and math.isfinite(self.hi) and self.lo < self.hi, (self.lo, self.hi)
        assert self.family != "loguniform" or self.lo > 0, self.lo

    def text(self) -> str:
        """Return the prior as ``acr-des params`` shows it, e.g. ``uniform [0, 1]``."""
        return f"{self.family} [{self.lo:g}, {self.hi:g}]"

    def from_unit(self, u: float) -> float:
        """Return the value at quantile ``u`` in [0, 1]: the prior is uniform in ``u`` (in the log for loguniform)."""
        if self.family == "loguniform":
            return math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))
        return self.lo + u * (self.hi - self.lo)

    def applies(self, flat: Mapping[str, object]) -> bool:
        """Return True if every ``when`` setting holds in ``flat`` (dotted name -> value, ``Params.flat()``)."""
        return all(flat.get(k) in v if isinstance(v, tuple) else flat.get(k) == v for k, v in self.when)


FORCE = (("fault_physics.push_law", "force"),)
ATTEMPTS = (("fault_physics.push_law", "attempts"),)
SQUEEZE = (("passing", ("squeeze", "compliant")),)  # the squeeze law draws under both

PRIORS: dict[str, Prior] = {
    # today's calibrated four: probabilities and a share of a robot's drive, nothing physical
    # bounds them inside their ranges, so the prior is the whole range (the paper's data decide)
    "fault_physics.squeeze_no_gap": Prior(
        "uniform", 0.0, 1.0, "calibrated: a chance per maneuver, any value possible; the early curves set it", SQUEEZE
    ),
    "fault_physics.nudge_going_to_dig": Prior(
        "uniform", 0.0, 1.0, "calibrated: a chance per contact, any value possible; the body's drift sets it"
    ),
    "fault_physics.nudge_going_home": Prior(
        "uniform",
        0.0,
        1.0,
        "calibrated: a chance per contact; the old fit's objective is flat over 0-0.7 (issue 25), so the whole range",
    ),
    "fault_physics.body_resistance": Prior(
        "uniform",
        0.1,
        0.95,
        "calibrated: kept off the two extremes no result needs, a body that slides as fast as a free robot "
        "drives (0) and one a push cannot move (1)",
        FORCE,
    ),
    # judgement values that move the headline (issue 25: friction 0-1 moves the ratio 1.81-2.09,
    # push_s 1-4 s 2.07-1.41) or the map's worth (data/results/discrimination: robot_hold)
    "fault_physics.robot_hold": Prior(
        "uniform",
        0.0,
        1.0,
        "judgement: the cost of pushing an active robot, from yielding freely (0) to holding (1); "
        "studies/discrimination.py spans the whole range",
        FORCE,
    ),
    "fault_physics.push_follow_cm": Prior(
        "uniform",
        8.0,
        32.0,
        "judgement: how far a pusher that has lost its body drives on before it takes the way as clear, a "
        "quarter to one body length (32 cm); below about 8 cm the push's reach follows the lattice cell "
        "(bench/bench_discretization.py)",
        FORCE,
    ),
    "fault_physics.push_stall_s": Prior(
        "loguniform",
        0.2,
        5.0,
        "judgement: one stall of a push, from a wheel's slip (a fifth of a second) to the body catching on the "
        "floor (seconds); its scale, not its size, is unknown",
        (("fault_physics.push_law", "force"), ("fault_physics.push_timing", "stalls")),
    ),
    "fault_physics.push_success": Prior(
        "uniform", 0.0, 1.0, "the attempt rule's success per push; the old fit sat on its box edge (issue 25)", ATTEMPTS
    ),
    "fault_physics.push_s": Prior(
        "uniform", 0.5, 4.0, "the attempt rule's duration of one push: 0.5-4 s, the range issue 25 measured", ATTEMPTS
    ),
    "fault_physics.friction": Prior(
        "uniform", 0.0, 1.0, "judgement: plastic on plastic is about 0.2-0.6, rubber on plastic up to about 1"
    ),
    "wait_limit_s": Prior(
        "uniform", 60.0, 240.0, "judgement: the paper gives no bound on waits; half to twice T_g (120 s)"
    ),
    "maneuver_max_s": Prior(
        "uniform",
        3.0,
        8.0,
        "judgement: a default maneuver backs off and turns 1 to 2.5 body lengths (32 cm) at 10 cm/s; the "
        "shortest (maneuver_min_s, 2 s) stays fixed",
    ),
    "turn_s": Prior(
        "uniform", 1.5, 6.0, "judgement: a half turn in place at 30-120 degrees per second (differential drive)"
    ),
    "sensing.misread_probability": Prior(
        "uniform",
        0.0,
        0.3,
        "judgement: the largest one-at-a-time span of data/results/sensing (ACR 17.4 -> 11.1 pellets over 0-0.5); "
        "the paper calibrated its sensor, so misreading more than 30 % of contacts is taken as implausible",
    ),
    "contact_map.weight": Prior(
        "loguniform",
        0.25,
        4.0,
        "judgement: W moves ACR 11.9 -> 17.4 pellets over 0.25-4 (data/results/sensing, one at a time); "
        "a scale, so uniform in its logarithm over the range that study tried",
    ),
}

# Judgement values that stay fixed, and why (data/results/sensing: 20 replicates per level, one
# at a time; a span below about twice the typical 95 % half-width, 2.7 pellets, is noise)
FIXED: dict[str, str] = {
    "contact_map.decay": "one-at-a-time span 1.4 pellets over 0-0.5 (noise); Sobol ST 0.06 [0, 0.53]",
    "contact_map.decay_interval_s": "one-at-a-time span 1.85 pellets over 2-60 s (noise)",
    "contact_map.w_wall": "one-at-a-time span 0.4 pellets over 0.5-1 (noise); its wide Sobol interval is interaction",
    "contact_map.w_robot": "left at none: 1 - misread, so the misread prior carries it",
    "sensing.position_noise_cm": "one-at-a-time span 1.65 pellets over 0-64 cm (noise)",
    "contact_map.bin_cm": "a discretization (acr_des.params.discretization), not a physical unknown",
    "dig_mean_s": "sets the scale of output; every statistic the paper reports is a ratio, a shape or a direction",
    "dig_success_probability": "sets the scale of output, as dig_mean_s",
}


def priors_for(flat: Mapping[str, object]) -> dict[str, Prior]:
    """Return the priors that apply under the settings ``flat`` (``Params.flat()``), in table order."""
    return {name: p for name, p in PRIORS.items() if p.applies(flat)}


def prior_text(name: str) -> str:
    """Return the prior of ``name`` as shown by ``acr-des params``, ``fixed`` for a listed fixed value, else ``-``."""
    if name in PRIORS:
        return PRIORS[name].text()
    return "fixed" if name in FIXED else "-"
