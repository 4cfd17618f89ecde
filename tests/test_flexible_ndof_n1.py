"""``flexible-ndof-linear`` at N = 1 is ``flexible-1dof-pd`` (and, with the P admittance
(5.24), ``flexible-1dof``), matrix for matrix.

Both derivations are symbolic: after renaming the 1x1 matrix symbols (``M_11 -> m``,
``K_m_11 -> K_m`` ...) every entry of every common matrix must cancel exactly, and the two
must agree numerically at many random parameter sets (``m != M_theta``, ``m_hat != m``).
The user's numeric route (:func:`symbolic.numeric.numeric_model`, parameters substituted
before the derivation) is compared at random sets too.
"""

from __future__ import annotations

from functools import cache

import flexible_ndof_laws as fl
import numpy as np
import pytest
import sympy as sp

from symbolic.engine import derive
from symbolic.models import get_derived
from symbolic.models.flexible_ndof import flexible_ndof_linear
from symbolic.numeric import numeric_model

PAIRS = {"pd": "flexible-1dof-pd", "p": "flexible-1dof"}
N_SETS = 40


@cache
def _pair(admittance: str):
    ours = derive(flexible_ndof_linear(1, admittance))
    theirs = get_derived(PAIRS[admittance])
    rename = {}
    for p in ours.spec.params:
        rename[p.symbol[0, 0]] = theirs.spec.param(p.name.replace("M_hat", "m_hat")
                                                   if p.name != "M" else "m").symbol
    return ours, theirs, rename


def _common(ours, theirs):
    keys = sorted(set(ours.matrices) & set(theirs.matrices))
    assert {"A_i", "A_a", "S_ai", "S_ia", "A_des_passive", "A_des_rigid",
            "A_des_rigid_block", "C"} <= set(keys)
    return keys


@pytest.mark.parametrize("admittance", ["pd", "p"])
def test_symbolic_identity(admittance):
    ours, theirs, rename = _pair(admittance)
    keys = _common(ours, theirs)
    if admittance == "pd":
        assert "B_ai" in keys
    else:
        assert "B_ai" not in ours.matrices and "B_ai" not in theirs.matrices
    for k in keys:
        a, b = ours.matrices[k].xreplace(rename), theirs.matrices[k]
        assert a.shape == b.shape, k
        for i, j in np.ndindex(a.shape):
            assert sp.cancel(a[i, j] - b[i, j]) == 0, (k, i, j, a[i, j], b[i, j])


@pytest.mark.parametrize("admittance", ["pd", "p"])
def test_random_parameter_sets(admittance):
    ours, theirs, rename = _pair(admittance)
    keys = _common(ours, theirs)
    syms = sorted(rename.values(), key=str)
    f_ours = sp.lambdify(syms, [ours.matrices[k].xreplace(rename) for k in keys], "numpy")
    f_theirs = sp.lambdify(syms, [theirs.matrices[k] for k in keys], "numpy")
    for index in range(N_SETS):
        p = fl.random_parameters(index, 1)
        vals = {theirs.spec.param("m" if k == "M" else k.replace("M_hat", "m_hat")).symbol:
                float(v[0, 0]) for k, v in p.items()}
        assert vals[theirs.spec.param("m").symbol] != vals[theirs.spec.param("M_theta").symbol]
        args = [vals[s] for s in syms]
        for k, a, b in zip(keys, f_ours(*args), f_theirs(*args), strict=True):
            a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max(),
                                       err_msg=f"{admittance} {k} set {index}")


@pytest.mark.parametrize("index", [1])
def test_numeric_route_equals_flexible_1dof_pd(index):
    """numeric_model (numbers first) at N = 1 gives flexible-1dof-pd's float matrices."""
    over = {k: float(v[0, 0]) for k, v in fl.random_parameters(index, 1).items()}
    one = {("m" if k == "M" else k.replace("M_hat", "m_hat")): v for k, v in over.items()}
    _, _, ours = numeric_model("flexible-ndof-linear", overrides=over, dof=1)
    _, _, theirs = numeric_model("flexible-1dof-pd", overrides=one)
    for k in set(ours) & set(theirs):
        np.testing.assert_array_equal(ours[k], theirs[k], err_msg=k)


def test_a_different_law_is_detected():
    """The P and PD forms differ at N = 1 (the comparison can fail)."""
    ours, _, rename = _pair("p")
    _, theirs, _ = _pair("pd")
    diff = ours.matrices["A_a"].xreplace(rename) - theirs.matrices["A_a"]
    assert any(sp.cancel(d) != 0 for d in diff)
