"""Dask failures end in one line (issue 18, item 5): the scheduler killed, the only worker killed.

A LocalCluster runs in its own process group (so killing it leaves no orphan) and a worker
without a nanny joins it (so nothing restarts a killed worker). The sweep in this process
must stop with one SweepError line, keep every committed part, and resume to the same rows as
an uninterrupted sequential sweep.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from acr_des import load_scenario, sweep
from acr_des.sweep import executors

pytest.importorskip("distributed")
pytestmark = pytest.mark.slow

GRID = {"n_robots": [2, 3]}
REPS = 8
CLUSTER = (
    "import sys, time\n"
    "from distributed import LocalCluster\n"
    "c = LocalCluster(n_workers=int(sys.argv[1]), threads_per_worker=1, processes=True, host='127.0.0.1',\n"
    "                 dashboard_address=None, silence_logs=50)\n"
    "print(c.scheduler_address, flush=True)\n"
    "while True:\n"
    "    time.sleep(1)\n"
)


@pytest.fixture(scope="module")
def base():
    return load_scenario("paper").with_overrides({"duration_s": 900.0})


@pytest.fixture(scope="module")
def reference(base, tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "o"
    return sweep.run(base, GRID, REPS, root_seed=3, scheduler="sequential", out=out, progress=False)


def _start(args: list[str]) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, start_new_session=True,
                            env=env)  # fmt: skip


def _kill(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=30)


def _cluster(n_workers: int) -> tuple[subprocess.Popen, str]:
    proc = _start([sys.executable, "-c", CLUSTER, str(n_workers)])
    assert proc.stdout is not None
    address = proc.stdout.readline().strip()
    assert address.startswith("tcp://"), address
    return proc, address


def _worker(address: str) -> subprocess.Popen:
    dask = Path(sys.executable).with_name("dask")
    return _start([str(dask), "worker", address, "--no-nanny", "--nthreads", "1", "--no-dashboard"])


def _kill_after_first_part(out: Path, victim: subprocess.Popen) -> threading.Thread:
    def watch() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            try:
                if json.loads((out / "parts.json").read_text())["parts"]:
                    break
            except (OSError, ValueError, KeyError):
                pass
            time.sleep(0.05)
        _kill(victim)

    t = threading.Thread(target=watch, daemon=True)
    t.start()
    return t


def _run(base, out: Path, address: str, **kw):
    return sweep.run(base, GRID, REPS, root_seed=3, scheduler=address, out=out, progress=False, part_rows=1,
                     batch_size=1, **kw)  # fmt: skip


def _same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    cols = [c for c in a.columns if c != "wall_s"]
    pd.testing.assert_frame_equal(a[cols].reset_index(drop=True), b[cols].reset_index(drop=True), check_dtype=False)


@pytest.mark.parametrize("victim", ["scheduler", "worker"])
def test_a_lost_scheduler_or_worker_is_one_line_and_resume_completes(base, reference, tmp_path, victim, monkeypatch):
    monkeypatch.setattr(executors, "NO_WORKERS_S", 5.0)
    out = tmp_path / "o"
    cluster, address = _cluster(0)
    worker = _worker(address)
    try:
        watcher = _kill_after_first_part(out, cluster if victim == "scheduler" else worker)
        t0 = time.monotonic()
        with pytest.raises(sweep.SweepError) as e:
            _run(base, out, address)
        watcher.join()
        assert "\n" not in str(e.value) and "resume" in str(e.value), str(e.value)
        assert ("no worker" if victim == "worker" else "Dask") in str(e.value)
        assert time.monotonic() - t0 < 120
        kept = sweep.load(out)
        assert 0 < len(kept) < len(reference)
        _same(reference.merge(kept[["row", "replicate"]]), kept)  # the committed rows are intact
    finally:
        _kill(worker)
        _kill(cluster)
    cluster, address = _cluster(1)
    try:
        _same(reference, _run(base, out, address, resume=True))
    finally:
        _kill(cluster)
