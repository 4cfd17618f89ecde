"""The package's architecture, read from the code with ``ast`` (nothing is imported).

* no import cycle between modules (function-level and type-checking imports included);
* packages point one way, in the order of the data flow (:data:`PACKAGE_ORDER`):
  ``symbolic`` -> ``runtime`` -> ``numerics`` -> ``models`` -> ``continuous`` -> ``digital``
  -> ``analysis`` -> ``simulate`` -> ``design`` -> ``adaptive`` -> ``export`` -> ``validate``
  -> the facade ``hybrid_opt/__init__`` -> ``figures`` -> ``report`` -> ``cli``;
* no loose module at the top of ``hybrid_opt/`` (every module is in a stage package);
* ``runtime`` and ``numerics`` import no model code (nothing of ``symbolic`` but its
  error base class);
* no name with a leading underscore is imported from another module;
* ``argparse``, ``print`` and ``sys.exit`` only in the CLI (``hybrid_opt/cli/``);
* no ``matplotlib.use`` anywhere in the package.

Each check is shown to fail on a small planted violation (the ``*_detects_*`` tests).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("symbolic", "hybrid_opt")

#: issue 14 is done in two halves (branches i14a: CLI, i14c: core); the checks on the
#: whole package hold once both are merged (the integrator removes this mark)
MERGED = pytest.mark.xfail(reason="issue 14: holds once the CLI half (i14a) and the core "
                                  "half (i14c) are both merged", strict=False)


# ----------------------------------------------------------------------------- reading
def modules(root: Path = ROOT, packages=PACKAGES) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` file of ``packages`` under ``root``."""
    out = {}
    for pkg in packages:
        for f in sorted((root / pkg).rglob("*.py")):
            parts = list(f.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


def _resolve(mod: str, is_pkg: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _owner(name: str, mods: dict[str, Path]) -> str | None:
    while name and name not in mods:
        name = name.rpartition(".")[0]
    return name or None


def imports(mods: dict[str, Path]):
    """``(edges, private)``: module -> imported project modules (with line numbers), and
    every ``from X import _name`` of another module's private name."""
    edges: dict[str, dict[str, int]] = {m: {} for m in mods}
    private = []
    for m, f in mods.items():
        tree = ast.parse(f.read_text(), str(f))
        is_pkg = f.name == "__init__.py"
        for node in ast.walk(tree):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(m, is_pkg, node)
                for a in node.names:
                    sub = f"{base}.{a.name}"
                    if sub in mods:
                        targets.append(sub)
                        continue
                    targets.append(base)
                    if (a.name.startswith("_") and not a.name.startswith("__")
                            and base in mods and base != m):
                        private.append(f"{f.relative_to(ROOT)}:{node.lineno}: {m} imports "
                                       f"{base}.{a.name}")
            for t in targets:
                t = _owner(t, mods)
                # a module's own package (its __init__) is not an edge of the module
                if t and t != m and not m.startswith(t + "."):
                    edges[m].setdefault(t, node.lineno)
    return edges, private


def cycles(edges: dict[str, dict[str, int]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


# ----------------------------------------------------------------------------- layers
#: the packages of hybrid_opt in the order of the data flow (README "Where things live"):
#: a package imports only packages before it (and ``symbolic``); the API facade
#: ``hybrid_opt/__init__`` sits between ``export`` and ``figures`` (it re-exports the API and
#: never imports presentation)
PACKAGE_ORDER = ("runtime", "numerics", "models", "continuous", "digital", "analysis",
                 "simulate", "design", "adaptive", "export", "validate", "facade", "figures",
                 "report", "cli")
FACADE = "hybrid_opt"
LAYER_NAMES = {0: "symbolic", **{i + 1: name for i, name in enumerate(PACKAGE_ORDER)}}
#: packages that hold no model knowledge: they import nothing of ``symbolic`` but its
#: error base class, and nothing of ``hybrid_opt`` outside themselves
MODEL_FREE = ("runtime", "numerics")


def layer(mod: str) -> int:
    """Layer number of ``mod`` (higher may import lower, never the reverse)."""
    if mod == FACADE:
        return PACKAGE_ORDER.index("facade") + 1
    parts = mod.split(".")
    if parts[0] == "symbolic":
        return 0
    if len(parts) < 2 or parts[1] not in PACKAGE_ORDER:
        raise ValueError(f"{mod} is in no package of PACKAGE_ORDER (a loose module?)")
    return PACKAGE_ORDER.index(parts[1]) + 1


def loose(mods: dict[str, Path]) -> list[str]:
    """Modules of ``hybrid_opt`` outside every package of :data:`PACKAGE_ORDER`."""
    return sorted(m for m in mods if m != FACADE and m.startswith(FACADE + ".")
                  and m.split(".")[1] not in PACKAGE_ORDER)


def model_code(edges: dict[str, dict[str, int]], mods: dict[str, Path]) -> list[str]:
    """Imports of model code from the model-free packages (:data:`MODEL_FREE`)."""
    out = []
    for m, targets in sorted(edges.items()):
        parts = m.split(".")
        if parts[0] != FACADE or len(parts) < 2 or parts[1] not in MODEL_FREE:
            continue
        for t, line in sorted(targets.items()):
            tp = t.split(".")
            own = tp[0] == FACADE and len(tp) > 1 and tp[1] in MODEL_FREE
            if not own and t != "symbolic.errors":
                out.append(f"{mods[m].relative_to(ROOT)}:{line}: {m} imports {t}")
    return out


def upward(edges: dict[str, dict[str, int]], mods: dict[str, Path]) -> list[str]:
    out = []
    for m, targets in sorted(edges.items()):
        for t, line in sorted(targets.items()):
            if layer(t) > layer(m):
                out.append(f"{mods[m].relative_to(ROOT)}:{line}: {m} ({LAYER_NAMES[layer(m)]})"
                           f" imports {t} ({LAYER_NAMES[layer(t)]})")
    return out


# ----------------------------------------------------------------------------- UI calls
def _is_cli(mod: str) -> bool:
    return mod == "hybrid_opt.cli" or mod.startswith("hybrid_opt.cli.")


def ui_calls(mods: dict[str, Path]) -> tuple[list[str], list[str]]:
    """``(argparse/print/sys.exit outside the CLI, matplotlib.use anywhere)``."""
    ui, mpl = [], []
    for m, f in mods.items():
        tree = ast.parse(f.read_text(), str(f))
        where = f.relative_to(ROOT)
        for node in ast.walk(tree):
            if isinstance(node, ast.Import | ast.ImportFrom):
                names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                         else [node.module or ""])
                if any(n == "argparse" or n.startswith("argparse.") for n in names) \
                        and not _is_cli(m):
                    ui.append(f"{where}:{node.lineno}: imports argparse")
                if isinstance(node, ast.ImportFrom) and node.module == "matplotlib" \
                        and any(a.name == "use" for a in node.names):
                    mpl.append(f"{where}:{node.lineno}: imports matplotlib.use")
            if not isinstance(node, ast.Call):
                continue
            fn = node.func
            if isinstance(fn, ast.Name) and fn.id == "print" and not _is_cli(m):
                ui.append(f"{where}:{node.lineno}: print()")
            if isinstance(fn, ast.Attribute) and isinstance(fn.value, ast.Name):
                if fn.value.id == "sys" and fn.attr == "exit" and not _is_cli(m):
                    ui.append(f"{where}:{node.lineno}: sys.exit()")
                if fn.value.id in ("matplotlib", "mpl") and fn.attr == "use":
                    mpl.append(f"{where}:{node.lineno}: matplotlib.use()")
    return ui, mpl


# ----------------------------------------------------------------------------- tests
@pytest.fixture(scope="module")
def graph():
    mods = modules()
    edges, private = imports(mods)
    return mods, edges, private



def test_no_import_cycles(graph):
    _, edges, _ = graph
    found = cycles(edges)
    assert not found, "import cycles:\n" + "\n".join(" -> ".join(c) for c in found)



def test_layers_point_one_way(graph):
    mods, edges, _ = graph
    bad = upward(edges, mods)
    assert not bad, "upward imports:\n" + "\n".join(bad)



def test_no_loose_modules(graph):
    mods, _, _ = graph
    assert not loose(mods), "modules outside the stage packages: " + ", ".join(loose(mods))


def test_runtime_and_numerics_hold_no_model_code(graph):
    mods, edges, _ = graph
    bad = model_code(edges, mods)
    assert not bad, "model code in runtime/numerics:\n" + "\n".join(bad)


def test_no_private_names_across_modules(graph):
    _, _, private = graph
    assert not private, "private names imported across modules:\n" + "\n".join(private)



def test_argparse_print_exit_only_in_cli():
    ui, _ = ui_calls(modules())
    assert not ui, "UI code outside hybrid_opt/cli/:\n" + "\n".join(ui)



def test_no_matplotlib_use_in_the_package():
    _, mpl = ui_calls(modules())
    assert not mpl, "matplotlib.use in the package:\n" + "\n".join(mpl)


def _plant(tmp_path: Path, files: dict[str, str]) -> dict[str, Path]:
    for rel, text in files.items():
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return modules(tmp_path, ("hybrid_opt",))


def test_checks_detect_planted_violations(tmp_path, monkeypatch):
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    mods = _plant(tmp_path, {
        "hybrid_opt/__init__.py": "",
        "hybrid_opt/analysis/stability.py": "def f():\n    from hybrid_opt.design.gamma import g\n",
        "hybrid_opt/design/__init__.py": "",
        "hybrid_opt/design/gamma.py": ("import argparse\nfrom hybrid_opt.analysis.stability import "
                                       "_context\nimport matplotlib\nmatplotlib.use('Agg')\n"
                                       "def g():\n    print(1)\n"),
        "hybrid_opt/cli/__init__.py": "import argparse\nimport sys\nsys.exit(print(1))\n",
    })
    edges, private = imports(mods)
    assert cycles(edges) == [["hybrid_opt.analysis.stability", "hybrid_opt.design.gamma"]]
    assert [u.split(": ", 1)[1] for u in upward(edges, mods)] == [
        "hybrid_opt.analysis.stability (analysis) imports hybrid_opt.design.gamma (design)"]
    assert private == ["hybrid_opt/design/gamma.py:2: hybrid_opt.design.gamma imports "
                       "hybrid_opt.analysis.stability._context"]
    ui, mpl = ui_calls(mods)
    assert sorted(ui) == ["hybrid_opt/design/gamma.py:1: imports argparse",
                          "hybrid_opt/design/gamma.py:6: print()"]
    assert mpl == ["hybrid_opt/design/gamma.py:4: matplotlib.use()"]


def test_layer_of_modules():
    assert [layer(m) for m in ("symbolic.engine", "hybrid_opt.runtime.cache",
                               "hybrid_opt.models.loop", "hybrid_opt.analysis.stability",
                               "hybrid_opt.simulate.run", "hybrid_opt.design.robust.range",
                               "hybrid_opt.adaptive.schedule", "hybrid_opt.export.reset_c",
                               "hybrid_opt", "hybrid_opt.figures.maps",
                               "hybrid_opt.report.build", "hybrid_opt.cli.design.kpa")] \
        == [0, 1, 3, 6, 7, 8, 9, 10, 12, 13, 14, 15]
    with pytest.raises(ValueError, match="loose"):
        layer("hybrid_opt.stability")


def test_loose_and_model_code_checks_detect_planted_violations(tmp_path, monkeypatch):
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    mods = _plant(tmp_path, {
        "hybrid_opt/__init__.py": "",
        "hybrid_opt/stray.py": "",
        "hybrid_opt/runtime/__init__.py": "",
        "hybrid_opt/runtime/cache.py": ("from symbolic.errors import HybridOptError\n"
                                        "from hybrid_opt.models.loop import Loop\n"),
        "hybrid_opt/models/__init__.py": "",
        "hybrid_opt/models/loop.py": "",
    })
    edges, _ = imports(mods)
    assert loose(mods) == ["hybrid_opt.stray"]
    assert model_code(edges, mods) == ["hybrid_opt/runtime/cache.py:2: hybrid_opt.runtime.cache "
                                       "imports hybrid_opt.models.loop"]
