"""An impatient Ctrl-C Ctrl-C (issue 28): two or three SIGINTs end a piped 2-worker sweep within seconds.

Before, the second SIGINT cut the cleanup short and the pool's workers (which had the SIGINT too)
were joined at exit for ever (``multiprocessing.util._exit_function`` -> ``Process.join``).
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from acr_des import sweep

# About 10 s of work on 2 workers: the sweep must still be running when the signals come, on a
# loaded machine too (40 replicates of 30 minutes, about 2 s, once finished first while the other
# xdist worker ran a study, and the late signals then met an interpreter already exiting: exit 0)
REPS = 100
DESIGN = f'replicates = {REPS}\nroot_seed = 3\n[base]\nduration_s = 3600.0\n[grid]\npolicy = ["baseline", "acr"]\n'


def _committed(out: Path) -> int:
    try:
        return len(json.loads((out / "parts.json").read_text())["parts"])
    except (OSError, ValueError, KeyError):
        return 0


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def interrupt_once(tmp_path: Path, n_signals: int, i: int = 0, *extra: str, at_start: bool = False) -> None:
    """Start a piped 2-worker sweep, wait for its first commit, send ``n_signals`` SIGINTs 50 ms apart, resume it.

    ``extra`` options go to the sweep (``--scheduler local``); ``at_start`` interrupts as soon as
    the folder is made (while the executor starts) instead of after the first commit.
    """
    design = tmp_path / "d.toml"
    design.write_text(DESIGN)
    out = tmp_path / f"o{i}"
    cmd = [sys.executable, "-m", "acr_des.cli", "sweep", str(design), "--out", str(out), "--quiet"]
    opts = ["--workers", "2", "--part-rows", "1", "--batch-size", "1", *extra]
    # SIGINT at its default in the child: a test run started in the background of a script (nohup
    # ... &) ignores SIGINT, the child inherits that, and Python then installs no KeyboardInterrupt
    proc = subprocess.Popen(
        [*cmd, *opts],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,
    )
    try:
        deadline = time.monotonic() + 60
        started = (lambda: (out / "sweep.json").exists()) if at_start else (lambda: _committed(out) > 0)
        while not started() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        for _ in range(n_signals):
            proc.send_signal(signal.SIGINT)
            time.sleep(0.05)
        _, err = proc.communicate(timeout=15)  # a hang fails here
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, f"exit {proc.returncode}, {_committed(out)} of {2 * REPS} committed: {err}"
    lines = err.strip().splitlines()
    assert lines[-1:] == ["acr-des: interrupted"], err
    if not extra:  # Dask's own log lines (a port in use, a worker outliving its scheduler) are not ours
        assert len(lines) == 1, err
    if not at_start:
        assert 0 < len(sweep.load(out)) < 2 * REPS
    done = subprocess.run([*cmd, *opts, "--resume"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    df = sweep.load(out)
    assert len(df) == 2 * REPS and not df.duplicated(["row", "replicate"]).any()


def test_two_sigints_50_ms_apart_end_a_piped_pool_sweep(tmp_path):
    interrupt_once(tmp_path, 2)


@pytest.mark.slow
@pytest.mark.parametrize("n_signals", [2, 3])
def test_repeated_sigints_always_end_a_piped_pool_sweep(tmp_path, n_signals):
    for i in range(4):
        interrupt_once(tmp_path, n_signals, i)


@pytest.mark.slow
@pytest.mark.parametrize("at_start", [False, True])
def test_two_sigints_end_a_dask_local_sweep_even_while_its_cluster_starts(tmp_path, at_start):
    pytest.importorskip("distributed")
    interrupt_once(tmp_path, 2, 0, "--scheduler", "local", at_start=at_start)
