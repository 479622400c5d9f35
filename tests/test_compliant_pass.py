"""No jump (issue 24): a squeeze past a body is motion, and a pushed body never outruns its pusher.

Hand-built: robot 0 goes home in lane 0 (cells 40-47) behind a perpendicular body (cells 35-39
in both lanes) that leaves no gap, with a squeeze chance of 1 and no nudges. After its contact
at 0 s and a 2 s maneuver it passes the body: under ``passing = "squeeze"`` (the rule before)
its position jumps 13 cells at 2 s, under ``"compliant"`` it steps them one at a time, dx / v =
0.4 s apart, holding the span it left and the span it goes to until it has passed. Both take
the same time, so it is home at 2 + 13 * 0.4 + 35 * 0.4 = 21.2 s either way.

Then ``fault_physics.push_timing``: a force-law push advances at exponential times
(``"poisson"``), so a burst outruns the pusher's own speed; under ``"stalls"`` the pusher drives
at its own speed and random stalls (a compound Poisson process) give the same mean rate.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import HandModel, quiet_params

from acr_des import Fault, load_scenario
from acr_des.analysis import jumps
from acr_des.core.states import State
from acr_des.engine import freerun, physics
from acr_des.engine.records import frame
from acr_des.params import NO_JUMP_PHYSICS

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from physics_audit import audit_run, recording  # noqa: E402

STEP_S = 4.0 / 10.0  # dx / v at the defaults
PASS_AT = 2.0  # the contact at 0 s, then a default maneuver of 2 s


def blocked(passing: str, *, behind: bool = False, **over: object) -> tuple[HandModel, list[tuple[float, int, set]]]:
    """Robot 0 going home behind the body (and robot 1 behind it, ``behind``); samples taken mid-pass."""
    p = quiet_params(
        n_robots=2 if behind else 1,
        policy="baseline",
        passing=passing,
        record_timeline=True,
        faults=[Fault(x_cm=150.0, theta_deg=90.0)],
        **{"fault_physics.squeeze_no_gap": 1.0, **over},
    )
    h = HandModel(p)
    assert h.model.faults[0].span(0) == (35, 40) and h.model.faults[0].blocks_both_lanes
    h.place(0, lo=40, lane=0, heading=-1, state=State.GOING_HOME)
    h.model.robots[0].note()  # its row where it starts (cell 40: 176 cm)
    h.start_leg(0)
    if behind:
        h.place(1, lo=49, lane=0, heading=-1, state=State.GOING_HOME)
        h.model.robots[1].note()
        h.start_leg(1)
    seen: list[tuple[float, int, set]] = []

    def sample():
        for t in (PASS_AT + 0.5, PASS_AT + 2.1, PASS_AT + 5.1, PASS_AT + 5.3):
            yield h.env.timeout(t - h.env.now)
            r = h.model.robots[0]
            seen.append((h.env.now, freerun.body_lo(r, h.env.now), r.cells()))

    h.env.process(sample())
    h.run(60.0)
    return h, seen


def rows_of(h: HandModel, robot: int, lane: int = 0) -> list[tuple[float, float]]:
    return [(r.time_s, r.x_cm) for r in h.model.records.timeline if r.robot == robot and r.lane == lane]


def test_the_squeeze_jumps_thirteen_cells_at_once() -> None:
    h, _ = blocked("squeeze")
    rows = rows_of(h, 0)
    assert (pytest.approx(PASS_AT), 124.0) in rows  # from 176 cm (cell 40) to 124 cm (cell 27) at 2 s
    assert len(jumps(frame("timeline", h.model.records.timeline), 4.0)) == 1


def test_the_compliant_squeeze_steps_a_cell_per_hop_and_takes_the_same_time() -> None:
    h, _ = blocked("compliant")
    rows = rows_of(h, 0)
    # a row per cell as it begins to move into it (a hop's convention): 2.0, 2.4, ... 6.8 s, and
    # the next hop's row at 7.2 s, the end of the pass, one step on
    passing = [(t, x) for t, x in rows if t >= PASS_AT - 1e-9 and x < 176.0]
    assert [x for _, x in passing][:14] == [176.0 - 4.0 * j for j in range(1, 15)]
    assert [t for t, _ in passing][:14] == pytest.approx([PASS_AT + j * STEP_S for j in range(14)])
    assert jumps(frame("timeline", h.model.records.timeline), 4.0).empty
    squeezed, _ = blocked("squeeze")
    assert h.legs[(0, "t")] == pytest.approx(squeezed.legs[(0, "t")]) == pytest.approx(2.0 + 48 * STEP_S)


def test_mid_pass_it_holds_where_it_began_and_where_it_ends_and_reads_where_it_is() -> None:
    _, seen = blocked("compliant")
    start, goal = {(0, c) for c in range(40, 48)}, {(0, c) for c in range(27, 35)}
    (_, lo1, cells1), (_, lo2, cells2), (_, lo3, cells3), (_, lo4, cells4) = seen
    assert (lo1, lo2, lo3) == (40 - 2, 40 - 6, 40 - 13)  # 0.5, 2.1 and 5.1 s into the pass of 5.2 s
    assert cells1 == cells2 == cells3 == start | goal
    assert lo4 == 26 and not cells4 & start  # passed at 7.2 s, and a hop on: the span it left is free


def test_no_one_slips_into_the_span_the_squeezer_is_leaving() -> None:
    # robot 1 (cells 49-56) can take cell 48 of lane 0, not robot 0's start (40-47), until the
    # pass is over; after a jump that span is free at once (beside, in lane 1, it may drive on)
    def nearest(passing: str) -> float:
        h, _ = blocked(passing, behind=True)
        return min(x for t, x in rows_of(h, 1) if 0.0 < t < PASS_AT + 13 * STEP_S)

    assert nearest("compliant") == (48 + 4) * 4.0
    assert nearest("squeeze") == (40 + 4) * 4.0  # cell 40, next to the body


def test_the_body_feels_the_pass_as_a_passive_contact() -> None:
    # with nudges certain, the pass nudges the body once more (toward home): more moves than the contact's
    def moves(passing: str) -> int:
        h, _ = blocked(passing, **{"fault_physics.nudge_going_home": 1.0})
        return len(h.model.records.fault_track)

    assert moves("compliant") > moves("squeeze") > 0


# --- a pushed body's advance times ----------------------------------------------------------


def advance_times(timing: str, load: float, n: int = 20_000, cell_cm: float = 4.0, per: int = 1) -> np.ndarray:
    """``n`` times to advance ``per`` cells of ``cell_cm`` against ``load`` (fixed seed)."""
    over = {"fault_physics.push_timing": timing, "cell_cm": cell_cm}
    if cell_cm != 4.0:
        over.update({"wall_contact_rate": 0.0, "wall_contact_rate_face": 0.0})
    h = HandModel(quiet_params(n_robots=1, **over), seed=5)
    r = h.model.robots[0]
    rate = 10.0 / cell_cm * (1.0 - load)
    return np.array([sum(physics.advance_s(r, rate, load) for _ in range(per)) for _ in range(n)])


@pytest.mark.parametrize("load", [0.2, 0.49, 0.8])
def test_both_timings_keep_the_mean_rate_and_only_stalls_never_outrun_the_drive(load: float) -> None:
    mean = STEP_S / (1.0 - load)
    for timing in ("poisson", "stalls"):
        dt = advance_times(timing, load)
        se = dt.std(ddof=1) / np.sqrt(len(dt))
        assert abs(dt.mean() - mean) < 4.0 * se, (timing, dt.mean(), mean)
    assert advance_times("stalls", load).min() >= STEP_S
    assert (advance_times("poisson", load) < STEP_S).mean() > 0.1  # faster than the drive, often


def test_under_stalls_the_time_over_a_distance_does_not_follow_the_cell() -> None:
    """32 cm against the body's load: 8 cells of 4 cm or 16 of 2 cm, 6,000 pushes each.

    Stalls are a compound Poisson process, so both the mean and the spread stay; Poisson
    advance times halve the variance with the cell (a push's luck set by the lattice).
    """
    n = 6_000

    def moments(timing: str, cell: float) -> tuple[float, float, float]:
        t = advance_times(timing, 0.49, n, cell, round(32.0 / cell))
        return t.mean(), t.var(ddof=1), t.std(ddof=1) / np.sqrt(n)

    m4, v4, se4 = moments("stalls", 4.0)
    m2, v2, se2 = moments("stalls", 2.0)
    assert abs(m4 - m2) < 4.0 * np.hypot(se4, se2)
    assert 0.85 < v2 / v4 < 1.15, v2 / v4
    p4, p2 = moments("poisson", 4.0)[1], moments("poisson", 2.0)[1]
    assert p2 / p4 < 0.6, p2 / p4


def test_unloaded_stalls_advances_take_the_drive_time_and_draw_nothing() -> None:
    h = HandModel(quiet_params(n_robots=1, **{"fault_physics.push_timing": "stalls"}), seed=5)
    r = h.model.robots[0]
    assert physics.advance_s(r, 1.0 / STEP_S, 0.0) == STEP_S
    fresh = HandModel(quiet_params(n_robots=1, **{"fault_physics.push_timing": "stalls"}), seed=5)
    assert h.model.world.rng.faults.uniform() == fresh.model.world.rng.faults.uniform()  # nothing drawn
    assert physics.advance_s(r, 0.0, 1.0) == float("inf")


# --- whole runs -----------------------------------------------------------------------------


@pytest.mark.parametrize("policy", ["baseline", "acr", "push_always"])
def test_no_jump_in_paper_runs_under_the_no_jump_physics(policy: str) -> None:
    """Timeline and trajectory (sampled every second), 12 paper runs: not one step over a cell or a drive.

    Under the defaults (the squeeze, Poisson push times) the same seeds jump: the squeeze in
    the timeline, bursts of a push in the trajectory (bench/physics_audit.py counts both).
    """
    p = recording(load_scenario("paper").with_overrides({"policy": policy, **NO_JUMP_PHYSICS}), trajectory=True)
    found = [audit_run((p, s)) for s in range(12)]
    assert sum(r["jumps"] for r in found) == 0
    assert sum(r["trajectory_jumps"] for r in found) == 0
    before = recording(load_scenario("paper").with_overrides({"policy": policy}), trajectory=True)
    assert sum(audit_run((before, s))["jumps"] for s in range(12)) > 0
