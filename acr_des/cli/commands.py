"""The ``acr-des`` command: run one replicate, list scenarios and parameters, run sweeps.

Bad input of any kind ends in one line on stderr naming the field and what is allowed, and
exit code 2; no traceback.
"""

from __future__ import annotations

import argparse
import errno
import math
import os
import shutil
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from acr_des import jsonio, provenance
from acr_des.cli import compare as compare_cli
from acr_des.cli import sweep as sweep_cli
from acr_des.cli.options import add_fault_option, build_params, engine_option
from acr_des.engines import ENGINES
from acr_des.errors import AcrError, CliError, Terminated
from acr_des.help_format import DefaultsHelpFormatter, add_engine_option
from acr_des.inputs import broken_link
from acr_des.params import Params, describe_fields, scenario_description, scenario_names
from acr_des.params.priors import prior_text
from acr_des.policies import REGISTRY
from acr_des.seeds import check_seed
from acr_des.version import __version__


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def fault_name(k: int) -> str:
    """Return the name a user reads for faulty body ``k`` (the ``fault`` column): F0, F1, ...

    A letter of its own, so that it is never read as active robot ``k`` (the ``robot`` columns).
    """
    return f"F{int(k)}"


def _pellet_line(s: dict[str, Any], duration_s: float) -> str:
    """Pellets at 10 and 30 min, saying so when the run ended before (not a misleading 0)."""
    parts = []
    for minutes, key in ((10, "pellets_at_10min"), (30, "pellets_at_30min")):
        if duration_s >= 60.0 * minutes:
            parts.append(f"at {minutes} min {s[key]}")
        else:
            parts.append(f"at {minutes} min -- (run shorter)")
    total = f"total {s['total_pellets']} in {duration_s:g} s (clumps brought home)"
    return f"pellets           {'   '.join(parts)}   {total}"


def _fault_lines(res: Any) -> list[str]:
    """One line per faulty body (F0, F1, ...): where it appeared, how it lay, where it ended or that it left."""
    ft = res.fault_track
    if len(ft) == 0:
        return ["faulty robot      none"]
    lines = []
    for k, g in ft.sort_values("time_s", kind="stable").groupby("fault", sort=True):
        first, last = g.iloc[0], g.iloc[-1]
        when = "" if first.time_s == 0 else f" (failed at {first.time_s:.0f} s)"
        gone = int(last.lanes) == 0 or float(last.x_cm) < 0
        pose = f"x = {_fmt(float(last.x_cm))} cm, theta = {_fmt(float(last.theta_deg))} deg"
        end = "left the tunnel" if gone else pose
        lines.append(
            f"faulty robot {fault_name(k):<4s} start x = {_fmt(float(first.x_cm))} cm, "
            f"theta = {_fmt(float(first.theta_deg))} deg{when};  end {end}"
        )
    lines.append("                  (x from the home end; theta 0 = parallel to the tunnel, 90 = across it)")
    return lines


def _robots_text(p: Params) -> str:
    """``3 active``, or ``3+3 joining`` when robots join during the run (Params.arrivals)."""
    joining = p.total_robots - p.n_robots
    return f"{p.n_robots}+{joining} joining" if joining else f"{p.n_robots} active"


def human_summary(res: Any) -> str:
    """Return the lines ``acr-des run`` prints for a replicate: pellets, faulty robots, failures, contacts, trips.

    Each line says in a few words what its numbers count, for a reader who has not read
    ``SUMMARY_DOC`` (``--json`` prints the summary's keys unchanged).
    """
    s, p = res.summary, res.params
    lines = [
        f"acr-des {__version__}  policy={p.policy}  robots={_robots_text(p)}  seed={res.seed}  "
        f"duration={p.duration_s:g} s",
        _pellet_line(s, p.duration_s),
    ]
    lines += _fault_lines(res)
    if s["n_faults"] > 1 or s["faults_pending"] or not math.isnan(s["first_failure_s"]):
        first = "" if math.isnan(s["first_failure_s"]) else f", first at {s['first_failure_s']:.0f} s"
        lines.append(
            f"failures          {s['n_faults']} faulty robot(s){first}; {s['faults_exited']} left the tunnel; "
            f"{s['faults_pending']} scheduled failure(s) never struck"
        )
    lines += [
        f"contacts          with active robots {s['contacts_robot']}   with faulty robots {s['contacts_fault']}   "
        f"with walls {s['contacts_wall']}   (as sensed: a robot-robot contact counts twice)",
        f"ACR pushes        {s['acr_activations']} begun",
        f"trips             {s['trips']} from home toward the face",
        f"handling contacts {100 * s['blocked_fraction']:.1f}% of robot-time (maneuvers, pushes, lane changes, waits; "
        "of all time, resting too)",
        f"final P_e         {s['mean_p_e_final']:.2f} (mean chance of leaving home for a trip: up after one with "
        "pellets, down after one without)",
        f"wall time         {s['wall_s']:.3f} s   ({s['n_events']} events)",
    ]
    return "\n".join(lines)


def check_run_out(out: Path) -> None:
    """Refuse an output that would mix two runs or cannot be a folder, before the run starts."""
    broken = broken_link(out)  # the OS would say "Not a directory" or "File exists"
    if broken:
        raise CliError(f"--out {out}: {broken}: give a new folder name, or a symlink to a folder")
    if out.exists() and not out.is_dir():
        raise CliError(f"--out {out}: is a file, not a folder")
    if out.is_dir() and any(out.iterdir()):
        raise CliError(f"--out {out}: the folder is not empty (it would mix two runs): choose a new or empty folder")


def write_run(res: Any, out: Path, command: Sequence[str], engine: str | None = None) -> None:
    """Write a run's tables (parquet), summary.json and provenance.json to the new folder ``out``.

    They go into a temporary folder that is then renamed to ``out``, so ``out`` holds one whole run
    or nothing (a full disk leaves no partial folder). Raise CliError if ``out`` is taken or cannot
    be written.
    """
    check_run_out(out)
    tmp = out.with_name(f".{out.name}.tmp-{os.getpid()}")
    try:
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        for name, df in res.tables().items():
            df.to_parquet(tmp / f"{name}.parquet", index=False)
        (tmp / "summary.json").write_text(jsonio.dumps(res.summary, indent=2) + "\n")
        prov = provenance.record(
            "run",
            params=res.params,
            seed=res.seed,
            seed_rule=res.provenance["seed_rule"],
            command=command,
            details={"wall_s": res.summary["wall_s"]},
            engine=engine,
        )
        provenance.write(tmp / "provenance.json", prov)
        if out.is_dir():
            out.rmdir()  # empty (checked above): the rename replaces it
        os.replace(tmp, out)
    except OSError as e:
        shutil.rmtree(tmp, ignore_errors=True)
        raise CliError(f"--out {out}: cannot write the run ({e.strerror or e}); nothing was kept") from None


def cmd_run(a: argparse.Namespace) -> int:
    """Run ``acr-des run``: one replicate, its summary printed (or as JSON), its files written to ``--out``.

    Return the exit code, 0.
    """
    from acr_des.experiment import run_replicate

    check_seed(a.seed, "--seed", CliError)
    engine = engine_option(a)
    p = build_params(a.scenario, a.policy, a.set, a.fault)
    if a.out == "":
        raise CliError("--out '': give a folder name (a new or empty folder)")
    if a.out:
        check_run_out(Path(a.out))
    res = run_replicate(p, seed=a.seed, engine=engine)
    if a.out:
        write_run(res, Path(a.out), a.command, engine)
    if a.json:
        print(jsonio.dumps(res.summary))
    else:
        print(human_summary(res))
        if a.out:
            print(f"tables, summary and provenance written to {a.out}")
    return 0


def cmd_scenarios(a: argparse.Namespace) -> int:
    """Run ``acr-des scenarios``: print each built-in scenario's name and description; return 0."""
    for name in scenario_names():
        print(f"{name:18s} {scenario_description(name)}")
    return 0


def params_table(width: int | None = None) -> list[str]:
    """Return the lines of ``acr-des params``: one table whose columns line up at any width.

    Name and source are as wide as their longest entry; default, unit, range and prior
    (acr_des.params.priors: the inference's prior, "fixed" for a judgement value kept fixed on
    purpose, "-" for none) at most 12, 10, 24 and 24 characters, wrapping inside their column;
    the meaning fills the rest of the line (at least 24 characters) and wraps under itself.
    ``width`` defaults to the terminal's.
    """
    import textwrap

    rows = [("name", "default", "unit", "range", "source", "prior", "meaning")]
    for name, default, unit, rng, doc, source in describe_fields():
        shown = f"{default:.4g}" if isinstance(default, float) else str(default)
        rows.append((name, shown, unit, rng, source, prior_text(name), doc))
    caps = (None, 12, 10, 24, None, 24)
    cols = [min(max(len(r[k]) for r in rows), cap or 10**6) for k, cap in enumerate(caps)]
    width = width or shutil.get_terminal_size((120, 24)).columns
    cols.append(max(24, width - sum(cols) - 2 * len(cols)))
    right = {1}  # the default, right-aligned
    lines = []
    for r in rows:
        cells = [textwrap.wrap(text, w, break_on_hyphens=False) or [""] for text, w in zip(r, cols, strict=True)]
        for i in range(max(len(c) for c in cells)):
            parts = []
            for k, (c, w) in enumerate(zip(cells, cols, strict=True)):
                text = c[i] if i < len(c) else ""
                parts.append(f"{text:>{w}}" if k in right else f"{text:<{w}}")
            lines.append("  ".join(parts).rstrip())
    return lines


def cmd_params(a: argparse.Namespace) -> int:
    """Run ``acr-des params``: print each parameter's name, default, unit, range, source, prior, meaning; return 0."""
    print("\n".join(params_table()))
    return 0


# --- acr-des animate (the trial view, acr_des.view) ---------------------------------------


def _configure_animate(sp: argparse.ArgumentParser) -> None:
    sp.description = "Run one replicate and write its animated top view (self-contained HTML, GIF or MP4)."
    sp.add_argument("--scenario", default="paper", help="built-in name or a TOML path (default: %(default)s)")
    sp.add_argument("--policy", default=None, help=f"{' | '.join(tuple(REGISTRY))} (default: the scenario's)")
    sp.add_argument(
        "--seed", type=int, default=0, help="replicate seed, an integer in [0, 2**64) (default: %(default)s)"
    )
    sp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a parameter (repeatable)")
    add_fault_option(sp)
    sp.add_argument(
        "--out",
        default="trial.html",
        help=".html (plays offline; its pellet chart also shows the Baseline of the same seed: one more run "
        "that records nothing, some 0.05 s for the paper trial), .gif or .mp4 (default: %(default)s)",
    )
    sp.add_argument("--fps", type=float, default=5.0, help="frames per second of playback (default: %(default)s)")
    sp.add_argument(
        "--speed", type=float, default=60.0, help="simulated seconds per second of playback (default: %(default)s)"
    )
    sp.add_argument("--robot", type=int, default=None, help="whose R_c to draw (default: the most fault contacts)")
    add_engine_option(sp, ENGINES)


def cmd_animate(a: argparse.Namespace) -> int:
    """Run ``acr-des animate``: one replicate recorded for the view, written to ``--out``.

    Every option is checked before the run: ``--out`` (suffix, folder), ``--fps`` and ``--speed``
    (the frame count of a GIF or MP4), ``--robot`` against the scenario's robot count. Return 0.
    """
    from acr_des.experiment import run_replicate
    from acr_des.view.output import PLAYER_MAP_EVERY_S, animate, check_options, view_params

    check_seed(a.seed, "--seed", CliError)
    engine = engine_option(a)
    for name in ("fps", "speed"):
        value = getattr(a, name)
        if not (math.isfinite(value) and value > 0):
            raise CliError(f"--{name} {value:g}: must be a number > 0")
    p = build_params(a.scenario, a.policy, a.set, a.fault)
    out = check_options(a.out, fps=a.fps, speed=a.speed, duration_s=p.duration_s)  # ValueError: one line, exit 2
    if a.robot is not None and not 0 <= a.robot < p.n_robots:
        raise CliError(f"--robot {a.robot}: allowed 0 to {p.n_robots - 1}")
    html = out.suffix.lower() == ".html"
    vp = view_params(p, map_every_s=PLAYER_MAP_EVERY_S) if html else view_params(p, fps=a.fps, speed=a.speed)
    res = run_replicate(vp, seed=a.seed, engine=engine)
    compare = None
    if html and p.policy != "baseline":  # the pellet chart's Baseline: one more run of the same seed, nothing recorded
        from acr_des.view.player import baseline_series

        reference = run_replicate(p.with_overrides({"policy": "baseline"}), seed=a.seed, engine=engine)
        compare = [baseline_series(reference)]
    animate(res, out, fps=a.fps, speed=a.speed, robot=a.robot, compare=compare)
    print(f"wrote {out}")
    return 0


def cmd_app(a: argparse.Namespace) -> int:
    """Run ``acr-des app``: serve the live app until Ctrl-C; return 0."""
    if not 0 < a.port < 65536:
        raise CliError(f"--port {a.port}: allowed 1 to 65535")
    from acr_des.app.hosts import allowed_hosts

    hosts = allowed_hosts(a.address, a.allow_host)  # one line naming the option before Panel is imported
    check_listen(a.address, a.port)
    try:
        import panel  # noqa: F401
    except ImportError:
        raise CliError("acr-des app needs Panel, the [app] extra: pip install -e '.[app]'") from None
    from acr_des.app.live import serve

    print(f"acr-des app on http://{a.address}:{a.port}/ (Ctrl-C to stop; answers to {', '.join(hosts)})", flush=True)
    try:
        serve(port=a.port, address=a.address, allow_hosts=a.allow_host, show=not a.no_browser)
    except OSError as e:  # taken between the check and the start
        if e.errno != errno.EADDRINUSE:
            raise
        raise CliError(_port_in_use(a.address, a.port)) from None
    return 0


def _port_in_use(address: str, port: int) -> str:
    other = port + 1 if port < 65535 else 5006
    return f"--port {port}: already in use on {address}: give another port, e.g. --port {other}"


def check_listen(address: str, port: int) -> None:
    """Refuse, before the app starts, an ``--address`` this machine cannot listen on or a ``--port`` in use there."""
    import socket

    example = "e.g. 127.0.0.1 (this machine only), localhost or 0.0.0.0 (every interface)"
    try:
        infos = socket.getaddrinfo(address, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (OSError, UnicodeError) as e:  # socket.gaierror: "Name or service not known"
        why = e.strerror if isinstance(e, OSError) and e.strerror else str(e)
        raise CliError(f"--address {address!r}: not a host name or address here ({why}); {example}") from None
    for family, kind, proto, _, where in infos:  # the server listens on each, as Tornado does
        with socket.socket(family, kind, proto) as s:
            if os.name != "nt":  # as the server does: a port left in TIME_WAIT is free
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                s.bind(where)
            except OSError as e:
                if e.errno == errno.EADDRINUSE:
                    raise CliError(_port_in_use(address, port)) from None
                raise CliError(f"--address {address!r}: cannot listen there ({e.strerror or e}); {example}") from None


class _OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (the CLI's promise), still with exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def make_parser() -> argparse.ArgumentParser:
    """Return the ``acr-des`` parser with its subcommands: run, scenarios, params, sweep, compare, animate and app."""
    ap = _OneLineParser(prog="acr-des", description="Fault-tolerant robot swarms in confined tunnels (ACR).")
    ap.add_argument("--version", action="version", version=f"acr-des {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one replicate and print its summary", formatter_class=DefaultsHelpFormatter)
    run.add_argument("--scenario", default="paper", help="built-in name (see `acr-des scenarios`) or a TOML path")
    run.add_argument("--policy", default=None, help=" | ".join(tuple(REGISTRY)) + " (default: the scenario's)")
    run.add_argument("--seed", type=int, default=0, help="replicate seed, an integer in [0, 2**64)")
    run.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a parameter (repeatable)"
    )
    add_fault_option(run)
    run.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    run.add_argument(
        "--out", default=None, help="write tables (parquet), summary and provenance.json to this new folder"
    )
    add_engine_option(run, ENGINES)
    run.set_defaults(func=cmd_run)
    sub.add_parser("scenarios", help="list the built-in scenarios").set_defaults(func=cmd_scenarios)
    sub.add_parser("params", help="list every parameter with unit, range, source and meaning").set_defaults(
        func=cmd_params
    )
    sw = sub.add_parser("sweep", help=sweep_cli.HELP)
    sweep_cli.configure(sw)
    sw.set_defaults(func=sweep_cli.handle)
    cp = sub.add_parser("compare", help=compare_cli.HELP)
    compare_cli.configure(cp)
    cp.set_defaults(func=compare_cli.handle)
    ap_app = sub.add_parser("app", help="serve the live app on this machine (needs the [app] extra: Panel)")
    ap_app.description = (
        "Serve the live app: run a trial and watch it in the player, or compare two policies as replicates finish."
    )
    ap_app.add_argument("--port", type=int, default=5006, help="port (default: %(default)s)")
    ap_app.add_argument(
        "--address", default="127.0.0.1", help="address to listen on (default: %(default)s, local only)"
    )
    ap_app.add_argument(
        "--allow-host",
        action="append",
        default=[],
        metavar="NAME",
        help="answer to this Host name too (repeatable); by default only 127.0.0.1, localhost and --address: "
        "a page reached through another name (DNS rebinding) is refused",
    )
    ap_app.add_argument("--no-browser", action="store_true", help="do not open a browser window")
    ap_app.set_defaults(func=cmd_app)
    an = sub.add_parser("animate", help="run one replicate and write its animated top view (HTML, GIF or MP4)")
    _configure_animate(an)
    an.set_defaults(func=cmd_animate)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``acr-des`` command line on ``argv`` (default: ``sys.argv[1:]``) and return its exit code.

    0 on success; 2 for bad input or a file error, as one line on stderr without a traceback; 130
    after Ctrl-C; 143 after SIGTERM during a sweep (the finished replicates are on disk).
    """
    ap = make_parser()
    a = ap.parse_args(argv)
    writes_sweep = a.command == "sweep"  # the subcommand, before a.command becomes the command line
    a.command = ["acr-des", *(sys.argv[1:] if argv is None else argv)]
    try:
        return int(a.func(a))
    except AcrError as e:  # ParamError, CliError, SweepError: the user's input
        print(f"acr-des: error: {e}", file=sys.stderr)
        return 2
    except ValueError as e:  # e.g. a bad seed; still the user's input
        print(f"acr-des: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head and friends
        sys.stderr.close()
        return 0
    except OSError as e:  # a disk or file error the commands did not name themselves
        where = f"{e.filename}: " if e.filename else ""
        print(f"acr-des: error: {where}{e.strerror or e}", file=sys.stderr)
        return 2
    except Terminated as e:  # SIGTERM: what a sweep finished is on disk; compare writes nothing
        _ignore_more_interrupts(argv)
        kept = "nothing was kept: run it again"
        if writes_sweep:
            kept = "the replicates that finished are on disk: --resume runs the rest"
        print(f"acr-des: {e}; {kept}", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        _ignore_more_interrupts(argv)
        print("acr-des: interrupted", file=sys.stderr)
        return 130


def _ignore_more_interrupts(argv: Sequence[str] | None) -> None:
    """Ignore any further Ctrl-C (a second, impatient one) while a stopped command prints its line and exits.

    Only for the command itself (``argv`` None): a caller of :func:`main` keeps its own handlers.
    """
    if argv is None and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
