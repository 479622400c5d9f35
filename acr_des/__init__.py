"""acr_des: a discrete-event simulator of fault-tolerant robot swarms in confined tunnels.

Quick start::

    from acr_des import load_scenario, run_replicate
    res = run_replicate(load_scenario("paper"), seed=7)
    res.summary["pellets_at_30min"]

May import: ``acr_des.errors``, ``acr_des.params``, ``acr_des.experiment``, ``acr_des.version`` (and
the standard library).
"""

from typing import TYPE_CHECKING, Any

from acr_des.errors import ParamError
from acr_des.params import Fault, Params, load_scenario, scenario_names
from acr_des.version import __version__

if TYPE_CHECKING:
    from acr_des.experiment import Result, run_replicate


def __getattr__(name: str) -> Any:
    """Load ``Result`` and ``run_replicate`` on first use, so importing the core loads no SimPy."""
    if name in ("Result", "run_replicate"):
        from acr_des import experiment

        return getattr(experiment, name)
    raise AttributeError(f"module 'acr_des' has no attribute {name!r}")


__all__ = ["Fault", "ParamError", "Params", "Result", "__version__", "load_scenario", "run_replicate", "scenario_names"]
