"""Every public function and class of ``hybrid_opt`` and ``symbolic`` has a docstring, and
every public function of two or more parameters a numpydoc ``Parameters`` section naming
each of them (issue 21). Read from the source (``ast``): nothing is imported.

Public: a module-level function or class in the module's ``__all__`` (every name not
starting with ``_`` where there is none), and the methods and properties of a public class
not starting with ``_``, in modules whose own name does not start with ``_``. ``self`` and
``cls`` are not parameters; ``*args`` and ``**kwargs`` are. A section names a parameter if
the name appears in it as a word (``model, delta, n : float`` names three).

:data:`PARAMETERS_TODO` lists the modules whose multi-parameter functions are not all
documented yet, with how many lack the section: the test fails on any other module with
a gap, on a listed module with more gaps than listed, and on a listed module with fewer
(lower its count, or remove it when it reaches 0), so the list only shrinks.
"""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("hybrid_opt", "symbolic")

_SECTION = re.compile(r"^[ \t]*Parameters[ \t]*\n[ \t]*-{3,}[ \t]*$", re.M)
_NEXT = re.compile(r"^[ \t]*(Returns|Yields|Receives|Raises|Warns|Other Parameters|Attributes|"
                   r"See Also|Notes|References|Examples)[ \t]*\n[ \t]*-{3,}[ \t]*$", re.M)

#: module -> number of its public multi-parameter functions still without a complete
#: Parameters section (module doc); only ever lowered
PARAMETERS_TODO: dict[str, int] = {
}


def parameters_text(doc: str) -> str | None:
    """The body of the docstring's ``Parameters`` section, None if it has none."""
    m = _SECTION.search(doc)
    if m is None:
        return None
    rest = doc[m.end():]
    nxt = _NEXT.search(rest)
    return rest[:nxt.start()] if nxt else rest


def _arguments(node: ast.FunctionDef | ast.AsyncFunctionDef) -> list[str]:
    a = node.args
    names = [x.arg for x in [*a.posonlyargs, *a.args, *a.kwonlyargs]]
    if names and names[0] in ("self", "cls"):
        names = names[1:]
    names += [x.arg for x in (a.vararg, a.kwarg) if x is not None]
    return names


def gaps(source: str, module: str) -> list[tuple[str, str]]:
    """``(qualified name, problem)`` for every public function or class of ``source``
    without a docstring, and every public multi-parameter function whose docstring has no
    ``Parameters`` section or one that does not name all its parameters."""
    tree = ast.parse(source)
    exported = None
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "__all__"
                                                for t in node.targets):
            try:
                exported = set(ast.literal_eval(node.value))
            except ValueError:  # a computed __all__: every name without "_"
                pass

    def public(name: str) -> bool:
        return not name.startswith("_") and (exported is None or name in exported)

    out: list[tuple[str, str]] = []

    def function(node, qual: str) -> None:
        doc = ast.get_docstring(node)
        if not doc:
            out.append((qual, "no docstring"))
            return
        args = _arguments(node)
        if len(args) < 2:
            return
        text = parameters_text(doc)
        if text is None:
            out.append((qual, "no Parameters section"))
            return
        missing = [x for x in args if not re.search(rf"(?<!\w){re.escape(x)}(?!\w)", text)]
        if missing:
            out.append((qual, "Parameters section does not name " + ", ".join(missing)))

    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and public(node.name):
            function(node, f"{module}.{node.name}")
        elif isinstance(node, ast.ClassDef) and public(node.name):
            if not ast.get_docstring(node):
                out.append((f"{module}.{node.name}", "no docstring"))
            for sub in node.body:
                if (isinstance(sub, ast.FunctionDef | ast.AsyncFunctionDef)
                        and not sub.name.startswith("_")):
                    function(sub, f"{module}.{node.name}.{sub.name}")
    return out


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = f.relative_to(ROOT).with_suffix("").parts
            if any(p.startswith("_") and p != "__init__" for p in parts):
                continue  # a private module (cli/_args.py): not API
            out[".".join(p for p in parts if p != "__init__")] = f
    return out


MODULES = _modules()


@functools.cache
def _all_gaps() -> dict[str, list[tuple[str, str]]]:
    return {m: g for m, f in MODULES.items() if (g := gaps(f.read_text(), m))}


@pytest.mark.slow  # parses every module once (about 1-3 s), shared with the next test
def test_public_names_have_docstrings() -> None:
    missing = [q for g in _all_gaps().values() for q, why in g if why == "no docstring"]
    assert not missing, "no docstring: " + ", ".join(missing)


@pytest.mark.slow
def test_multi_parameter_functions_document_their_parameters() -> None:
    found = {m: [(q, why) for q, why in g if why != "no docstring"]
             for m, g in _all_gaps().items()}
    found = {m: g for m, g in found.items() if g}
    over = {m: g for m, g in found.items() if len(g) > PARAMETERS_TODO.get(m, 0)}
    assert not over, "\n".join(f"{q}: {why}" for g in over.values() for q, why in g)
    under = {m: (n, len(found.get(m, []))) for m, n in PARAMETERS_TODO.items()
             if len(found.get(m, [])) < n}
    assert not under, f"PARAMETERS_TODO lists more gaps than remain (listed, found): {under}"


def test_todo_names_real_modules() -> None:
    assert set(PARAMETERS_TODO) <= set(MODULES), sorted(set(PARAMETERS_TODO) - set(MODULES))


@pytest.mark.parametrize("source, problems", [
    ("def f(a, b):\n    pass\n", ["no docstring"]),
    ('def f(a, b):\n    """Doc."""\n', ["no Parameters section"]),
    ('def f(a, b):\n    """Doc.\n\n    Parameters\n    ----------\n    a : int\n        A.\n'
     '\n    Returns\n    -------\n    b : int\n    """\n',
     ["Parameters section does not name b"]),
    ('def f(a, *, b=1, **kw):\n    """Doc.\n\n    Parameters\n    ----------\n    a, b : int\n'
     '    **kw\n        Rest.\n    """\n', []),
    ('def f(a):\n    """One parameter: no section needed."""\n', []),
    ('def _f(a, b):\n    pass\n', []),
    ('__all__ = ["g"]\ndef f(a, b):\n    pass\ndef g():\n    """Doc."""\n', []),
    ('class C:\n    def m(self, x):\n        pass\n', ["no docstring", "no docstring"]),
    ('class C:\n    """Doc."""\n    def m(self, x, y):\n        """Doc."""\n',
     ["no Parameters section"]),
])
def test_the_check_finds_each_gap(source: str, problems: list[str]) -> None:
    """The checker fails where it should (and only there)."""
    assert [why for _, why in gaps(source, "m")] == problems
