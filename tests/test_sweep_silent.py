"""What used to go silently wrong, or say the wrong thing, in sweeps (issue 28).

``--time-limit 1e10`` turned every replicate into an error row and exited 0; a TOML key given
both dotted and as a table kept one without a word; ``load(folder, "deposits")`` on a sweep that
kept no tables returned an empty frame; ``compare`` stopped by SIGTERM said the finished
replicates were on disk (it writes nothing).
"""

from __future__ import annotations

import subprocess
import sys

import pytest
from conftest import SIGTERM_AT_REPLICATE_2

from acr_des import cli, load_scenario, sweep

DESIGN = 'replicates = 2\n[base]\nduration_s = 30.0\n[grid]\npolicy = ["baseline", "acr"]\n'


@pytest.fixture(scope="module")
def base():
    return load_scenario("paper").with_overrides({"duration_s": 30.0})


@pytest.mark.parametrize("limit", [1e10, 1e300, 2**70])
def test_a_time_limit_past_what_the_timers_take_is_refused(base, limit):
    with pytest.raises(sweep.SweepError, match=r"time_limit_s = .* at most 1e\+09"):
        sweep.run(base, {"n_robots": [2]}, 1, scheduler="sequential", progress=False, time_limit_s=limit)


def test_the_longest_time_limit_allowed_runs_correctly(base):
    df = sweep.run(base, {"n_robots": [2]}, 2, scheduler="sequential", progress=False, time_limit_s=1e9)
    ref = sweep.run(base, {"n_robots": [2]}, 2, scheduler="sequential", progress=False)
    assert (df.status == "ok").all() and df.total_pellets.tolist() == ref.total_pellets.tolist()


def test_the_command_refuses_a_huge_time_limit_in_one_line(tmp_path, capsys):
    design = tmp_path / "d.toml"
    design.write_text(DESIGN)
    code = cli.main(["sweep", str(design), "--out", str(tmp_path / "o"), "--time-limit", "1e10", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--time-limit = 1e+10 must be" in err[0]
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "text,where",
    [
        ('[grid]\n"contact_map.decay" = [0.1]\n[grid.contact_map]\ndecay = [0.2]\n', "[grid]"),
        ('[grid.contact_map]\ndecay = [0.2]\n[grid]\n"contact_map.decay" = [0.1]\n', "[grid]"),
        ('[base]\n"contact_map.decay" = 0.1\n[base.contact_map]\ndecay = 0.2\n[grid]\nn_robots = [2]\n', "[base]"),
        ('[[rows]]\n"contact_map.decay" = 0.1\ncontact_map = {decay = 0.2}\n', "rows 0"),
    ],
)
def test_a_key_given_dotted_and_as_a_table_is_one_error(tmp_path, capsys, text, where):
    design = tmp_path / "d.toml"
    design.write_text("replicates = 1\n" + text)
    assert cli.main(["sweep", str(design), "--dry-run"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{where}: contact_map.decay is given twice" in err[0], err


def test_loading_a_table_the_sweep_did_not_keep_is_one_error(base, tmp_path):
    out = tmp_path / "o"
    sweep.run(base, {"n_robots": [2]}, 1, scheduler="sequential", progress=False, out=out, collect=False)
    with pytest.raises(sweep.SweepError, match=r"kept no deposits table \(its tables: none\)"):
        sweep.load(out, "deposits")
    kept = tmp_path / "k"
    sweep.run(base, {"n_robots": [2]}, 1, scheduler="sequential", progress=False, out=kept, tables=["deposits"])
    assert "pellets" in sweep.load(kept, "deposits").columns  # kept, if empty in 30 s
    with pytest.raises(sweep.SweepError, match=r"kept no contacts table \(its tables: deposits\)"):
        sweep.load(kept, "contacts")


def test_compare_stopped_by_sigterm_does_not_claim_anything_is_on_disk():
    code = SIGTERM_AT_REPLICATE_2
    args = ["compare", "--replicates", "4", "--set", "duration_s=30", "--quiet"]
    proc = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 143 and len(lines) == 1 and "SIGTERM" in lines[0], proc.stderr
    assert "on disk" not in lines[0] and "--resume" not in lines[0]
