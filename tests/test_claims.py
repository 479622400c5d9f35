"""studies/claims.py: the table's shape, and every verdict follows its stated rule from the numbers.

Tiny options (4 replicates, one process): the verdicts themselves are not asserted, only that
each one is what its rule gives from the row's own value and interval.
"""

import math
import sys
from pathlib import Path

import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "studies"))
import claims  # noqa: E402

COLUMNS = [
    "id", "claim", "where", "paper_value", "model_value", "ci_low", "ci_high",
    "rule", "rule_kind", "rule_lo", "rule_hi", "verdict", "fitted", "note",
]  # fmt: skip


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("claims")
    assert claims.main(["--replicates", "4", "--workers", "1", "--quiet", "--out", str(out)]) == 0
    return out, pd.read_csv(out / "claims.csv", keep_default_na=True)


def test_table_has_one_row_per_claim_and_the_columns(report):
    out, t = report
    assert list(t.columns) == COLUMNS
    assert t.id.tolist() == [c.id for c in claims.CLAIMS]
    assert t.id.is_unique
    assert set(t.verdict) <= {"reproduced", "not reproduced", "not testable"}
    assert (out / "claims.md").read_text().count("\n| C") == len(t)
    assert (out / "provenance.json").exists()


def _f(v):
    return float(v) if pd.notna(v) else math.nan


def _by_hand(kind, lo, hi, value, ci_lo, ci_hi):
    """The rules as docs/calibration.md states them, written out again independently."""
    if kind == "none" or not math.isfinite(value):
        return "not testable"
    if kind.startswith("ci_") and not (math.isfinite(ci_lo) and math.isfinite(ci_hi)):
        return "not testable"
    ok = {
        "ci_overlaps": ci_lo <= hi and ci_hi >= lo,
        "ci_above": ci_lo > lo,
        "ci_below": ci_hi < hi,
        "value_above": value > lo,
        "value_below": value < hi,
    }[kind]
    return "reproduced" if ok else "not reproduced"


def test_every_verdict_follows_its_rule_from_the_numbers(report):
    _, t = report
    for r in t.itertuples(index=False):
        want = _by_hand(r.rule_kind, _f(r.rule_lo), _f(r.rule_hi), _f(r.model_value), _f(r.ci_low), _f(r.ci_high))
        assert r.verdict == want, r.id
        if math.isfinite(_f(r.ci_low)):
            assert _f(r.ci_low) <= _f(r.ci_high), r.id


def test_not_testable_rows_give_a_reason(report):
    _, t = report
    nt = t[t.verdict == "not testable"]
    assert nt.note.str.len().gt(10).all()
    for name in claims.ABLATIONS:
        row = t[t.claim.str.contains(name)]
        if name not in claims.POLICY_NAMES:
            assert (row.verdict == "not testable").all() and row.note.str.contains("not in this model").all()


def test_verdict_rule_edges():
    v = claims.verdict
    assert v("ci_overlaps", 1.6, 2.4, 1.0, 1.2, 1.6) == "reproduced"  # touching the band counts
    assert v("ci_overlaps", 1.6, 2.4, 1.0, 1.2, 1.59) == "not reproduced"
    assert v("ci_above", 0.0, math.nan, 1.0, 0.0, 2.0) == "not reproduced"  # strictly above
    assert v("ci_below", math.nan, 0.1, 0.0, 0.0, 0.099) == "reproduced"
    assert v("value_above", 0.05, math.nan, 0.05, math.nan, math.nan) == "not reproduced"
    assert v("ci_above", 0.0, math.nan, math.nan, 1.0, 2.0) == "not testable"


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
