"""Execute every chapter notebook ``notebooks/ch*.py`` with nbclient; any cell error fails.

The notebooks are jupytext percent-format sources (``# %%`` cells), read with
``jupytext.read``. Kernel ``python3``, at most 300 s per cell, working directory the
notebooks folder. Nothing is skipped: a missing kernel or a missing notebook is a failure
with a message. ``ch4_panda.py`` needs the optional ``[robots]`` extra (the 130 MB
example-robot-data wheel, never a test dependency): ``tests/test_panda_notebook.py``
executes it where the extra is installed.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import jupytext
import pytest
from nbclient import NotebookClient

NB_DIR = Path(__file__).resolve().parents[1] / "notebooks"
EXPECTED = ("ch2_rigid_1dof.py", "ch3_preliminary.py", "ch4_ndof.py", "ch5_flexible.py",
            "ch6_lwr.py")
OWN_TEST = {"ch4_panda.py"}  # executed by tests/test_panda_notebook.py (needs [robots])
NOTEBOOKS = sorted((set(EXPECTED) | {p.name for p in NB_DIR.glob("ch*.py")}) - OWN_TEST)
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


def read_notebook(name: str):
    """The notebook ``notebooks/<name>`` as an nbformat notebook (jupytext percent format)."""
    path = NB_DIR / name
    assert path.is_file(), f"{path} is missing"
    nb = jupytext.read(path, fmt="py:percent")
    assert nb.cells and nb.cells[0].cell_type == "markdown", f"{name}: no title cell"
    return nb


@pytest.mark.slow
@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_executes(name: str) -> None:
    nb = read_notebook(name)
    _require_kernel()
    client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name=KERNEL,
                            resources={"metadata": {"path": str(NB_DIR)}})
    client.execute()  # raises CellExecutionError on the first failing cell
    errors = [o for c in nb.cells if c.cell_type == "code"
              for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors, errors


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_is_a_percent_source(name: str) -> None:
    """Each notebook parses as percent cells, has code and Markdown, and stores no outputs."""
    text = (NB_DIR / name).read_text()
    assert "# %% [markdown]" in text and "\n# %%\n" in text, name
    nb = read_notebook(name)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert len(code) >= 5, name
    assert all(not c.get("outputs") for c in code), name
    compile(text, name, "exec")  # the source is plain Python
