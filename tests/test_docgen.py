"""The parameter table in docs/model.md is the one the code generates."""

from __future__ import annotations

from pathlib import Path

import pytest

from acr_des.params import FaultPhysicsParams, describe_fields, docgen

DOC = Path(__file__).resolve().parent.parent / "docs" / "model.md"


def test_committed_table_matches_the_code() -> None:
    text = DOC.read_text()
    assert docgen.with_table(text) == text, "docs/model.md is out of date: run python -m acr_des.params.docgen"


def test_table_has_one_row_per_parameter_with_its_default() -> None:
    rows = docgen.params_table().splitlines()[2:]
    fields = describe_fields()
    assert len(rows) == len(fields)
    by_name = {r.split(" | ")[0].strip("| `"): r.split(" | ")[1] for r in rows}
    fp = FaultPhysicsParams()
    assert by_name["fault_physics.squeeze_no_gap"] == f"{fp.squeeze_no_gap:g}"
    assert by_name["fault_physics.push_success"] == f"{fp.push_success:g}"
    assert by_name["fault_physics.push_contacts"] == "episode"
    assert by_name["n_robots"] == "3"


def test_policy_table_has_a_row_per_registered_policy_with_its_parameters() -> None:
    """The table of policies in docs/model.md is generated from the registry: it cannot fall behind it."""
    from acr_des.policies import REGISTRY

    rows = [r.split(" | ") for r in docgen.policies_table().splitlines()[2:]]
    assert [r[0].strip("| `") for r in rows] == list(REGISTRY)
    by_name = {r[0].strip("| `"): r for r in rows}
    assert by_name["acr"][1] == "yes" and by_name["baseline"][1] == "no"
    assert by_name["adaptive_reversal"][2] == "`policy.step`, `policy.half_life_s`"
    assert "not implementable" in by_name["oracle"][3]
    text = DOC.read_text()
    assert docgen.POLICIES_START in text and docgen.policies_table() in text


def test_check_mode_fails_on_a_stale_table(tmp_path: Path) -> None:
    stale = tmp_path / "m.md"
    stale.write_text(f"intro\n{docgen.START}\n| old |\n{docgen.END}\nrest\n")
    assert docgen.main([str(stale), "--check"]) == 1
    assert docgen.main([str(stale)]) == 0
    assert docgen.main([str(stale), "--check"]) == 0
    assert stale.read_text().startswith("intro\n") and stale.read_text().endswith(f"{docgen.END}\nrest\n")
    with pytest.raises(ValueError, match="markers"):
        docgen.with_table("no markers here")
