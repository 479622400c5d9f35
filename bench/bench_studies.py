"""Wall time of the scaling study and of a 1,000-replicate paper sweep on each engine (issue 20, item 4).

    python bench/bench_studies.py --workers 2             # the whole scaling study and 1,000 replicates
                                                          # per engine: hours on a 2-core machine
    python bench/bench_studies.py --quick                 # a smoke run: a small scaling, 50 replicates
    python bench/bench_studies.py --only sweep --repeats 3 --json OUT

Each job is a subprocess of this tree (``python studies/scaling.py ... --engine E`` and
``acr-des sweep DESIGN --engine E``, DESIGN the paper scenario with ``replicates`` = 1000), run once
per engine and repeat, in a fresh temporary output folder, alternately on the same machine: hops,
runs, then runs, hops, and so on (a drift of the shared machine hits both engines alike). Each
figure is the median wall time over the repeats; the ratio is runs / hops.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENGINES = ("hops", "runs")
# --quick: every part of the scaling study on a few small configurations
QUICK_SCALING = [
    "--robots", "1,3",
    "--sizes", "3,30",
    "--rates", "0,2",
    "--failure-robots", "30",
    "--failure-replicates", "2",
    "--replicates", "2",
    "--duration", "120",
]  # fmt: skip


def acr_des_command() -> list[str]:
    """The ``acr-des`` command beside this Python, else ``python -m acr_des.cli``."""
    script = Path(sys.executable).with_name("acr-des")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "acr_des.cli"]


def job_command(job: str, engine: str, out: Path, a: argparse.Namespace) -> list[str]:
    """The command line of ``job`` (scaling or sweep) on ``engine``, writing under the fresh folder ``out``."""
    common = ["--engine", engine, "--workers", str(a.workers), "--quiet"]
    if job == "scaling":
        extra = QUICK_SCALING if a.quick else []
        return [sys.executable, str(ROOT / "studies" / "scaling.py"), *extra, "--out", str(out / "scaling"), *common]
    design = out / "paper.toml"
    design.write_text(f'scenario = "paper"\nreplicates = {a.replicates}\nroot_seed = 0\n[grid]\npolicy = ["acr"]\n')
    return [*acr_des_command(), "sweep", str(design), "--out", str(out / "sweep"), *common]


def run_job(job: str, engine: str, a: argparse.Namespace) -> float:
    """Wall seconds of one job in a fresh temporary folder (removed after); exit 1 with its stderr if it fails."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    with tempfile.TemporaryDirectory(prefix=f"bench-{job}-{engine}-") as tmp:
        cmd = job_command(job, engine, Path(tmp), a)
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, env=env, cwd=tmp, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    if proc.returncode != 0:
        print(f"{job} --engine {engine} failed (exit {proc.returncode}):\n{proc.stderr.strip()}", file=sys.stderr)
        raise SystemExit(1)
    return wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="worker processes of every job")
    ap.add_argument("--repeats", type=int, default=1, help="runs of each job per engine (alternating)")
    ap.add_argument("--replicates", type=int, default=None, help="replicates of the paper sweep (default 1000)")
    ap.add_argument("--only", choices=("scaling", "sweep"), default=None, help="one job only")
    ap.add_argument("--quick", action="store_true", help="a small scaling study and 50 replicates: a smoke run")
    ap.add_argument("--json", metavar="OUT", default=None, help="write the wall times to this JSON file")
    a = ap.parse_args(argv)
    if a.workers < 1 or a.repeats < 1 or (a.replicates is not None and a.replicates < 1):
        ap.error("--workers, --repeats and --replicates must be >= 1")
    if a.replicates is None:
        a.replicates = 50 if a.quick else 1000
    jobs = [a.only] if a.only else ["scaling", "sweep"]
    walls: dict[str, dict[str, list[float]]] = {j: {e: [] for e in ENGINES} for j in jobs}
    for rep in range(a.repeats):
        order = ENGINES if rep % 2 == 0 else ENGINES[::-1]
        for job in jobs:
            for engine in order:
                w = run_job(job, engine, a)
                walls[job][engine].append(w)
                print(f"  {job:<8} --engine {engine}: {w:8.1f} s", flush=True)
    what = {
        "scaling": "python studies/scaling.py" + (" (--quick: a small configuration)" if a.quick else ""),
        "sweep": f"acr-des sweep, paper scenario, {a.replicates} replicates",
    }
    print(f"\n{a.workers} worker(s), median of {a.repeats} run(s) per engine, alternating")
    print(f"{'job':<8} {'hops s':>9} {'runs s':>9} {'runs/hops':>9}  command")
    for job in jobs:
        h, r = statistics.median(walls[job]["hops"]), statistics.median(walls[job]["runs"])
        print(f"{job:<8} {h:>9.1f} {r:>9.1f} {r / h:>9.2f}  {what[job]}")
    if a.json:
        doc = {"workers": a.workers, "repeats": a.repeats, "quick": a.quick, "replicates": a.replicates}
        doc["wall_s"] = walls
        Path(a.json).write_text(json.dumps(doc, indent=2) + "\n")
        print(f"wrote {a.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
