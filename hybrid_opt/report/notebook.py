"""Display helpers of the chapter notebooks (``notebooks/chN_*.py``).

Each chapter notebook shows a model's declaration, its derived matrices, the errata
ledger rows of the chapter, each mode's stability and the chapter's figures; the cells
that do so call the functions here, so that the code is linted and tested once instead
of being pasted into every notebook.

The functions that build text (:func:`markdown_table`, :func:`code_span`,
:func:`plain_text`, :func:`ledger_summary`, :func:`stability_rows`) are pure; the
``show_*`` functions, :func:`md_table` and :func:`stability_table` display their result
with IPython (imported when first used, so this module imports without it).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import sympy as sp

from hybrid_opt.report.ledger import cached_ledger
from symbolic.errata import LedgerRow, counts
from symbolic.model import DerivedModel, ModelSpec
from symbolic.models import get_derived, get_spec
from symbolic.numeric import mode_stability

__all__ = ["FIGURES_ENV", "check_ledger", "code_span", "draws_other_figures", "figure_dir",
           "ledger_summary", "markdown_table",
           "md_table", "plain_text", "show_chapter_figures", "show_declaration",
           "show_declarations", "show_derived", "show_figure", "show_ledger", "show_matrices",
           "show_params", "show_plot", "stability_rows", "stability_table"]


def _display(*objs: Any) -> None:
    from IPython.display import display

    display(*objs)


def _markdown(text: str) -> Any:
    from IPython.display import Markdown

    return Markdown(text)


def _text(*parts: object) -> None:
    """Display ``parts`` as one line of plain text (what ``print`` would show)."""
    from IPython.display import Pretty

    _display(Pretty(" ".join(str(p) for p in parts)))


# ------------------------------------------------------------------ Markdown text
def code_span(s: object) -> str:
    """``s`` as a Markdown code span.

    Examples
    --------
    >>> code_span("k_e")
    '`k_e`'
    """
    return f"`{s}`"


def plain_text(s: object) -> str:
    """``s`` as Markdown text, with the emphasis characters ``*`` and ``_`` escaped.

    Examples
    --------
    >>> print(plain_text("K_theta * x"))
    K\\_theta \\* x
    """
    return str(s).replace("*", "\\*").replace("_", "\\_")


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A Markdown table of ``rows`` under ``header`` (``|`` escaped, newlines as spaces).

    Parameters
    ----------
    header : sequence of str
        Column names.
    rows : iterable of sequences
        The cells (any objects, shown with ``str``).

    Examples
    --------
    >>> print(markdown_table(["n", "stable"], [(0.5, True), ("a|b", False)]))
    | n | stable |
    | --- | --- |
    | 0.5 | True |
    | a\\|b | False |
    """
    def cell(v: object) -> str:
        return str(v).replace("|", "\\|").replace("\n", " ")

    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def md_table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> None:
    """Display :func:`markdown_table` (the notebooks have no pandas).

    Parameters
    ----------
    header : sequence of str
        Column names.
    rows : iterable of sequences
        The cells.
    """
    _display(_markdown(markdown_table(header, rows)))


# ------------------------------------------------------------------ declarations, matrices
def show_params(spec: Any) -> None:
    """The parameters of a :class:`~symbolic.model.ModelSpec`: name, symbol, unit, rule,
    description and default (``derived`` where the default follows from a rule)."""
    md_table(["name", "symbol", "unit", "rule", "description", "default"],
             [(code_span(p.name), f"${sp.latex(p.symbol)}$", p.unit, p.rule,
               plain_text(p.description), "derived" if p.default is None else p.default)
              for p in spec.params])


def show_declaration(spec: Any) -> None:
    """Plant, laws, reference ODE, environment, states and reset of a ModelSpec."""
    _display(_markdown("**Equations of motion** (`expr = 0`)"))
    for eq in spec.eom:
        _display(sp.Eq(eq, 0))
    for law in (spec.impedance, spec.admittance):
        _display(_markdown(f"**{law.name} law**"))
        for u, expr in zip(spec.control, law.expr, strict=True):
            _display(sp.Eq(u, expr))
    _display(_markdown("**reference: admittance ODE**"))
    for c, acc in zip(spec.reference.coords, spec.reference.accel, strict=True):
        _display(sp.Eq(c.acc, acc))
    for k, v in spec.aux.items():
        _display(sp.Eq(k, v))
    env = spec.environment
    if env is None:
        _display(_markdown("**environment:** `F_ext` is a measured input"))
    else:
        _display(_markdown("**environment**"))
        for f, v in zip(spec.f_ext, env if isinstance(env, list) else [env], strict=True):
            _display(sp.Eq(f, v))
    for mode, states in (("impedance", spec.states_i), ("admittance", spec.states_a)):
        _display(_markdown(f"**{mode} states**"))
        _display(sp.Eq(sp.Matrix([s for s, _ in states]), sp.Matrix([d for _, d in states]),
                       evaluate=False))
    _text("reset continuity:", spec.reset.conditions, "  free reset input:", spec.reset.free)


def show_matrices(derived: Any, simplify: bool = True,
                  subs: Mapping[sp.Basic, object] | None = None) -> None:
    """Every derived matrix of a :class:`~symbolic.engine.Derived`, by name.

    Parameters
    ----------
    derived
        The derivation (``symbolic.models.get_derived``).
    simplify
        Show ``sympy.simplify`` of each matrix.
    subs
        Substitutions made before simplifying (e.g. an equilibrium ``q_0 = 0``).
    """
    _text(f"{derived.id}: states {derived.states}; exact (not a linearisation): "
          f"{derived.exact}")
    for name, mat in derived.matrices.items():
        _display(_markdown(f"**{name}**"))
        if subs:
            mat = mat.subs(subs)
        _display(sp.simplify(mat) if simplify else mat)


def _heading(model: str, several: bool) -> None:
    if several:
        _display(_markdown(f"### {code_span(model)}"))


def show_declarations(models: Sequence[str]) -> dict[str, ModelSpec]:
    """A chapter's declarations: the parameters of the first of ``models``
    (:func:`show_params`), then each model's :func:`show_declaration`, under a heading
    ``### `model``` when there are several.

    Returns
    -------
    dict
        The :class:`~symbolic.model.ModelSpec` of each model by id
        (``symbolic.models.get_spec``).
    """
    specs = {model: get_spec(model) for model in models}
    show_params(next(iter(specs.values())))
    for model, spec in specs.items():
        _heading(model, len(specs) > 1)
        show_declaration(spec)
    return specs


def show_derived(models: Sequence[str], subs: Mapping[str, object] | None = None
                 ) -> dict[str, DerivedModel]:
    """Each model's derived matrices (:func:`show_matrices`, simplified), under a heading
    ``### `model``` when there are several.

    Parameters
    ----------
    models
        Model ids (``symbolic.models.get_derived``).
    subs
        Parameter values by *name* substituted before simplifying (e.g. the equilibrium
        ``{"q_0": 0}`` of a linearised model).

    Returns
    -------
    dict
        The derivation of each model by id (``symbolic.models.get_derived``).
    """
    derived = {model: get_derived(model) for model in models}
    for model, d in derived.items():
        _heading(model, len(derived) > 1)
        symbols = {p.name: p.symbol for p in d.spec.params}
        show_matrices(d, subs={symbols[k]: v for k, v in (subs or {}).items()})
    return derived


# ------------------------------------------------------------------ errata ledger
def ledger_summary(rows: Sequence[LedgerRow]) -> tuple[list[tuple], list[tuple]]:
    """The ledger as two tables: per printed equation, and the entries that differ.

    Returns
    -------
    per_equation, differ
        Rows ``(model, "(eq)", entries, agree, differ)`` in ledger order, and rows
        ``(model, "(eq)", entry, printed, derived, verdict, reason)`` of every entry whose
        verdict is not ``agrees`` (code spans and escaped text, for :func:`md_table`).

    Examples
    --------
    >>> from symbolic.errata import LedgerRow
    >>> rows = [LedgerRow("m", "2.18", "s11", "0", "0", "agrees", ""),
    ...         LedgerRow("m", "2.18", "s21", "a", "b", "thesis-typo", "sign")]
    >>> per_eq, differ = ledger_summary(rows)
    >>> per_eq
    [('m', '(2.18)', 2, 1, 1)]
    >>> differ[0][5:]
    ('thesis-typo', 'sign')
    """
    per_eq: dict[tuple[str, str], list[str]] = {}
    for r in rows:
        per_eq.setdefault((r.model, r.equation), []).append(r.verdict)
    per_equation = [(m, f"({eq})", len(v), v.count("agrees"), len(v) - v.count("agrees"))
                    for (m, eq), v in per_eq.items()]
    differ = [(r.model, f"({r.equation})", code_span(r.entry), code_span(r.printed),
               code_span(r.derived), r.verdict, plain_text(r.reason))
              for r in rows if r.verdict != "agrees"]
    return per_equation, differ


def show_ledger(models: Iterable[str]) -> list[LedgerRow]:
    """Summary per printed equation, then every row where printed and derived differ.

    Returns the ledger rows of ``models`` (``symbolic.errata.ledger``), through the disk
    cache of :func:`hybrid_opt.report.ledger.cached_ledger` (the same rows, keyed on every source
    file of ``symbolic`` and the SymPy version: a chapter's ledger is derived once).
    """
    rows = tuple(cached_ledger(tuple(models)))
    per_equation, differ = ledger_summary(rows)
    md_table(["model", "equation", "entries", "agree", "differ"], per_equation)
    _display(_markdown(f"**{len(differ)} entries where printed and derived differ**"))
    md_table(["model", "eq.", "entry", "printed", "derived", "verdict", "reason"], differ)
    return rows


def check_ledger(models: Iterable[str], rows: Sequence[LedgerRow]) -> dict[str, int]:
    """Show the verdict counts per model and over all ``rows``; return the total.

    The notebooks assert that ``"unexplained"`` is not a key of the result: every entry
    where printed and derived differ must carry a reason.

    Parameters
    ----------
    models : iterable of str
        The chapter's model ids (one count line each).
    rows : sequence of LedgerRow
        The ledger rows (:func:`symbolic.errata.ledger`).
    """
    for model in models:
        _text(f"{model:24s}", counts([r for r in rows if r.model == model]))
    total = counts(rows)
    _text(f"{'all':24s}", total)
    return total


# ------------------------------------------------------------------ stability of each mode
def stability_rows(cases: Iterable[tuple[str, Mapping[str, Any]]]) -> list[tuple]:
    """One row per mode: ``(label, mode, Hurwitz, max Re(eig), slowest eigenvalue)``.

    ``cases`` are ``(label, matrices)`` pairs, the matrices of ``numeric_model``; each
    mode's verdict is ``symbolic.numeric.mode_stability``.

    Examples
    --------
    >>> import numpy as np
    >>> stability_rows([("demo", {"A_i": np.diag([-1.0, -2.0]), "A_a": np.eye(1)})])
    [('demo', 'impedance', True, '-1', '-1 +0j'), ('demo', 'admittance', False, '1', '1 +0j')]
    """
    out = []
    for label, mats in cases:
        for mode, s in mode_stability(mats).items():
            re, im = s["slowest_eigenvalue"]
            out.append((label, mode, s["stable"], f"{s['max_real_part']:.4g}",
                        f"{re:.4g} {im:+.4g}j"))
    return out


def stability_table(cases: Iterable[tuple[str, Mapping[str, Any]]]) -> None:
    """Display :func:`stability_rows` as a table."""
    md_table(["case", "mode", "Hurwitz", "max Re(eig)", "slowest eigenvalue"],
             stability_rows(cases))


# ------------------------------------------------------------------ figures
def figure_dir() -> str:
    """Prepare a notebook for figures: the CasADi VM and a temporary folder for PNGs.

    The figures simulate through CasADi; ``HYBRID_OPT_NO_COMPILE=1`` uses its virtual
    machine (no C compiler needed, no compile time in a notebook). A kernel started with
    ``HYBRID_OPT_NO_COMPILE`` already set keeps that choice (``0``: the compiled
    simulators of the cache, as the notebook tests do when it holds them). Where this
    function makes the choice itself, the :class:`~hybrid_opt.runtime.codegen.NoCompilerWarning`
    that names the variable is silenced: the reader never set it, the VM is what was
    asked for. The PNGs go to a new temporary folder, so running a notebook leaves no
    files in the repository. Returns that folder.
    """
    if "HYBRID_OPT_NO_COMPILE" not in os.environ:
        import warnings

        from hybrid_opt.runtime.codegen import NoCompilerWarning

        os.environ["HYBRID_OPT_NO_COMPILE"] = "1"
        warnings.filterwarnings("ignore", message="compilation disabled by HYBRID_OPT_NO_COMPILE",
                                category=NoCompilerWarning)
    return tempfile.mkdtemp()


def show_plot(fig: Any, fig_dir: str, name: str) -> str:
    """Write the Matplotlib figure ``fig`` as ``fig_dir/name`` (PNG) and show it.

    The package's figures are built without pyplot (:func:`hybrid_opt.figures.subplots`),
    so a notebook shows such a figure as its ``<Figure ...>`` text; this shows the image.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (closed afterwards by :func:`hybrid_opt.figures.save_figure`).
    fig_dir : str
        Folder of :func:`figure_dir`.
    name : str
        File name, e.g. ``"scenarios.png"``.

    Returns
    -------
    str
        The PNG's path.
    """
    from IPython.display import Image

    from hybrid_opt.figures import save_figure

    png = os.path.join(fig_dir, name)
    save_figure(fig, png)
    _display(Image(png))
    return png


def show_figure(number: str, fig_dir: str, *, fast: bool = True) -> dict:
    """Reproduce Figure ``number`` (e.g. ``"2.3"``) into ``fig_dir``, show it and its caption.

    The same function as ``hybrid-opt reproduce --figure NUMBER`` (``fast``: the coarse
    grids of ``--fast``). Returns the figure function's result (``"caption"``, ...).

    Parameters
    ----------
    number : str
        A figure id of the registries (``hybrid-opt reproduce`` ids).
    fig_dir : str
        Folder of the PNG (:func:`figure_dir`).
    fast : bool
        The coarse grids of ``--fast``.
    """
    from IPython.display import Image

    from hybrid_opt.report.build import ReproduceError, registries

    reg = registries()
    if number not in reg.figures:
        why = reg.unavailable.get(number, "valid ids: " + ", ".join(reg.figures))
        raise ReproduceError(f"figure {number} cannot be shown ({why})")
    png = os.path.join(fig_dir, f"fig-{number}.png")
    r = reg.figures[number](png, fast=fast)
    _display(Image(png))
    _text(r["caption"])
    return r


#: environment variable of the notebook tests (``tests/test_notebooks.py``): ``listed``
#: makes :func:`show_chapter_figures` list the chapter's other figures without drawing them
FIGURES_ENV = "HYBRID_OPT_NOTEBOOK_FIGURES"


def draws_other_figures() -> bool:
    """Whether :func:`show_chapter_figures` draws the figures (default) or only lists them.

    ``HYBRID_OPT_NOTEBOOK_FIGURES=listed`` (set by the notebook tests only, to keep the
    suite fast) lists them: each id is still looked up in the registry and its
    availability shown, but none is computed; the figure tests
    (``tests/test_simulation_figures.py``, ``test_stability_figures.py``,
    ``test_lwr_figures.py``, ``test_digital_figures.py``) draw every one of them. Any other
    value, or none, draws them all, as a person running the notebook gets them.
    """
    mode = os.environ.get(FIGURES_ENV, "") or "all"
    if mode not in ("all", "listed"):
        raise ValueError(f"{FIGURES_ENV} must be 'all' or 'listed', got {mode!r}")
    return mode == "all"


def show_chapter_figures(chapter: str, shown: str, fig_dir: str, *,
                         fast: bool = True) -> list[str]:
    """Every figure of ``chapter`` the toolkit covers except ``shown``, each with its caption.

    Figures registered as unavailable print the reason. Returns the figure ids. With
    ``HYBRID_OPT_NOTEBOOK_FIGURES=listed`` (the notebook tests, :func:`draws_other_figures`)
    the available figures are listed, not drawn.

    Parameters
    ----------
    chapter : str
        Chapter number (``"2"``).
    shown : str
        The figure the notebook already showed (skipped).
    fig_dir : str
        Folder of the PNGs (:func:`figure_dir`).
    fast : bool
        The coarse grids of ``--fast``.
    """
    from IPython.display import Image

    from hybrid_opt.report.build import registries

    reg = registries()
    others = [k for k in reg.ids if k.split(".")[0] == chapter and k != shown]
    draw = draws_other_figures()
    for k in others:
        if k in reg.unavailable:
            _text(f"Figure {k}: {reg.unavailable[k]}")
            continue
        if not draw:
            if not callable(reg.figures[k]):
                raise TypeError(f"figure {k} is registered without a function")
            _text(f"Figure {k}: listed, not drawn ({FIGURES_ENV}=listed)")
            continue
        png = os.path.join(fig_dir, f"fig-{k}.png")
        r = reg.figures[k](png, fast=fast)
        _display(Image(png))
        _text(f"Figure {k}. {r['caption']}")
    return others
