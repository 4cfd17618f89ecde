"""hybrid_opt.report.notebook: the display helpers of the chapter notebooks, without a kernel
(IPython's ``display`` replaced by a list)."""

from __future__ import annotations

import IPython.display
import pytest
import sympy as sp

from hybrid_opt.report import notebook as nb
from hybrid_opt.report.build import ReproduceError
from symbolic.errata import LedgerRow
from symbolic.models import get_derived, get_spec


@pytest.fixture
def shown(monkeypatch):
    out: list = []
    monkeypatch.setattr(IPython.display, "display", lambda *objs: out.extend(objs))
    return out


def _texts(shown) -> list[str]:
    return [o.data for o in shown if isinstance(o, IPython.display.DisplayObject)]


def test_show_params_is_one_markdown_table(shown) -> None:
    spec = get_spec("rigid-1dof")
    nb.show_params(spec)
    assert len(shown) == 1 and isinstance(shown[0], IPython.display.Markdown)
    lines = shown[0].data.splitlines()
    assert lines[0] == "| name | symbol | unit | rule | description | default |"
    assert len(lines) == 2 + len(spec.params)
    assert any(line.startswith("| `K_d` |") and "derived" in line for line in lines)


def test_show_declaration_and_matrices(shown) -> None:
    spec = get_spec("rigid-1dof-pd")
    nb.show_declaration(spec)
    eqs = [o for o in shown if isinstance(o, sp.Eq)]
    assert len(eqs) >= len(spec.eom) + 2
    assert any("reset continuity:" in t for t in _texts(shown))
    shown.clear()
    d = get_derived("rigid-1dof")
    nb.show_matrices(d, simplify=False)
    assert [o for o in shown if isinstance(o, sp.MatrixBase)] == list(d.matrices.values())
    assert _texts(shown)[0].startswith("rigid-1dof: states")


def test_check_ledger_counts(shown) -> None:
    rows = [LedgerRow("a", "2.18", "s11", "0", "0", "agrees", ""),
            LedgerRow("a", "2.18", "s21", "x", "y", "thesis-typo", "sign"),
            LedgerRow("b", "3.36", "s11", "x", "z", "unexplained", "")]
    total = nb.check_ledger(("a", "b"), rows)
    assert total == {"agrees": 1, "thesis-typo": 1, "unexplained": 1}
    texts = _texts(shown)
    assert len(texts) == 3 and texts[-1].startswith("all")
    per_eq, differ = nb.ledger_summary(rows)
    assert per_eq == [("a", "(2.18)", 2, 1, 1), ("b", "(3.36)", 1, 0, 1)]
    assert [r[5] for r in differ] == ["thesis-typo", "unexplained"]


def test_stability_table_and_unknown_figure(shown) -> None:
    import numpy as np

    nb.stability_table([("demo", {"A_i": -np.eye(2), "A_a": np.eye(2)})])
    table = shown[0].data.splitlines()
    assert table[2].startswith("| demo | impedance | True |")
    assert table[3].startswith("| demo | admittance | False |")
    with pytest.raises(ReproduceError, match="figure 9.9 cannot be shown"):
        nb.show_figure("9.9", "/nonexistent")


def test_show_declarations_and_derived_of_a_chapter(shown) -> None:
    """The setup cells of the chapter notebooks: one parameter table (the first model's),
    then per model a heading (only when there are several) and its declaration / matrices."""
    models = ("rigid-1dof", "rigid-1dof-pd")
    specs = nb.show_declarations(models)
    assert list(specs) == list(models) and [s.id for s in specs.values()] == list(models)
    tables = [t for t in _texts(shown) if t.startswith("| name | symbol |")]
    assert len(tables) == 1 and len(tables[0].splitlines()) == 2 + len(specs["rigid-1dof"].params)
    headings = [t for t in _texts(shown) if t.startswith("### ")]
    assert headings == ["### `rigid-1dof`", "### `rigid-1dof-pd`"]
    assert sum("reset continuity:" in t for t in _texts(shown)) == 2
    shown.clear()
    (spec,) = nb.show_declarations(("rigid-1dof",)).values()
    assert not [t for t in _texts(shown) if t.startswith("### ")]
    shown.clear()
    d = get_derived("rigid-1dof")
    m, m_hat = (next(p.symbol for p in spec.params if p.name == k) for k in ("m", "m_hat"))
    derived = nb.show_derived(("rigid-1dof",), subs={"m_hat": m})
    assert derived == {"rigid-1dof": d}
    mats = [o for o in shown if isinstance(o, sp.MatrixBase)]
    assert len(mats) == len(d.matrices)
    want = sp.simplify(d.matrices["A_i"].subs(m_hat, m))
    assert mats[0] == want and m_hat not in mats[0].free_symbols
    assert m_hat in d.matrices["A_i"].free_symbols  # the substitution did something
