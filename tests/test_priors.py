"""The priors of the unknowns (acr_des.params.priors): inside each parameter's range, one for every calibrated one."""

from __future__ import annotations

import math

import pytest

from acr_des.params import Params, describe_fields
from acr_des.params.params import parameter_fields
from acr_des.params.priors import FIXED, PRIORS, Prior, prior_text, priors_for

FIELDS = dict(parameter_fields())
SOURCES = {row[0]: row[5] for row in describe_fields()}


@pytest.mark.parametrize("name", sorted(PRIORS))
def test_every_prior_lies_inside_the_parameters_allowed_range(name: str) -> None:
    assert name in FIELDS, f"{name} is not a parameter"
    meta, prior = FIELDS[name].metadata, PRIORS[name]
    lo = -math.inf if meta["lo"] is None else meta["lo"]
    hi = math.inf if meta["hi"] is None else meta["hi"]
    assert prior.lo > lo if meta["open_lo"] else prior.lo >= lo, (name, prior, lo)
    assert prior.hi <= hi, (name, prior, hi)
    assert SOURCES[name] != "paper", f"{name}: the paper gives it, so it needs no prior"


def test_every_calibrated_parameter_has_a_prior() -> None:
    calibrated = {n for n, s in SOURCES.items() if s == "calibrated"}
    assert calibrated and calibrated <= set(PRIORS), calibrated - set(PRIORS)


def test_fixed_values_are_judgement_parameters_without_a_prior() -> None:
    assert not set(FIXED) & set(PRIORS)
    assert all(SOURCES[n] == "judgement" for n in FIXED), [n for n in FIXED if SOURCES.get(n) != "judgement"]


def test_a_prior_drawn_at_its_bounds_makes_valid_params() -> None:
    base = Params()
    for pick in (lambda p: p.lo, lambda p: p.hi):
        Params().with_overrides({n: pick(p) for n, p in priors_for(base.flat()).items()})


def test_priors_follow_the_push_law() -> None:
    force = priors_for(Params().flat())
    attempts = priors_for(Params().with_overrides({"fault_physics.push_law": "attempts"}).flat())
    assert "fault_physics.body_resistance" in force and "fault_physics.push_success" not in force
    assert "fault_physics.push_success" in attempts and "fault_physics.body_resistance" not in attempts


def test_prior_text_and_bad_priors() -> None:
    assert prior_text("fault_physics.nudge_going_home") == "uniform [0, 1]"
    assert prior_text("contact_map.decay") == "fixed"
    assert prior_text("reversal_probability") == "-"
    with pytest.raises(AssertionError):
        Prior("loguniform", 0.0, 1.0, "a log scale cannot start at 0")
    with pytest.raises(AssertionError):
        Prior("uniform", 1.0, 1.0, "empty")
