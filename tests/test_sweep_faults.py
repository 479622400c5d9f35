"""Fault injection: kills, concurrent writers, failed and interrupted writes, corrupt and copied parts,
a killed worker, a full disk. After each fault the sweep is resumed and compared, row for row,
with an uninterrupted run of the same sweep."""

from __future__ import annotations

import multiprocessing
import os
import random
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from conftest import SIGTERM_AT_REPLICATE_2

from acr_des import cli, load_scenario, sweep
from acr_des.sweep import runner
from acr_des.sweep.lock import FolderLock

GRID = {"policy": ["baseline", "acr"], "n_robots": [2, 3]}
REPS = 5
SEED = 7
TABLES = ("deposits",)
FORK = multiprocessing.get_context("fork")


@pytest.fixture(scope="module")
def base():
    return load_scenario("paper").with_overrides({"duration_s": 150.0})


@pytest.fixture(scope="module")
def reference(base, tmp_path_factory):
    """The uninterrupted sweep: (summary, deposits)."""
    out = tmp_path_factory.mktemp("ref") / "o"
    sweep.run(base, GRID, REPS, root_seed=SEED, tables=TABLES, scheduler="sequential", out=out, progress=False)
    summary, deposits = sweep.load(out), sweep.load(out, "deposits")
    assert len(deposits) > 0 and summary.total_pellets.sum() == deposits.pellets.sum()
    return summary, deposits


def _kw(out: Path, **extra):
    kw = {"root_seed": SEED, "tables": TABLES, "scheduler": "sequential", "out": out, "progress": False}
    kw.update({"part_rows": 2, "batch_size": 1, **extra})
    return kw


def same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Equal frames, row for row, except the wall-clock column."""
    cols = [c for c in a.columns if c != "wall_s"]
    assert list(a.columns) == list(b.columns)
    pd.testing.assert_frame_equal(a[cols].reset_index(drop=True), b[cols].reset_index(drop=True), check_dtype=False)


def resume_and_compare(base, reference, out: Path, **extra) -> None:
    sweep.run(base, GRID, REPS, resume=True, collect=False, **_kw(out, **extra))
    summary, deposits = reference
    same(summary, sweep.load(out))
    dep = sweep.load(out, "deposits").sort_values(["row", "replicate", "time_s"], kind="stable")
    ref = deposits.sort_values(["row", "replicate", "time_s"], kind="stable")
    same(ref, dep)


def consistent(out: Path) -> int:
    """What a killed sweep left is loadable: no duplicated pair, tables only for committed rows."""
    if not (out / sweep.MANIFEST).exists():
        return 0
    df = sweep.load(out)
    assert not df.duplicated(["row", "replicate"]).any()
    dep = sweep.load(out, "deposits")
    assert set(zip(dep.row, dep.replicate, strict=True)) <= set(zip(df.row, df.replicate, strict=True))
    return len(df)


def _child(base, out: Path, kw: dict) -> None:
    sweep.run(base, GRID, REPS, resume=True, collect=False, **_kw(out, **kw))


# --- kills -------------------------------------------------------------------------------------


def test_sigkill_at_twelve_random_moments_then_resume_is_exact(base, reference, tmp_path):
    t0 = time.monotonic()  # how long a whole forked sweep takes here: the kills land within it
    proc = FORK.Process(target=_child, args=(base, tmp_path / "timing", {}))
    proc.start()
    proc.join()
    span = time.monotonic() - t0
    out = tmp_path / "o"
    rng = random.Random(2024)
    counts = []
    for i in range(12):
        kw = {"scheduler": "processes", "workers": 2} if i % 4 == 3 else {}
        proc = FORK.Process(target=_child, args=(base, out, kw))
        proc.start()
        time.sleep(rng.uniform(0.0, span / 3))
        os.kill(proc.pid, signal.SIGKILL)  # a killed parent's pool workers die with it (PR_SET_PDEATHSIG)
        proc.join()
        counts.append(consistent(out))  # and its lock never blocks the next run
    total = len(GRID["policy"]) * len(GRID["n_robots"]) * REPS
    assert any(0 < c < total for c in counts), counts  # some kills landed mid-sweep
    resume_and_compare(base, reference, out)


def _hold_bar_lock_and_wait() -> None:
    bar = runner._bar(1, 0, False)
    type(bar).get_lock().acquire()  # as a child killed while it makes or closes a bar
    time.sleep(60)


def test_a_child_killed_holding_the_bar_lock_does_not_block_the_parent():
    runner._bar(1, 0, False).close()  # the parent has made a bar before it forks
    child = FORK.Process(target=_hold_bar_lock_and_wait)
    child.start()
    time.sleep(0.5)
    os.kill(child.pid, signal.SIGKILL)
    child.join()
    done = threading.Event()
    worker = threading.Thread(target=lambda: (runner._bar(1, 0, False).close(), done.set()), daemon=True)
    worker.start()
    assert done.wait(10), "a bar in the parent waits for a lock a killed child held"


def _children(pid: int) -> list[int]:
    kids = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        kids += [int(k) for k in (task / "children").read_text().split()]
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(") ", 1)[1][0]
    except FileNotFoundError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc")
def test_pool_workers_exit_when_the_parent_is_killed(base, tmp_path):
    out = tmp_path / "o"
    slow = base.with_overrides({"duration_s": 1800.0})
    args = (slow, {"policy": ["acr"]}, 40)
    kw = {"scheduler": "processes", "workers": 2, "out": out, "progress": False, "collect": False}
    proc = FORK.Process(target=sweep.run, args=args, kwargs=kw)
    proc.start()
    deadline = time.monotonic() + 20
    workers: list[int] = []
    while len(workers) < 2 and time.monotonic() < deadline:
        workers = _children(proc.pid)
        time.sleep(0.05)
    assert len(workers) == 2, "the pool did not start"
    os.kill(proc.pid, signal.SIGKILL)  # only the parent: nobody tells the workers
    proc.join()
    deadline = time.monotonic() + 5
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(w) for w in workers), "pool workers outlived their parent"
    with FolderLock(out):  # nor do they keep the folder's lock
        pass


def test_a_killed_worker_is_one_error_and_resume_completes(base, reference, tmp_path, monkeypatch, capsys):
    real = sweep.runner.run_replicate

    def oom(p, seed, **kw):
        if tuple(seed.spawn_key) == (2, 1):
            os.kill(os.getpid(), signal.SIGKILL)  # as the out-of-memory killer would
        return real(p, seed, **kw)

    monkeypatch.setattr(sweep.runner, "run_replicate", oom)  # forked pool workers inherit it
    out = tmp_path / "o"
    with pytest.raises(sweep.SweepError, match="worker process died.*--resume"):
        sweep.run(base, GRID, REPS, **_kw(out, scheduler="processes", workers=2))
    consistent(out)
    design = tmp_path / "d.toml"
    design.write_text(
        f'replicates = {REPS}\nroot_seed = {SEED}\ntables = ["deposits"]\n[base]\nduration_s = 150.0\n'
        '[grid]\npolicy = ["baseline", "acr"]\nn_robots = [2, 3]\n'
    )
    cmd = ["sweep", str(design), "--out", str(out), "--resume", "--quiet", "--workers", "2", "--batch-size", "1"]
    assert cli.main(cmd) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "worker process died" in err and "Traceback" not in err, err
    monkeypatch.setattr(sweep.runner, "run_replicate", real)
    assert cli.main(cmd) == 0
    resume_and_compare(base, reference, out)


# --- concurrent writers ---------------------------------------------------------------------------


def test_a_second_writer_gets_one_line_and_exit_2(base, reference, tmp_path, capsys):
    out = tmp_path / "o"
    design = tmp_path / "d.toml"
    design.write_text("replicates = 2\n[base]\nduration_s = 60.0\n[grid]\nn_robots = [2]\n")
    out.mkdir()
    with FolderLock(out):  # a live writer holds the folder
        assert cli.main(["sweep", str(design), "--out", str(out), "--resume", "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "in use by another sweep" in err and f"pid {os.getpid()}" in err, err
        with pytest.raises(sweep.SweepError, match="in use by another sweep"):
            sweep.run(base, GRID, REPS, **_kw(out))
    (out / ".lock").write_text("999999\n")  # a lock file left by a dead process does not block
    resume_and_compare(base, reference, out)


def test_a_folder_being_set_up_by_a_live_sweep_is_in_use_not_foreign(tmp_path, capsys):
    # a live writer between its lock and its sweep.json: the folder holds only a temporary file
    out = tmp_path / "o"
    design = tmp_path / "d.toml"
    design.write_text("replicates = 2\n[base]\nduration_s = 60.0\n[grid]\nn_robots = [2]\n")
    out.mkdir()
    (out / ".sweep.json.tmp").write_text("{}")
    with FolderLock(out):
        assert cli.main(["sweep", str(design), "--out", str(out), "--resume", "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "in use by another sweep" in err, err
    # with nobody holding it the same folder is foreign, and it gets no lock file of ours
    (out / ".lock").unlink()
    assert cli.main(["sweep", str(design), "--out", str(out), "--resume", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds files but no sweep.json" in err, err
    assert sorted(e.name for e in out.iterdir()) == [".sweep.json.tmp"]


def _cli_child(args: list[str], err_path: Path) -> None:
    with open(err_path, "w") as fh:
        os.dup2(fh.fileno(), 2)
        sys.stderr = fh
        code = cli.main(args)
    os._exit(code)


def test_two_concurrent_cli_sweeps_write_every_replicate_once(base, tmp_path):
    design = tmp_path / "d.toml"
    design.write_text(
        'replicates = 20\nroot_seed = 3\n[base]\nduration_s = 120.0\n[grid]\npolicy = ["baseline", "acr"]\n'
    )
    out = tmp_path / "o"
    args = ["sweep", str(design), "--out", str(out), "--resume", "--quiet", "--scheduler", "sequential"]
    args += ["--part-rows", "5"]
    procs = [FORK.Process(target=_cli_child, args=(args, tmp_path / f"err{i}")) for i in range(2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
    codes = sorted(p.exitcode for p in procs)
    errs = [(tmp_path / f"err{i}").read_text() for i in range(2)]
    # either they overlapped (one refused, one line) or the second found the sweep finished
    assert codes in ([0, 0], [0, 2]), (codes, errs)
    for p, err in zip(procs, errs, strict=True):
        if p.exitcode == 2:
            assert err.count("\n") == 1 and "in use by another sweep" in err, err
    df = sweep.load(out)
    assert len(df) == 40 and not df.duplicated(["row", "replicate"]).any()
    ref = sweep.run(base.with_overrides({"duration_s": 120.0}), {"policy": ["baseline", "acr"]}, 20, root_seed=3,
                    scheduler="sequential", progress=False)  # fmt: skip
    same(ref, df)


# --- failed and interrupted writes -------------------------------------------------------------------


def test_a_failed_table_write_keeps_no_rows_and_resume_writes_them(base, reference, tmp_path, monkeypatch):
    out = tmp_path / "o"
    real = sweep.store._write_file

    def fails(path, df):
        if path.parent.name == "deposits":
            raise OSError(28, "No space left on device")
        return real(path, df)

    monkeypatch.setattr(sweep.store, "_write_file", fails)
    with pytest.raises(sweep.SweepError, match=r"tables/deposits/part-.*cannot write this part"):
        sweep.run(base, GRID, REPS, **_kw(out))
    monkeypatch.setattr(sweep.store, "_write_file", real)
    assert not sweep.store._parts(out / "summary")  # the summary part was not committed without its table
    assert sweep.store.read_ledger(out) == {}
    resume_and_compare(base, reference, out)


def test_a_folder_not_laid_out_as_a_sweep_is_refused_before_anything_is_touched(base, tmp_path):
    out = tmp_path / "o"
    (out / "tables").mkdir(parents=True)
    (out / "tables" / "deposits").write_text("a file where a folder belongs")
    with pytest.raises(sweep.SweepError, match="holds files but no sweep.json") as e:
        sweep.run(base, GRID, REPS, **_kw(out))
    assert "\n" not in str(e.value) and (out / "tables" / "deposits").read_text().startswith("a file")
    done = _finished(base, tmp_path / "done")
    table_parts = sorted((done / "tables" / "deposits").iterdir())
    shutil.rmtree(done / "summary")
    (done / "summary").write_text("a file where the summary folder belongs")
    for resume in (True, False):
        with pytest.raises(sweep.SweepError, match="summary is not a folder as in a sweep's folder"):
            sweep.run(base, GRID, REPS, resume=resume, **_kw(done))
    with pytest.raises(sweep.SweepError, match="summary is not a folder"):
        sweep.load(done)
    assert sorted((done / "tables" / "deposits").iterdir()) == table_parts  # nothing deleted


def test_ctrl_c_during_a_table_write_never_writes_rows_twice(base, reference, tmp_path, monkeypatch):
    out = tmp_path / "o"
    real = sweep.store._write_file
    calls = {"n": 0}

    def interrupted(path, df):
        calls["n"] += 1
        if calls["n"] == 5:  # the third part's table
            raise KeyboardInterrupt
        return real(path, df)

    monkeypatch.setattr(sweep.store, "_write_file", interrupted)
    with pytest.raises(KeyboardInterrupt):
        sweep.run(base, GRID, REPS, **_kw(out))
    monkeypatch.setattr(sweep.store, "_write_file", real)
    assert consistent(out) == 4  # two whole parts; the third's rows were dropped, not written twice
    resume_and_compare(base, reference, out)


@pytest.mark.skipif(os.geteuid() != 0 or not shutil.which("mount"), reason="mounting a tmpfs needs root")
def test_a_full_disk_is_one_error_and_resume_completes(base, reference, tmp_path, capsys):
    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(disk)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        out = disk / "o"
        ballast = disk / "ballast"
        sweep.run(base, {"n_robots": [2]}, 1, scheduler="sequential", out=disk / "probe", progress=False)
        shutil.rmtree(disk / "probe")
        fd = os.open(ballast, os.O_WRONLY | os.O_CREAT)
        try:  # fill the disk, then give back a few kB: room for the manifest, not for the parts
            while True:
                os.write(fd, b"\0" * 4096)
        except OSError:
            pass
        finally:
            os.close(fd)
        os.truncate(ballast, ballast.stat().st_size - 12_288)
        with pytest.raises(sweep.SweepError, match="No space left on device"):
            sweep.run(base, GRID, REPS, **_kw(out, part_rows=4))
        assert not list(out.rglob(".part-*.tmp"))
        assert cli.main(["run", *"--set duration_s=60 --out".split(), str(disk / "run")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "No space left" in err and not (disk / "run").exists(), err
        assert not [p for p in disk.iterdir() if p.name.startswith(".run")]  # no partial folder either
        ballast.unlink()
        resume_and_compare(base, reference, out)
    finally:
        subprocess.run(["umount", str(disk)], check=False)


# --- corrupt, copied and half-written parts ------------------------------------------------------------


def _finished(base, tmp_path) -> Path:
    out = tmp_path / "o"
    sweep.run(base, GRID, REPS, collect=False, **_kw(out, part_rows=6))
    return out


def test_a_corrupt_part_is_named_and_resume_reruns_its_rows(base, reference, tmp_path, capsys):
    out = _finished(base, tmp_path)
    part = sweep.store._parts(out / "summary")[1]
    part.write_bytes(part.read_bytes()[:100])  # truncated, as a bad copy would leave it
    with pytest.raises(sweep.SweepError, match=f"{part.name}: its content differs from the SHA-256") as e:
        sweep.load(out)
    assert "\n" not in str(e.value) and "resume=True" in str(e.value)
    resume_and_compare(base, reference, out)
    assert "content differs" in capsys.readouterr().err
    assert (out / "quarantine" / f"summary-{part.name}").exists()


def test_a_part_of_another_schema_is_left_out_with_one_line(base, reference, tmp_path, capsys):
    out = _finished(base, tmp_path)
    pd.DataFrame({"x": [1]}).to_parquet(out / "summary" / "part-9.parquet")
    same(reference[0], sweep.load(out))
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "part-9.parquet: not listed in parts.json" in err


def test_a_copied_part_is_left_out_by_load_and_set_aside_by_resume(base, reference, tmp_path, capsys):
    out = _finished(base, tmp_path)
    part = sweep.store._parts(out / "summary")[0]
    shutil.copy(part, out / "summary" / "part-zz-copy.parquet")
    same(reference[0], sweep.load(out))
    assert "part-zz-copy.parquet: not listed" in capsys.readouterr().err
    resume_and_compare(base, reference, out)
    assert (out / "quarantine" / "summary-part-zz-copy.parquet").exists()


def test_a_missing_part_and_a_part_that_overlaps_it_are_set_aside_and_rerun(base, reference, tmp_path):
    out = _finished(base, tmp_path)
    first, second = sweep.store._parts(out / "summary")[:2]
    both = pd.concat([pd.read_parquet(first).iloc[:1], pd.read_parquet(second).iloc[:1]])
    second.unlink()  # so the mixed part holds one pair on disk and one that is not
    both.to_parquet(out / "summary" / "part-zz-mixed.parquet", index=False)
    with pytest.raises(sweep.SweepError, match=f"{second.name}: listed in parts.json but missing"):
        sweep.load(out)
    resume_and_compare(base, reference, out)
    assert (out / "quarantine" / "summary-part-zz-mixed.parquet").exists()


def test_half_written_parts_are_ignored_and_cleaned(base, reference, tmp_path):
    out = _finished(base, tmp_path)
    summary, deposits = reference
    (out / "summary" / ".part-x.parquet.tmp").write_bytes(b"half")
    orphan = out / "tables" / "deposits" / "part-00000000000000000001-orphan00.parquet"
    deposits.iloc[:3].to_parquet(orphan)  # a table whose summary part was never committed
    same(summary, sweep.load(out))
    assert len(sweep.load(out, "deposits")) == len(deposits)
    resume_and_compare(base, reference, out)
    assert not orphan.exists() and not list(out.rglob("*.tmp"))


# --- resume checks ------------------------------------------------------------------------------------


def test_resume_checks_version_tables_and_manifest(base, tmp_path, capsys):
    out = _finished(base, tmp_path)
    with pytest.raises(sweep.SweepError, match="tables"):
        sweep.run(base, GRID, REPS, resume=True, **_kw(out, tables=("deposits", "contacts")))
    text = (out / "sweep.json").read_text()
    (out / "sweep.json").write_text(text.replace('"version": "', '"version": "0.0.0-old'))
    with pytest.raises(sweep.SweepError, match="package version"):
        sweep.run(base, GRID, REPS, resume=True, **_kw(out))
    (out / "sweep.json").write_text("[]")
    with pytest.raises(sweep.SweepError, match="sweep.json: not a sweep manifest"):
        sweep.run(base, GRID, REPS, resume=True, **_kw(out))
    (out / "sweep.json").write_bytes(b"\xff\xfe{")
    with pytest.raises(sweep.SweepError, match="sweep.json: not a sweep manifest"):
        sweep.load(out)


def test_an_unreachable_scheduler_leaves_no_folder_behind(base, tmp_path, monkeypatch):
    def unreachable(scheduler, workers=None):
        raise OSError("Timed out trying to connect to tcp://10.255.255.1:8786 after 1 s")

    monkeypatch.setattr(sweep.api, "make_executor", unreachable)
    out = tmp_path / "o"
    with pytest.raises(sweep.SweepError, match="scheduler tcp://10.255.255.1:8786: cannot start or reach it"):
        sweep.run(base, GRID, 1, scheduler="tcp://10.255.255.1:8786", out=out, progress=False)
    assert not out.exists()  # so a retry without --resume is not refused
    monkeypatch.undo()
    assert len(sweep.run(base, GRID, 1, scheduler="sequential", out=out, progress=False)) == 4


# --- time limit -------------------------------------------------------------------------------------


@pytest.mark.parametrize("scheduler", ["sequential", "processes"])
def test_a_replicate_past_the_wall_limit_becomes_an_error_row(base, tmp_path, monkeypatch, scheduler):
    real = sweep.runner.run_replicate

    def hangs(p, seed, **kw):
        if tuple(seed.spawn_key) == (1, 0):
            while True:
                pass
        return real(p, seed, **kw)

    monkeypatch.setattr(sweep.runner, "run_replicate", hangs)
    t0 = time.monotonic()
    df = sweep.run(base, GRID, 2, time_limit_s=0.5, scheduler=scheduler, workers=2, progress=False)
    assert time.monotonic() - t0 < 20
    bad = df[df.status == "error"]
    assert bad[["row", "replicate"]].values.tolist() == [[1, 0]]
    assert bad.error.item().startswith("ReplicateTimeout: the replicate ran past time_limit_s = 0.5 s")
    assert (df[df.status == "ok"].total_pellets >= 0).all() and len(df) == 8


def test_the_wall_limit_works_in_a_worker_thread_too():
    import threading

    from acr_des.sweep.timeout import ReplicateTimeout, wall_limit

    got = []

    def spin():
        try:
            with wall_limit(0.3):
                while True:
                    pass
        except ReplicateTimeout as e:
            got.append(str(e))

    t = threading.Thread(target=spin)
    t.start()
    t.join(10)
    assert not t.is_alive() and got == ["the replicate ran past time_limit_s = 0.3 s of wall-clock time"]


def test_sigterm_commits_what_finished_and_resume_completes(base, reference, tmp_path, monkeypatch):
    real = sweep.runner.run_replicate
    order: list[tuple[int, int]] = []

    def stop_at(p, seed, **kw):
        key = tuple(seed.spawn_key)
        if key == (2, 3):  # as a batch scheduler's or `kill`'s SIGTERM would, mid-sweep
            os.kill(os.getpid(), signal.SIGTERM)  # the handler raises here: this one never finishes
        result = real(p, seed, **kw)
        order.append(key)
        return result

    monkeypatch.setattr(sweep.runner, "run_replicate", stop_at)
    out = tmp_path / "o"
    before = signal.getsignal(signal.SIGTERM)
    # parts of 1000 rows: nothing would reach the disk before the end but for the unwinding
    with pytest.raises(sweep.Terminated, match="SIGTERM"):
        sweep.run(base, GRID, REPS, **_kw(out, part_rows=1000))
    assert signal.getsignal(signal.SIGTERM) is before  # the handler is the sweep's only while it runs
    df = sweep.load(out)
    assert sorted(zip(df.row, df.replicate, strict=True)) == sorted(order)  # every finished one, once
    assert len(df) == 2 * REPS + 3
    monkeypatch.setattr(sweep.runner, "run_replicate", real)
    resume_and_compare(base, reference, out)


def test_the_command_exits_143_with_one_line_on_sigterm(tmp_path):
    design = tmp_path / "d.toml"
    design.write_text(
        'scenario = "paper"\nreplicates = 4\nroot_seed = 5\n[base]\nduration_s = 60.0\n[grid]\npolicy = ["acr"]\n'
    )
    out = tmp_path / "o"
    code = SIGTERM_AT_REPLICATE_2
    cmd = [sys.executable, "-c", code, "sweep", str(design), "--out", str(out), "--quiet", "--scheduler", "sequential"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 143, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "SIGTERM" in lines[0] and "--resume" in lines[0]
    assert len(sweep.load(out)) == 2
