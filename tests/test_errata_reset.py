"""(2.22)-(2.23): the printed reset relations compared as whole rows of S_ai; the
comparison can fail (a perturbed relation is caught, the corrected one agrees)."""

from symbolic import errata
from symbolic.printed import PRINTED, PrintedEntry


def _entry(eq):
    return next(e for e in PRINTED if (e.model, e.equation) == ("rigid-1dof", eq))


def test_222_agrees_and_a_perturbed_relation_differs():
    e = _entry("2.22")
    p, d = errata._exact_scalar(e.model, e)
    assert errata.is_zero(p - d)
    bad = PrintedEntry(**{**e.__dict__, "printed": "e + 1/K_p*(F_i - K_d*edot)"})
    p, d = errata._exact_scalar(bad.model, bad)
    assert not errata.is_zero(p - d)


def test_223_with_the_missing_mass_restored_agrees():
    e = _entry("2.23")
    p, d = errata._exact_scalar(e.model, e)
    assert not errata.is_zero(p - d)
    fixed = PrintedEntry(**{**e.__dict__,
                            "printed": "edot + 1/K_p*(Fdot_i + K_d*(F_1 + F_ext)/m)"})
    p, d = errata._exact_scalar(fixed.model, fixed)
    assert errata.is_zero(p - d)
