"""docs/tutorial.md runs as written: its files are saved and its commands run in order, in an empty folder.

The tutorial's fences: ```sh blocks hold commands (one a line), ```toml or ```python blocks with
``title="name"`` are files to save. The fast test checks that every command parses (the
``acr-des`` parser, Python's compiler, the design loader); the slow one runs it all, end to end.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from acr_des.cli import make_parser

TUTORIAL = Path(__file__).resolve().parent.parent / "docs" / "tutorial.md"


@dataclass(frozen=True)
class Step:
    line: int  # of the opening fence in tutorial.md
    kind: str  # "command" or "file"
    text: str  # the command line, or the file's text
    name: str = ""  # the file's name


def steps(text: str) -> list[Step]:
    """The tutorial's commands and files, in order."""
    out = []
    for m in re.finditer(r'^```(\w+)(?: title="([^"]+)")?[ \t]*\n(.*?)^```[ \t]*$', text, flags=re.M | re.S):
        line = text.count("\n", 0, m.start()) + 1
        lang, title, body = m.groups()
        if title:
            out.append(Step(line, "file", body, title))
        elif lang == "sh":
            out += [Step(line, "command", c) for c in body.splitlines() if c.strip() and not c.startswith("#")]
    return out


STEPS = steps(TUTORIAL.read_text())
COMMANDS = [s for s in STEPS if s.kind == "command"]


def test_the_tutorial_has_the_five_parts() -> None:
    words = [shlex.split(s.text)[:2] for s in COMMANDS]
    for cmd in (["acr-des", "run"], ["acr-des", "compare"], ["acr-des", "animate"], ["acr-des", "sweep"]):
        assert cmd in words, cmd
    assert any("--fault" in s.text for s in COMMANDS if s.text.startswith("acr-des compare"))
    assert [s.name for s in STEPS if s.kind == "file"] == ["angles.toml", "figure.py"]
    assert ["python", "figure.py"] in words


@pytest.mark.parametrize("step", COMMANDS, ids=lambda s: f"line{s.line}")
def test_every_command_parses(step: Step) -> None:
    argv = shlex.split(step.text)
    if argv[0] == "acr-des":
        a = make_parser().parse_args(argv[1:])  # a bad option exits 2 here
        assert a.func is not None
    else:
        assert argv[0] == "python" and any(s.name == argv[1] for s in STEPS), step


def test_the_files_are_a_design_and_a_script(tmp_path: Path) -> None:
    from acr_des.sweep.design import read_design

    for s in STEPS:
        if s.name.endswith(".py"):
            compile(s.text, s.name, "exec")
        elif s.name.endswith(".toml"):
            (tmp_path / s.name).write_text(s.text)
            d = read_design(tmp_path / s.name)
            assert isinstance(d.design, dict) and d.replicates == 10
            assert len(d.design["policy"]) * len(d.design["faults"]) == 8  # the 8 rows the text names


def _run(step: Step, cwd: Path, env: dict[str, str]) -> str:
    argv = shlex.split(step.text)
    # the interpreter of the tests, whatever is on PATH: the same code, the same environment
    argv = [sys.executable, "-m", "acr_des.cli", *argv[1:]] if argv[0] == "acr-des" else [sys.executable, *argv[1:]]
    done = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"tutorial.md:{step.line}: {step.text}\n{done.stderr}"
    return done.stdout


@pytest.mark.slow
def test_the_tutorial_runs_end_to_end(tmp_path: Path) -> None:
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(Path(__file__).resolve().parent.parent)}
    out = {}
    for s in STEPS:
        if s.kind == "file":
            (tmp_path / s.name).write_text(s.text)
        else:
            out[s.text] = _run(s, tmp_path, env)
    said = "\n".join(out.values())
    assert "faulty robot F0" in said and "Fieller, paired" in said
    assert (tmp_path / "trial.html").stat().st_size > 10_000
    assert (tmp_path / "angles.png").stat().st_size > 10_000
    from acr_des import sweep

    df = sweep.load(tmp_path / "angles")
    assert len(df) == 80 and sorted(set(df.fault_theta0_deg)) == [0.0, 30.0, 60.0, 90.0]
    table = out["python figure.py"]
    assert re.search(r"acr\s+90\.0\s+[\d.]+", table), table
