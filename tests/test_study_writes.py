"""A study's final files are written whole or not at all (acr_des.study.outputs.replaced).

A write that fails halfway (a full disk, a kill between two writes) must leave the file as it
was, never a truncated table that a replot or a reader takes for a result, and no temporary
file behind.
"""

from __future__ import annotations

import ast
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd
import pytest

from acr_des import study

STUDIES = Path(__file__).resolve().parents[1] / "studies"


class DiskFull(OSError):
    pass


def test_a_table_that_fails_halfway_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch) -> None:
    path = tmp_path / "means.csv"
    study.write_table(pd.DataFrame({"a": [1, 2]}), path)
    old = path.read_bytes()
    real = pd.DataFrame.to_csv

    def half(self, target, **kw):
        Path(target).write_text(real(self, **kw)[:5])  # a part of the table reaches the disk, then it fails
        raise DiskFull("no space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_csv", half)
    with pytest.raises(DiskFull):
        study.write_table(pd.DataFrame({"a": range(1000)}), path)
    assert path.read_bytes() == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["means.csv"]


@pytest.mark.parametrize("name", ["runs.parquet", "means.csv"])
def test_a_table_round_trips_in_its_format(tmp_path, name) -> None:
    df = pd.DataFrame({"x": [0.1, 2.5], "policy": ["acr", "baseline"]})
    study.write_table(df, tmp_path / name)
    back = pd.read_parquet(tmp_path / name) if name.endswith(".parquet") else pd.read_csv(tmp_path / name)
    pd.testing.assert_frame_equal(back, df)
    assert [p.name for p in tmp_path.iterdir()] == [name]


def test_a_text_and_a_figure_are_replaced_whole(tmp_path, monkeypatch) -> None:
    study.write_text(tmp_path / "summary.md", "# old\n")
    with pytest.raises(DiskFull), study.replaced(tmp_path / "summary.md") as tmp:
        tmp.write_text("# new, half")
        raise DiskFull("no space left on device")
    assert (tmp_path / "summary.md").read_text() == "# old\n"
    fig, ax = plt.subplots()
    ax.plot([0, 1])
    study.save_figure(fig, tmp_path / "fig.png")
    assert (tmp_path / "fig.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png", "summary.md"]


def test_no_study_writes_a_final_file_directly() -> None:
    """Every table and summary of studies/ goes through study.write_table / write_text / save_figure."""
    direct = []
    for script in sorted(STUDIES.glob("*.py")):
        for node in ast.walk(ast.parse(script.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                via_study = isinstance(node.func.value, ast.Name) and node.func.value.id == "study"
                if not via_study and node.func.attr in ("to_csv", "to_parquet", "write_text", "write_bytes", "savefig"):
                    direct.append(f"{script.name}:{node.lineno} .{node.func.attr}")
    assert direct == []
