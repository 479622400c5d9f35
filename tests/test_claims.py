"""studies/claims.py: the rules that cannot flatter, on constructed data; the report's shape (slow).

The rule tests build their own tables and numbers (deterministic, no simulation): an interval
that overlaps a band without lying inside it fails, a 1 mm move is not "toward home", the
ANOVA claim reads the share of draws with p < 0.05, obstruction is read from output and lanes,
the robot-contact peak is located window by window, the face body leaves digging room. The
end-to-end run (4 replicates of a shortened run) checks that every verdict is what its rule
gives from the row's own value and interval.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from acr_des import load_scenario
from acr_des.analysis.intervals import wilson_interval
from acr_des.analysis.pushing import loaded_pushing
from acr_des.core.fault import FaultyRobot
from acr_des.core.tunnel import Tunnel, body_cells, lattice_cells

sys.path.insert(0, str(Path(__file__).parents[1] / "studies"))
import claims  # noqa: E402

COLUMNS = [
    "id", "claim", "where", "paper_value", "model_value", "ci_low", "ci_high",
    "rule", "rule_kind", "rule_lo", "rule_hi", "verdict", "fitted", "note", "sentence",
]  # fmt: skip


# --- rule 1: equivalence needs the interval inside the band -------------------------------------


def test_an_interval_overlapping_the_band_but_not_inside_it_fails():
    v = claims.verdict
    assert v("ci_inside", 0.8, 1.25, 1.0, 0.7, 1.1) == "not reproduced"  # overlaps, reaches below
    assert v("ci_inside", 0.8, 1.25, 1.0, 0.9, 1.3) == "not reproduced"  # overlaps, reaches above
    assert v("ci_inside", 0.8, 1.25, 1.0, 0.1, 5.0) == "not reproduced"  # a vague estimate covers it all
    assert v("ci_inside", 0.8, 1.25, 1.0, 0.8, 1.25) == "reproduced"  # touching the edges is inside
    assert v("ci_inside", 0.8, 1.25, 1.0, 0.85, 1.2) == "reproduced"
    assert claims.too_vague("ci_inside", 0.8, 1.25, 0.1, 5.0)
    assert not claims.too_vague("ci_inside", 0.8, 1.25, 0.85, 1.2)  # inside: not vague
    assert not claims.too_vague("ci_inside", 0.8, 1.25, 0.1, 0.5)  # outside: simply not reproduced


def test_every_equivalence_claim_uses_the_inside_rule():
    for c in claims.CLAIMS:
        words = c.claim.lower()
        if any(w in words for w in ("alike", "do not differ", "nearly twice", "minimal degradation")):
            assert c.rule.kind == "ci_inside", c.id


# --- rule 2: a difference needs a stated minimum effect -----------------------------------------


def test_a_1_mm_move_does_not_count_as_toward_home_or_deeper():
    rng = np.random.default_rng(0)
    tiny = -0.1 + rng.normal(0.0, 0.01, 200)  # 1 mm toward home, measured very precisely
    assert claims.displacement_clears(tiny, claims.DEEPER_MIN_CM, toward_face=False)[3] is False
    assert claims.displacement_clears(-tiny, claims.DEEPER_MIN_CM, toward_face=True)[3] is False
    far = -30.0 + rng.normal(0.0, 2.0, 200)  # more than a body width, clearly
    assert claims.displacement_clears(far, claims.DEEPER_MIN_CM, toward_face=False)[3] is True
    assert claims.displacement_clears(far, claims.DEEPER_MIN_CM, toward_face=True)[3] is False  # the wrong way
    # the same rule, as the report applies it to C13 and C14
    c13, c14 = (next(c for c in claims.CLAIMS if c.id == i) for i in ("C13", "C14"))
    m, lo, hi, _ = claims.displacement_clears(tiny, claims.DEEPER_MIN_CM, toward_face=False)
    assert claims.verdict(c14.rule.kind, c14.rule.lo, c14.rule.hi, m, lo, hi) == "not reproduced"
    m, lo, hi, _ = claims.displacement_clears(far, claims.DEEPER_MIN_CM, toward_face=False)
    assert claims.verdict(c14.rule.kind, c14.rule.lo, c14.rule.hi, m, lo, hi) == "reproduced"
    assert c13.rule.lo == claims.DEEPER_MIN_CM


def _moved(policy: str, d_cm: np.ndarray) -> claims.Runs:
    """Runs whose faulty body ended ``d_cm`` from where it started (+ toward the face), one per replicate."""
    s = pd.DataFrame({"replicate": range(len(d_cm)), "fault_x0_cm": 150.0, "fault_x_cm": 150.0 + d_cm})
    r = _runs(s, pd.DataFrame(columns=["replicate", "time_s", "pellets"]))
    r.summary[policy] = r.summary.pop("acr")
    return r


@pytest.mark.parametrize(("claim", "policy", "sign"), [("C13", "baseline", 1.0), ("C14", "acr", -1.0)])
def test_deeper_or_toward_home_means_more_than_one_body_width_of_the_scenario(
    claim: str, policy: str, sign: float
) -> None:
    """C13 (Baseline pushes the body deeper) and C14 (ACR toward home) need a move past one body width.

    The width is the paper scenario's ``robot_width_cm``: measured precisely, a move of 0.8
    widths is not reproduced and one of 1.25 widths is, whatever the constant in claims.py says.
    """
    c = next(c for c in claims.CLAIMS if c.id == claim)
    width = load_scenario("paper").robot_width_cm
    rng = np.random.default_rng(3)
    for widths, want in ((0.8, "not reproduced"), (1.25, "reproduced")):
        d = sign * widths * width + rng.normal(0.0, 0.01 * width, 200)
        value, lo, hi, _ = c.measure(_moved(policy, d))
        assert claims.verdict(c.rule.kind, c.rule.lo, c.rule.hi, value, lo, hi) == want, (widths, value, lo, hi)


def test_difference_claims_never_use_zero_as_threshold():
    for c in claims.CLAIMS:
        if c.rule.kind == "ci_above" and not c.id.startswith(("C09", "C10", "C32")):  # shares against 1/2
            assert c.rule.lo > 0, c.id
        if c.rule.kind == "ci_below" and c.id not in ("C11", "C29b"):  # a share below 0.1; a time below 10 min
            assert c.rule.hi < 0, c.id


# --- rule 3: the ANOVA claims read the share of 3-trial draws ---------------------------------


def _runs(summary: pd.DataFrame, deposits: pd.DataFrame, duration_s: float = 1800.0) -> claims.Runs:
    dep = deposits.assign(config="paper", row=0)
    return claims.Runs(
        {"acr": summary.assign(config="paper")},
        {"acr": {"deposits": dep}},
        np.random.default_rng(1),
        180.0,
        duration_s,
        3,
        300.0,
        32.0,
        4.0,
    )


def test_anova_share_of_draws_against_five_percent():
    rng = np.random.default_rng(7)
    n = 60
    alike = pd.DataFrame(  # every trial deposits at the same rate: exchangeable trials
        [(k, t, 1) for k in range(n) for t in np.sort(rng.uniform(0, 1800, rng.poisson(20)))],
        columns=["replicate", "time_s", "pellets"],
    )
    s = pd.DataFrame({"replicate": range(n)})
    share, lo, hi, note = claims.m_anova("acr")(_runs(s, alike))
    assert 0.0 <= lo <= share <= hi <= 0.2 and "random 3-trial draws" in note
    assert claims.verdict("ci_inside", *claims.ANOVA_BAND, share, lo, hi) == "reproduced"
    # a third of the trials deposit eight times as fast as the rest: most draws differ
    split = pd.DataFrame(
        [(k, t, 1) for k in range(n) for t in rng.uniform(0, 1800, 80 if k % 3 == 0 else 10)],
        columns=["replicate", "time_s", "pellets"],
    )
    share, lo, hi, _ = claims.m_anova("acr")(_runs(s, split))
    assert lo > claims.ANOVA_BAND[1]
    assert claims.verdict("ci_inside", *claims.ANOVA_BAND, share, lo, hi) == "not reproduced"
    # the interval is Wilson's on the draws
    assert (share, lo, hi) == wilson_interval(round(share * claims.N_DRAWS), claims.N_DRAWS)


# --- rule 4: the face body leaves digging room ---------------------------------------------------


def test_the_face_body_leaves_the_diggers_cells_and_turning_room():
    p = load_scenario("paper")
    x = claims.face_x(p)
    cells = body_cells(p.robot_length_cm, p.cell_cm)
    n = lattice_cells(p.tunnel_length_cm, p.cell_cm, cells)
    body = FaultyRobot.for_params(0, x, 90.0, 0, Tunnel(n), p)
    assert body.blocks_both_lanes and body.hi <= n - cells - 1  # digging cells and the turn's extra cell free
    assert x > p.tunnel_length_cm - p.face_zone_cm - p.robot_length_cm  # still near the face
    nearer = FaultyRobot.for_params(0, x + p.cell_cm / 2, 90.0, 0, Tunnel(n), p)
    assert nearer.hi > body.hi  # the next half cell toward the face would take the turning room
    at_face = FaultyRobot.for_params(0, 280.0, 90.0, 0, Tunnel(n), p)
    assert at_face.hi > n - cells  # the old placement covered the digging cells
    assert claims.configurations(p)["face_perpendicular"]["faults"][0]["x_cm"] == x


# --- rule 5: obstruction by output and by lanes ------------------------------------------------


def test_obstruction_is_read_from_output_not_angle():
    dep = pd.DataFrame({"replicate": [0, 0, 1, 3], "time_s": [100.0, 1500.0, 1100.0, 1800.0], "pellets": 1})
    reps = np.array([0, 1, 2, 3])
    exited = np.array([False, False, True, False])
    got = claims.obstructed(dep, reps, exited, 1800.0, 600.0)
    # 0 deposited at 25 min; 1 last at 18 min (obstructed); 2 nothing but the body left; 3 at the end
    assert got.tolist() == [False, True, False, False]


def test_lanes_freed_compares_the_last_pose_with_the_first():
    track = pd.DataFrame(
        {
            "replicate": [0, 0, 1, 1, 2, 2, 2],
            "time_s": [0.0, 50.0, 0.0, 70.0, 0.0, 10.0, 90.0],
            "lanes": [2, 1, 2, 2, 2, 1, 0],
        }
    )
    assert claims.lanes_freed(track).to_dict() == {0: True, 1: False, 2: True}


# --- new claim: the robot-contact peak against the body, window by window ------------------------


def test_contact_peaks_locate_the_busiest_body_length():
    rng = np.random.default_rng(3)
    near = rng.normal(150.0, 5.0, 30)  # window 0: contacts around the body
    far = rng.normal(40.0, 5.0, 30)  # window 1: contacts near home, body still at 150
    contacts = pd.DataFrame(
        {
            "replicate": 0,
            "time_s": np.r_[np.linspace(0, 290, 30), np.linspace(300, 590, 30), [610.0, 620.0]],
            "est_x_cm": np.r_[near, far, [150.0, 151.0]],  # window 2: too few contacts
            "sensed_type": "robot",
        }
    )
    walls = contacts.assign(sensed_type="wall", est_x_cm=280.0)  # never counted
    track = pd.DataFrame({"replicate": [0], "time_s": [0.0], "x_cm": [150.0], "lanes": [2]})
    p = claims.contact_peaks(
        pd.concat([contacts, walls, walls]),
        track,
        window_s=300.0,
        duration_s=900.0,
        tunnel_length_cm=300.0,
        bin_cm=4.0,
        body_length_cm=32.0,
        min_contacts=5,
    )
    assert p.window.tolist() == [0, 1]
    assert p.near.tolist() == [True, False]
    assert abs(p.peak_x_cm.iloc[0] - 150.0) <= 8.0 and abs(p.peak_x_cm.iloc[1] - 40.0) <= 8.0
    out = track.assign(lanes=0)  # the body out of the tunnel: no window
    assert claims.contact_peaks(
        contacts, out, window_s=300.0, duration_s=900.0, tunnel_length_cm=300.0, bin_cm=4.0,
        body_length_cm=32.0, min_contacts=5,
    ).empty  # fmt: skip


# --- C29 (clustering, then robots get past) and C30 (curriculum): data on each side of the rules -----------


def _claim(cid: str) -> claims.Claim:
    return next(c for c in claims.CLAIMS if c.id == cid)


def _judge(cid: str, r: claims.Runs) -> str:
    c = _claim(cid)
    value, lo, hi, _ = c.measure(r)
    return claims.verdict(c.rule.kind, c.rule.lo, c.rule.hi, value, lo, hi)


def _clustered(early: np.ndarray, late: np.ndarray, first_pass_s: np.ndarray) -> claims.Runs:
    r = _runs(pd.DataFrame({"replicate": range(len(early))}), pd.DataFrame(columns=["replicate", "time_s", "pellets"]))
    r.clustering = pd.DataFrame(
        {"share_early": early, "share_late": late, "share_diff": early - late, "first_pass_s": first_pass_s}
    )
    return r


def test_c29a_needs_the_early_share_clearly_above_the_late_one():
    rng = np.random.default_rng(29)
    late = rng.uniform(0.1, 0.2, 100)
    passes = np.full(100, 60.0)
    assert _judge("C29a", _clustered(late + 0.2 + rng.normal(0, 0.02, 100), late, passes)) == "reproduced"
    # clustering early, but by 5 points only: below the stated minimum of 10, however precise
    assert _judge("C29a", _clustered(late + 0.05 + rng.normal(0, 0.01, 100), late, passes)) == "not reproduced"
    assert _claim("C29a").rule.lo == claims.SHARE_MIN == 0.1
    # no robot in the tunnel late (NaN shares) in some runs: they are left out, not counted as 0
    early = late + 0.2
    late_nan = late.copy()
    late_nan[:50] = np.nan
    v = _claim("C29a").measure(_clustered(early, late_nan, passes))
    assert v[0] == pytest.approx(0.2) and "0-5" in v[3]


def test_c29b_needs_robots_past_the_body_in_most_runs_within_ten_minutes():
    rng = np.random.default_rng(30)
    shares = np.full(100, 0.3), np.full(100, 0.1)
    assert _judge("C29b", _clustered(*shares, rng.uniform(60.0, 240.0, 100))) == "reproduced"
    assert _judge("C29b", _clustered(*shares, rng.uniform(660.0, 900.0, 100))) == "not reproduced"  # 11-15 min
    # robots pass quickly in 40 runs but never in 60: a run that never passes counts at the end (30 min)
    never = np.r_[rng.uniform(60.0, 120.0, 40), np.full(60, np.nan)]
    value, lo, hi, note = _claim("C29b").measure(_clustered(*shares, never))
    assert value == 30.0 and "60 runs never" in note
    assert claims.verdict("ci_below", math.nan, 10.0, value, lo, hi) == "not reproduced"


def _curriculum(gain: np.ndarray) -> claims.Runs:
    rng = np.random.default_rng(31)
    every = rng.poisson(11.0, len(gain)).astype(float)
    s = pd.concat(
        [
            pd.DataFrame({"replicate": range(len(gain)), "config": "curriculum_all", "pellets_at_30min": every}),
            pd.DataFrame(
                {"replicate": range(len(gain)), "config": "curriculum_gradual", "pellets_at_30min": every + gain}
            ),
        ]
    )
    r = _runs(pd.DataFrame({"replicate": []}), pd.DataFrame(columns=["replicate", "time_s", "pellets"]))
    r.summary["acr"] = s
    return r


def test_c30_needs_the_gradual_schedule_at_least_one_pellet_ahead_paired_by_seed():
    rng = np.random.default_rng(32)
    assert _judge("C30", _curriculum(2.0 + rng.normal(0, 0.5, 100))) == "reproduced"
    assert _judge("C30", _curriculum(0.6 + rng.normal(0, 0.1, 100))) == "not reproduced"  # ahead, but < 1 pellet
    assert _judge("C30", _curriculum(-2.0 + rng.normal(0, 0.5, 100))) == "not reproduced"
    # paired: the spread the two schedules share cancels (a gain of exactly 1.5 in every replicate)
    value, lo, hi, note = _claim("C30").measure(_curriculum(np.full(50, 1.5)))
    assert (value, lo, hi) == (1.5, 1.5, 1.5) and "every 2 min" in note
    assert (claims.CURRICULUM_ROBOTS, claims.CURRICULUM_START, claims.CURRICULUM_EVERY_S) == (6, 2, 120.0)


# --- the early-phase measurement: pushing while loaded --------------------------------------------


def test_loaded_pushing_counts_only_the_loaded_leg_and_names_the_target():
    tl = pd.DataFrame(
        {
            "replicate": 0,
            "robot": 0,
            "time_s": [0.0, 5.0, 8.0, 10.0, 30.0, 40.0, 50.0, 60.0, 80.0],
            "state": [
                "going_to_dig",
                "pushing",  # before the dig: not loaded
                "going_to_dig",
                "digging",
                "going_home",
                "pushing",  # the body
                "pushing",  # still pushing (a move writes a row)
                "going_home",
                "at_home",
            ],
        }
    )
    dep = pd.DataFrame({"replicate": [0], "robot": [0], "time_s": [80.0]})
    ct = pd.DataFrame(
        {
            "replicate": 0,
            "robot": 0,
            "time_s": [5.0, 40.0],
            "true_type": ["robot", "fault"],
            "response": ["acr", "acr"],
        }
    )
    row = loaded_pushing(tl, dep, ct).iloc[0]
    assert row.leg_start_s == 30.0 and row.leg_s == 50.0
    assert row.pushing_s == 20.0 and row.pushing_fault_s == 20.0 and row.pushing_robot_s == 0.0


@pytest.mark.slow
def test_early_phase_writes_its_tables(tmp_path):
    import early_phase

    out = tmp_path / "ep"
    assert early_phase.main(["--replicates", "2", "--workers", "1", "--quiet", "--out", str(out)]) == 0
    ratios = pd.read_csv(out / "ratios.csv")
    push = pd.read_csv(out / "pushing.csv")
    assert set(ratios.config) == {"fault", "no_fault"} and set(ratios.time_min) == {3.0, 5.0, 10.0}
    assert "baseline" not in set(ratios.policy)
    assert (push[push.policy == "baseline"].mean_pushing_s == 0).all()  # the Baseline never pushes
    assert (out / "early_phase.md").exists() and (out / "provenance.json").exists()


# --- end to end (a shortened run) ---------------------------------------------------------------


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("claims")
    argv = ["--replicates", "4", "--duration", "1080", "--workers", "1", "--quiet", "--out", str(out)]
    assert claims.main(argv) == 0
    return out, pd.read_csv(out / "claims.csv", keep_default_na=True)


def _f(v):
    return float(v) if pd.notna(v) else math.nan


def _by_hand(kind, lo, hi, value, ci_lo, ci_hi):
    """The rules as docs/claims.md states them, written out again independently."""
    if kind == "none" or not math.isfinite(value):
        return "not testable"
    if kind.startswith("ci_") and not (math.isfinite(ci_lo) and math.isfinite(ci_hi)):
        return "not testable"
    ok = {
        "ci_inside": lo <= ci_lo and ci_hi <= hi,
        "ci_above": ci_lo > lo,
        "ci_below": ci_hi < hi,
        "value_above": value > lo,
        "value_below": value < hi,
    }[kind]
    return "reproduced" if ok else "not reproduced"


@pytest.mark.slow
def test_table_has_one_row_per_claim_and_the_columns(report):
    out, t = report
    assert list(t.columns) == COLUMNS
    assert t.id.tolist() == [c.id for c in claims.CLAIMS]
    assert t.id.is_unique
    assert set(t.verdict) <= {"reproduced", "not reproduced", "not testable"}
    text = (out / "claims.md").read_text()
    assert text.count("\n| C") == len(t)
    assert all(f"- {i} (" in text for i in t.id)  # every claim's sentence is quoted
    assert (out / "provenance.json").exists()


@pytest.mark.slow
def test_every_verdict_follows_its_rule_from_the_numbers(report):
    _, t = report
    for r in t.itertuples(index=False):
        want = _by_hand(r.rule_kind, _f(r.rule_lo), _f(r.rule_hi), _f(r.model_value), _f(r.ci_low), _f(r.ci_high))
        assert r.verdict == want, r.id
        if math.isfinite(_f(r.ci_low)):
            assert _f(r.ci_low) <= _f(r.ci_high), r.id
        if claims.too_vague(r.rule_kind, _f(r.rule_lo), _f(r.rule_hi), _f(r.ci_low), _f(r.ci_high)):
            assert r.note.startswith("interval overlaps the band"), r.id


@pytest.mark.slow
def test_not_testable_rows_give_a_reason(report):
    _, t = report
    nt = t[t.verdict == "not testable"]
    assert nt.note.str.len().gt(10).all()
    for name in claims.ABLATIONS:
        row = t[t.claim.str.contains(name)]
        assert len(row) >= 1, name
        if name not in claims.POLICY_NAMES:
            assert (row.verdict == "not testable").all() and row.note.str.contains("not in this model").all()


def test_verdict_rule_edges():
    v = claims.verdict
    assert v("ci_above", 0.0, math.nan, 1.0, 0.0, 2.0) == "not reproduced"  # strictly above
    assert v("ci_below", math.nan, 0.1, 0.0, 0.0, 0.099) == "reproduced"
    assert v("value_above", 0.05, math.nan, 0.05, math.nan, math.nan) == "not reproduced"
    assert v("ci_above", 0.0, math.nan, math.nan, 1.0, 2.0) == "not testable"
    assert v("ci_overlaps", 0.0, 1.0, 0.5, 0.0, 1.0) == "not testable"  # the old rule is gone


@pytest.mark.parametrize(
    ("argv", "needle"),
    [(["--replicates", "2"], "--replicates"), (["--replicates", "4", "--set", "fault_physics.nope=1"], "nope")],
)
def test_bad_input_exits_2(capsys, tmp_path, argv, needle):
    with pytest.raises(SystemExit) as e:
        claims.main([*argv, "--quiet", "--out", str(tmp_path)])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1, err


def test_c29b_draws_from_a_generator_of_its_own():
    """The shared generator feeds the bootstrap of the claims after C29b: measuring C29b must not move it."""
    r = _clustered(np.full(30, 0.3), np.full(30, 0.1), np.linspace(60.0, 240.0, 30))
    before = r.rng.bit_generator.state
    first = _claim("C29b").measure(r)
    assert r.rng.bit_generator.state == before
    assert _claim("C29b").measure(r) == first  # and it is the same every time
