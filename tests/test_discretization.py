"""Halving a discretization step, rates held, does not move the headline (issue 24; slow).

For every entry of ``DISCRETIZATIONS``: 200 paired seeds, SeedSequence(ROOT_SEED, (0, r)) for
r = 0..199, of Baseline and ACR in the paper scenario, at the defaults and with the entry's
``halve`` overrides (the same seeds). Neither ACR / Baseline pellets at 30 min nor ACR -
Baseline may move by more than the half-width of the *default step's* 95% interval (Fieller
for the ratio, paired t for the difference). An entry whose fields the parameters lack fails
(AttributeError), it is not skipped: ``room poll`` needs ``room_poll_s``, which comes with
the physics of issue 24.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from acr_des import load_scenario
from acr_des.params.discretization import DISCRETIZATIONS

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from bench_discretization import invariance  # noqa: E402

pytestmark = pytest.mark.slow

ROOT_SEED = 24_900
PAIRS = 200

# Under push_law = attempts (before issue 24) a push advanced a body one cell per attempt of
# push_s, so half the cell was half the push speed: ACR moved the body out in about a third of
# the runs instead of nine in ten, and ACR / Baseline fell to about 1. Under the force law (pushes
# at a speed, a nudge a distance, a push one contact) the Baseline's own pellets still depend on
# the cell: at 200 pairs halving it moved ACR / Baseline from 2.31 to 2.76 (half-width 0.14)
# while ACR - Baseline stayed within (+9.10 -> +8.76, half-width 0.70), before the refit. Which
# per-cell rule of the Baseline does it is not found yet (issue 24's note): strict, so the test
# says so once it is.
# The room poll at 0.5 s is not yet a pure step either: halving it moved ACR / Baseline from 2.04
# to 1.90 (half-width 0.12) and ACR - Baseline from +8.21 to +7.24 (half-width 0.73) at the
# refit defaults (python bench/bench_discretization.py --only "room poll" --root-seed 24900);
# robots that wait for the same room race for it at their looks. A smaller poll, or room taken
# as it frees, is the next step (issue 24's note).
KNOWN = {
    "lattice cell": pytest.mark.xfail(
        strict=True, reason="the Baseline's pellets depend on the lattice cell (issue 24: not found yet)"
    ),
    "room poll": pytest.mark.xfail(strict=True, reason="waiting robots race for room at their looks (issue 24)"),
}
ENTRIES = [pytest.param(d, id=d.name, marks=KNOWN.get(d.name, ())) for d in DISCRETIZATIONS]


@pytest.mark.parametrize("entry", ENTRIES)
def test_halving_the_step_moves_neither_the_ratio_nor_the_difference(entry):
    r = invariance(entry, load_scenario("paper"), PAIRS, ROOT_SEED)
    assert r["default"]["n"] == r["halved"]["n"] == PAIRS
    for what, m in r["moves"].items():
        assert abs(m["moved"]) <= m["half_width"], (
            f"{entry.name}: halving it ({r['overrides']}) moved ACR {'/' if what == 'ratio' else '-'} Baseline by "
            f"{m['moved']:+.3f}, more than the half-width {m['half_width']:.3f} of the default's 95% interval "
            f"(default {r['default']}, halved {r['halved']})"
        )
