"""Execute every chapter notebook ``notebooks/ch*.py`` with nbclient; any cell error fails.

The notebooks are jupytext percent-format sources (``# %%`` cells), read with
``jupytext.read``. Kernel ``python3``, at most 300 s per cell, working directory the
notebooks folder. Nothing is skipped: a missing kernel or a missing notebook is a failure
with a message. ``ch4_panda.py`` needs the optional ``[robots]`` extra (the 130 MB
example-robot-data wheel, never a test dependency): ``tests/test_panda_notebook.py``
executes it where the extra is installed.

Cost (issue 14): the notebooks of one test process share one kernel (:func:`kernel`),
whose namespace is reset (``%reset -f``, figures closed, working directory back to the
notebooks folder) before each notebook: every notebook still runs all its cells from an
empty namespace, but the kernel start, the package imports, the memoised derivations
(``get_derived``) and the figure registry are paid once per process, not once per
notebook. What a kernel keeps is module state only (``sys.modules``, caches,
``os.environ``). The kernel simulates with the compiled CasADi kernels of the test cache
when it holds them (``HYBRID_OPT_NO_COMPILE=0``, :func:`kernel_env`; the VM otherwise),
and lists rather than draws each chapter's *other* figures
(``HYBRID_OPT_NOTEBOOK_FIGURES=listed``, ``hybrid_opt.report.notebook.draws_other_figures``):
each notebook's headline figure is drawn, the others are drawn by the figure tests.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import jupytext
import pytest
from conftest import ONE_THREAD
from nbclient import NotebookClient
from nbformat.v4 import new_code_cell, new_notebook

from hybrid_opt.report.notebook import FIGURES_ENV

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


#: run before each notebook in the shared kernel: an empty namespace, no open figures
RESET = (f"%reset -f\nimport os as _os\n_os.chdir({str(NB_DIR)!r})\nimport sys as _sys\n"
         "if 'matplotlib.pyplot' in _sys.modules:\n"
         "    _sys.modules['matplotlib.pyplot'].close('all')\n"
         "del _os, _sys")


#: single-threaded BLAS in the kernel: the notebooks' matrices are small (at most 28 x 28),
#: where OpenBLAS threads only spin (the Panda's Moore-Penrose grid: 11.7 -> 0.4 CPU-s)


def kernel_env() -> dict[str, str]:
    """The kernel's environment: this process's (the test cache, the compiled simulators it
    holds and the VM for the rest: ``HYBRID_OPT_NO_COMPILE=cached`` of conftest), the other
    figures listed, single-threaded BLAS (:data:`ONE_THREAD`)."""
    path = os.pathsep.join([str(NB_DIR.parent), *filter(None, [os.environ.get("PYTHONPATH")])])
    return {**os.environ, "PYTHONPATH": path, FIGURES_ENV: "listed", "MPLBACKEND": "Agg",
            **ONE_THREAD}


@pytest.fixture(scope="session")
def kernel():
    """One kernel for the notebooks of this process (module doc); shut down at the end of
    the session (session scope: under xdist a worker may run other files' tests between
    two notebooks, and a module fixture would be torn down and started again)."""
    _require_kernel()
    host = NotebookClient(new_notebook(), timeout=CELL_TIMEOUT, kernel_name=KERNEL)
    host.km = host.create_kernel_manager()
    host.start_new_kernel(cwd=str(NB_DIR), env=kernel_env())
    host.start_new_kernel_client()
    yield host
    host._cleanup_kernel()


def _run(host: NotebookClient, nb) -> None:
    """Execute ``nb`` in the shared kernel; raises CellExecutionError on a failing cell."""
    client = NotebookClient(nb, km=host.km, timeout=CELL_TIMEOUT, kernel_name=KERNEL,
                            resources={"metadata": {"path": str(NB_DIR)}})
    client.kc = host.kc
    client.execute()


@pytest.mark.slow
@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_executes(name: str, kernel) -> None:
    nb = read_notebook(name)
    _run(kernel, new_notebook(cells=[new_code_cell(RESET)]))
    _run(kernel, nb)  # raises CellExecutionError on the first failing cell
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    errors = [o for o in outputs if o.get("output_type") == "error"]
    assert not errors, errors
    # a figure shown as its repr, a bare return value of a helper (a temporary folder)
    texts = [o.get("data", {}).get("text/plain", "") for o in outputs
             if o.get("output_type") in ("execute_result", "display_data")
             and "image/png" not in o.get("data", {})]
    assert not [t for t in texts if t.startswith("<Figure size")], name
    assert not [t for t in texts if t.startswith(("'/", '"/'))], (name, texts)


@pytest.mark.slow
def test_shared_kernel_resets_and_fails(kernel) -> None:
    """The reset empties the namespace (a notebook cannot use a name of the previous one),
    and a failing cell in the shared kernel fails the run."""
    from nbclient.exceptions import CellExecutionError

    _run(kernel, new_notebook(cells=[new_code_cell("import numpy as np\nleak = np.pi")]))
    _run(kernel, new_notebook(cells=[new_code_cell(RESET)]))
    for src in ("leak", "np.pi", "1 / 0"):
        with pytest.raises(CellExecutionError):
            _run(kernel, new_notebook(cells=[new_code_cell(src)]))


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


def test_listed_figures_are_looked_up_not_drawn(monkeypatch, tmp_path) -> None:
    """``HYBRID_OPT_NOTEBOOK_FIGURES=listed`` lists a chapter's other figures (every id
    registered, no PNG written); an unknown mode is refused; unset draws them."""
    from hybrid_opt.report import notebook as nb

    monkeypatch.delenv(FIGURES_ENV, raising=False)
    assert nb.draws_other_figures()
    monkeypatch.setenv(FIGURES_ENV, "some")
    with pytest.raises(ValueError, match=FIGURES_ENV):
        nb.draws_other_figures()
    monkeypatch.setenv(FIGURES_ENV, "listed")
    others = nb.show_chapter_figures("2", "2.3", str(tmp_path))
    assert "2.4" in others and "2.3" not in others
    assert not list(tmp_path.iterdir())


def test_figure_dir_silences_only_its_own_choice(monkeypatch) -> None:
    """:func:`figure_dir` picks the CasADi VM for a reader who set nothing, without the
    ``NoCompilerWarning`` that names a variable the reader never set; a reader who set
    ``HYBRID_OPT_NO_COMPILE`` still gets it."""
    import warnings

    import casadi as ca

    from hybrid_opt.report.notebook import figure_dir
    from hybrid_opt.runtime.codegen import NoCompilerWarning, compiled

    x = ca.SX.sym("x")
    fun = ca.Function("nb_probe", [x], [2 * x])
    for preset in (None, "1"):
        if preset is None:
            monkeypatch.delenv("HYBRID_OPT_NO_COMPILE", raising=False)
        else:
            monkeypatch.setenv("HYBRID_OPT_NO_COMPILE", preset)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", NoCompilerWarning)
            folder = figure_dir()
            assert os.environ["HYBRID_OPT_NO_COMPILE"] == "1"
            assert compiled(fun) is fun  # the VM either way
        os.rmdir(folder)
        got = [w for w in caught if issubclass(w.category, NoCompilerWarning)]
        assert bool(got) == (preset is not None), (preset, [str(w.message) for w in got])
