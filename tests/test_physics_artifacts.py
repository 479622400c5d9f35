"""No jump and no standstill over the bound in many paper fault runs of every policy (issue 24; slow).

(i) No robot's position changes by more than one cell between two consecutive timeline rows
of its own (a row is written at every cell change), nor between two trajectory samples by
more than its own drive covers (bench/physics_audit.py, trajectory_cells), in 300 runs per
policy. (ii) No active robot out of home and not digging keeps one cell and lane for more
than T_g + wait_limit_s, whatever its states meanwhile, in 500 runs per policy.

Under the rules before issue 24 both fail: ``squeeze_past`` moves a robot 13-18 cells past a
body in zero time, and a push restarts the waiting clock, so a robot that keeps pushing stands
still for minutes. Each is an expected failure (strict) while the defaults keep its rule
(``passing = "squeeze"``, ``wait_clock = "state"``, or no such parameter) and a real test once
they do not.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from acr_des import Params, load_scenario
from acr_des.params import NO_JUMP_PHYSICS
from acr_des.policies import REGISTRY

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from physics_audit import (  # noqa: E402
    audit_run,
    bound_s,
    burst_pushes,
    pool_map,
    recording,
    squeeze_physics,
    state_clock,
)

pytestmark = pytest.mark.slow

JUMP_SEEDS = range(24_000, 24_300)  # (i): 300 runs per policy
STILL_SEEDS = range(24_300, 24_800)  # (ii): 500 runs per policy
WORKERS = 2

# a jump past a body in the timeline (the squeeze), or a push's burst faster than a drive in the
# trajectory (Poisson push times): either fails the test while the defaults keep it
squeeze = pytest.mark.xfail(
    squeeze_physics(Params()) or burst_pushes(Params()),
    strict=True,
    reason="passing = squeeze jumps a robot past a body; push_timing = poisson outruns the pusher's drive",
)
# Under wait_clock = state every push restarted the waiting clock (stays of 20 minutes); under the
# position clock the bound holds (a push given up at T_g ends its default maneuver at the bound).
state_clock_rule = pytest.mark.xfail(
    state_clock(Params()), strict=True, reason="wait_clock = state restarts the clock at every push"
)
# stays are differences of simulated times that are sums of many draws: one at the bound exactly
# reads a few ulps over it (240.00000000000006 s)
TIME_ULPS_S = 1e-9


def last_hop_s(p: Params) -> float:
    """The longest hop: a stay read from the timeline may include it, the bound does not.

    A hop's timeline row is written when the robot takes its next cell, at the hop's start; it
    stands still from the hop's end, and the bound counts from there (``Robot.moved_s``). So a
    stay that a hop began reads up to one hop longer than the robot stood (push_repeated, seed
    24428 at issue 25's defaults: 240.39 s, the hop into the cell 0.39 s of it).
    """
    return p.cell_cm / p.speed_cm_s * (1.0 + p.hop_jitter)


def audit(seeds: range, *, trajectory: bool, over: dict | None = None) -> dict[str, list[dict]]:
    """:func:`physics_audit.audit_run` of the paper scenario (with ``over``) for every policy and seed, by policy."""
    paper = load_scenario("paper").with_overrides(over or {})
    pols = list(REGISTRY)
    tasks = [(recording(paper.with_overrides({"policy": p}), trajectory=trajectory), s) for p in pols for s in seeds]
    res = pool_map(audit_run, tasks, WORKERS, desc="", progress=False)
    n = len(seeds)
    return {p: res[i * n : (i + 1) * n] for i, p in enumerate(pols)}


def check_no_jump(over: dict | None = None) -> None:
    by_policy = audit(JUMP_SEEDS, trajectory=True, over=over)
    found = {
        p: (sum(r["jumps"] for r in runs), sum(r["trajectory_jumps"] for r in runs)) for p, runs in by_policy.items()
    }
    bad = {p: f"{j} timeline, {t} trajectory" for p, (j, t) in found.items() if j or t}
    assert not bad, f"jumps over one cell in {len(JUMP_SEEDS)} runs per policy: {bad}"


@squeeze
def test_no_robot_moves_more_than_a_cell_between_two_positions_of_its_own():
    check_no_jump()


def test_no_robot_moves_more_than_a_cell_under_the_no_jump_physics():
    """The same 300 runs per policy under NO_JUMP_PHYSICS (not the defaults yet): a real test now."""
    check_no_jump(NO_JUMP_PHYSICS)


def test_no_standstill_over_the_bound_under_the_no_jump_physics():
    """A squeeze holds the span a robot leaves for the pass (a few seconds): no stay over the bound (200 runs)."""
    p = load_scenario("paper").with_overrides(NO_JUMP_PHYSICS)
    bound, slack = bound_s(p), last_hop_s(p) + TIME_ULPS_S
    by_policy = audit(STILL_SEEDS[:200], trajectory=False, over=NO_JUMP_PHYSICS)
    over = {k: [d for r in runs for d in r["standstills"] if d > bound + slack] for k, runs in by_policy.items()}
    assert not {k: v for k, v in over.items() if v}, over


@state_clock_rule
def test_no_robot_stands_still_longer_than_give_up_plus_wait_limit():
    bound = bound_s(load_scenario("paper"))
    assert bound < float("inf"), "the paper's defaults bound waits (wait_limit_s is set)"
    by_policy = audit(STILL_SEEDS, trajectory=False)
    slack = last_hop_s(load_scenario("paper")) + TIME_ULPS_S
    over = {p: [d for r in runs for d in r["standstills"] if d > bound + slack] for p, runs in by_policy.items()}
    bad = {p: f"{len(v)} (longest {max(v):.0f} s)" for p, v in over.items() if v}
    assert not bad, f"standstills over {bound:g} s in {len(STILL_SEEDS)} runs per policy: {bad}"
