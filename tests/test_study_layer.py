"""The study layer: no study imports acr_des.cli or another study, and acr_des.study imports no cli.

A study script is thin (acr_des.study for options, sweeps and files; acr_des.analysis for the
statistics): a piece two studies share lives in the package, not in a study both import.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
STUDIES = sorted((ROOT / "studies").glob("*.py"))
STUDY_NAMES = {p.stem for p in STUDIES} | {"_runs"}


def _problems(path: Path) -> list[str]:
    """Every import of acr_des.cli or of a study module, and every use of sys.path, in ``path``."""
    bad = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            names = [mod, *(f"{mod}.{a.name}" for a in node.names)] if node.level == 0 else ["<relative>"]
        elif isinstance(node, ast.Attribute) and node.attr == "path" and getattr(node.value, "id", "") == "sys":
            bad.append(f"{path.name}:{node.lineno}: uses sys.path")
        hits = [n for n in names if n.split(".")[:2] == ["acr_des", "cli"] or n.split(".")[0] in STUDY_NAMES]
        if hits or "<relative>" in names:
            bad.append(f"{path.name}:{node.lineno}: imports {(hits or names)[0]}")
    return sorted(bad, key=lambda b: int(b.split(":")[1]))


def test_there_are_studies() -> None:
    assert {"anova", "calibrate", "claims", "crowding", "scaling"} <= {p.stem for p in STUDIES}
    assert not (ROOT / "studies" / "_runs.py").exists(), "the shared study code lives in acr_des/study"


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.name)
def test_a_study_imports_neither_the_cli_nor_another_study(path: Path) -> None:
    assert not _problems(path), "\n".join(_problems(path))


def test_the_study_package_imports_no_cli() -> None:
    bad = [b for f in sorted((ROOT / "acr_des" / "study").rglob("*.py")) for b in _problems(f)]
    assert not bad, "\n".join(bad)


def test_the_check_catches_each_kind(tmp_path: Path) -> None:
    f = tmp_path / "x.py"
    f.write_text(
        "import sys\nsys.path.insert(0, '.')\nimport calibrate\nfrom acr_des.cli import parse_sets\n"
        "from acr_des import cli\nfrom claims import CLAIMS\nfrom acr_des import study\nimport acr_des.analysis\n"
    )
    got = _problems(f)
    assert len(got) == 5, got
    assert [g.split(":")[1] for g in got] == ["2", "3", "4", "5", "6"]
