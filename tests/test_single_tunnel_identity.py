"""The single-tunnel model, bit for bit: hashes of every table of a set of replicates.

The hashes were computed on the model before the multi-tunnel site (issue 12) was built and
are stored here; a one-tunnel replicate must still produce them. Only the columns that
existed then are hashed (the site adds a ``tunnel`` column, checked to be all 0 here), and
the four calibrated fault-physics values are written out, so a change of their defaults
does not change what this test runs.

Regenerate (only on purpose, for a deliberate change of the single-tunnel model) with
``python tests/test_single_tunnel_identity.py``.
"""

from __future__ import annotations

import hashlib
import math
import sys
from typing import Any

import pytest

from acr_des import load_scenario, run_replicate
from acr_des.params import LEGACY_PHYSICS

POLICIES = ("baseline", "acr", "acr_share", "push_always", "push_fixed")
SCENARIOS = ("paper", "no_fault", "midrun_failure")
SEEDS = (0, 7)
# today's calibrated defaults, written out so they survive a change of default
FIXED = {
    "fault_physics.squeeze_no_gap": 0.2,
    "fault_physics.nudge_going_to_dig": 0.2,
    "fault_physics.nudge_going_home": 0.1,
    "fault_physics.push_success": 0.1,
    "trajectory_dt_s": 30.0,
    "record_timeline": True,
    "map_snapshots_s": [600.0, 1800.0],
    **LEGACY_PHYSICS,  # the physics the hashes were computed with (before issue 17)
}
# the columns of each table before the site was built
COLUMNS = {
    "deposits": ["time_s", "robot", "pellets"],
    "contacts": ["time_s", "robot", "state", "true_type", "sensed_type", "x_cm", "est_x_cm", "r_c", "response"],
    "fault_track": ["time_s", "fault", "x_cm", "theta_deg", "lanes", "y_cm"],
    "robots": [
        "robot",
        "trips",
        "successes",
        "pellets",
        "p_e_final",
        "contacts",
        "blocked_s",
        "active_s",
        "hops",
        "failed",
    ],
    "trajectory": ["time_s", "robot", "x_cm", "state"],
    "maps": ["time_s", "robot", "bin", "x_cm", "c_r", "c_w", "r_c"],
    "timeline": ["time_s", "robot", "x_cm", "lane", "heading", "state"],
}
SUMMARY_KEYS = (
    "total_pellets",
    "pellets_at_10min",
    "fault_x0_cm",
    "fault_theta0_deg",
    "fault_x_cm",
    "fault_theta_deg",
    "fault_exited",
    "n_faults",
    "faults_exited",
    "faults_pending",
    "first_failure_s",
    "contacts_robot",
    "contacts_fault",
    "contacts_wall",
    "acr_activations",
    "trips",
    "blocked_fraction",
    "blocked_fraction_active",
    "mean_p_e_final",
    "n_events",
    "cell_moves",
)


def replicate_hash(scenario: str, policy: str, seed: int) -> str:
    """sha256 over the CSV text of every table (today's columns) and the summary's values."""
    p = load_scenario(scenario).with_overrides({**FIXED, "policy": policy})
    r = run_replicate(p, seed)
    h = hashlib.sha256()
    tables = r.tables()
    for name, cols in COLUMNS.items():
        df = tables.get(name)
        if df is None:
            h.update(f"{name}:none;".encode())
            continue
        if "tunnel" in df.columns:
            assert (df["tunnel"] == 0).all(), f"{name}: a one-tunnel replicate has rows outside tunnel 0"
        h.update(name.encode())
        h.update(df[cols].to_csv(index=False).encode())
    for k in SUMMARY_KEYS:
        v: Any = r.summary[k]
        h.update(f"{k}={'nan' if isinstance(v, float) and math.isnan(v) else repr(v)};".encode())
    return h.hexdigest()


EXPECTED: dict[tuple[str, str, int], str] = {
    ("paper", "baseline", 0): "44a2897395c3011ff0591467d1f44ef4a29e0b9956a9801f5b307e5e5debdc67",
    ("paper", "baseline", 7): "71d8ace244c0da0a092f2dfa74593bf99367e551607e1c59fd9ff4c1b1097344",
    ("paper", "acr", 0): "354430ac7641edc7e16b8cf65c47299e4a1c4f0fdd367a11efe646d582b62b4b",
    ("paper", "acr", 7): "8c6d4896b884221fe9e7a4469360496497b93160541612d9687d83fe5eec27a1",
    ("paper", "acr_share", 0): "7b32b84bb420a52e7cd2739d63bfe5ca1dbcdc3f30679adc6f4ea87a8b5aeb0f",
    ("paper", "acr_share", 7): "39633bd892135266abe840f1d578059865697dd9f73b0703740e10cdab602a2c",
    ("paper", "push_always", 0): "39bf42f0ace2dfc3f57eef36ecba86fa05f6ecd421a38fe1fb434fecbba37751",
    ("paper", "push_always", 7): "e2d480b4cb264f1f1591ff0d8e589dfc6acc1696a3702feec80c2378a971a31f",
    ("paper", "push_fixed", 0): "5993d4e9e855cf657e4d7f6ad329966e69a9e034c14a8a6e62b19962e149825c",
    ("paper", "push_fixed", 7): "7cb9c85f6bee9374f8a4b64a8667808b8639631448e3bc8aaf3970d507387f67",
    ("no_fault", "baseline", 0): "7dc0d9cb4b6e5ed2e6b8fbafe2d481fd97b1bf4d79a5ed02038218c6767bd8c0",
    ("no_fault", "baseline", 7): "fea26a492cd124e858116e56b8cdfa337f3ea2d6dc7af55b214d779cf85bfa3f",
    ("no_fault", "acr", 0): "98eb9081db9163bdb604f94bac0ce35f36c2c96c463a679e4307df3982dbad5a",
    ("no_fault", "acr", 7): "c1cf2588edf1e28afef2ff23becd1c19178d53737d248be539bec490f964dabf",
    ("no_fault", "acr_share", 0): "6e4bf9d93e234ef5c711a769da9475cd36252be9846194e39b141c7795a56664",
    ("no_fault", "acr_share", 7): "68aeb8beeb9c182be595a9bb6bdbd06da5f655f7ea6c4b3abd21a9f3db7ffdbf",
    ("no_fault", "push_always", 0): "ea2ae89b730b46cdeb1bc3a7a9a709b22c9c7681ffc8046e8e075dc41571f7df",
    ("no_fault", "push_always", 7): "49ab414a525bb69dfaa941f3faac88d692f1a3befda422cd31bf0578366c8909",
    ("no_fault", "push_fixed", 0): "1b6ec4dd1b4a007a181138d46aad029ddaac009a5bb1ac359ec2ec8f8c969642",
    ("no_fault", "push_fixed", 7): "fa7ebca27faab22b48be9ecc51dc58fea2bce80c6a6c1072f0be0ea41dda7745",
    ("midrun_failure", "baseline", 0): "ceae689d1c01bd697acd24b5292563b7cb8f9e6a704161771435ae33e11cc98d",
    ("midrun_failure", "baseline", 7): "8b58fa9ca4e6d52eec4ed627e011b410df77944d40b4cc7a53f872aef1dc69b3",
    ("midrun_failure", "acr", 0): "7cb3bd88ceec81052f3e9962e4828497f7ef5dbf45ef214a53c9b6755ca1f173",
    ("midrun_failure", "acr", 7): "910b21444315eafa3e1dd351ccb4ba03da00e5696fd774a1564b1b19b3c65e33",
    ("midrun_failure", "acr_share", 0): "3ba2b4564db3b8de8fe78330b5b609e10a8b9822961d28a2481ab8cb67e8efb2",
    ("midrun_failure", "acr_share", 7): "37e15603beda75b1ae86a90d7dd88f030724b42e6d3d074a75c63a5cc3977428",
    ("midrun_failure", "push_always", 0): "3646a5c66a565b5d844edfe6b6ae6233aad1abe8e3aacef518a6af1862456699",
    ("midrun_failure", "push_always", 7): "c783e2032ce31e25d9f9669105e9194a8307b39fd4faa56d4599c14eb9795b12",
    ("midrun_failure", "push_fixed", 0): "6591088f95c365884b2282c35b1a556d8dc21e884129dd99416bf5112f18333d",
    ("midrun_failure", "push_fixed", 7): "a85f7e888e64b8b6a88ec997b8ad001c5aadcc45db0437037f0c3ea51d66a070",
}


CASES = [(s, pol, seed) for s in SCENARIOS for pol in POLICIES for seed in SEEDS]


@pytest.mark.parametrize(("scenario", "policy", "seed"), CASES)
def test_single_tunnel_tables_unchanged(scenario: str, policy: str, seed: int) -> None:
    assert replicate_hash(scenario, policy, seed) == EXPECTED[(scenario, policy, seed)]


if __name__ == "__main__":
    for case in CASES:
        print(f"    {case!r}: {replicate_hash(*case)!r},")
    sys.exit(0)
