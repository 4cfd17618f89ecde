"""The errata ledger: coverage, verdicts, and that a wrong printed entry is caught."""

import pytest
import sympy as sp

from symbolic import errata
from symbolic.errata_reasons import REASONS
from symbolic.printed import PRINTED, PrintedEntry

REQUIRED = ["2.18", "2.21", "2.22", "2.23", "2.25", "2.26", "3.23", "3.24", "3.25", "3.33",
            "3.36", "3.42", "3.43", "3.44", "3.63", "3.64", "3.67", "3.68", "3.77", "3.78",
            "3.79", "3.80",
            "4.19", "4.20", "4.25", "4.26", "4.27", "4.28", "4.49", "4.53", "4.54", "4.55",
            "4.56", "4.64", "5.16", "5.39", "5.40", "5.43", "5.44", "5.48", "5.53", "5.65",
            "5.69", "5.75", "5.80", "5.81", "5.89", "5.90", "5.114", "5.115", "5.117",
            "5.124", "5.131", "5.132", "5.133"]


@pytest.fixture(scope="module")
def rows():
    return errata.ledger()


@pytest.mark.slow
def test_every_required_equation_is_covered(rows):
    seen = {r.equation for r in rows}
    assert not [eq for eq in REQUIRED if eq not in seen]


@pytest.mark.slow
def test_no_difference_is_unexplained(rows):
    assert [r for r in rows if r.verdict == "unexplained"] == []


@pytest.mark.slow
def test_every_recorded_reason_is_used(rows):
    used = {(r.model, r.equation, r.entry) for r in rows if r.verdict != "agrees"}
    assert set(REASONS) <= used


@pytest.mark.parametrize("key, verdict", [
    (("flexible-1dof", "5.53", "s11"), "thesis-typo"),
    (("flexible-1dof", "5.53", "s23"), "agrees"),
    (("rigid-ndof-linear", "4.26", "S_12"), "thesis-typo"),
    (("rigid-ndof-linear", "4.28", "S_22"), "agrees"),
    (("rigid-1dof", "2.25", "s22"), "agrees"),
    (("rigid-1dof", "2.22", "e_d"), "agrees"),
    (("rigid-1dof", "2.23", "edot_d"), "thesis-typo"),
    (("rigid-1dof-measured", "3.63", "A_i[2,2]"), "thesis-typo"),
])
@pytest.mark.slow
def test_known_verdicts(rows, key, verdict):
    match = [r for r in rows if (r.model, r.equation, r.entry) == key]
    assert match and match[0].verdict == verdict


def test_a_wrong_printed_entry_is_caught():
    good = next(e for e in PRINTED if (e.model, e.entry) == ("rigid-1dof", "s12"))
    printed, derived = errata._exact_scalar(good.model, good)
    assert errata.is_zero(printed - derived)
    bad = PrintedEntry(**{**good.__dict__, "printed": good.printed.replace("-", "+")})
    printed, derived = errata._exact_scalar(bad.model, bad)
    assert not errata.is_zero(printed - derived)


@pytest.mark.slow
def test_block_order_matters():
    entry = next(e for e in PRINTED if (e.model, e.equation) == ("rigid-ndof-linear", "4.26"))
    agree, _ = errata._block_compare(entry)
    assert not agree  # equal for N = 1, not for N = 2
    fixed = PrintedEntry(**{**entry.__dict__,
                            "printed": "K_p**-1*K_d - K_p**-1*M*M_theta**-1*D_theta"})
    agree, _ = errata._block_compare(fixed)
    assert agree


def test_eval_block_keeps_order():
    a, b = sp.Matrix([[1, 2], [0, 1]]), sp.Matrix([[1, 0], [3, 1]])
    table = errata._block_table()
    expr = sp.sympify("A*B - B*A", locals={**table, "A": sp.Symbol("A", commutative=False),
                                           "B": sp.Symbol("B", commutative=False)})
    assert errata.eval_block(expr, {"A": a, "B": b}, 2) == a * b - b * a
