"""Simulation-based inference: a posterior over every unknown, from the paper's experiment as data.

    python studies/infer.py [--quick] [--population N] [--generations G] [--models default,issue17]
                            [--seed S] [--out DIR] [--workers W] [--scheduler S] [--resume] [--quiet]

ABC-SMC (pyabc) over the priors of acr_des/params/priors.py. One simulation is the paper's
experiment: 3 Baseline and 3 ACR trials of the paper scenario (30 min, independent seeds),
summarized by the statistics of acr_des/analysis/paper_data.py and scored by its distance
to the paper's observed vector (docs/calibration.md, "Inference"). Two runs share one history
database (``<out>/runs/inference.db``): the posterior under the default physics, then, when
``--models`` names more than one model, model selection between them (posterior model
probabilities). ``--resume`` continues both from their last finished generation (pyabc's
``abc.load``): a killed run loses at most the generation it was in.

Seeds: simulation seeds follow from ``--seed`` and the particle's parameters
(``SeedSequence(seed, spawn_key=(model, hash of the parameters, policy, trial))``), so a
particle's experiment is the same in any process. pyabc draws its proposals from NumPy's
global generator, which the study seeds with ``--seed``: with ``--workers 1`` a run is
deterministic; with more workers pyabc's samplers reseed their processes and accept particles
in the order they finish, so a run is not.

Writes to ``--out`` (default data/results/inference): ``posterior.parquet`` (the last
generation's particles and weights), ``marginals.png`` (each marginal against its prior),
``pairs.png``, ``identifiability.csv``, ``ppc.csv`` (posterior predictive check of every
fitted statistic), ``heldout.csv`` (posterior predictions of the paper's other statements),
``models.csv``, ``generations.csv``, ``point.toml`` (the posterior medians of the calibrated
parameters: the defaults), ``summary.md`` and ``provenance.json``.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import importlib.util
import logging
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from acr_des import Params, study
from acr_des.analysis import paper_data
from acr_des.analysis.intervals import wilson_interval
from acr_des.experiment import run_replicate
from acr_des.params import ISSUE17_PHYSICS, calibrated_names
from acr_des.params.priors import Prior, priors_for
from acr_des.sweep.lock import FolderBusy, FolderLock

STUDY = "inference"
ROOT_SEED = 2500  # used by no other study
MODELS: dict[str, dict[str, object]] = {"default": {}, "issue17": dict(ISSUE17_PHYSICS)}
# (population, generations, simulation cap of the posterior run): the full run fits in about an hour
# on 2 cores; the model selection stops at MODEL_SHARE of the cap (it only needs the direction)
SIZES = {"full": (400, 8, 8000), "quick": (24, 3, 0)}
MODEL_SHARE = 0.5
# The proposal: pyabc's Gaussian kernel density, widened threefold, mixed with the prior (a
# defensive mixture, Hesterberg 1995). Most of the 11 priors are flat boxes the data barely
# narrow, and a kernel density of a box has thin corners, so the few particles accepted there
# carried all the weight: with the plain kernel the effective sample size fell 120 -> 16 -> 3
# in the run of stop 31, and 400 -> 88 at the first step with the widened one alone. With a
# share of prior draws a weight (prior / proposal) is at most 1 / PRIOR_SHARE. On a toy of 8
# flat and 3 informative parameters (120 particles, 6 generations) the effective sample size
# stays 108-117 at share 0.2 and width 3, against 9 -> 2 with the plain kernel (bench/abc_proposal.py).
TRANSITION_SCALING = 3.0
PRIOR_SHARE = 0.2
# Stop after a generation whose effective sample size falls below this share of the population;
# the posterior is the last generation at or above it (the next narrows epsilon only by weight on a few)
ESS_STOP = 0.15
MIN_ESS = 30.0  # effective particles below which a narrow posterior says nothing (about 1/4 of the population)
PPC_DRAWS = 100  # posterior predictive experiments (about 0.35 s each)
HELDOUT_DRAWS = 40  # posterior draws for the held-out predictions: a share's Wilson half-width <= 0.16
KEY_PPC, KEY_HELDOUT = 1, 2  # spawn keys of the predictive seeds (the ABC runs use 0)
# The defaults of the "calibrated" parameters are the posterior's weighted medians, rounded to
# POINT_DECIMALS: with about 390 effective particles over a nearly flat posterior a median's Monte
# Carlo standard error is about 1.25 * 0.28 / sqrt(390) = 0.018, so a third decimal would be noise
POINT_DECIMALS = 2
MID, HOME, FACE = 150.0, 50.0, 254.0  # body centres (cm), as studies/claims.py: FACE is its face_x at this geometry


# --- one simulated experiment --------------------------------------------------------------


def particle_key(values: Mapping[str, float]) -> int:
    """A 64-bit integer of a particle's parameter values (their names sorted): its simulations' seed."""
    text = ",".join(f"{k}={float(values[k])!r}" for k in sorted(values))
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little")


def experiment(p: Params, seed: int, key: Sequence[int], trials: int = paper_data.PAPER_TRIALS) -> dict[str, float]:
    """Run the paper's experiment (``trials`` Baseline and ACR trials of ``p``) and return its statistics."""
    rows, deps, tracks = [], [], []
    for k, pol in enumerate(paper_data.POLICIES):
        q = p.with_overrides({"policy": pol})
        for i in range(trials):
            res = run_replicate(q, np.random.SeedSequence(seed, spawn_key=(*key, k, i)))
            rows.append({"policy": pol, "trial": i, **res.summary})
            deps.append(res.deposits.assign(policy=pol, trial=i))
            tracks.append(res.fault_track.assign(policy=pol, trial=i))
    return paper_data.experiment_statistics(
        pd.DataFrame(rows), pd.concat(deps, ignore_index=True), pd.concat(tracks, ignore_index=True), p.duration_s
    )


@dataclass(frozen=True)
class Simulator:
    """pyabc's model: a particle's parameters -> the statistics of one experiment (picklable)."""

    base: Params
    seed: int
    model: int
    priors: Mapping[str, Prior]

    def __call__(self, pars: Mapping[str, float]) -> dict[str, float]:
        values = from_unit(pars, self.priors)
        return experiment(self.base.with_overrides(values), self.seed, (0, self.model, particle_key(values)))


def from_unit(pars: Mapping[str, float], priors: Mapping[str, Prior]) -> dict[str, float]:
    """pyabc's particle (each parameter as its prior quantile, flat names) -> dotted name -> value."""
    return {unflat(k): priors[unflat(k)].from_unit(float(v)) for k, v in pars.items()}


def flat(name: str) -> str:
    """A dotted parameter name as a pyabc parameter name (``fault_physics.friction`` -> ``fault_physics__friction``)."""
    return name.replace(".", "__")


def unflat(name: str) -> str:
    return name.replace("__", ".")


def model_base(base: Params, name: str) -> Params:
    return study.make_params(base, MODELS[name])


def pyabc_prior(priors: Mapping[str, Prior]) -> Any:
    """Every parameter as its prior quantile, uniform on [0, 1] (for W, the quantile of its logarithm).

    :class:`Simulator` maps a quantile back (:func:`from_unit`): the same prior, and the prior part
    of the proposal (:func:`defensive_kernel`) is the unit box.
    """
    import pyabc

    return pyabc.Distribution(**{flat(n): pyabc.RV("uniform", 0.0, 1.0) for n in priors})


# --- the ABC runs ---------------------------------------------------------------------------


def sampler(args: argparse.Namespace) -> Any:
    """pyabc's sampler for the options: one process, a process pool, or Dask (local or an address)."""
    from pyabc import sampler as s

    if args.scheduler not in ("processes", "sequential"):
        from distributed import Client, LocalCluster

        client = Client(args.scheduler) if "://" in args.scheduler else Client(LocalCluster(n_workers=args.workers))
        return s.DaskDistributedSampler(dask_client=client)
    if args.workers == 1 or args.scheduler == "sequential":
        return s.SingleCoreSampler()
    return s.MulticoreEvalParallelSampler(n_procs=args.workers)


def abc_run(
    args: argparse.Namespace, base: Params, names: Sequence[str], db: Path, abc_id: int, label: str, cap: int
) -> tuple[Any, list[dict[str, Prior]]]:
    """Run (or, with ``--resume``, continue) ABC-SMC over the models ``names`` up to ``--generations``.

    Each generation after the first runs on a fresh ``ABCSMC`` that loads the history (pyabc's
    ``abc.load``): the path of a resume, so a resumed run and an uninterrupted one are the same
    code (rerunning one ``ABCSMC`` object would keep its first epsilon). Returns the history and
    the priors of each model.
    """
    import pyabc

    quiet_pyabc()
    bases = [model_base(base, n) for n in names]
    priors = [priors_for(b.flat()) for b in bases]
    sims = [Simulator(b, args.seed, i, p) for i, (b, p) in enumerate(zip(bases, priors, strict=True))]
    pool = sampler(args)  # one per run: every generation's fresh ABCSMC reuses it (with Dask, one cluster)

    def make() -> Any:
        kernels = [defensive_kernel() for _ in sims]
        return pyabc.ABCSMC(
            sims if len(sims) > 1 else sims[0],
            [pyabc_prior(p) for p in priors] if len(sims) > 1 else pyabc_prior(priors[0]),
            paper_data.distance,
            population_size=args.population,
            transitions=kernels if len(sims) > 1 else kernels[0],
            sampler=pool,
        )

    url = f"sqlite:///{db}"
    abc, done = None, 0
    if args.resume and db.exists() and _has_run(db, abc_id):
        done = int(pyabc.History(url, _id=abc_id).max_t) + 1
    else:
        abc = make()
        if abc.new(url, paper_data.observed()).id != abc_id:
            study.fail(f"{db}: holds other runs; start without --resume in a new --out, or remove it")
    bar = _bar(args.generations, done, label, args.quiet)
    history = None if abc is not None else pyabc.History(url, _id=abc_id)
    for _ in range(done, args.generations):
        if cap and history is not None and history.total_nr_simulations >= cap:
            break  # the budget is spent: stop at a whole generation (a resume with a larger one continues)
        if len(sims) == 1 and history is not None and posterior_generation(history, args.population) < history.max_t:
            break  # the weight is on a few particles: a further generation would only narrow epsilon on them
        if abc is None:
            abc = make()
            abc.load(url, abc_id)
        history = abc.run(max_nr_populations=1)
        abc = None
        bar.set_postfix(eps=f"{history.get_all_populations().epsilon.iloc[-1]:.3g}", sims=history.total_nr_simulations)
        bar.update(1)
    bar.close()
    return history if history is not None else pyabc.History(url, _id=abc_id), priors


@functools.cache
def _defensive_class() -> type:
    """pyabc's Gaussian kernel density mixed with the unit-box prior (made on first use: pyabc is an extra)."""
    from pyabc.parameters import Parameter
    from pyabc.transition import MultivariateNormalTransition

    class DefensiveTransition(MultivariateNormalTransition):  # type: ignore[misc]
        """(1 - share) x the kernel density of the last generation + share x the prior (1 on the unit box)."""

        def __init__(self, share: float, scaling: float) -> None:
            super().__init__(scaling=scaling)
            self.share = share

        def rvs_single(self) -> Any:
            if np.random.uniform() < self.share:  # pyabc's proposals all come from NumPy's global generator
                return Parameter({k: float(np.random.uniform()) for k in self.X.columns})
            return super().rvs_single()

        def rvs(self, size: int | None = None) -> Any:
            if size is None:
                return self.rvs_single()
            return pd.DataFrame([dict(self.rvs_single()) for _ in range(size)])

        def pdf(self, x: Any) -> Any:
            return (1.0 - self.share) * super().pdf(x) + self.share  # particles lie in the box: prior density 1

    return DefensiveTransition


def defensive_kernel() -> Any:
    """The proposal of every generation after the first (PRIOR_SHARE, TRANSITION_SCALING)."""
    return _defensive_class()(PRIOR_SHARE, TRANSITION_SCALING)


def quiet_pyabc() -> None:
    """pyabc logs every generation at INFO on stderr; the study's bar shows progress instead."""
    for name in list(logging.root.manager.loggerDict):
        if name.startswith("ABC"):
            logging.getLogger(name).setLevel(logging.WARNING)


def _has_run(db: Path, abc_id: int) -> bool:
    import pyabc

    return any(int(r.id) == abc_id for r in pyabc.History(f"sqlite:///{db}").all_runs())


def _bar(total: int, initial: int, label: str, quiet: bool) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=label, unit="gen", disable=quiet, file=sys.stderr)


# --- what the posterior says ---------------------------------------------------------------


def posterior_generation(history: Any, population: int) -> int:
    """The last generation whose effective sample size is at least ESS_STOP of the population (0 at worst)."""
    for t in range(int(history.max_t), 0, -1):
        if ess(history.get_distribution(m=0, t=t)[1]) >= ESS_STOP * population:
            return t
    return 0


def posterior(history: Any, priors: Mapping[str, Prior], t: int, m: int = 0) -> pd.DataFrame:
    """Generation ``t``'s particles of model ``m``: one column per parameter (dotted names, values) and ``weight``."""
    df, w = history.get_distribution(m=m, t=t)
    values = [from_unit(row, priors) for row in df.to_dict("records")]
    out = pd.DataFrame(values, columns=sorted(values[0])).reset_index(drop=True)
    out["weight"] = np.asarray(w, float) / float(np.sum(w))
    return out


def weighted_quantile(x: np.ndarray, w: np.ndarray, q: Sequence[float]) -> np.ndarray:
    i = np.argsort(x)
    cw = np.cumsum(w[i]) - 0.5 * w[i]
    return np.interp(q, cw / w.sum(), x[i])


def identifiability(post: pd.DataFrame, priors: Mapping[str, Prior]) -> pd.DataFrame:
    """Per parameter: the posterior's central 90 % interval against the prior's, in the prior's own scale.

    "identified" when the posterior interval is at most half the prior's (the paper's data rule
    out at least half of what was thought possible), else "not identified by the paper's data".
    Log scale for a loguniform prior. When a few particles carry the weight (an effective sample
    size below MIN_ESS), an interval is theirs, not the data's, narrow or wide: the verdict is
    "undecided (effective sample size N)".
    """
    rows = []
    w = post.weight.to_numpy(float)
    n_eff = ess(w)
    for name, p in priors.items():
        log = p.family == "loguniform"
        f: Callable[[Any], Any] = np.log if log else (lambda v: v)
        x = f(post[name].to_numpy(float))
        lo, med, hi = weighted_quantile(x, w, (0.05, 0.5, 0.95))
        prior_w = 0.9 * (f(p.hi) - f(p.lo))
        ratio = (hi - lo) / prior_w
        back: Callable[[Any], Any] = np.exp if log else (lambda v: v)
        rows.append(
            {
                "parameter": name,
                "prior": p.text(),
                "median": float(back(med)),
                "q05": float(back(lo)),
                "q95": float(back(hi)),
                "width_ratio": float(ratio),
                "verdict": (
                    f"undecided (effective sample size {n_eff:.0f})"
                    if n_eff < MIN_ESS
                    else "identified"
                    if ratio <= 0.5
                    else "not identified by the paper's data"
                ),
                "ess": n_eff,
            }
        )
    return pd.DataFrame(rows)


def point_estimate(post: pd.DataFrame, names: Sequence[str] | None = None) -> dict[str, float]:
    """The posterior point estimate the defaults use: each weighted median, rounded to POINT_DECIMALS.

    Medians, not a MAP: the posterior is nearly flat (identifiability.csv), so a kernel density's
    mode would move with the bandwidth and the particles' noise; a median moves by its standard error.
    """
    w = post.weight.to_numpy(float)
    out = {}
    for n in names if names is not None else calibrated_names():
        med = weighted_quantile(post[n].to_numpy(float), w, (0.5,))[0]
        out[n] = round(float(med), POINT_DECIMALS)
    return out


def write_point(out: Path, post: pd.DataFrame, source: str) -> dict[str, float]:
    """Write ``point.toml``: the point estimate, as overrides (the defaults in acr_des/params are these)."""
    point = point_estimate(post)
    header = [
        "The posterior point estimate: weighted medians of studies/infer.py's posterior, rounded to "
        f"{POINT_DECIMALS} decimals",
        f"(docs/calibration.md). Source: {source}. The defaults of the calibrated parameters are these.",
    ]
    study.write_overrides(out / "point.toml", point, header)
    return point


def ess(w: Any) -> float:
    """Kish's effective sample size of importance weights (pyabc's): how many equal particles they are worth."""
    from pyabc.weighted_statistics import effective_sample_size

    return float(effective_sample_size(np.asarray(w, float)))


def draws(post: pd.DataFrame, n: int, rng: np.random.Generator) -> pd.DataFrame:
    """``n`` particles resampled by weight (with replacement), parameters only."""
    idx = rng.choice(len(post), size=n, p=post.weight.to_numpy(float))
    return post.drop(columns=["weight"]).iloc[idx].reset_index(drop=True)


def predictive_check(base: Params, post: pd.DataFrame, args: argparse.Namespace, n: int) -> pd.DataFrame:
    """Fresh experiments at ``n`` posterior draws: each fitted statistic's predictive 90 % interval vs the paper's."""
    rng = np.random.default_rng(np.random.SeedSequence(args.seed, spawn_key=(KEY_PPC,)))
    sims = [
        experiment(study.make_params(base, d), args.seed, (KEY_PPC, j))
        for j, d in enumerate(_records(draws(post, n, rng)))
    ]
    sim = pd.DataFrame(sims)
    rows = []
    for s in paper_data.OBSERVED:
        v = sim[s.name].dropna().to_numpy(float)
        lo, med, hi = np.quantile(v, (0.05, 0.5, 0.95))
        rows.append(
            {
                "statistic": s.name,
                "paper": s.observed,
                "median": med,
                "q05": lo,
                "q95": hi,
                "paper_inside_90": bool(lo <= s.observed <= hi),
                "share_at_or_below_paper": float(np.mean(v <= s.observed)),
                "experiments": len(v),
            }
        )
    return pd.DataFrame(rows)


def _records(df: pd.DataFrame) -> list[dict[str, float]]:
    return [{k: float(v) for k, v in r.items()} for r in df.to_dict("records")]


# the held-out configurations (studies/claims.py's): label -> (overrides of the paper scenario, policies)
def _fault(x: float, theta: float) -> list[dict[str, float]]:
    return [{"x_cm": x, "theta_deg": theta}]


HELDOUT_CONFIGS: dict[str, tuple[dict[str, Any], tuple[str, ...]]] = {
    "paper": ({"faults": _fault(MID, 90.0)}, ("baseline", "acr", "push_always", "push_fixed")),
    "face_perpendicular": ({"faults": _fault(FACE, 90.0)}, ("baseline", "acr")),
    "home_parallel": ({"faults": _fault(HOME, 0.0)}, ("baseline", "acr")),
    "six_robots": ({"faults": _fault(MID, 90.0), "n_robots": 6}, ("baseline", "acr")),
    "midrun_failure": ({"faults": [{"robot": 0, "at_s": 600.0}], "n_robots": 4}, ("baseline", "acr")),
}


Pellets = Mapping[tuple[str, str], np.ndarray]  # (configuration, policy) -> pellets at 30 min per replicate


def _m(r: Pellets, c: str, p: str) -> float:
    return float(np.mean(r[(c, p)]))


def _gain(r: Pellets, c: str) -> float:
    return _m(r, c, "acr") - _m(r, c, "baseline")


def _ratio(r: Pellets, c: str) -> float:
    return _m(r, c, "acr") / max(_m(r, c, "baseline"), 1e-9)


@dataclass(frozen=True)
class HeldOut:
    """A statement of the paper the fit never saw, as a measure of one draw's runs and studies/claims.py's rule."""

    claim: str
    what: str
    measure: Callable[[Pellets], float]
    side: str  # the rule holds when the measure is "above" or "below" the threshold
    threshold: float


HELDOUT = (
    HeldOut(
        "C17",
        "ACR's gain (pellets) with the body at the face minus mid-tunnel (pushing fails at a dead end)",
        lambda r: _gain(r, "face_perpendicular") - _gain(r, "paper"),
        "below",
        -1.0,
    ),
    HeldOut(
        "C18",
        "ACR / Baseline with 6 robots minus with 3 (more robots make convergence harder)",
        lambda r: _ratio(r, "six_robots") - _ratio(r, "paper"),
        "below",
        -0.1,
    ),
    HeldOut(
        "C21",
        "Baseline pellets, body parallel near home minus perpendicular mid-tunnel (least interference near home)",
        lambda r: _m(r, "home_parallel", "baseline") - _m(r, "paper", "baseline"),
        "above",
        1.0,
    ),
    HeldOut(
        "C31",
        "ACR - Baseline pellets when a robot fails at 10 min (recovery; pellets, not the report's recovery time)",
        lambda r: _gain(r, "midrun_failure"),
        "above",
        1.0,
    ),
    HeldOut(
        "C27",
        "ACR - push_always pellets, paper scenario (ablation: the map matters)",
        lambda r: _m(r, "paper", "acr") - _m(r, "paper", "push_always"),
        "above",
        1.0,
    ),
    HeldOut(
        "C28",
        "ACR - push_fixed pellets, paper scenario (ablation: the map matters)",
        lambda r: _m(r, "paper", "acr") - _m(r, "paper", "push_fixed"),
        "above",
        1.0,
    ),
)


def heldout(base: Params, post: pd.DataFrame, args: argparse.Namespace, n: int) -> pd.DataFrame:
    """Posterior predictions of the paper's other statements: per draw, ``--replicates`` paired runs a configuration."""
    rng = np.random.default_rng(np.random.SeedSequence(args.seed, spawn_key=(KEY_HELDOUT,)))
    values: dict[str, list[float]] = {h.claim: [] for h in HELDOUT}
    for j, d in enumerate(_records(draws(post, n, rng))):
        p = study.make_params(base, d)
        got: dict[tuple[str, str], np.ndarray] = {}
        for c_i, (label, (over, pols)) in enumerate(HELDOUT_CONFIGS.items()):
            q = study.make_params(p, over)
            for pol in pols:  # every policy of a configuration on the same seeds (common random numbers)
                qq = q.with_overrides({"policy": pol})
                got[(label, pol)] = np.array(
                    [
                        run_replicate(
                            qq, np.random.SeedSequence(args.seed, spawn_key=(KEY_HELDOUT, j, c_i, r))
                        ).summary["pellets_at_30min"]
                        for r in range(args.replicates)
                    ],
                    float,
                )
        for h in HELDOUT:
            values[h.claim].append(h.measure(got))
    rows = []
    for h in HELDOUT:
        v = np.asarray(values[h.claim])
        holds = v < h.threshold if h.side == "below" else v > h.threshold
        lo, hi = wilson_interval(int(holds.sum()), len(v))[1:]
        rows.append(
            {
                "claim": h.claim,
                "prediction": h.what,
                "median": float(np.median(v)),
                "q05": float(np.quantile(v, 0.05)),
                "q95": float(np.quantile(v, 0.95)),
                "rule": f"{h.side} {h.threshold:g}",
                "share_holding": float(holds.mean()),
                "share_lo": lo,
                "share_hi": hi,
                "draws": len(v),
            }
        )
    return pd.DataFrame(rows)


def model_probabilities(history: Any, names: Sequence[str]) -> pd.DataFrame:
    probs = history.get_model_probabilities()
    rows = []
    for t, r in probs.iterrows():
        for m, name in enumerate(names):
            rows.append({"generation": int(t), "model": name, "probability": float(r.get(m, 0.0))})
    return pd.DataFrame(rows)


# --- figures --------------------------------------------------------------------------------


def marginals_figure(post: pd.DataFrame, priors: Mapping[str, Prior], path: Path) -> None:
    import matplotlib.pyplot as plt

    names = list(priors)
    cols = 4
    fig, axes = plt.subplots(
        # 3 in a panel: four in a row stay within the 12.5 in (1500 px) a README shows (tests/test_figures.py)
        math.ceil(len(names) / cols),
        cols,
        figsize=(3.0 * cols, 2.4 * math.ceil(len(names) / cols)),
    )
    for ax, name in zip(np.ravel(axes), names, strict=False):
        p = priors[name]
        log = p.family == "loguniform"
        edges = np.geomspace(p.lo, p.hi, 21) if log else np.linspace(p.lo, p.hi, 21)
        ax.hist(post[name], bins=edges, weights=post.weight, density=True, color="C0", alpha=0.7, label="posterior")
        xs = np.geomspace(p.lo, p.hi, 200) if log else np.linspace(p.lo, p.hi, 200)
        dens = 1.0 / (xs * math.log(p.hi / p.lo)) if log else np.full_like(xs, 1.0 / (p.hi - p.lo))
        ax.plot(xs, dens, color="k", lw=1.2, label="prior")
        if log:
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(plt.NullFormatter())  # the minor labels overlap on a short log axis
        ax.set_title(name.split(".")[-1], fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in np.ravel(axes)[len(names) :]:
        ax.axis("off")
    np.ravel(axes)[0].legend(fontsize=7)
    fig.tight_layout()
    study.save_figure(fig, path)


def pairs_figure(post: pd.DataFrame, rng: np.random.Generator, path: Path) -> None:
    import seaborn as sns

    sample = draws(post, min(400, 4 * len(post)), rng).rename(columns=lambda c: c.split(".")[-1])
    grid = sns.pairplot(sample, kind="scatter", corner=True, plot_kws={"s": 6, "alpha": 0.4}, height=1.2)
    study.save_figure(grid.figure, path, dpi=80)


# --- the study ------------------------------------------------------------------------------


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    ap = study.parser(__doc__)
    ap.add_argument("--quick", action="store_true", help="a try in minutes: population 24, 3 generations, few draws")
    ap.add_argument("--population", type=int, default=None, help="particles per generation (default 400; quick 24)")
    ap.add_argument("--generations", type=int, default=None, help="ABC-SMC generations (default 8; quick 3)")
    ap.add_argument(
        "--max-simulations",
        type=int,
        default=None,
        help="start no generation once the posterior run has used this many simulations, the model selection half as "
        "many (0: no cap; default 8000, quick 0)",
    )
    ap.add_argument("--models", default="default,issue17", help=f"models to compare, of: {', '.join(MODELS)}")
    study.add_common(ap, study=STUDY, replicates=5, seed=ROOT_SEED, duration=False)
    args = ap.parse_args(None if argv is None else list(argv))
    pop, gen, cap = SIZES["quick" if args.quick else "full"]
    args.population = pop if args.population is None else args.population
    args.generations = gen if args.generations is None else args.generations
    args.max_simulations = cap if args.max_simulations is None else args.max_simulations
    if args.population < 2:
        study.fail(f"--population = {args.population} must be >= 2")
    if args.generations < 1:
        study.fail(f"--generations = {args.generations} must be >= 1")
    if args.max_simulations < 0:
        study.fail(f"--max-simulations = {args.max_simulations} must be >= 0 (0: no cap)")
    names = [m.strip() for m in args.models.split(",") if m.strip()]
    bad = [m for m in names if m not in MODELS]
    if bad or not names or names[0] != "default" or len(set(names)) != len(names):
        study.fail(f"--models {args.models!r}: give default first, then others of {', '.join(MODELS)}, each once")
    args.models = ",".join(names)
    study.check_common(args)
    if importlib.util.find_spec("pyabc") is None:  # an extra: say how to get it, no traceback
        study.fail("needs pyabc, the [infer] extra: pip install -e '.[infer]'")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    t0 = time.perf_counter()
    out = study.out_dir(args)
    (out / "runs").mkdir(exist_ok=True)
    # one inference per folder: a second would remove the first's history database under it
    try:
        lock = FolderLock(out / "runs").acquire()
    except FolderBusy as e:
        study.fail(f"--out {out}: {e}")
    try:
        return _infer(args, out, t0, argv)
    finally:
        lock.release()


def _infer(args: argparse.Namespace, out: Path, t0: float, argv: Sequence[str] | None) -> int:
    db = out / "runs" / "inference.db"
    if not args.resume and db.exists():
        db.unlink()
    base = study.load_base(argparse.Namespace(scenario="paper"))
    # pyabc proposes from NumPy's global generator (its API offers no other): seeded once, here
    np.random.seed(args.seed % 2**32)
    names = args.models.split(",")
    hist, priors = abc_run(args, base, ["default"], db, 1, "posterior", args.max_simulations)
    t_post = posterior_generation(hist, args.population)
    post = posterior(hist, priors[0], t_post)
    rng = np.random.default_rng(np.random.SeedSequence(args.seed, spawn_key=(3,)))
    n_ppc, n_held = (12, 6) if args.quick else (PPC_DRAWS, HELDOUT_DRAWS)
    tables = {
        "identifiability": identifiability(post, priors[0]),
        "ppc": predictive_check(base, post, args, n_ppc),
        "heldout": heldout(base, post, args, n_held),
    }
    gens = hist.get_all_populations()
    tables["generations"] = gens[gens.t >= 0][["t", "epsilon", "samples"]].rename(columns={"t": "generation"})
    tables["generations"]["ess"] = [ess(hist.get_distribution(t=int(t))[1]) for t in tables["generations"].generation]
    tables["generations"]["posterior"] = tables["generations"].generation == t_post
    if len(names) > 1:
        mhist, _ = abc_run(args, base, names, db, 2, "models", round(MODEL_SHARE * args.max_simulations))
        tables["models"] = model_probabilities(mhist, names)
        n_model_sims, n_model_gens = int(mhist.total_nr_simulations), int(mhist.max_t) + 1
    else:
        n_model_sims, n_model_gens = 0, 0
    study.write_table(post, out / "posterior.parquet")
    point = write_point(out, post, "posterior.parquet beside this file")
    for name, df in tables.items():
        study.write_table(df, out / f"{name}.csv")
    marginals_figure(post, priors[0], out / "marginals.png")
    pairs_figure(post, rng, out / "pairs.png")
    sims = int(hist.total_nr_simulations)
    wall = time.perf_counter() - t0
    abc_min = abc_minutes(db)
    study.write_text(
        out / "summary.md", summary(args, tables, sims, n_model_sims, n_ppc, n_held, wall, abc_min, point=point)
    )
    study.write_provenance(
        out,
        STUDY,
        args,
        base,
        {
            "models": {n: MODELS[n] for n in names},
            "priors": {n: vars(p) for n, p in priors[0].items()},
            "observed": paper_data.observed(),
            "simulations": {"posterior": sims, "models": n_model_sims},
            "generations": {"posterior": int(hist.max_t) + 1, "models": n_model_gens},
            "pyabc": _pyabc_version(),
            "wall_s": round(wall, 1),
            "abc_wall_min": round(abc_min, 1),
        },
        argv=argv,
        seed_rule="SeedSequence(seed, spawn_key=(0, model, particle_key(parameters), policy, trial)); "
        "predictive checks (1, draw, ...), held-out (2, draw, configuration, replicate)",
    )
    if not args.quiet:
        print(f"inference: {sims} + {n_model_sims} simulations in {wall:.0f} s; wrote {out}", file=sys.stderr)
    return 0


def _pyabc_version() -> str:
    import pyabc

    return str(pyabc.__version__)


def _said(df: pd.DataFrame, column: str, name: str, labels: Mapping[Any, str] | None = None) -> str:
    """One sentence: the rows of each value of ``column`` (``labels`` renames the values)."""
    parts = [f"{(labels or {}).get(v, v)}: {', '.join(map(str, g[name]))}" for v, g in df.groupby(column, sort=False)]
    return "; ".join(parts) + "."


def abc_minutes(db: Path) -> float:
    """Wall minutes of the ABC runs in ``db``, each from its start to its last generation (a resume included)."""
    import pyabc

    runs = pyabc.History(f"sqlite:///{db}").all_runs()
    return sum((r.end_time - r.start_time).total_seconds() for r in runs if r.end_time is not None) / 60.0


def _point_lines(point: Mapping[str, float] | None) -> list[str]:
    """The section on point.toml: the calibrated parameters' posterior medians, which the defaults take."""
    if not point:
        return []
    rows = ", ".join(f"`{k}` = {v:g}" for k, v in point.items())
    return [
        f"## Point estimate (point.toml: weighted medians, {POINT_DECIMALS} decimals)",
        "",
        f"{rows}. The defaults of the calibrated parameters (acr_des/params/groups.py) are these values; "
        "tests/test_infer.py checks that they agree.",
        "",
    ]


def summary(
    args: argparse.Namespace,
    t: Mapping[str, pd.DataFrame],
    sims: int,
    model_sims: int,
    n_ppc: int,
    n_held: int,
    wall: float,
    abc_min: float = math.nan,
    point: Mapping[str, float] | None = None,
) -> str:
    lines = [
        "# Inference: a posterior over the unknowns from the paper's experiment",
        "",
        f"ABC-SMC (pyabc), population {args.population}, {len(t['generations'])} generations (of at most "
        f"{args.generations}; no generation started past {args.max_simulations or 'no cap of'} simulations, the model "
        f"selection past half that; proposal: kernel widened {TRANSITION_SCALING:g}x, {PRIOR_SHARE:g} from the prior), "
        f"root seed {args.seed}, "
        f"{args.workers} worker(s){' (--quick)' if args.quick else ''}: {sims} simulated experiments for the "
        f"posterior, {model_sims} for the model selection ({args.models}); one experiment = 3 Baseline + 3 ACR "
        f"trials of 30 min. The ABC runs took {abc_min:.1f} min (their history, a resume included), this "
        f"invocation {wall / 60:.1f} min. On the defaults of the branch this ran on: a change of "
        "the physics needs a rerun.",
        "",
        "## Identifiability (posterior / prior width of the central 90 % interval; identified at <= 0.5)",
        "",
        _said(t["identifiability"], "verdict", "parameter"),
        "",
        study.markdown_table(t["identifiability"]),
        "",
        *_point_lines(point),
        f"## Posterior predictive check ({n_ppc} fresh experiments at posterior draws)",
        "",
        "The paper's value against the 90 % predictive interval: "
        + _said(t["ppc"], "paper_inside_90", "statistic", {True: "inside", False: "outside"}),
        "",
        study.markdown_table(t["ppc"]),
        "",
        f"## Held-out predictions ({n_held} posterior draws x {args.replicates} paired replicates per configuration)",
        "",
        "Never fitted. `share_holding`: the share of draws under which the claims report's rule holds "
        "(`share_lo`, `share_hi`: its Wilson 95 % interval).",
        "",
        study.markdown_table(t["heldout"]),
        "",
    ]
    if "models" in t:
        last = t["models"][t["models"].generation == t["models"].generation.max()]
        lines += ["## Posterior model probabilities (last generation)", "", study.markdown_table(last), ""]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
