"""acr_des.analysis and acr_des.plots see DataFrames only: no import of the simulator."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "acr_des"


def _imports(path: Path, package: str) -> list[str]:
    """Every module ``path`` imports, relative imports resolved against ``package``."""
    names = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # from . import x / from ..x import y
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                names.append(".".join([*base, *([node.module] if node.module else [])]))
            else:
                names.append(node.module or "")
    return names


@pytest.mark.parametrize("sub", ["analysis", "plots"])
def test_subpackage_imports_nothing_of_the_simulator(sub: str) -> None:
    files = sorted((PACKAGE / sub).rglob("*.py"))
    assert files, f"acr_des/{sub} has no modules"
    bad = []
    for f in files:
        for name in _imports(f, f"acr_des.{sub}"):
            top = name.split(".")
            if top[0] == "acr_des" and (len(top) < 2 or top[1] != sub):
                bad.append(f"{f.relative_to(PACKAGE.parent)}: imports {name}")
    assert not bad, "\n".join(bad)


def test_the_check_catches_a_simulator_import(tmp_path: Path) -> None:
    f = tmp_path / "m.py"
    f.write_text("import acr_des.engine.model\nfrom .. import sweep\nfrom acr_des.analysis import stats\n")
    got = _imports(f, "acr_des.analysis")
    assert got == ["acr_des.engine.model", "acr_des", "acr_des.analysis"]


def test_old_modules_are_gone() -> None:
    for old in ("stats.py", "recovery.py", "plots.py", "plots_faults.py", "plots_scaling.py"):
        assert not (PACKAGE / old).exists(), old
