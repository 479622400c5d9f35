"""ABC-SMC's effective sample size on a toy like the inference: pyabc's plain kernel against studies/infer.py's.

    python bench/abc_proposal.py            # 4 proposals x 6 generations of 120 particles: 3-5 minutes
    python bench/abc_proposal.py --population 60 --generations 4

The toy has the inference's shape: 11 parameters uniform on [0, 1], of which 3 are seen (each
plus Gaussian noise, sd 0.15) and 8 are not. Each proposal runs the same ABC-SMC (pyabc's
median epsilon, one process, NumPy's global generator seeded alike); the table gives the
effective sample size (Kish) of every generation and the simulations of the last one. The
plain kernel density of a flat box has thin corners, so the particles accepted there carry the
weight; studies/infer.py mixes the prior into its proposal (docs/calibration.md, "The proposal").
"""

from __future__ import annotations

import argparse
import importlib.util
import logging
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SEEN, DIM, NOISE = np.array([0.2, 0.5, 0.8]), 11, 0.15


def _infer() -> Any:
    spec = importlib.util.spec_from_file_location("infer", ROOT / "studies" / "infer.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["infer"] = mod  # its dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def simulate(p: dict[str, float]) -> dict[str, np.ndarray]:
    theta = np.array([p[f"p{i}"] for i in range(len(SEEN))])
    return {"y": theta + np.random.normal(0.0, NOISE, len(SEEN))}


def distance(x: dict[str, np.ndarray], x0: dict[str, np.ndarray]) -> float:
    return float(np.sqrt(((x["y"] - x0["y"]) ** 2).sum()))


def run(kernel: Any, population: int, generations: int, db: Path) -> tuple[list[float], int]:
    import pyabc
    from pyabc.weighted_statistics import effective_sample_size

    prior = pyabc.Distribution(**{f"p{i}": pyabc.RV("uniform", 0.0, 1.0) for i in range(DIM)})
    np.random.seed(1)
    single = pyabc.sampler.SingleCoreSampler()
    abc = pyabc.ABCSMC(simulate, prior, distance, population_size=population, transitions=kernel, sampler=single)
    abc.new(f"sqlite:///{db}", {"y": SEEN})
    h = abc.run(max_nr_populations=generations)
    ess = [float(effective_sample_size(h.get_distribution(t=t)[1])) for t in range(h.max_t + 1)]
    return ess, int(h.get_all_populations().samples.iloc[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--population", type=int, default=120)
    ap.add_argument("--generations", type=int, default=6)
    args = ap.parse_args()
    import pyabc

    infer = _infer()
    infer.quiet_pyabc()
    logging.getLogger("ABC").setLevel(logging.WARNING)
    kernels = {
        "plain (pyabc's default)": lambda: pyabc.MultivariateNormalTransition(),
        "widened 3x": lambda: pyabc.MultivariateNormalTransition(scaling=3.0),
        "prior share 0.2, widened 1x": lambda: infer._defensive_class()(0.2, 1.0),
        f"infer.py (share {infer.PRIOR_SHARE:g}, widened {infer.TRANSITION_SCALING:g}x)": infer.defensive_kernel,
    }
    print(f"| proposal | effective sample size per generation (of {args.population}) | last generation's simulations |")
    print("|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for k, (name, make) in enumerate(kernels.items()):
            ess, sims = run(make(), args.population, args.generations, Path(tmp) / f"{k}.db")
            print(f"| {name} | {' / '.join(f'{e:.0f}' for e in ess)} | {sims} |", flush=True)


if __name__ == "__main__":
    main()
