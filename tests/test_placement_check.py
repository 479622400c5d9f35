"""The check of bodies present at t = 0 is arithmetic on numbers, and decides as placing them on lattices does.

The reference below does not re-state the check: it builds each tunnel's lattice, makes the
bodies with the core's ``FaultyRobot`` and places them in order (``FaultyRobot.place``, which
reads the lattice), and reads off which body fails first and why (reaching out of the tunnel
is where its cells are; an overlap is the lattice refusing it). The check
(acr_des.params.placement, with the one ``placement_error`` of acr_des.core.geometry) builds
neither; both must name the same body for the same reason on random scenes, and give the same
footprints on random poses. The wording of each message is pinned separately on fixed cases.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from acr_des import Fault, ParamError, Params
from acr_des.core.fault import FaultyRobot
from acr_des.core.geometry import footprint
from acr_des.core.tunnel import Tunnel, body_cells, lattice_cells
from acr_des.params import FaultPhysicsParams, PlacedFault
from acr_des.params.placement import check_initial_placements

# the reason a message gives, by the words that name it
REASONS = {"home area": "home", "past the face": "face", "overlaps another": "overlap"}


def lattice_decision(p: SimpleNamespace) -> tuple[str, str] | None:
    """Place the bodies in order on empty lattices of their tunnels: (x_cm as printed, reason) of the first failure."""
    tunnels: dict[int, Tunnel] = {}
    present = [f for f in p.faults if f.present_at_start]
    for i, spec in enumerate(present):
        k = spec.tunnel
        if k not in tunnels:
            n = lattice_cells(p.tunnel_lengths_cm[k], p.cell_cm, body_cells(p.robot_length_cm, p.cell_cm))
            tunnels[k] = Tunnel(n)
        x = float(spec.x_cm)
        f = FaultyRobot.for_params(i, x, float(spec.theta_deg or 0.0), spec.lane, tunnels[k], p, k)
        if f.lo < 0:  # the union of its runs starts in the home area
            return f"{x:g}", "home"
        if f.hi > f.tunnel.n_cells:  # ... or ends past the face
            return f"{x:g}", "face"
        if not f.place():
            return f"{x:g}", "overlap"
    return None


def pure_decision(p: SimpleNamespace) -> tuple[str, str] | None:
    """The check under test: (x_cm as its message prints it, the reason its message names), or None."""
    try:
        check_initial_placements(p)  # type: ignore[arg-type]
    except ParamError as e:
        head, why = str(e).split(": ", 1)
        assert head.startswith("faults.x_cm = "), str(e)
        reasons = [r for words, r in REASONS.items() if words in why]
        assert len(reasons) == 1, str(e)
        return head.removeprefix("faults.x_cm = "), reasons[0]
    return None


def random_scene(rng: np.random.Generator) -> SimpleNamespace:
    cell = float(rng.choice([0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 8.0]))
    length = float(rng.uniform(cell, 40.0))
    width = float(rng.uniform(5.0, 30.0))
    tunnel_width = 2.0 * width * float(rng.uniform(1.0, 1.6))
    n_tunnels = int(rng.integers(1, 4))
    lengths = tuple(float(rng.uniform(2.0 * length, 300.0)) for _ in range(n_tunnels))
    faults = []
    for _ in range(int(rng.integers(1, 7))):
        k = int(rng.integers(0, n_tunnels))
        theta = None if rng.uniform() < 0.1 else float(rng.choice([0.0, 90.0, rng.uniform(0.0, 90.0)]))
        x = float(rng.uniform(-10.0, lengths[k] + 10.0))
        faults.append(PlacedFault(x_cm=x, theta_deg=theta, lane=int(rng.integers(0, 2)), tunnel=k))
        if rng.uniform() < 0.3:  # a robot failure in between: neither check looks at it
            faults.append(Fault(robot=0, at_s=1.0))
    return SimpleNamespace(
        faults=tuple(faults),
        cell_cm=cell,
        robot_length_cm=length,
        robot_width_cm=width,
        tunnel_width_cm=tunnel_width,
        tunnel_lengths_cm=lengths,
        fault_physics=FaultPhysicsParams(),
    )


def test_same_decisions_as_placing_on_lattices() -> None:
    rng = np.random.default_rng(20261217)
    outcomes: dict[str, int] = {}
    for _ in range(3000):
        scene = random_scene(rng)
        truth, check = lattice_decision(scene), pure_decision(scene)
        assert check == truth, (scene, truth, check)
        kind = "ok" if truth is None else truth[1]
        outcomes[kind] = outcomes.get(kind, 0) + 1
    # every decision occurs often enough that a difference in any of them would show
    assert len(outcomes) == 4 and min(outcomes.values()) > 100, outcomes


@pytest.mark.parametrize(
    ("faults", "message"),
    [
        (
            [Fault(x_cm=5.0, theta_deg=0.0)],
            "faults.x_cm = 5: the body would reach into the home area (allowed: its footprint inside the tunnel)",
        ),
        (
            [Fault(x_cm=299.0, theta_deg=0.0)],
            "faults.x_cm = 299: the body would reach past the face (allowed: its footprint inside the tunnel)",
        ),
        (
            [Fault(x_cm=100.0, theta_deg=90.0), Fault(x_cm=104.5, theta_deg=90.0)],
            "faults.x_cm = 104.5: overlaps another faulty robot (allowed: disjoint footprints)",
        ),
    ],
)
def test_each_refusal_is_one_line_naming_the_body_and_what_is_allowed(faults: list[Fault], message: str) -> None:
    with pytest.raises(ParamError) as err:
        Params(faults=faults)
    assert str(err.value) == message


def test_same_footprints_as_the_core_body_on_random_poses() -> None:
    rng = np.random.default_rng(7)
    for _ in range(5000):
        scene = random_scene(rng)
        x, theta = float(rng.uniform(-50.0, 350.0)), float(rng.uniform(-720.0, 720.0))
        lane = int(rng.integers(0, 2))
        body = FaultyRobot.for_params(0, x, theta, lane, Tunnel(10), scene)  # type: ignore[arg-type]
        spans = footprint(
            x, theta, lane, scene.cell_cm, scene.robot_length_cm, scene.robot_width_cm, scene.tunnel_width_cm
        )
        assert spans == body.spans, (x, theta, lane, scene)


def test_params_rejects_what_the_model_could_not_place() -> None:
    with pytest.raises(ParamError, match="overlaps another faulty robot"):
        Params(faults=[Fault(x_cm=100.0, theta_deg=90.0), Fault(x_cm=104.0, theta_deg=90.0)])
    # the same two bodies in two tunnels, or in one tunnel far apart, stand
    Params(tunnels=2, faults=[Fault(x_cm=100.0, theta_deg=90.0), Fault(x_cm=104.0, theta_deg=90.0, tunnel=1)])
    Params(faults=[Fault(x_cm=100.0, theta_deg=90.0), Fault(x_cm=200.0, theta_deg=90.0)])
    # two parallel bodies side by side in the two lanes stand too
    Params(faults=[Fault(x_cm=100.0, theta_deg=0.0, lane=0), Fault(x_cm=100.0, theta_deg=0.0, lane=1)])


def test_the_check_builds_no_lattice(monkeypatch: pytest.MonkeyPatch) -> None:
    import acr_des.core.tunnel

    def refuse(*_: object) -> None:
        raise AssertionError("Params built a lattice")

    monkeypatch.setattr(acr_des.core.tunnel.Tunnel, "__init__", refuse)
    p = Params(faults=[Fault(x_cm=100.0 + 40.0 * i, theta_deg=90.0) for i in range(5)])
    assert len(p.faults) == 5 and math.isclose(p.faults[4].x_cm, 260.0)
