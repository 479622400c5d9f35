"""Clean exits (issue 18, item 3): a finished sweep never aborts at interpreter exit.

The abort ("terminate called without an active exception", exit 134) came from Arrow threads
releasing Python buffers (pandas hands Arrow a Python file for a path) while the interpreter
finalized: taking the GIL then ends the thread with pthread_exit, whose forced unwind through
Arrow's C++ frames calls std::terminate. The store now gives Arrow native buffers only, and the
progress bar starts no monitor thread.
"""

from __future__ import annotations

import subprocess
import sys
import threading
from collections import Counter

import pyarrow as pa
import pytest

from acr_des import load_scenario, sweep
from acr_des.sweep import store


def test_a_sweep_leaves_no_progress_monitor_thread(tmp_path):
    base = load_scenario("paper").with_overrides({"duration_s": 30.0})
    sweep.run(base, {"n_robots": [2, 3]}, 1, scheduler="sequential", out=tmp_path / "o", progress=True)
    assert not [t for t in threading.enumerate() if type(t).__name__ == "TMonitor"]


def test_parts_are_read_from_arrow_buffers_not_python_files(tmp_path, monkeypatch):
    base = load_scenario("paper").with_overrides({"duration_s": 30.0})
    out = tmp_path / "o"
    sweep.run(base, {"n_robots": [2, 3]}, 1, scheduler="sequential", out=out, progress=False, part_rows=1)
    sources = []
    real = store.pd.read_parquet

    def spy(source, *args, **kwargs):
        sources.append(source)
        return real(source, *args, **kwargs)

    monkeypatch.setattr(store.pd, "read_parquet", spy)
    assert len(sweep.load(out)) == 2 and sweep.report(out)["replicates"] == 2
    assert len(sources) == 4 and all(isinstance(s, pa.NativeFile) for s in sources)


CODE = "import sys\nfrom acr_des import cli\nsys.exit(cli.main(sys.argv[1:]))\n"


@pytest.mark.slow
def test_thirty_sweeps_beside_two_busy_processes_never_abort(tmp_path):
    design = tmp_path / "d.toml"
    design.write_text(
        'replicates = 2\n[base]\nduration_s = 60.0\n[grid]\npolicy = ["baseline", "acr"]\nn_robots = [2, 3]\n'
    )
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    codes: Counter[int] = Counter()
    try:
        for i in range(30):
            out = tmp_path / f"o{i}"
            cmd = [sys.executable, "-c", CODE, "sweep", str(design), "--out", str(out), "--workers", "2"]
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
            codes[proc.returncode] += 1
            assert "terminate called" not in proc.stderr, proc.stderr
    finally:
        for b in busy:
            b.kill()
            b.wait()
    assert codes == Counter({0: 30}), codes
