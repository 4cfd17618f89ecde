"""Sphinx configuration of the hybrid-opt documentation (``sphinx-build -W docs docs/_build``)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("HYBRID_OPT_NO_COMPILE", "1")  # importing never compiles C

project = "hybrid-opt"
author = "hybrid-opt contributors"
copyright = "hybrid-opt contributors"  # noqa: A001 (the Sphinx option's name)
release = "0.1.0"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "myst_nb",
]

# the chapter notebooks are jupytext percent sources (notebooks/chN_*.py, linked as
# docs/notebooks); they are shown, not executed, in the doc build (the tests execute them)
nb_custom_formats = {".py": ["jupytext.reads", {"fmt": "py:percent"}]}
nb_execution_mode = "off"
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".py": "myst-nb"}
exclude_patterns = ["_build", "conf.py", "**/__pycache__", "**/.ipynb_checkpoints"]
myst_enable_extensions = ["dollarmath", "amsmath"]
# README.md is included as the user guide (docs/guide.md): its "#section" links resolve
myst_heading_anchors = 3
suppress_warnings = ["mystnb.unknown_mime_type"]

autosummary_generate = True
autosummary_imported_members = False
# a package documents its submodules; the names it re-exports are documented where defined
autodoc_default_options = {"members": True, "show-inheritance": True, "ignore-module-all": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_mock_imports: list[str] = []
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_rtype = False

html_theme = "alabaster"
html_title = "hybrid-opt"
templates_path = ["_templates"]
