"""One provenance record: the same keys everywhere, strict JSON, versions and the command."""

from __future__ import annotations

import datetime as dt
import json
import math
from pathlib import Path

import numpy as np
import pytest

from acr_des import load_scenario, provenance
from acr_des.cli import main


def _strict(text: str) -> object:
    def bad(token: str) -> None:
        raise ValueError(f"non-standard JSON constant {token}")

    return json.loads(text, parse_constant=bad)


def test_record_has_every_key_in_order_and_is_strict_json(tmp_path: Path) -> None:
    p = load_scenario("paper")
    rec = provenance.record(
        "study:x",
        params=p,
        seed=3,
        seed_rule="rule",
        command=["studies/x.py", "--seed", "3"],
        details={"nan": math.nan, "inf": -math.inf, "np": np.float64(2.5), "arr": np.arange(3), "t": (1, 2)},
    )
    assert tuple(rec) == provenance.KEYS
    assert rec["command"] == ["studies/x.py", "--seed", "3"] and rec["seed"] == 3 and rec["kind"] == "study:x"
    assert rec["engine"] is None  # not said
    assert provenance.record("run", params=p, seed=3, seed_rule="rule", engine="hops")["engine"] == "hops"
    assert rec["params"] == json.loads(json.dumps(p.to_dict(), default=list))
    assert rec["details"] == {"nan": None, "inf": None, "np": 2.5, "arr": [0, 1, 2], "t": [1, 2]}
    assert set(rec["libraries"]) == {"simpy", "numpy", "pandas", "scipy", "statsmodels"}
    assert rec["libraries"]["numpy"] == np.__version__
    stamp = dt.datetime.fromisoformat(rec["created_utc"])
    assert stamp.utcoffset() == dt.timedelta(0)
    path = provenance.write(tmp_path / "provenance.json", rec)
    assert _strict(path.read_text()) == rec


def test_run_out_writes_the_record_and_strict_summary(tmp_path: Path) -> None:
    out = tmp_path / "run"
    argv = ["run", "--scenario", "no_fault", "--seed", "2", "--set", "duration_s=60", "--out", str(out)]
    assert main(argv) == 0
    prov = _strict((out / "provenance.json").read_text())
    assert isinstance(prov, dict) and tuple(prov) == provenance.KEYS
    assert prov["kind"] == "run" and prov["command"] == ["acr-des", *argv] and prov["seed"] == 2
    assert prov["engine"] == "runs"  # the default
    assert prov["params"]["duration_s"] == 60.0
    summary = _strict((out / "summary.json").read_text())
    assert isinstance(summary, dict) and summary["fault_x_cm"] is None  # NaN (no fault) as null


def test_run_out_to_a_file_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["run", "--set", "duration_s=10", "--out", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a file" in err


def test_sweep_manifest_carries_the_record(tmp_path: Path) -> None:
    from acr_des import sweep

    base = load_scenario("paper").with_overrides({"duration_s": 30.0})
    sweep.run(base, {"policy": ["baseline", "acr"]}, 1, root_seed=4, out=tmp_path / "s", scheduler="sequential",
              progress=False, seed_by=())  # fmt: skip
    m = _strict((tmp_path / "s" / "sweep.json").read_text())
    assert isinstance(m, dict) and set(provenance.KEYS) <= set(m)
    assert m["kind"] == "sweep" and m["seed"] == 4 and m["params"]["duration_s"] == 30.0
    assert m["details"] == {"rows": 2, "seed_by": [], "engines": ["runs"]} and m["engine"] == "runs"


def test_cli_has_the_sweep_subcommand_without_a_registry() -> None:
    from acr_des import cli

    assert not hasattr(cli, "SUBCOMMANDS")
    sub = next(a for a in cli.make_parser()._actions if a.dest == "command")
    assert set(sub.choices) == {"run", "scenarios", "params", "sweep", "compare", "animate", "app"}  # type: ignore[union-attr]
