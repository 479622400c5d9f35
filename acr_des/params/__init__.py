"""Parameters: frozen, validated dataclasses, the fault specs, and the TOML scenarios that hold them.

Every field carries its unit, its allowed range, a one-line meaning and its source in its
metadata (:mod:`~acr_des.params.fields`); validation and the generated parameter table in
docs/model.md (:mod:`~acr_des.params.docgen`) read the same metadata. The groups
(:mod:`~acr_des.params.groups`), the ``[policy]`` table (:mod:`~acr_des.params.policy_table`),
the fault specs (:mod:`~acr_des.params.faults`), the robots that join
(:mod:`~acr_des.params.arrivals`), the rules between fields and the bounds on
their products (:mod:`~acr_des.params.checks`, :mod:`~acr_des.params.limits`), ``Params``
itself (:mod:`~acr_des.params.params`), scenario loading (:mod:`~acr_des.params.scenarios`) and
``--set key=value`` as text (:mod:`~acr_des.params.overrides`) are modules of their own, and so
is the prior of every unknown the inference fits (:mod:`~acr_des.params.priors`, data only).
Layer rule: this package imports only :mod:`acr_des.errors`, :mod:`acr_des.inputs` (reading
a scenario file; the standard library only), :mod:`acr_des.policies` (for their registry,
which loads :mod:`acr_des.core.states`) and, for where the bodies present at t = 0 can stand,
:mod:`acr_des.core.geometry` and :mod:`acr_des.core.tunnel` (pure arithmetic that imports
nothing above it: the one footprint and placement check, and the lattice size, shared with
the model so they cannot drift); never SimPy, the rest of the core or the engine, which read it.
Its modules import each other directly, never through this ``__init__``.

May import: ``numpy``, ``acr_des.errors``, ``acr_des.inputs``, ``acr_des.policies``,
``acr_des.core.geometry``, ``acr_des.core.tunnel`` (and the standard library).
"""

from __future__ import annotations

from acr_des.params.faults import Fault, PlacedFault, RobotFailure, StretchFailure
from acr_des.params.fields import SOURCES
from acr_des.params.groups import (
    GROUPS,
    ContactMapParams,
    FaultPhysicsParams,
    SensingParams,
    map_weights,
    one_contact_r_c,
)
from acr_des.params.params import (
    ISSUE17_FIT,
    ISSUE17_PHYSICS,
    ISSUE24_FIT,
    ISSUE24_PHYSICS,
    LEGACY_PHYSICS,
    NO_JUMP_PHYSICS,
    Params,
    calibrated_names,
    describe_fields,
)
from acr_des.params.scenarios import load_scenario, scenario_description, scenario_names

__all__ = [
    "GROUPS",
    "ISSUE17_FIT",
    "ISSUE17_PHYSICS",
    "ISSUE24_FIT",
    "ISSUE24_PHYSICS",
    "LEGACY_PHYSICS",
    "NO_JUMP_PHYSICS",
    "SOURCES",
    "ContactMapParams",
    "Fault",
    "FaultPhysicsParams",
    "Params",
    "PlacedFault",
    "RobotFailure",
    "SensingParams",
    "StretchFailure",
    "calibrated_names",
    "describe_fields",
    "load_scenario",
    "map_weights",
    "one_contact_r_c",
    "scenario_description",
    "scenario_names",
]
