"""Shared fixtures: quiet (noise-free) parameters and a hand-driven model for exact timelines.

Parameter defaults are being calibrated, so no test here hard-codes a simulation outcome:
exact timelines are computed from the parameters the test itself sets, and everything else
asserts relations (equal, ordered, bounded) rather than values.
"""

from __future__ import annotations

import os
from collections.abc import Generator
from typing import Any

import matplotlib
import pytest

from acr_des import Params
from acr_des.core.states import State
from acr_des.engine.model import Model
from acr_des.policies import Sensed, SensedContact

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")

# Every source of noise that a tiny timeline must not see, switched off. Digging time is the
# only draw left; the timeline tests read it from the replicate's own digging stream.
QUIET: dict[str, Any] = {
    "hop_jitter": 0.0,
    "wall_contact_rate": 0.0,
    "wall_contact_rate_face": 0.0,
    "sensing.misread_probability": 0.0,
    "sensing.position_noise_cm": 0.0,
    "maneuver_min_s": 2.0,
    "maneuver_max_s": 2.0,
    "dig_success_probability": 1.0,
    "fault_physics.nudge_going_to_dig": 0.0,
    "fault_physics.nudge_going_home": 0.0,
    "faults": [],
}


def quiet_params(**overrides: Any) -> Params:
    """The paper's defaults with every noise source off, then ``overrides`` (dotted names as keys)."""
    return Params().with_overrides({**QUIET, **overrides})


@pytest.fixture
def quiet() -> Any:
    return quiet_params


def sensed_contact(
    state: State,
    sensed: Sensed | str,
    r_c: float = float("nan"),
    u: float = 0.5,
    *,
    t: float = 0.0,
    x_cm: float = 0.0,
    lane: int = 0,
    trip: int = 1,
    truth: str | None = None,
) -> SensedContact:
    """One contact as a policy sees it, for respond tables: what the test does not set is a neutral value."""
    return SensedContact(t, state, Sensed(sensed), r_c, u, x_cm, lane, trip, truth)


class HandModel:
    """A Model whose robots do not run their FSM: the test places them and drives their legs.

    ``Model(params, seed)`` schedules nothing (``Model.start`` would start every robot's
    ``run()`` process), so only the processes the test starts exist. Uses only public
    attributes of Model and Robot.
    """

    def __init__(self, params: Params, seed: int = 0) -> None:
        self.model = Model(params, seed)
        self.env = self.model.env
        for r in self.model.robots:
            r.note()  # the timeline's row at t = 0, as Model.start writes it (nothing when it is off)
        self.legs: dict[int, Any] = {}

    def place(self, robot: int, lo: int, lane: int, heading: int, state: Any) -> None:
        r = self.model.robots[robot]
        r.lo, r.lane, r.heading, r.state = lo, lane, heading, state
        self.model.tunnel.fill(lane, lo, lo + r.len, r.id)

    def start_leg(self, robot: int) -> None:
        """Run one ``travel`` leg of ``robot`` from now; its end code lands in ``self.legs``."""
        r = self.model.robots[robot]

        def leg() -> Generator[Any, Any, None]:
            self.legs[robot] = yield from r.travel(self.env.now)
            self.legs[(robot, "t")] = self.env.now

        self.env.process(leg())

    def run(self, until: float) -> None:
        self.env.run(until=until)
