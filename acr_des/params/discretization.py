"""The model's discretizations: every interval or step that is a numerical choice, not physics.

Each entry says how to halve it *with the physical rates held*, as parameter overrides of a
given :class:`~acr_des.params.Params`. A result that moves when one of them is halved is an
artifact of that step; tests/test_discretization.py (slow) and bench/bench_discretization.py
check each one on paired seeds. docs/model.md lists them with the reason each is a step.

Steps that are not here have no free interval: a push moves a body cell by cell at
exponential times of its force-law speed (no push step), a hop takes dx / v, a lane change
the time to drive half the tunnel's width, a turn turn_s (durations of motions, not steps).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from acr_des.params.params import Params


@dataclass(frozen=True)
class Discretization:
    """One step of the model: its name, what it is, and the overrides that halve it with rates held."""

    name: str
    meaning: str
    halve: Callable[[Params], dict[str, Any]]


def _halve_decay(p: Params) -> dict[str, Any]:
    # the map loses beta every dC: half the loss every half the interval keeps the loss per second
    cm = p.contact_map
    return {"contact_map.decay_interval_s": cm.decay_interval_s / 2.0, "contact_map.decay": cm.decay / 2.0}


def _halve_room_poll(p: Params) -> dict[str, Any]:
    # room_poll_s = None (the rule before issue 24) waits a default maneuver: no step to halve
    if p.room_poll_s is None:
        raise ValueError("room_poll_s is none (a default maneuver): set it to halve the room poll")
    return {"room_poll_s": p.room_poll_s / 2.0}


def _halve_cell(p: Params) -> dict[str, Any]:
    # wall contacts are counted per cell travelled: half a cell, half the contacts per cell
    return {
        "cell_cm": p.cell_cm / 2.0,
        "wall_contact_rate": p.wall_contact_rate / 2.0,
        "wall_contact_rate_face": p.wall_contact_rate_face / 2.0,
    }


DISCRETIZATIONS: tuple[Discretization, ...] = (
    Discretization(
        "map decay tick",
        "the contact map decays by beta once every dC (contact_map.decay_interval_s), Algorithm 1's clock",
        _halve_decay,
    ),
    Discretization(
        "room poll",
        "a robot waiting for turning room or digging room looks again every room_poll_s",
        _halve_room_poll,
    ),
    Discretization(
        "lattice cell",
        "space: bodies hold whole cells of cell_cm; hops, back-up steps and push advances are one cell",
        _halve_cell,
    ),
)
