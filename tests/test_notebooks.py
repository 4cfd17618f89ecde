"""Execute every ``notebooks/*.ipynb`` with nbclient; any cell error fails the test.

Kernel ``python3``, at most 300 s per cell, working directory the notebooks folder.
Nothing is skipped: a missing kernel or a missing notebook is a failure with a message.
The stored notebooks must also be exactly what ``notebooks/make_notebooks.py`` writes
(no outputs, no execution counts).
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NB_DIR = Path(__file__).resolve().parents[1] / "notebooks"
EXPECTED = ("ch2_rigid_1dof.ipynb", "ch3_preliminary.ipynb", "ch4_ndof.ipynb",
            "ch5_flexible.ipynb", "ch6_lwr.ipynb")
NOTEBOOKS = sorted(set(EXPECTED) | {p.name for p in NB_DIR.glob("*.ipynb")})
KERNEL = "python3"
CELL_TIMEOUT = 300


def _require_kernel() -> None:
    if importlib.util.find_spec("ipykernel") is None:
        pytest.fail("ipykernel is not installed: the notebooks cannot be executed "
                    "(pip install ipykernel, or the project's [test] extra)")
    from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel

    try:
        KernelSpecManager().get_kernel_spec(KERNEL)
    except NoSuchKernel:
        pytest.fail(f"no Jupyter kernel named {KERNEL!r} "
                    "(python -m ipykernel install --sys-prefix)")


def _load_generator():
    spec = importlib.util.spec_from_file_location("make_notebooks", NB_DIR / "make_notebooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_executes(name: str) -> None:
    path = NB_DIR / name
    assert path.is_file(), f"{path} is missing (run python notebooks/make_notebooks.py)"
    _require_kernel()
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name=KERNEL,
                            resources={"metadata": {"path": str(NB_DIR)}})
    client.execute()  # raises CellExecutionError on the first failing cell
    errors = [o for c in nb.cells if c.cell_type == "code"
              for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors, errors


def test_notebooks_are_generated_and_clean() -> None:
    built = _load_generator().build()
    assert set(built) == set(EXPECTED)
    for name, nb in built.items():
        path = NB_DIR / name
        assert path.is_file(), f"{path} is missing (run python notebooks/make_notebooks.py)"
        stored = json.loads(path.read_text())
        for cell in stored["cells"]:
            if cell["cell_type"] == "code":
                assert cell["outputs"] == [] and cell["execution_count"] is None, name
        assert stored == json.loads(nbformat.writes(nb)), (
            f"{name} differs from what make_notebooks.py writes; rerun it")
