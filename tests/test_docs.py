"""The documentation: docstring examples run as doctests, and the Sphinx site builds
with warnings as errors (``sphinx-build -W docs docs/_build``, README)."""

from __future__ import annotations

import doctest
import importlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("symbolic", "hybrid_opt")
#: modules whose public docstrings carry Examples sections (at least these many examples)
WITH_EXAMPLES = {"hybrid_opt.models.interop": 4, "hybrid_opt.report.notebook": 5,
                 "hybrid_opt.analysis.stability": 2, "hybrid_opt.design.moore_penrose": 1,
                 "hybrid_opt.continuous.period_map": 1,
                 "hybrid_opt.numerics.expm": 1, "symbolic.numeric": 2, "hybrid_opt.models.loop": 2,
                 "hybrid_opt.digital.lifted": 2}


def _modules() -> list[str]:
    out = []
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out.append(".".join(parts))
    return out


MODULES = _modules()
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _examples(name: str) -> list[doctest.DocTest]:
    module = importlib.import_module(name)
    tests = doctest.DocTestFinder(exclude_empty=True).find(module, name)
    return [t for t in tests if t.examples
            and (getattr(t, "filename", None) is None
                 or Path(t.filename).resolve() == Path(module.__file__).resolve())]


@pytest.mark.parametrize("name", sorted(WITH_EXAMPLES))
def test_docstring_examples_run(name: str, monkeypatch) -> None:
    monkeypatch.setenv("HYBRID_OPT_NO_COMPILE", "1")
    tests = _examples(name)
    count = sum(len(t.examples) for t in tests)
    assert count >= WITH_EXAMPLES[name], f"{name}: {count} examples"
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    for t in tests:
        runner.run(t)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} examples failed"


def test_every_module_with_examples_is_listed() -> None:
    """A module that gains an Examples section is run above (grep, no imports)."""
    have = set()
    for m in MODULES:
        path = ROOT / (m.replace(".", "/") + ".py")
        if not path.is_file():
            path = ROOT / m.replace(".", "/") / "__init__.py"
        if ">>> " in path.read_text():
            have.add(m)
    assert have <= set(WITH_EXAMPLES), sorted(have - set(WITH_EXAMPLES))


def test_a_wrong_example_fails() -> None:
    """The runner does report a wrong expected output (the doctests can fail)."""
    parser = doctest.DocTestParser()
    test = parser.get_doctest(">>> 1 + 1\n3\n", {}, "wrong", None, 0)
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    with open(os.devnull, "w") as sink:
        runner.run(test, out=sink.write)
    assert runner.summarize(verbose=False).failed == 1


def _sphinx_dir(tmp_path: Path, config) -> Path:
    """Where the site is built: a fresh folder with ``HYBRID_OPT_TEST_CACHE=session``, else
    one kept between sessions, ``.pytest_cache/sphinx/<key>`` (module doc of
    :func:`test_sphinx_builds_without_warnings`); folders of other keys are removed."""
    if os.environ.get("HYBRID_OPT_TEST_CACHE", "stable") == "session":
        return tmp_path
    import hashlib

    import sphinx

    h = hashlib.sha256()
    for part in (sys.version, sphinx.__version__, *MODULES,
                 *sorted(p.name for p in (ROOT / "notebooks").glob("*.py"))):
        h.update(part.encode() + b"\0")
    h.update((ROOT / "README.md").read_bytes())  # included by docs/guide.md
    for f in sorted((ROOT / "docs").rglob("*")):
        if f.is_file() and not {"_build", "api"} & set(f.relative_to(ROOT / "docs").parts):
            h.update(str(f.relative_to(ROOT)).encode() + b"\0" + f.read_bytes() + b"\0")
    base = Path(config.rootpath) / ".pytest_cache" / "sphinx"
    key = h.hexdigest()[:24]
    if base.is_dir():
        for old in base.iterdir():
            if old.name != key:
                shutil.rmtree(old, ignore_errors=True)
    return base / key


@pytest.mark.slow
def test_sphinx_builds_without_warnings(tmp_path: Path, pytestconfig) -> None:
    """The site from a copy of ``docs/`` (so the build leaves nothing in the tree).

    Cost (issue 14): the build folder (sources, doctrees, HTML) is kept between sessions
    in ``.pytest_cache/sphinx/<key>``, the key a digest of the Python and Sphinx versions,
    every file of ``docs/`` (``conf.py`` included), the module list and the notebook
    names, so that Sphinx rebuilds incrementally: the pages whose source, notebook or
    documented module (autodoc records the module file) changed are read again, the
    autosummary stubs regenerated every time (about 7 instead of 30 CPU-s). A failed build
    removes the folder, so the next run is a full build that reports every warning again.
    What an incremental build cannot see is a new warning in an unchanged page caused by
    another page (an ambiguous cross-reference); ``HYBRID_OPT_TEST_CACHE=session`` builds
    from scratch in a fresh folder.
    """
    pytest.importorskip("sphinx")
    work = _sphinx_dir(tmp_path, pytestconfig)
    src = work / "docs"
    shutil.copytree(ROOT / "docs", src, symlinks=True, dirs_exist_ok=True,
                    ignore=shutil.ignore_patterns("_build", "api", "notebooks"))
    if not (src / "notebooks").is_symlink():
        (src / "notebooks").symlink_to(ROOT / "notebooks", target_is_directory=True)
    if not (work / "README.md").is_symlink():  # docs/guide.md includes ../README.md
        (work / "README.md").symlink_to(ROOT / "README.md")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "HYBRID_OPT_NO_COMPILE": "1"}
    done = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
         "-d", str(work / "doctrees"), str(src), str(work / "html")],
        capture_output=True, text=True, env=env, cwd=work, timeout=900)
    if done.returncode != 0 and work != tmp_path:
        shutil.rmtree(work, ignore_errors=True)  # the next run builds from scratch
    assert done.returncode == 0, done.stderr[-4000:]
    html = work / "html"
    pages = {p.stem for p in (html / "api").glob("*.html")}
    for module in ("hybrid_opt.models.interop", "hybrid_opt.report.notebook",
                   "hybrid_opt.analysis.stability", "hybrid_opt.design.moore_penrose",
                   "symbolic.engine", "symbolic.numeric"):
        assert module in pages, sorted(pages)
    assert len(pages) >= len(MODULES) - 5, (len(pages), len(MODULES))
    # the modules behind names the package re-exports (issue 21): their own pages
    for module, names in (("hybrid_opt.models.loop", ("Loop", "as_loop", "model_id_of")),
                          ("hybrid_opt.analysis.margins", ("Margins", "margins"))):
        page = (html / "api" / f"{module}.html").read_text()
        for name in names:
            assert f'id="{module}.{name}"' in page, (module, name)
    guide = (html / "guide.html").read_text()  # the README: CLI guide and JSON schemas
    assert "JSON schemas" in guide and "hybrid-opt reproduce" in guide
    for nb in ("ch2_rigid_1dof", "ch3_preliminary", "ch4_ndof", "ch5_flexible", "ch6_lwr"):
        assert "show_" in (html / "notebooks" / f"{nb}.html").read_text(), nb
