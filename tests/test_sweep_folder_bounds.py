"""A sweep reads, writes, moves and deletes only inside its own folder (issue 28).

A crafted ``parts.json`` (an absolute path, ``../x``, ``..``) is a corrupt ledger: one line,
nothing moved; a ``summary/`` or table folder that is a symlink to somewhere else is refused;
a part seeded by other columns (``seed_by``) is not kept.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from acr_des import load_scenario, sweep

GRID = {"policy": ["baseline", "acr"], "n_robots": [2, 3]}


@pytest.fixture(scope="module")
def base():
    return load_scenario("paper").with_overrides({"duration_s": 30.0})


def make(base, out: Path, **kw) -> None:
    kw = {"scheduler": "sequential", "progress": False, "part_rows": 2, "root_seed": 4, **kw}
    sweep.run(base, GRID, 2, out=out, collect=False, **kw)


def ledger(out: Path) -> dict:
    return json.loads((out / "parts.json").read_text())


def cli_sweep(tmp_path: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    design = tmp_path / "d.toml"
    design.write_text(
        'replicates = 2\nroot_seed = 4\n[base]\nduration_s = 30.0\n[grid]\npolicy = ["baseline", "acr"]\n'
    )
    cmd = [sys.executable, "-m", "acr_des.cli", "sweep", str(design), "--out", str(out), "--quiet", *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("name", ["ABS", "../victim.parquet", "..", "part-x/../../victim.parquet"])
def test_a_ledger_entry_that_is_not_a_bare_part_name_moves_nothing(base, tmp_path, name):
    victim = tmp_path / "victim.parquet"
    victim.write_text("the user's file")
    out = tmp_path / "o"
    make(base, out)
    doc = ledger(out)
    entry = next(iter(doc["parts"].values()))
    doc["parts"][str(victim) if name == "ABS" else name] = entry
    (out / "parts.json").write_text(json.dumps(doc))
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    for call in (lambda: sweep.load(out), lambda: make(base, out, resume=True)):
        with pytest.raises(sweep.SweepError, match="corrupt part list.*not a part name.*nothing was moved") as e:
            call()
        assert "\n" not in str(e.value)
    assert victim.read_text() == "the user's file"
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before


def test_the_command_names_a_ledger_entry_dot_dot_as_corrupt_in_one_line(tmp_path):
    out = tmp_path / "o"
    assert cli_sweep(tmp_path, out).returncode == 0
    doc = ledger(out)
    doc["parts"][".."] = next(iter(doc["parts"].values()))
    (out / "parts.json").write_text(json.dumps(doc))
    proc = cli_sweep(tmp_path, out, "--resume")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "corrupt part list" in lines[0] and "'..'" in lines[0], proc.stderr
    assert "busy" not in proc.stderr


def test_a_ledger_table_that_is_not_a_table_name_is_corrupt(base, tmp_path):
    out = tmp_path / "o"
    make(base, out)
    doc = ledger(out)
    next(iter(doc["parts"].values()))["tables"] = {"../../x": {"sha256": "0", "rows": 1}}
    (out / "parts.json").write_text(json.dumps(doc))
    with pytest.raises(sweep.SweepError, match=r"corrupt part list: '\.\./\.\./x' is not a table"):
        make(base, out, resume=True)


@pytest.mark.parametrize("where", ["summary", "tables", "tables/deposits"])
def test_a_folder_that_links_into_another_sweep_is_refused_and_nothing_moves(base, tmp_path, where):
    mine, other = tmp_path / "mine", tmp_path / "other"
    make(base, mine, tables=("deposits",))
    make(base, other, tables=("deposits",), root_seed=5)
    theirs = sorted(p.name for p in (other / where).rglob("*"))
    shutil.rmtree(mine / where)
    (mine / where).symlink_to(other / where)
    for call in (lambda: sweep.load(mine), lambda: make(base, mine, tables=("deposits",), resume=True)):
        with pytest.raises(sweep.SweepError, match="is a symlink to .* outside the sweep's folder") as e:
            call()
        assert "\n" not in str(e.value)
    assert sorted(p.name for p in (other / where).rglob("*")) == theirs
    assert len(sweep.load(other)) == 8 and not (mine / "quarantine").exists()


def test_a_link_inside_the_folder_is_still_accepted(base, tmp_path):
    out = tmp_path / "o"
    make(base, out)
    (out / "summary").rename(out / "summary-real")
    (out / "summary").symlink_to("summary-real")
    assert len(sweep.load(out)) == 8


def test_a_part_copied_from_a_sweep_seeded_otherwise_is_not_kept(base, tmp_path, capsys):
    crn, plain = tmp_path / "crn", tmp_path / "plain"
    make(base, crn, seed_by=["n_robots"])
    make(base, plain)  # the same design and root seed, every row its own seed group
    ref = sweep.load(crn)
    # copy one of plain's parts, with its ledger entry, over crn's part holding the same rows
    src_name, src_entry = sorted(ledger(plain)["parts"].items())[-1]
    doc = ledger(crn)
    rows = set(sweep.store.read_summary(plain, sweep.manifest(plain), src_name, src_entry)["row"])
    for name in list(doc["parts"]):
        if set(sweep.store.read_summary(crn, sweep.manifest(crn), name, doc["parts"][name])["row"]) == rows:
            (crn / "summary" / name).rename(tmp_path / name)  # set aside, so the copy sorts first
            del doc["parts"][name]
    shutil.copy(plain / "summary" / src_name, crn / "summary" / ("part-0" + src_name[5:]))
    doc["parts"]["part-0" + src_name[5:]] = src_entry
    (crn / "parts.json").write_text(json.dumps(doc))
    with pytest.raises(sweep.SweepError, match="seed group"):
        sweep.load(crn)
    capsys.readouterr()
    make(base, crn, seed_by=["n_robots"], resume=True)
    assert "seed group" in capsys.readouterr().err
    got = sweep.load(crn)
    cols = [c for c in ref.columns if c != "wall_s"]
    assert got[cols].equals(ref[cols])


def _drop_key_from_every_part(out: Path, key: str) -> None:
    """Rewrite ``out``'s summary parts as a version before summary key ``key`` existed would have."""
    doc = ledger(out)
    for name, entry in doc["parts"].items():
        path = out / "summary" / name
        df = sweep.store._read_part(path).drop(columns=[key])
        entry["summary"] = sweep.store._write_file(path, df)
    (out / "parts.json").write_text(json.dumps(doc))


def test_resuming_a_folder_written_before_a_summary_key_reruns_it_with_one_note(base, tmp_path, capsys):
    out, ref = tmp_path / "o", tmp_path / "ref"
    make(base, ref)
    make(base, out)
    _drop_key_from_every_part(out, "mean_p_e_final")
    capsys.readouterr()
    old = sweep.load(out)
    note = capsys.readouterr().err.strip().splitlines()
    assert len(note) == 1 and "before the summary key(s) mean_p_e_final existed" in note[0]
    assert "mean_p_e_final" not in old.columns
    make(base, out, resume=True)
    lines = [line for line in capsys.readouterr().err.splitlines() if "mean_p_e_final" in line]
    assert len(lines) == 1 and "moved to quarantine/; their replicates run again" in lines[0]
    got, want = sweep.load(out), sweep.load(ref)
    assert capsys.readouterr().err == ""
    cols = [c for c in want.columns if c != "wall_s"]
    assert got[cols].equals(want[cols]) and got.mean_p_e_final.notna().all()
