"""The summary's keys are its documentation's: ``experiment.SUMMARY_DOC`` documents every key of
``run_replicate(...).summary`` and nothing else, whatever the run (one tunnel or a site, a fault or
none, failures mid-run, a run shorter than the 10 and 30 minute marks); and every table's columns
are the ones ``records.DOCS`` documents."""

from __future__ import annotations

import math
import numbers

import pytest

from acr_des import Fault, load_scenario, run_replicate
from acr_des.engine.records import COLUMNS, DOCS
from acr_des.experiment import SUMMARY_DOC

RUNS = {
    "paper acr": ("paper", {"policy": "acr", "duration_s": 300.0}),
    "no fault baseline": ("no_fault", {"policy": "baseline", "duration_s": 300.0}),
    "shorter than 10 min": ("paper", {"duration_s": 60.0}),
    "every fault kind": (
        "paper",
        {
            "duration_s": 400.0,
            "faults": [
                Fault(x_cm=100.0, theta_deg=60.0),
                Fault(robot=0, at_s=30.0),
                Fault(at_s=60.0, x_range_cm=(150.0, 250.0)),
            ],
        },
    ),
    "a site with failures at a rate": ("network", {"duration_s": 300.0, "failure_rate_per_h": 20.0}),
}


@pytest.fixture(scope="module")
def summaries() -> dict[str, dict]:
    return {name: run_replicate(load_scenario(s).with_overrides(o), seed=3).summary for name, (s, o) in RUNS.items()}


@pytest.fixture(params=list(RUNS))
def summary(request: pytest.FixtureRequest, summaries: dict[str, dict]) -> dict:
    return summaries[request.param]


def test_every_key_is_documented_and_every_documented_key_is_there(summary: dict) -> None:
    undocumented = [k for k in summary if k not in SUMMARY_DOC]
    missing = [k for k in SUMMARY_DOC if k not in summary]
    assert not undocumented, f"summary keys without a line in experiment.SUMMARY_DOC: {undocumented}"
    assert not missing, f"documented in experiment.SUMMARY_DOC but not in the summary: {missing}"
    assert list(summary) == list(SUMMARY_DOC), "the summary lists its keys in the documented order"


def test_every_value_is_one_number(summary: dict) -> None:
    """A sweep row holds the summary as columns: one plain number (or flag) per key."""
    bad = {k: type(v).__name__ for k, v in summary.items() if not isinstance(v, numbers.Real)}
    assert not bad, bad


def test_each_key_has_a_one_line_meaning() -> None:
    for key, doc in SUMMARY_DOC.items():
        assert key.isidentifier() and key == key.lower(), key
        assert isinstance(doc, str) and doc.strip() and "\n" not in doc, key


def test_the_runs_reach_the_keys_that_need_them(summaries: dict[str, dict]) -> None:
    """The runs above are not all alike: a mid-run failure struck, and one site has several tunnels."""
    got = summaries
    assert got["every fault kind"]["n_faults"] >= 2
    assert not math.isnan(got["every fault kind"]["first_failure_s"])
    assert got["no fault baseline"]["n_faults"] == 0
    assert got["a site with failures at a rate"]["tunnels_with_pellets"] > 1


def test_every_table_has_its_documented_columns() -> None:
    """The README points to records.DOCS for the tables: each table of a run that records all of them."""
    p = load_scenario("paper").with_overrides(
        {"duration_s": 200.0, "trajectory_dt_s": 10.0, "map_snapshots_s": [100.0], "record_timeline": True}
    )
    tables = run_replicate(p, seed=3).tables()
    assert set(tables) == set(COLUMNS), "a table without documented columns, or one the run does not give"
    for name, df in tables.items():
        assert list(df.columns) == list(COLUMNS[name]), name
        assert all(DOCS[name][c].strip() for c in df.columns), name
