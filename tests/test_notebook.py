"""notebooks/explore.ipynb executes top to bottom (nbclient; slow: a kernel and a trial of each policy) and is
stored without outputs."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from acr_des.policies import REGISTRY

NOTEBOOK = Path(__file__).resolve().parent.parent / "notebooks" / "explore.ipynb"


def test_notebook_is_stored_without_outputs() -> None:
    nb = nbformat.read(NOTEBOOK, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None


@pytest.mark.slow
def test_notebook_executes(tmp_path: Path) -> None:
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError on the first failing cell
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(not any(o.output_type == "error" for o in c.outputs) for c in code)
    # nothing on stderr: no warning above the player (IPython's HTML() warned about its iframe)
    stderr = [o.get("text", "") for c in code for o in c.outputs if o.output_type == "stream" and o.name == "stderr"]
    assert not stderr, stderr
    images = sum("image/png" in o.get("data", {}) for c in code for o in c.outputs)
    assert images >= 5, "the four figures and the parameter plot"
    printed = "".join(o.get("text", "") for o in code[0].outputs if o.output_type == "stream")
    assert all(name in printed for name in tuple(REGISTRY)), printed
    (view_cell,) = [c for c in code if "interactive_output" in c.source]
    html = [o["data"]["text/html"] for o in view_cell.outputs if "text/html" in o.get("data", {})]
    assert html and "<iframe srcdoc=" in html[0] and "acrPlayer" in html[0], "the player, inline"
    kinds = [k for o in view_cell.outputs for k in o.get("data", {})]
    assert "application/vnd.jupyter.widget-view+json" in kinds, "and the controls of a new run"
    (dropdown,) = [c for c in code if "widgets.Dropdown(options=list(REGISTRY)" in c.source]
    (trials,) = [c for c in code if "TRIALS = " in c.source]
    assert int(trials.source.split("TRIALS = ")[1].split()[0]) >= 100, "enough trials for the headline"
    table = "".join(o.get("data", {}).get("text/plain", "") for o in trials.outputs)
    assert "helps" in table, table  # the paired interval of ACR - Baseline excludes 0, as in the headline
    (sweep_cell,) = [c for c in code if "sweep.run(" in c.source]
    assert "for seed in" not in sweep_cell.source
    # the P_r plot's error bars stay at or above 0 pellets (mean +- sd reached below 0)
    assert 'errorbar="sd"' not in sweep_cell.source and 'errorbar=("ci", 95)' in sweep_cell.source
