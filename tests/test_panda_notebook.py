"""Execute ``notebooks/ch4_panda.py`` (jupytext percent format) as a new user would: any
cell error fails. Skips without example-robot-data (an optional extra, never a test
dependency) or pinocchio."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from conftest import ONE_THREAD
from robot_data import needs_panda

pytest.importorskip("pinocchio")
jupytext = pytest.importorskip("jupytext")
nbclient = pytest.importorskip("nbclient")

#: single-threaded BLAS (as tests/test_notebooks.py): the notebook's matrices are at most
#: 28 x 28, where OpenBLAS threads only spin (its Moore-Penrose grid: 11.7 -> 0.4 CPU-s)
NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "ch4_panda.py"


@needs_panda
@pytest.mark.slow
def test_panda_notebook_executes(monkeypatch):
    root = str(NOTEBOOK.parents[1])
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [root, *filter(None, [os.environ.get("PYTHONPATH")])]))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    for k, v in ONE_THREAD.items():  # small matrices: BLAS threads only spin
        monkeypatch.setenv(k, v)
    nb = jupytext.read(NOTEBOOK)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(NOTEBOOK.parent)}})
    client.execute()  # raises CellExecutionError on the first failing cell
    errors = [o for c in nb.cells if c.cell_type == "code"
              for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors, errors
