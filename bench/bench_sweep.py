"""Sweep benchmark: throughput per worker count, Dask overhead, and the parent's peak memory.

    python bench/bench_sweep.py                 # about two minutes on 2 cores
    python bench/bench_sweep.py --replicates 200 --memory-counts 1000 10000

Prints, from one run:
  - replicates per second with 1 worker and with all local workers (process pool), and the speed-up;
  - the same sweep through a Dask LocalCluster: via an already running cluster (scheduling overhead
    alone) and via ``scheduler="local"`` (cluster start-up included), against the process pool;
  - the peak resident memory of the parent process streaming N summary replicates to parquet, for
    each N, each in a fresh process (``ru_maxrss``; the workers are not counted), through the API
    (``sweep.run(..., collect=False)``) and through the command line (``acr-des sweep``, which
    streams the same way and reads its closing report back from disk).

    python bench/bench_sweep.py --memory-only --memory-counts 1000 8000   # the memory table alone
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from acr_des import load_scenario, sweep


def _cpu() -> float:
    """CPU seconds of this process plus its finished (joined) children."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def timed(base, design, reps, **kw) -> float:
    return timed_cpu(base, design, reps, **kw)[0]


def timed_cpu(base, design, reps, **kw) -> tuple[float, float]:
    """(wall seconds, CPU seconds of parent and pool workers) of one sweep."""
    c0, t0 = _cpu(), time.perf_counter()
    df = sweep.run(base, design, reps, progress=False, **kw)
    dt, dc = time.perf_counter() - t0, _cpu() - c0
    assert len(df) == reps * max(1, len(sweep.expand_design(design))) and (df.status == "ok").all()
    return dt, dc


def best_of(k: int, fn) -> tuple[float, float]:
    """The fastest of k runs (the one least disturbed by other work on the machine)."""
    return min(fn() for _ in range(k))


def memory_child(n: int, duration_s: float, path: str) -> None:
    """Stream n short summary replicates to a temporary folder through the API or the command line;
    print the parent's peak RSS in MiB."""
    import contextlib
    import io

    from acr_des import cli

    base = load_scenario("paper").with_overrides({"duration_s": duration_s})
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "o"
        t0 = time.perf_counter()
        if path == "api":
            sweep.run(base, {"policy": ["baseline", "acr"]}, n // 2, out=out, collect=False, progress=False)
        else:
            design = Path(tmp) / "d.toml"
            design.write_text(
                f'replicates = {n // 2}\n[base]\nduration_s = {duration_s!r}\n[grid]\npolicy = ["baseline", "acr"]\n'
            )
            with contextlib.redirect_stdout(io.StringIO()):
                assert cli.main(["sweep", str(design), "--out", str(out), "--quiet"]) == 0
        dt = time.perf_counter() - t0
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB; before load() below
        rows = len(sweep.load(out))
    print(json.dumps({"n": n, "rows": rows, "peak_mib": peak, "seconds": dt}))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    # 1200: long enough (about 5 s on 2 cores) that a sweep's fixed cost, mostly connecting a Dask
    # client (about 0.3 s), does not pass for a per-replicate overhead
    ap.add_argument("--replicates", type=int, default=1200, help="paper replicates per throughput measurement")
    ap.add_argument("--memory-counts", type=int, nargs="+", default=[1000, 10000], help="replicates per memory run")
    ap.add_argument("--memory-duration", type=float, default=60.0, help="simulated seconds of a memory replicate")
    ap.add_argument("--repeat", type=int, default=2, help="time each throughput run this many times, keep the best")
    ap.add_argument("--memory-only", action="store_true", help="measure only the parent's peak memory")
    ap.add_argument("--_memory", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--_path", default="api", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a._memory is not None:
        memory_child(a._memory, a.memory_duration, a._path)
        return 0
    if a.replicates < 2 or any(n < 2 for n in a.memory_counts) or a.memory_duration <= 0 or a.repeat < 1:
        print("bench_sweep: error: counts must be >= 2, --repeat >= 1 and --memory-duration > 0", file=sys.stderr)
        return 2

    cores = os.cpu_count() or 1
    if a.memory_only:
        memory_table(a)
        return 0
    base = load_scenario("paper")
    design = {"policy": ["baseline", "acr"]}
    reps = a.replicates // 2
    n = 2 * reps
    print(f"acr_des sweep benchmark: {n} paper replicates (30 min simulated each), {cores} cores")
    print(f"  load average before: {os.getloadavg()[0]:.2f} (other work on the machine skews the speed-up)")

    timed(base, design, 4, scheduler="processes", workers=cores)  # warm the file cache and imports
    k = a.repeat
    t_seq, c_seq = best_of(k, lambda: timed_cpu(base, design, reps, scheduler="sequential"))
    t1, c1 = best_of(k, lambda: timed_cpu(base, design, reps, scheduler="processes", workers=1))
    tn, cn = best_of(k, lambda: timed_cpu(base, design, reps, scheduler="processes", workers=cores))
    print(f"  (best of {k} runs each; 'cpu/wall' is the parallelism the machine actually gave us)")
    print(f"  sequential (in process)      {n / t_seq:8.1f} rep/s   {t_seq:6.2f} s   cpu/wall {c_seq / t_seq:.2f}")
    print(f"  process pool, 1 worker       {n / t1:8.1f} rep/s   {t1:6.2f} s   cpu/wall {c1 / t1:.2f}")
    print(
        f"  process pool, {cores} workers      {n / tn:8.1f} rep/s   {tn:6.2f} s   cpu/wall {cn / tn:.2f}"
        f"   speed-up {t1 / tn:.2f}x"
    )

    try:
        from distributed import LocalCluster
    except ImportError:
        print("  dask: not installed (pip install -e '.[dask]'); skipped")
    else:
        with LocalCluster(
            n_workers=cores, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
        ) as cluster:
            addr = cluster.scheduler_address
            timed(base, design, 4, scheduler=addr)  # workers import acr_des once
            td = min(timed(base, design, reps, scheduler=addr) for _ in range(k))
        tl = min(timed(base, design, reps, scheduler="local", workers=cores) for _ in range(k))
        print(
            f"  dask, running LocalCluster   {n / td:8.1f} rep/s   {td:6.2f} s   overhead {100 * (td / tn - 1):+.1f}%"
        )
        print(
            f"  dask, scheduler='local'      {n / tl:8.1f} rep/s   {tl:6.2f} s   overhead {100 * (tl / tn - 1):+.1f}%"
        )
        print("    (overhead against the process pool; 'local' includes starting and stopping the cluster)")

    memory_table(a)
    print(f"  load average after: {os.getloadavg()[0]:.2f}")
    return 0


def memory_table(a: argparse.Namespace) -> None:
    print(f"  parent peak memory, streaming summaries ({a.memory_duration:g} s simulated each, fresh process per N):")
    for path, label in (("api", "sweep.run(collect=False)"), ("cli", "acr-des sweep")):
        for count in a.memory_counts:
            cmd = [sys.executable, __file__, "--_memory", str(count), "--memory-duration", str(a.memory_duration)]
            out = subprocess.run([*cmd, "--_path", path], capture_output=True, text=True, check=True)
            r = json.loads(out.stdout.strip().splitlines()[-1])
            print(
                f"    {label:26s} {r['n']:>7d} replicates  peak {r['peak_mib']:7.1f} MiB"
                f"   ({r['rows']} rows on disk, {r['seconds']:.1f} s)"
            )


if __name__ == "__main__":
    sys.exit(main())
