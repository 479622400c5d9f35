"""Every parameter says where its value comes from: the paper, the calibration, or our judgement."""

from __future__ import annotations

import dataclasses

import pytest

from acr_des import Params
from acr_des.cli import main
from acr_des.params import SOURCES, ContactMapParams, FaultPhysicsParams, SensingParams, describe_fields
from acr_des.policies import REGISTRY

# the calibration (studies/calibrate.py) fits exactly these; docs/model.md lists them
CALIBRATED = {  # issue 24: body_resistance (the force law) in place of push_success
    "fault_physics.squeeze_no_gap",
    "fault_physics.body_resistance",
    "fault_physics.nudge_going_to_dig",
    "fault_physics.nudge_going_home",
}

# numbers the paper states (section 5 and Algorithm 1), with its values
PAPER = {
    "tunnel_length_cm": 300.0,
    "robot_length_cm": 32.0,
    "n_robots": 3,
    "duration_s": 1800.0,
    "reversal_probability": 0.36,  # the pseudo-code gives up when q > P_r = 0.64
    "entrance_initial": 1.0,
    "policy": "acr",
    "contact_map.decay_during": "trips",
}


def sources() -> dict[str, str]:
    return {row[0]: row[5] for row in describe_fields()}


def test_every_field_has_a_valid_source() -> None:
    src = sources()
    assert set(src) == set().union(*(Params(policy=n).flat() for n in REGISTRY))
    for name, s in src.items():
        assert s in SOURCES, f"{name}: source {s!r}"
    for cls in (Params, ContactMapParams, SensingParams, FaultPhysicsParams, *(c.Config for c in REGISTRY.values())):
        for f in dataclasses.fields(cls):
            assert f.metadata.get("source") in SOURCES, f"{cls.__name__}.{f.name}"


def test_calibrated_are_the_few_the_calibration_fits() -> None:
    calibrated = {n for n, s in sources().items() if s == "calibrated"}
    assert calibrated == CALIBRATED and len(calibrated) <= 4


def test_paper_values_carry_the_papers_numbers() -> None:
    src, flat = sources(), Params().flat()
    for name, value in PAPER.items():
        assert src[name] == "paper", name
        assert flat[name] == value, name
    assert {n for n, s in src.items() if s == "paper"} == set(PAPER)


def test_acr_des_params_shows_the_source(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["params"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split() == ["name", "default", "unit", "range", "source", "prior", "meaning"]
    lines = [line for line in out[1:] if not line.startswith(" ")]  # not the wrapped continuation lines
    rows = describe_fields()
    assert len(lines) == len(rows)
    for line, row in zip(lines, rows, strict=True):
        words = line.split()
        assert words[0] == row[0] and row[5] in words, line
