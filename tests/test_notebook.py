"""notebooks/explore.ipynb executes top to bottom (nbclient; slow: a kernel and a trial of each policy) and is
stored without outputs."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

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
    images = sum("image/png" in o.get("data", {}) for c in code for o in c.outputs)
    assert images >= 6, "the four figures, a frame of the trial view and the parameter plot"
    (view_cell,) = [c for c in code if "interactive_output" in c.source]
    kinds = [k for o in view_cell.outputs for k in o.get("data", {})]
    assert "image/png" in kinds, "the view draws one frame without a widget frontend"
    assert "application/vnd.jupyter.widget-view+json" in kinds, "and shows its controls"
    (sweep_cell,) = [c for c in code if "sweep.run(" in c.source]
    assert "for seed in" not in sweep_cell.source
