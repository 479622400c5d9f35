"""acr_des: a discrete-event simulator of fault-tolerant robot swarms in confined tunnels.

Quick start::

    from acr_des import load_scenario, run_replicate
    res = run_replicate(load_scenario("paper"), seed=7)
    res.summary["pellets_at_30min"]
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("acr_des")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0+unknown"

from typing import TYPE_CHECKING, Any  # noqa: E402

from acr_des.errors import ParamError  # noqa: E402
from acr_des.params import Fault, Params, load_scenario, scenario_names  # noqa: E402

if TYPE_CHECKING:
    from acr_des.experiment import Result, run_replicate


def __getattr__(name: str) -> Any:
    """Load ``Result`` and ``run_replicate`` on first use, so importing the core loads no SimPy."""
    if name in ("Result", "run_replicate"):
        from acr_des import experiment

        return getattr(experiment, name)
    raise AttributeError(f"module 'acr_des' has no attribute {name!r}")


__all__ = ["Fault", "ParamError", "Params", "Result", "__version__", "load_scenario", "run_replicate", "scenario_names"]
