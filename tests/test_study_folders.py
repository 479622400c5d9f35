"""A study owns its ``--out`` (issue 28): it creates or resumes only its own folder and deletes only what it wrote.

Before, ``anova --out V`` deleted ``V/runs/trials/`` whatever it held (a ``thesis.tex``), a study
mixed its files into another study's finished folder, and ``--out ''`` wrote into the current folder.
"""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path

import pytest

from acr_des.study import folder
from acr_des.study.options import RESULTS

STUDIES = Path(__file__).resolve().parents[1] / "studies"
TINY = ["--robots", "2", "--replicates", "2", "--duration", "30", "--workers", "1", "--quiet"]


def study_main(script: str, argv: list[str], monkeypatch, capsys) -> tuple[int, str]:
    """Run ``studies/<script>``'s main in this process; return (exit code, stderr)."""
    if str(STUDIES) not in sys.path:
        monkeypatch.syspath_prepend(str(STUDIES))
    module = importlib.import_module(script)
    monkeypatch.setattr(sys, "argv", [str(STUDIES / f"{script}.py"), *argv])
    capsys.readouterr()
    try:
        code = module.main(argv)
    except SystemExit as e:
        code = e.code
    return code, capsys.readouterr().err


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def test_a_file_in_a_folder_the_study_did_not_make_is_never_deleted(tmp_path, monkeypatch, capsys):
    v = tmp_path / "V"
    (v / "runs" / "trials").mkdir(parents=True)
    (v / "runs" / "trials" / "thesis.tex").write_text("x")
    code, err = study_main("anova", ["--replicates", "4", "--out", str(v), "--quiet"], monkeypatch, capsys)
    assert code == 2 and "holds files but no study's results" in one_line(err)
    assert (v / "runs" / "trials" / "thesis.tex").read_text() == "x"


def test_a_file_inside_the_studys_own_sweep_folder_is_never_deleted(tmp_path, monkeypatch, capsys):
    out = tmp_path / "C"
    assert study_main("crowding", [*TINY, "--out", str(out)], monkeypatch, capsys)[0] == 0
    (out / "runs" / "crowding" / "summary" / "thesis.tex").write_text("x")
    code, err = study_main("crowding", [*TINY, "--out", str(out)], monkeypatch, capsys)
    assert code == 2 and "thesis.tex was not written by a sweep: nothing was deleted" in one_line(err)
    assert (out / "runs" / "crowding" / "summary" / "thesis.tex").read_text() == "x"
    (out / "runs" / "crowding" / "summary" / "thesis.tex").unlink()
    assert study_main("crowding", [*TINY, "--out", str(out)], monkeypatch, capsys)[0] == 0  # its own: rerun
    assert study_main("crowding", [*TINY, "--out", str(out), "--resume"], monkeypatch, capsys)[0] == 0


def test_another_studys_folder_is_refused_and_left_as_it_was(tmp_path, monkeypatch, capsys):
    out = tmp_path / "C"
    assert study_main("crowding", [*TINY, "--out", str(out)], monkeypatch, capsys)[0] == 0
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    code, err = study_main("anova", ["--replicates", "4", "--out", str(out), "--quiet"], monkeypatch, capsys)
    assert code == 2 and "holds the results of the crowding study, not anova's" in one_line(err)
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


def test_a_folder_marked_by_a_killed_run_is_resumed_by_its_study_only(tmp_path, monkeypatch, capsys):
    out = tmp_path / "K"
    (out / "runs").mkdir(parents=True)
    (out / "runs" / ".study").write_text(json.dumps({"study": "crowding"}))  # killed before provenance.json
    code, err = study_main("anova", ["--replicates", "4", "--out", str(out), "--quiet"], monkeypatch, capsys)
    assert code == 2 and "the crowding study" in one_line(err)
    assert study_main("crowding", [*TINY, "--out", str(out), "--resume"], monkeypatch, capsys)[0] == 0


@pytest.mark.parametrize("value", ["", " "])
def test_an_empty_out_is_refused(tmp_path, monkeypatch, capsys, value):
    monkeypatch.chdir(tmp_path)
    code, err = study_main("anova", ["--replicates", "4", "--out", value], monkeypatch, capsys)
    assert code == 2 and "argument --out" in one_line(err) and "is not a folder" in err
    assert not any(tmp_path.iterdir())


def test_every_committed_results_folder_is_its_own_studys():
    folders = sorted(p for p in RESULTS.iterdir() if p.is_dir())
    assert len(folders) >= 10
    for path in folders:
        assert folder.owner(path) == path.name and folder.problem(path, path.name) is None
        others = {"anova", "crowding"} - {path.name}
        assert all(folder.problem(path, o) for o in others)


@pytest.mark.parametrize("resume", [False, True])
def test_a_symlinked_sweep_folder_is_named_as_one_and_not_followed(tmp_path, monkeypatch, capsys, resume):
    out, elsewhere = tmp_path / "C", tmp_path / "elsewhere"
    assert study_main("crowding", [*TINY, "--out", str(out)], monkeypatch, capsys)[0] == 0
    (out / "runs" / "crowding").rename(elsewhere)
    (out / "runs" / "crowding").symlink_to(elsewhere)
    before = {p: p.read_bytes() for p in elsewhere.rglob("*") if p.is_file() and p.name != ".lock"}
    argv = [*TINY, "--out", str(out), *(["--resume"] if resume else [])]
    code, err = study_main("crowding", argv, monkeypatch, capsys)
    assert code == 2 and "runs/crowding is a symlink (to " in one_line(err) and "scheduler" not in err
    assert {p: p.read_bytes() for p in elsewhere.rglob("*") if p.is_file() and p.name != ".lock"} == before
