"""Where the bodies present at t = 0 can stand, checked on numbers before anything is built.

``Params`` checks that every :class:`~acr_des.params.faults.PlacedFault` lies wholly inside its
tunnel (not reaching into the home area nor past the face) and that no two overlap, before
anything is built: no lattice, no body object, only the footprint arithmetic and the one
placement check of the core (acr_des/core/geometry.py), which the model's placing of the bodies
uses too; tests/test_placement_check.py compares the decisions with placing the bodies in order
on empty lattices.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from acr_des.core.geometry import Runs, footprint, placement_error, take
from acr_des.core.tunnel import body_cells, lattice_cells
from acr_des.errors import ParamError
from acr_des.params.faults import PlacedFault

if TYPE_CHECKING:
    from acr_des.params.params import Params


def check_initial_placements(p: Params) -> None:
    """Raise a one-line ParamError if the bodies present at t = 0 cannot all stand where ``p`` puts them.

    In order, as the model places them: the first body that reaches out of its tunnel or
    overlaps one placed before it in the same tunnel is named.
    """
    taken: dict[int, Runs] = {}  # tunnel -> lane -> runs held
    for spec in p.faults:
        if not isinstance(spec, PlacedFault):
            continue
        x = float(spec.x_cm)
        spans = footprint(
            x,
            float(spec.theta_deg or 0.0),
            spec.lane,
            p.cell_cm,
            p.robot_length_cm,
            p.robot_width_cm,
            p.tunnel_width_cm,
        )
        n_cells = lattice_cells(p.tunnel_lengths_cm[spec.tunnel], p.cell_cm, body_cells(p.robot_length_cm, p.cell_cm))
        runs = taken.setdefault(spec.tunnel, {})
        why = placement_error(spans, n_cells, runs, x)
        if why:
            raise ParamError(why)
        take(spans, runs)
