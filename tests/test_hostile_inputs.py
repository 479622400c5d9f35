"""Issue 28, hostile input outside sweep folders and the app: each case ends well or in one line.

Input paths must be regular files (a named pipe must not block, devices and folders are
refused); deeply nested brackets, boolean or undefined ``compare`` metrics, Dask addresses,
``--policies ''``, ``None`` passed to the view and a Ctrl-C while the command loads end in one
line, not a traceback; the messages for ``app --address``/``--port``, MP4 without ffmpeg, a full
disk, a broken symlink as ``--out``, ``[[rows]]`` with an empty table, ``map_every_s = 0`` and a
bad ``robot`` name the option and what is allowed; a compare label cannot break the page.
Each test failed on main before this change (noted per test where the old behaviour differs).
"""

from __future__ import annotations

import errno
import importlib.abc
import json
import logging
import os
import re
import socket
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from acr_des import load_scenario, run_replicate
from acr_des.cli.commands import main
from acr_des.errors import ParamError, ParamTypeError
from acr_des.study import options as study_options
from acr_des.sweep import executors
from acr_des.sweep.design import read_design
from acr_des.view import animate, check_options, view_params
from acr_des.view.player import pellet_series, player_data, player_page

DEEP = "[" * 500 + "]" * 500  # past Python's recursion limit inside tomllib


def one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str], *names: str) -> str:
    """Run ``acr-des argv``; assert exit 2 and one stderr line holding every one of ``names``."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for name in names:
        assert name in err, err
    return err


def in_thread(call: Callable[[], Any], unblock: Callable[[], None], timeout: float = 20.0) -> Any:
    """Return ``call()`` run in a thread; fail (after ``unblock()``) if it is still running after ``timeout``."""
    box: dict[str, Any] = {}

    def target() -> None:
        try:
            box["value"] = call()
        except BaseException as e:  # noqa: BLE001 - handed back to the test
            box["error"] = e

    t = threading.Thread(target=target, daemon=True)
    t.start()
    t.join(timeout)
    if t.is_alive():
        unblock()
        t.join(5)
        pytest.fail(f"blocked for over {timeout:g} s")
    if "error" in box:
        raise box["error"]
    return box["value"]


def _open_writer(fifo: Path) -> Callable[[], None]:
    # a reader blocked in open() on the pipe is released once a writer opens it
    return lambda: os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))


@pytest.fixture()
def fifo(tmp_path: Path) -> Path:
    if not hasattr(os, "mkfifo"):
        pytest.skip("no named pipes here")
    path = tmp_path / "f.toml"
    os.mkfifo(path)
    return path


@pytest.fixture(scope="module")
def short() -> Any:
    return load_scenario("paper").with_overrides({"duration_s": 120.0})


@pytest.fixture(scope="module")
def res(short: Any) -> Any:
    return run_replicate(view_params(short, map_every_s=5.0), seed=1)


# --- input paths: regular files only -----------------------------------------------------------


def test_a_named_pipe_as_scenario_is_refused_at_once(fifo: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Before: ``acr-des run --scenario f.toml`` blocked for ever in open()."""
    code = in_thread(lambda: main(["run", "--scenario", str(fifo)]), _open_writer(fifo))
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "f.toml" in err and "named pipe" in err, err


def test_a_named_pipe_as_design_is_refused_at_once(fifo: Path) -> None:
    with pytest.raises(ValueError, match="named pipe, not a design file") as e:
        in_thread(lambda: read_design(fifo), _open_writer(fifo))
    assert "\n" not in str(e.value)


def test_a_device_or_folder_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Before: /dev/null as a design was read as an empty file; a folder as a scenario named IsADirectoryError."""
    with pytest.raises(ValueError, match="character device, not a design file"):
        read_design("/dev/null")
    with pytest.raises(ParamError, match="it is a folder, not a regular file"):
        load_scenario(tmp_path)
    (tmp_path / "d.toml").mkdir()
    one_line_error(capsys, ["run", "--scenario", str(tmp_path / "d.toml")], "d.toml", "a folder")


def test_a_named_pipe_as_params_file_of_a_study(fifo: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Before: "no such file" for a pipe that is there."""
    with pytest.raises(SystemExit) as e:
        in_thread(lambda: study_options.overrides_from(fifo, []), _open_writer(fifo))
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--params-file" in err and "named pipe" in err, err


# --- deeply nested brackets ----------------------------------------------------------------------


def test_deep_brackets_in_a_scenario_a_set_and_a_design(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Before: RecursionError tracebacks, all three."""
    (tmp_path / "deep.toml").write_text(f"n_robots = {DEEP}\n")
    one_line_error(capsys, ["run", "--scenario", str(tmp_path / "deep.toml")], "deep.toml", "nested too deeply")
    one_line_error(capsys, ["run", "--set", f"faults={DEEP}"], "faults")
    (tmp_path / "d.toml").write_text(f"replicates = 1\n[grid]\nn_robots = {DEEP}\n")
    one_line_error(capsys, ["sweep", str(tmp_path / "d.toml"), "--dry-run"], "d.toml", "nested too deeply")
    readable = "[" * 450 + "]" * 450  # tomllib reads it; the design's own checks must not recurse
    (tmp_path / "r.toml").write_text(f"replicates = 1\n[grid]\nfaults = [{readable}]\n")
    one_line_error(capsys, ["sweep", str(tmp_path / "r.toml"), "--dry-run"], "r.toml", "faults")
    (tmp_path / "d.csv").write_text(f"n_robots\n{DEEP}\n")
    one_line_error(capsys, ["sweep", str(tmp_path / "d.csv"), "--dry-run", "--replicates", "1"], "n_robots")


def test_rows_with_one_empty_table_is_one_row_of_the_base(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Before: "design: the DataFrame has no rows"."""
    (tmp_path / "d.toml").write_text("replicates = 2\n[[rows]]\n")
    d = read_design(tmp_path / "d.toml")
    assert len(d.design) == 1 and not len(d.design.columns)
    assert main(["sweep", str(tmp_path / "d.toml"), "--dry-run"]) == 0
    assert "1 design rows x 2 replicates = 2 replicates" in capsys.readouterr().out


# --- compare metrics ------------------------------------------------------------------------------

COMPARE = ["compare", "--replicates", "3", "--workers", "1", "--quiet", "--set", "duration_s=120.0"]


def test_compare_a_yes_no_metric_as_proportions(capsys: pytest.CaptureFixture[str]) -> None:
    """Before: TypeError traceback (numpy cannot subtract booleans)."""
    assert main([*COMPARE, "--metric", "fault_exited", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["metric"] == "fault_exited" and res["n"] == 3
    assert all(0.0 <= m["mean"] <= 1.0 for m in res["policies"].values())


def test_compare_a_metric_undefined_in_every_replicate(capsys: pytest.CaptureFixture[str]) -> None:
    """Before: "compare: no replicate pair finished without an error"."""
    err = one_line_error(capsys, [*COMPARE, "--metric", "first_failure_s"], "--metric first_failure_s", "undefined")
    assert "no replicate pair finished" not in err


# --- scheduler addresses and Dask's log lines -----------------------------------------------------


@pytest.mark.parametrize(
    ("address", "says"),
    [
        ("inproc://x", "inproc:// protocol is not supported"),  # before: "not enough values to unpack"
        ("ucx://h:1", "ucx:// protocol is not supported"),  # before: TypeError traceback
        ("tcp://h:1/extra", "tcp://host:port"),  # before: "invalid literal for int()"
        ("tcp://", "tcp://host:port"),  # before: "missing port number in address ''"
        ("tcp://h:99999", "port 1 to 65535"),
        ("tcp://h", "tcp://host:port"),
    ],
)
def test_bad_scheduler_addresses_are_one_line_naming_the_option(
    address: str, says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "d.toml").write_text("replicates = 1\n[grid]\nn_robots = [2]\n")
    argv = ["sweep", str(tmp_path / "d.toml"), "--out", str(tmp_path / "o"), "--scheduler", address, "--quiet"]
    err = one_line_error(capsys, argv, "--scheduler", address, says)
    assert "allowed" in err or "expected" in err
    assert not (tmp_path / "o").exists()


def test_tls_without_dask_certificates_is_refused_in_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    """Before: distributed's TypeError ("TLS expects a `ssl_context` argument") as a traceback."""
    pytest.importorskip("distributed")
    import dask

    with dask.config.set({"distributed.comm.tls.ca-file": None}):
        with pytest.raises(ValueError, match="TLS needs Dask's certificates") as e:
            executors.check_scheduler("tls://127.0.0.1:8786")
    assert "\n" not in str(e.value)
    executors.check_scheduler("tcp://[::1]:8786")  # an IPv6 address with a port is fine


def test_studies_refuse_a_bad_scheduler_and_have_verbose(capsys: pytest.CaptureFixture[str]) -> None:
    ap = study_options.parser("a study")
    study_options.add_common(ap, study="x", replicates=2)
    args = ap.parse_args(["--scheduler", "ucx://h:1", "--out", "unused"])
    assert args.verbose is False
    with pytest.raises(SystemExit):
        study_options.check_common(args)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--scheduler" in err and "ucx://" in err, err


def test_dask_log_lines_stay_off_stderr_unless_verbose(capfd: pytest.CaptureFixture[str]) -> None:
    """Before: no way to keep distributed's logged tracebacks (a lost scheduler) off stderr."""
    pytest.importorskip("distributed")
    loggers = [logging.getLogger(n) for n in ("distributed", "distributed.client", "distributed.core", "tornado")]
    saved = [(lg, lg.level, [(h, h.level) for h in lg.handlers]) for lg in loggers]
    try:
        executors.quiet_dask_logs()
        for lg in loggers:
            lg.error("a logged traceback %s", lg.name)
        assert "a logged traceback" not in capfd.readouterr().err
    finally:
        executors._quiet_logs = False
        for lg, level, handlers in saved:
            lg.setLevel(level)
            for h, hl in handlers:
                h.setLevel(hl)


# --- studies' --policies ---------------------------------------------------------------------------


def test_study_policies_empty_or_unknown(capsys: pytest.CaptureFixture[str]) -> None:
    """Before: ``studies/crowding.py --policies ''`` ran Baseline alone and died on a KeyError."""
    for text, says in (("", "at least one policy besides baseline"), ("acr,nope", "unknown policy 'nope'")):
        with pytest.raises(SystemExit) as e:
            study_options.parse_policies(text)
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "--policies" in err and says in err and "acr_share" in err, err
    assert study_options.parse_policies("acr,acr") == ["baseline", "acr"]
    assert study_options.parse_policies("acr", with_baseline=False) == ["acr"]


# --- the view's API --------------------------------------------------------------------------------


def test_view_functions_refuse_none_and_bad_values(res: Any, short: Any, tmp_path: Path) -> None:
    """Before: AttributeError for None; "speed" blamed for map_every_s = 0; int('a'); robot 99 wrote a page."""
    with pytest.raises(ParamTypeError, match="view_params: params = None"):
        view_params(None)
    with pytest.raises(ParamTypeError, match="animate: result = None"):
        animate(None, tmp_path / "x.html")
    for bad in (0, -5.0, float("nan"), "5"):
        with pytest.raises(ParamError, match="map_every_s") as e:
            view_params(short, map_every_s=bad)
        assert "speed" not in str(e.value)
    with pytest.raises(ParamTypeError, match=r"robot = 'a' must be a robot number"):
        animate(res, tmp_path / "a.html", robot="a")
    with pytest.raises(ParamError, match=r"robot = 99: allowed 0 to 2"):
        animate(res, tmp_path / "b.html", robot=99)
    assert not list(tmp_path.iterdir())
    assert animate(res, tmp_path / "c.html", robot=2).exists()


def test_mp4_without_ffmpeg_is_refused_before_the_run(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """Before: refused only after the run, naming the temporary file (".x.tmp-123.mp4")."""
    from matplotlib.animation import FFMpegWriter

    monkeypatch.setattr(FFMpegWriter, "isAvailable", classmethod(lambda cls: False))
    with pytest.raises(ValueError, match="needs ffmpeg") as e:
        check_options(tmp_path / "x.mp4", fps=5.0, speed=60.0, duration_s=60.0)
    assert "tmp" not in str(e.value).replace(str(tmp_path), "") and "x.mp4" in str(e.value)


def test_a_full_disk_names_the_file_asked_for(res: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Before: the OSError named the hidden temporary file."""

    def full(self: Path, *a: Any, **k: Any) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self))

    monkeypatch.setattr(Path, "write_text", full)
    out = tmp_path / "trial.html"
    with pytest.raises(OSError) as e:
        animate(res, out)
    assert e.value.filename == str(out) and "No space left" in str(e.value) and ".tmp-" not in str(e.value)
    assert not list(tmp_path.iterdir())  # nothing kept, no temporary file either


LABELS = ["{{script}}", "<!--<script>", "</script><b>&amp;", "{{data}}"]


def _hostile_page(res: Any) -> str:
    data = player_data(res, compare=[pellet_series(res, label, "#123456") for label in LABELS])
    return player_page(data, title="{{caption}} <!--")


def test_compare_labels_cannot_break_the_page(res: Any) -> None:
    """Before: "{{script}}" was replaced by the player's script; "<!--<script>" hid the data's end tag."""
    labels = LABELS
    page = _hostile_page(res)
    m = re.search(r'<script id="data" type="application/json">(.*?)</script>', page, flags=re.S)
    assert m is not None
    embedded = m.group(1)
    assert "<" not in embedded and ">" not in embedded and "&" not in embedded  # nothing the HTML parser reads
    assert [s["label"] for s in json.loads(embedded)["series"][1:]] == labels
    assert page.count("window.acrPlayer = {") == 1  # the script once, where it belongs


@pytest.mark.slow
def test_a_page_with_hostile_labels_plays_in_chromium(res: Any, tmp_path: Path) -> None:
    """The same page in the system Chromium: the player starts and reads every label back."""
    import shutil

    binary = next((p for n in ("chromium", "chromium-browser") if (p := shutil.which(n))), None)
    if binary is None:
        pytest.skip("no Chromium on this machine")
    page, labels = tmp_path / "trial.html", LABELS
    page.write_text(_hostile_page(res), encoding="utf-8")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=binary, args=["--no-sandbox", "--disable-gpu"])
        try:
            pg = browser.new_page()
            errors: list[str] = []
            pg.on("pageerror", lambda e: errors.append(str(e)))
            pg.goto(page.as_uri())
            pg.wait_for_function("window.acrPlayer !== undefined", timeout=30_000)
            got = pg.evaluate('JSON.parse(document.getElementById("data").textContent).series.map(s => s.label)')
            assert got[1:] == labels and not errors, errors
        finally:
            browser.close()


# --- the command line's messages -------------------------------------------------------------------


def test_run_out_as_a_broken_symlink(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Before: "Not a directory" for a dangling symlink and for a loop; "File exists" under a loop."""
    (tmp_path / "dangling").symlink_to(tmp_path / "gone" / "abc")
    (tmp_path / "loop1").symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(tmp_path / "loop1")
    base = ["run", "--set", "duration_s=60.0", "--out"]
    one_line_error(capsys, [*base, str(tmp_path / "dangling")], "--out", "which does not exist")
    one_line_error(capsys, [*base, str(tmp_path / "loop1")], "--out", "symlink loop")
    anim = ["animate", "--set", "duration_s=60.0", "--out", str(tmp_path / "loop1" / "x.html")]
    one_line_error(capsys, anim, "symlink loop")


def test_app_address_and_port_in_use_name_the_option(capsys: pytest.CaptureFixture[str]) -> None:
    """Before: "Name or service not known" and "Address already in use", naming no option."""
    one_line_error(capsys, ["app", "--address", "no-such-host.invalid", "--no-browser"], "--address", "127.0.0.1")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        one_line_error(capsys, ["app", "--port", str(port), "--no-browser"], f"--port {port}", "already in use")


class _InterruptImport(importlib.abc.MetaPathFinder):
    """Raise KeyboardInterrupt when ``acr_des.cli.commands`` is imported: a Ctrl-C while the command loads."""

    def find_spec(self, name: str, path: Any, target: Any = None) -> None:
        if name == "acr_des.cli.commands":
            raise KeyboardInterrupt
        return None


def test_ctrl_c_while_the_command_loads(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """Before: a KeyboardInterrupt traceback from the imports."""
    import acr_des.cli

    monkeypatch.delitem(sys.modules, "acr_des.cli.commands")
    monkeypatch.delattr(acr_des.cli, "commands", raising=False)
    monkeypatch.setattr(sys, "meta_path", [_InterruptImport(), *sys.meta_path])
    try:
        code = acr_des.cli.main(["scenarios"])
    except KeyboardInterrupt:  # would stop the whole test session
        pytest.fail("the KeyboardInterrupt escaped as a traceback")
    assert code == 130
    assert capsys.readouterr().err == "acr-des: interrupted\n"


# --- a Dask scheduler killed mid-sweep: our one line, not distributed's logged traceback ----------

CLUSTER = (
    "from distributed import LocalCluster\n"
    "import time\n"
    "c = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host='127.0.0.1',\n"
    "                 dashboard_address=None, silence_logs=50)\n"
    "print(c.scheduler_address, flush=True)\n"
    "while True:\n"
    "    time.sleep(1)\n"
)


@pytest.mark.slow
@pytest.mark.parametrize("verbose", [False, True])
def test_a_killed_scheduler_is_one_line_unless_verbose(tmp_path: Path, verbose: bool) -> None:
    """Before: distributed could log a ~30-line traceback on stderr before the sweep's one line.

    Whether it does depends on the timing of the kill (it did not in the runs made for this
    test); test_dask_log_lines_stay_off_stderr_unless_verbose is the check that fails on main.
    """
    import signal
    import subprocess
    import time

    pytest.importorskip("distributed")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    cluster = subprocess.Popen(
        [sys.executable, "-c", CLUSTER], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env,
        start_new_session=True,
    )  # fmt: skip
    try:
        assert cluster.stdout is not None
        address = cluster.stdout.readline().strip()
        assert address.startswith("tcp://"), address
        (tmp_path / "d.toml").write_text("replicates = 8\n[grid]\nn_robots = [2, 3]\n[base]\nduration_s = 900.0\n")
        out = tmp_path / "o"
        argv = [sys.executable, "-m", "acr_des.cli", "sweep", str(tmp_path / "d.toml"), "--out", str(out)]
        argv += ["--scheduler", address, "--quiet", "--part-rows", "1", "--batch-size", "1"]
        sweep_proc = subprocess.Popen(
            argv + (["--verbose"] if verbose else []), stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
            env=env,
        )  # fmt: skip
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline and not _parts(out):
            time.sleep(0.05)
        os.killpg(cluster.pid, signal.SIGKILL)
        _, err = sweep_proc.communicate(timeout=240)
    finally:
        try:
            os.killpg(cluster.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        cluster.wait(timeout=30)
    assert sweep_proc.returncode != 0
    lines = err.strip().splitlines()
    assert lines and "resume" in lines[-1], err
    if not verbose:  # with --verbose distributed may add its own lines (how many depends on the timing)
        assert len(lines) == 1 and "Traceback" not in err, err


def _parts(out: Path) -> bool:
    """Whether the sweep in ``out`` has committed a part (then the scheduler is killed mid-sweep)."""
    try:
        return bool(json.loads((out / "parts.json").read_text())["parts"])
    except (OSError, ValueError, KeyError):
        return False


def test_compare_stopped_by_sigterm_says_nothing_was_kept(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Before: "the replicates that finished are on disk: --resume runs the rest" (compare writes nothing)."""
    from acr_des.cli import compare as compare_cli
    from acr_des.errors import Terminated

    def stopped(*a: Any, **k: Any) -> None:
        raise Terminated("stopped by signal SIGTERM")

    monkeypatch.setattr(compare_cli, "compare", stopped)
    assert main(["compare", "--replicates", "2", "--quiet"]) == 143
    err = capsys.readouterr().err
    assert err == "acr-des: stopped by signal SIGTERM; nothing was kept: run it again\n", err


@pytest.mark.slow
def test_a_tls_scheduler_works_with_dask_certificates(tmp_path: Path) -> None:
    """``tls://`` with Dask's TLS settings (here from the environment) gives the sequential sweep's rows."""
    import shutil
    import signal
    import subprocess
    import time

    import pandas as pd

    from acr_des import sweep

    pytest.importorskip("distributed")
    dask_cli = Path(sys.executable).with_name("dask")
    if not shutil.which("openssl") or not dask_cli.exists():
        pytest.skip("needs openssl (for a certificate) and the dask command")
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", str(key), "-out", str(cert),
         "-days", "1", "-subj", "/CN=localhost", "-addext", "subjectAltName=IP:127.0.0.1"],
        check=True, capture_output=True,
    )  # fmt: skip
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tls://127.0.0.1:{port}"
    tls = ["--tls-ca-file", str(cert), "--tls-cert", str(cert), "--tls-key", str(key), "--no-dashboard"]
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(sys.path),
        "DASK_DISTRIBUTED__COMM__TLS__CA_FILE": str(cert),
        "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT": str(cert),
        "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY": str(key),
    }
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "start_new_session": True, "env": env}
    cmd = [str(dask_cli), "scheduler", "--protocol", "tls", "--host", "127.0.0.1", "--port", str(port), *tls]
    procs = [subprocess.Popen(cmd, **quiet)]  # type: ignore[call-overload]
    try:
        time.sleep(3)
        procs.append(subprocess.Popen([str(dask_cli), "worker", address, "--nthreads", "1", *tls], **quiet))  # type: ignore[call-overload]
        (tmp_path / "d.toml").write_text("replicates = 2\n[grid]\nn_robots = [2, 3]\n[base]\nduration_s = 120.0\n")
        argv = [sys.executable, "-m", "acr_des.cli", "sweep", str(tmp_path / "d.toml"), "--quiet", "--out"]
        done = subprocess.run([*argv, str(tmp_path / "tls"), "--scheduler", address], env=env, capture_output=True,
                              text=True, timeout=240)  # fmt: skip
        assert done.returncode == 0, done.stderr
    finally:
        for p in procs:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait(timeout=30)
    subprocess.run([*argv, str(tmp_path / "seq"), "--scheduler", "sequential"], env=env, check=True, timeout=240)
    a, b = (sweep.load(tmp_path / n).sort_values(["row", "replicate"]).reset_index(drop=True) for n in ("tls", "seq"))
    cols = [c for c in a.columns if c != "wall_s"]
    pd.testing.assert_frame_equal(a[cols], b[cols])
