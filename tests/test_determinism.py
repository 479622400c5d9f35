"""Same (params, seed) gives identical tables, run after run and process after process; seeds matter."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from acr_des import Result, load_scenario, run_replicate

sys.path.insert(0, str(Path(__file__).parent / "golden"))
import corpus  # noqa: E402

PARAMS = {"trajectory_dt_s": 5.0, "map_snapshots_s": [600.0, 1800.0]}


def digest(res: Result) -> dict[str, str]:
    """Per table (and the summary without its wall time), its column hashes: the golden corpus's one result hash."""
    return {name: json.dumps(cols, sort_keys=True) for name, cols in corpus.result_hashes(res).items()}


@pytest.mark.parametrize("scenario", ["paper", "no_fault", "midrun_failure"])
@pytest.mark.parametrize("policy", ["baseline", "acr", "acr_share"])
def test_same_seed_same_tables(scenario: str, policy: str) -> None:
    p = load_scenario(scenario).with_overrides({**PARAMS, "policy": policy})
    a, b = run_replicate(p, 7), run_replicate(p, 7)
    assert a.tables().keys() == b.tables().keys()
    for name, df in a.tables().items():
        pd.testing.assert_frame_equal(df, b.tables()[name], check_exact=True)
    assert {k: v for k, v in a.summary.items() if k != "wall_s"} == {
        k: v for k, v in b.summary.items() if k != "wall_s"
    }
    assert a.provenance == b.provenance
    assert len(a.contacts) > 0 and a.trajectory is not None and len(a.trajectory) > 0


def test_int_seed_equals_its_seed_sequence() -> None:
    p = load_scenario("paper")
    assert digest(run_replicate(p, 5)) == digest(run_replicate(p, np.random.SeedSequence(5)))
    spawned = np.random.SeedSequence(5).spawn(2)
    assert digest(run_replicate(p, spawned[0])) != digest(run_replicate(p, spawned[1]))


def test_same_tables_in_another_process() -> None:
    p = load_scenario("paper").with_overrides(PARAMS)
    here = {seed: digest(run_replicate(p, seed)) for seed in (0, 3)}
    code = (
        "import json, sys\n"
        "sys.path.insert(0, sys.argv[1])\n"
        "from test_determinism import PARAMS, digest\n"
        "from acr_des import load_scenario, run_replicate\n"
        "p = load_scenario('paper').with_overrides(PARAMS)\n"
        "print(json.dumps({s: digest(run_replicate(p, s)) for s in (0, 3)}))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, str(Path(__file__).parent)],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONHASHSEED": "123", "PATH": ""},  # a different hash seed must not matter
    )
    there = {int(k): v for k, v in json.loads(out.stdout).items()}
    assert there == here


def test_different_seeds_differ() -> None:
    p = load_scenario("paper")
    digests = [digest(run_replicate(p, s)) for s in range(5)]
    contacts = {d["contacts"] for d in digests}
    assert len(contacts) == 5
    assert len({d["summary"] for d in digests}) == 5


def test_policies_share_the_environment_noise_until_acr_first_acts() -> None:
    """Named streams: under one seed, Baseline and ACR see the same contacts until the first push."""
    p = load_scenario("paper")
    for seed in range(3):
        base = run_replicate(p.with_overrides({"policy": "baseline"}), seed).contacts
        acr = run_replicate(p.with_overrides({"policy": "acr"}), seed).contacts
        first = acr.index[acr.response == "acr"]
        assert len(first) > 0
        n = int(first[0])
        cols = [c for c in acr.columns if c != "r_c"]
        assert n > 0
        pd.testing.assert_frame_equal(base[cols].iloc[:n], acr[cols].iloc[:n], check_exact=True)
        assert base.r_c.isna().all() and acr.r_c.iloc[:n].between(0.0, 1.0).all()


def test_provenance_reruns_the_result() -> None:
    from acr_des import Params

    p = load_scenario("paper").with_overrides({"policy": "baseline"})
    res = run_replicate(p, 9)
    prov = json.loads(json.dumps(res.provenance))  # what provenance.json holds
    again = run_replicate(Params.from_dict(prov["params"]), prov["seed"])
    assert digest(again) == digest(res)
    assert prov["version"] and prov["seed"] == 9
