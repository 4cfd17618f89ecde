"""hybrid_opt.models.loop.Loop: one resolved model for every algorithm."""

import dataclasses
import pickle

import numpy as np
import pytest
import scipy.linalg

from hybrid_opt.analysis.stability import spectral_radius
from hybrid_opt.design import moore_penrose_gain
from hybrid_opt.models.inputs import StabilityInputError
from hybrid_opt.models.loop import Loop, loop
from symbolic.errors import HybridOptError


@pytest.fixture(autouse=True)
def _vm(monkeypatch):
    """The CasADi VM (no C compilation): this file checks plumbing, not kernels."""
    monkeypatch.setenv("HYBRID_OPT_NO_COMPILE", "1")


def test_fields_and_parameter_vector():
    lp = loop("rigid-1dof-pd", preset="3.26", K_p=2e4)
    assert lp.id == lp.model_id == "rigid-1dof-pd" and not lp.convex
    names = list(lp.mf.param_names)
    assert lp.ke_index == names.index("k_e") and lp.n_index is None
    assert "k_e" not in lp.values and lp.values["K_p"] == 2e4
    p = lp.p(k_e=123.0)
    assert p[lp.ke_index] == 123.0 and p[names.index("K_p")] == 2e4
    assert lp.p0[lp.ke_index] != 123.0  # p() copies
    convex = loop("rigid-1dof-convex", preset="2.33")
    assert convex.convex and convex.p(k_e=5.0, n=0.25)[convex.n_index] == 0.25


def test_spectral_radius_of_a_loop_equals_the_model_id_and_an_independent_path():
    lp = loop("rigid-1dof", preset="2.33")
    rho = spectral_radius(lp, delta=0.05, n=0.4, k_e=500.0)
    assert rho == spectral_radius("rigid-1dof", delta=0.05, n=0.4, k_e=500.0, preset="2.33")
    # (2.28) by scipy: admittance for n delta after impedance for (1 - n) delta
    M = lp.mf.matrices(lp.p(k_e=500.0))
    A_i, A_a, S_ai, S_ia = (np.asarray(M[k], float) for k in ("A_i", "A_a", "S_ai", "S_ia"))
    A_dis = (S_ia @ scipy.linalg.expm(A_a * 0.4 * 0.05) @ S_ai
             @ scipy.linalg.expm(A_i * 0.6 * 0.05))
    assert rho == pytest.approx(np.abs(np.linalg.eigvals(A_dis)).max(), rel=1e-9)
    assert spectral_radius(lp, delta=0.05, n=0.4, k_e=5000.0) != pytest.approx(rho)


def test_designs_accept_a_loop():
    lp = loop("rigid-1dof-pd", preset="3.26")
    a = moore_penrose_gain(lp, delta=0.05, n=0.5, k_e=100.0)
    b = moore_penrose_gain("rigid-1dof-pd", delta=0.05, n=0.5, k_e=100.0, preset="3.26")
    np.testing.assert_array_equal(a.K_h, b.K_h)


def test_bad_input_is_one_line():
    lp = loop("rigid-1dof", preset="2.33")
    with pytest.raises(StabilityInputError, match="needs k_e"):
        lp.check(0.05, 0.5, None)
    with pytest.raises(StabilityInputError, match="omit k_e"):
        dataclasses.replace(lp, ke_index=None).check(0.025, 0.5, 1.0)  # as lwr-joint
    with pytest.raises(StabilityInputError, match="argument of its own"):
        loop("rigid-1dof", n=0.5)
    with pytest.raises(HybridOptError, match="already resolved"):
        loop(lp, preset="3.26")
    with pytest.raises(HybridOptError, match="one degree of freedom"):
        loop("rigid-1dof", dof=2)


def test_a_loop_pickles_for_process_pools():
    lp = loop("rigid-1dof", preset="2.33")
    back = pickle.loads(pickle.dumps(lp))
    assert isinstance(back, Loop) and back.id == lp.id
    np.testing.assert_array_equal(back.p0, lp.p0)
    assert spectral_radius(back, delta=0.05, n=0.5, k_e=100.0) == \
        spectral_radius(lp, delta=0.05, n=0.5, k_e=100.0)
