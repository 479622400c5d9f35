"""The options every study shares, and the one-line exit-2 error for bad input.

One vocabulary for every script in ``studies/``: ``--replicates``, ``--seed``, ``--out``,
``--workers``, ``--scheduler``, ``--engine``, ``--resume``, ``--quiet`` (and ``--duration`` where
the study takes it), with the same meaning everywhere (README, "Studies").
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

from acr_des import sweep
from acr_des.engines import ENGINES, check_engine
from acr_des.errors import AcrError
from acr_des.help_format import RawDefaultsHelpFormatter, add_engine_option
from acr_des.inputs import loads_toml, read_text
from acr_des.params import Params, load_scenario
from acr_des.params.overrides import parse_sets
from acr_des.seeds import check_seed
from acr_des.study import folder
from acr_des.study.files import write_text

RESULTS = Path(__file__).resolve().parents[2] / "data" / "results"


def fail(message: str) -> NoReturn:
    """Print a one-line error on stderr naming the study, and exit with status 2 (bad input).

    Parameters
    ----------
    message
        What is wrong and what is allowed, on one line.
    """
    print(f"{Path(sys.argv[0]).stem or 'study'}: error: {message}", file=sys.stderr)
    raise SystemExit(2)


def _folder(text: str) -> Path:
    """``--out``'s type: a folder path; '' (which Path reads as the current folder) is refused."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is not a folder: give a folder name (. for the current folder)")
    return Path(text)


class _OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (no usage block), still with exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def parser(doc: str) -> argparse.ArgumentParser:
    """Return an argument parser described by the study's docstring, with defaults in ``--help``.

    Parameters
    ----------
    doc
        The study's module docstring.
    """
    prog = Path(sys.argv[0]).stem if sys.argv and sys.argv[0].endswith(".py") else None
    return _OneLineParser(prog=prog, description=doc, formatter_class=RawDefaultsHelpFormatter)


def add_common(
    ap: argparse.ArgumentParser, *, study: str, replicates: int, seed: int = 0, duration: bool = True
) -> None:
    """Add the options every study shares.

    Parameters
    ----------
    ap
        The study's parser.
    study
        The study's name: the default output folder is ``data/results/<study>``.
    replicates
        The default of ``--replicates``.
    seed
        The default of ``--seed`` (0 unless the study keeps a seed range of its own).
    duration
        Whether to add ``--duration`` (simulated seconds per run).
    """
    ap.set_defaults(study=study)
    ap.add_argument("--replicates", type=int, default=replicates, help="replicates per configuration and policy")
    ap.add_argument("--seed", type=int, default=seed, help="root seed (>= 0)")
    ap.add_argument("--out", type=_folder, default=None, help=f"output folder (default: data/results/{study})")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="worker processes (1: in this process)")
    ap.add_argument(
        "--scheduler", default="processes", help="processes | sequential | local (Dask LocalCluster) | tcp://host:port"
    )
    add_engine_option(ap, ENGINES)
    ap.add_argument("--resume", action="store_true", help="continue the sweeps in OUT/runs instead of starting afresh")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--verbose", action="store_true", help="let Dask's own log lines through to stderr")
    if duration:
        help_duration = "simulated seconds per run (default: the scenario's)"
        ap.add_argument("--duration", type=float, default=None, help=help_duration)


def check_common(args: argparse.Namespace, *, min_replicates: int = 1, why: str = "") -> None:
    """Exit 2 with one line on a bad common option; fill in the default output folder.

    Parameters
    ----------
    args
        The parsed options.
    min_replicates
        The fewest replicates the study can analyse.
    why
        Appended to the ``--replicates`` error, e.g. " (the ANOVA draws 3 trials from them)".
    """
    if args.out is None:
        args.out = RESULTS / args.study
    if args.replicates < min_replicates:
        fail(f"--replicates = {args.replicates} must be >= {min_replicates}{why}")
    if args.workers < 1:
        fail(f"--workers = {args.workers} must be >= 1")
    try:
        check_seed(args.seed, "--seed")
    except AcrError as e:
        fail(str(e))
    duration = getattr(args, "duration", None)
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        fail(f"--duration = {duration} must be a finite number of seconds > 0")
    try:
        sweep.check_scheduler(args.scheduler)
    except ValueError as e:
        fail(f"--scheduler: {e}")
    if args.scheduler not in ("sequential", "processes") and not getattr(args, "verbose", False):
        from acr_des.sweep.executors import quiet_dask_logs

        quiet_dask_logs()
    try:
        check_engine(args.engine, "--engine")
    except AcrError as e:
        fail(str(e))
    if args.out.exists() and not args.out.is_dir():
        fail(f"--out {str(args.out)!r} is a file: give a folder")
    refused = folder.problem(args.out, args.study)  # only its own folder, another study's or a stranger's never
    if refused is not None:
        fail(refused)
    try:
        if folder.owner(args.out) is None:  # a folder its provenance already names needs no marker
            folder.mark(args.out, args.study)
    except OSError as e:
        fail(f"--out {str(args.out)!r}: {e.strerror or e}")


def parse(
    ap: argparse.ArgumentParser,
    argv: Sequence[str] | None,
    *,
    study: str,
    replicates: int,
    seed: int = 0,
    min_replicates: int = 1,
    why: str = "",
) -> argparse.Namespace:
    """Add the common options, parse ``argv`` and check them (exit 2 on bad input).

    Parameters
    ----------
    ap
        The study's parser with its own options.
    argv
        The arguments (None: ``sys.argv[1:]``).
    study, replicates, seed
        As in :func:`add_common`.
    min_replicates, why
        As in :func:`check_common`.

    Returns
    -------
    argparse.Namespace
        The options, ``out`` filled in.
    """
    add_common(ap, study=study, replicates=replicates, seed=seed)
    args = ap.parse_args(None if argv is None else list(argv))
    check_common(args, min_replicates=min_replicates, why=why)
    return args


def parse_floats(text: str, name: str, *, lo: float = -math.inf, hi: float = math.inf) -> list[float]:
    """Return comma-separated finite numbers in [lo, hi], each once, in order; exit 2 naming the option otherwise.

    Parameters
    ----------
    text
        The option's value.
    name
        The option, for the error.
    lo, hi
        The allowed range.
    """
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        fail(f"{name} = {text!r} must be a comma-separated list of numbers")
    if not values or not all(math.isfinite(v) for v in values):
        fail(f"{name} = {text!r} must hold at least one finite number")
    if any(not lo <= v <= hi for v in values):
        fail(f"{name} = {text!r}: each value must be in [{lo:g}, {hi:g}]")
    return list(dict.fromkeys(values))


def parse_ints(text: str, name: str) -> list[int]:
    """Return comma-separated integers, each once, in order; exit 2 naming the option otherwise.

    Parameters
    ----------
    text
        The option's value.
    name
        The option, for the error.
    """
    values = parse_floats(text, name)
    if any(v != int(v) for v in values):
        fail(f"{name} = {text!r} must be a comma-separated list of integers")
    return [int(v) for v in values]


def parse_policies(text: str, *, with_baseline: bool = True) -> list[str]:
    """Return comma-separated policy names, in order, without repeats; Baseline first when ``with_baseline``.

    Parameters
    ----------
    text
        The option's value.
    with_baseline
        Put ``baseline`` first (every gain is read against it).

    An unknown name, or no policy to run (besides Baseline, when it is put first), exits 2 with
    one line naming ``--policies`` and the allowed names.
    """
    from acr_des.policies import REGISTRY

    names = [p.strip() for p in text.split(",") if p.strip()]
    allowed = ", ".join(REGISTRY)
    for name in names:
        if name not in REGISTRY:
            fail(f"--policies {text!r}: unknown policy {name!r}; allowed: {allowed}")
    chosen = list(dict.fromkeys(["baseline", *names])) if with_baseline else list(dict.fromkeys(names))
    if len(chosen) < (2 if with_baseline else 1):
        besides = " besides baseline (always run)" if with_baseline else ""
        fail(f"--policies {text!r}: give at least one policy{besides}, comma-separated, of: {allowed}")
    return chosen


def read_overrides(path: Path) -> dict[str, Any]:
    """Return dotted name -> value from a TOML file of overrides (nested tables flattened, ``[meta]`` dropped).

    Parameters
    ----------
    path
        A TOML file such as the calibration's ``chosen.toml``; a missing file gives ``{}``.

    Raises
    ------
    tomllib.TOMLDecodeError
        If the file is not TOML (brackets nested too deeply included).
    OSError
        If it cannot be read (:class:`acr_des.inputs.NotRegularFile`: a folder, a named pipe, a device).
    """
    if not path.exists():
        return {}
    data = loads_toml(read_text(path))
    data.pop("meta", None)
    flat: dict[str, Any] = {}
    for k, v in data.items():
        if isinstance(v, dict):
            flat.update({f"{k}.{kk}": vv for kk, vv in v.items()})
        else:
            flat[k] = v
    return flat


def write_overrides(path: Path, values: Mapping[str, Any], header: Sequence[str]) -> None:
    """Write dotted name -> value as a TOML file of overrides that :func:`read_overrides` reads back.

    ``header``: comment lines (without the ``#``) saying where the values come from.
    """
    groups: dict[str, dict[str, Any]] = {}
    top: dict[str, Any] = {}
    for k, v in values.items():
        head, _, tail = k.partition(".")
        (groups.setdefault(head, {}).__setitem__(tail, v) if tail else top.__setitem__(k, v))
    lines = [f"# {h}" for h in header]
    lines += [f"{k} = {v!r}" for k, v in top.items()]
    for g, kv in groups.items():
        lines += ["", f"[{g}]", *(f"{k} = {v!r}" for k, v in kv.items())]
    write_text(path, "\n".join(lines) + "\n")


def overrides_from(params_file: Path | None, sets: Sequence[str], *, option: str = "--params-file") -> dict[str, Any]:
    """Return the overrides of a TOML file and ``--set KEY=VALUE`` items (``--set`` wins); exit 2 if bad.

    Parameters
    ----------
    params_file
        A TOML file of overrides (see :func:`read_overrides`), or None.
    sets
        ``KEY=VALUE`` items, values read as TOML would.
    option
        The option that named the file, for the error.
    """
    if params_file is not None and not params_file.exists():
        fail(f"{option} {params_file}: no such file")
    try:
        from_file = read_overrides(params_file) if params_file is not None else {}
    except tomllib.TOMLDecodeError as e:
        fail(f"{option} {params_file}: {e}")
    except (OSError, UnicodeDecodeError) as e:  # a folder, a named pipe, a device, no permission, not UTF-8
        fail(f"{option} {params_file}: cannot be read ({e.strerror if isinstance(e, OSError) else 'not UTF-8'})")
    try:
        return {**from_file, **parse_sets(list(sets))}
    except AcrError as e:
        fail(str(e))


def load_base(
    args: argparse.Namespace, overrides: Mapping[str, Any] | None = None, *, scenario: str | None = None
) -> Params:
    """Return the ``--scenario`` (or ``scenario``) with ``overrides`` and ``--duration``; a bad name or value exits 2.

    Parameters
    ----------
    args
        The parsed options (``scenario`` and ``duration`` are read when present).
    overrides
        Dotted parameter overrides.
    scenario
        A scenario name that replaces ``args.scenario``.
    """
    try:
        base = load_scenario(scenario or args.scenario)
    except AcrError as e:
        fail(str(e))
    overrides = dict(overrides or {})
    if getattr(args, "duration", None) is not None:
        overrides["duration_s"] = args.duration
    return make_params(base, overrides) if overrides else base


def make_params(base: Params, overrides: Mapping[str, Any]) -> Params:
    """Return ``base.with_overrides(overrides)``, a bad value turned into the one-line exit-2 error.

    Parameters
    ----------
    base
        The parameters to start from.
    overrides
        Dotted parameter overrides.
    """
    try:
        return base.with_overrides(dict(overrides))
    except AcrError as e:
        fail(str(e))
