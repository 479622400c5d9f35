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

import pandas as pd
import pytest
from scipy import stats

from acr_des import load_scenario, sweep
from acr_des.params.discretization import DISCRETIZATIONS

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from bench_discretization import invariance  # noqa: E402

pytestmark = pytest.mark.slow

ROOT_SEED = 24_900
PAIRS = 200

# Under push_law = attempts (before issue 24) a push advanced a body one cell per attempt of
# push_s, so half the cell was half the push speed: ACR moved the body out in about a third of
# the runs instead of nine in ten, and ACR / Baseline fell to about 1. Under the force law the
# Baseline's own pellets depended on the cell through the one-cell look: after its default
# maneuver a robot found a body it had nudged a few cm "gone" when its next cell was free, so a
# body reached dx / 2 and at 2 cm cells robots met it again instead of getting around it (more
# contacts, more reversals): 7.90 -> 6.40 pellets at 200 pairs. With a reach of 2 cm
# (physics.REACH_CM) it holds (7.90 -> 7.72; test below). ACR still moves: at 2 cm cells its
# pushes on the body end more often (15 a run instead of 10, moving it 15 cm each instead of 21),
# mostly at the look before an advance, which finds the body out of reach (5.6 -> 9.7 a run; after
# the advance and the pusher's follow 3.1 both), so more bodies stay in: ACR / Baseline 2.04 ->
# 1.74 (half-width 0.12), ACR - Baseline +8.23 -> +5.73 (half-width 0.72), at b683d99's defaults.
# What moves the body out of reach between two advances is not found yet (issue 24's note). At the
# second refit's defaults (body_resistance 0.387) halving the cell moves neither: ACR / Baseline
# 1.887 -> 1.859 (half-width 0.096), ACR - Baseline +8.45 -> +8.09 (half-width 0.63), so the
# xfail is gone and the test is a real one.
# The room poll: at 0.5 s robots that wait for the same room raced for it at their looks (halving
# it moved ACR / Baseline from 2.04 to 1.90, half-width 0.12, root seed 24900); at 0.1 s halving
# it moves neither (1.967 -> 1.967, half-width 0.114; +7.64 -> +7.53, half-width 0.74), so 0.1 s
# is the default and the test is a real one (issue 24).
# At the posterior medians (issue 25: body_resistance 0.54, a body pushed at 4.6 cm/s, and
# nudge_going_to_dig 0.50) the cell's effect on ACR is back, as the note above warned: ACR /
# Baseline 1.812 -> 1.712 (half-width 0.093), ACR - Baseline +7.66 -> +6.64 (half-width 0.69);
# the Baseline's pellets hold (8.92 -> 8.90 over 100 of these seeds) and ACR's fall (17.2 ->
# 15.7, activations 31 -> 37 a run, bodies out 98 -> 95 %). The mechanism is the one above (a
# push ends when the body is out of reach at the look, and the reach differs with the cell). The
# fix is the pusher's follow (fault_physics.push_follow_cm, 16 cm): a pusher that finds the body
# out of reach drives on at its own speed and pushes on, so a push's reach is a length, not a
# cell. At those medians it made halving the cell invariant (1.950 -> 1.958, half-width 0.096),
# and at the medians of the posterior rerun under it (body_resistance 0.49) halving moves ACR /
# Baseline 1.890 -> 1.862 (half-width 0.092) and ACR - Baseline +8.55 -> +8.34 (0.65): a real test again.
KNOWN: dict[str, pytest.MarkDecorator] = {}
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


def test_halving_the_cell_leaves_the_baselines_pellets() -> None:
    """The Baseline alone: halving the cell moves its pellets at 30 min by at most the default's 95 % half-width.

    Its mean over the same 200 seeds moved 7.90 -> 6.40 (half-width 0.41) while a robot looked one
    cell ahead for the body it had nudged.
    """
    base = load_scenario("paper").with_overrides({"policy": "baseline"})
    entry = next(d for d in DISCRETIZATIONS if d.name == "lattice cell")
    halved = entry.halve(base)
    flat = base.flat()
    rows = pd.DataFrame([{k: flat[k] for k in halved}, halved])
    df = sweep.run(base, rows, PAIRS, root_seed=ROOT_SEED, seed_by=(), workers=2, progress=False)
    at = df.pivot(index="replicate", columns="row", values="pellets_at_30min")
    assert len(at) == PAIRS
    default = at[0]
    half_width = stats.t.ppf(0.975, PAIRS - 1) * default.std(ddof=1) / PAIRS**0.5
    moved = at[1].mean() - default.mean()
    assert abs(moved) <= half_width, f"halving the cell ({halved}) moved the Baseline {moved:+.3f} > {half_width:.3f}"
