"""The README's Python code blocks (```python fences) run as written, in a temporary folder.

A block that runs single replicates runs whole. A block that runs a sweep runs in the default
suite with its base scenario cut to a short duration (everything else as written: the design, the
replicates, the workers, the folders, relative to the temporary folder), and exactly as written in
the slow suite.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

import acr_des
from acr_des import sweep

README = Path(__file__).resolve().parent.parent / "README.md"
SHORT_SWEEP_S = 120.0


@dataclass(frozen=True)
class Block:
    line: int  # of the opening fence in README.md
    code: str

    @property
    def runs_a_sweep(self) -> bool:
        return "sweep.run(" in self.code


def python_blocks(text: str) -> list[Block]:
    """Every ```python fenced block of ``text`` with the line of its opening fence."""
    blocks = []
    for m in re.finditer(r"^```python[ \t]*\n(.*?)^```[ \t]*$", text, flags=re.M | re.S):
        blocks.append(Block(text.count("\n", 0, m.start()) + 1, m.group(1)))
    return blocks


BLOCKS = python_blocks(README.read_text())
SWEEPS = [b for b in BLOCKS if b.runs_a_sweep]


def _exec(block: Block) -> dict[str, Any]:
    namespace: dict[str, Any] = {"__name__": "readme"}
    exec(compile(block.code, f"{README.name}:{block.line}", "exec"), namespace)
    return namespace


def _folders_named(code: str) -> list[str]:
    """The output folders a block names (``out="..."``), relative ones only."""
    return [f for f in re.findall(r"\bout\s*=\s*[\"']([^\"']+)[\"']", code) if not Path(f).is_absolute()]


def test_the_readme_has_python_blocks_and_a_sweep() -> None:
    assert len(BLOCKS) >= 2, "the README's ```python examples are gone or their fences changed"
    assert SWEEPS, "no README block runs sweep.run"
    assert all(_folders_named(b.code) for b in SWEEPS), "every README sweep writes to a folder"


@pytest.mark.parametrize("block", BLOCKS, ids=[f"README.md:{b.line}" for b in BLOCKS])
def test_block_runs(block: Block, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    if block.runs_a_sweep:
        real = sweep.run

        def short(base: acr_des.Params, *args: Any, **kwargs: Any) -> Any:
            return real(base.with_overrides({"duration_s": min(base.duration_s, SHORT_SWEEP_S)}), *args, **kwargs)

        monkeypatch.setattr(sweep, "run", short)
    _exec(block)
    for folder in _folders_named(block.code):
        assert (tmp_path / folder).is_dir(), folder
    if block.runs_a_sweep:
        for folder in _folders_named(block.code):
            assert set(sweep.load(tmp_path / folder).duration_s) == {SHORT_SWEEP_S}, "the sweep ran shortened"


@pytest.mark.slow
@pytest.mark.parametrize("block", SWEEPS, ids=[f"README.md:{b.line}" for b in SWEEPS])
def test_sweep_block_runs_exactly_as_written(block: Block, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    ns = _exec(block)
    for folder in _folders_named(block.code):
        assert (tmp_path / folder).is_dir(), folder
    frames = [v for v in ns.values() if hasattr(v, "columns") and "replicate" in getattr(v, "columns", ())]
    assert frames and all(len(f) > 0 and (f.status == "ok").all() for f in frames)
