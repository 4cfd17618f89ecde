"""One-period map: special cases, the DES relation (2.32), an mpmath spectral radius."""


import mpmath as mp
import numpy as np
import pytest
import scipy.linalg as sl

from hybrid_opt.analysis.stability import analyse_point, spectral_radius
from hybrid_opt.continuous.period_map import closed_form_rho2, discrete_equivalent, period_function
from hybrid_opt.models.bridge import model_function
from hybrid_opt.models.inputs import StabilityInputError, validate_inputs
from symbolic.numeric import numeric_model

pytestmark = [pytest.mark.usefixtures("vm_env"),
              pytest.mark.filterwarnings("ignore::RuntimeWarning")]


def _vec(model, values):
    return [float(values[k]) for k in model_function(model).param_names]


@pytest.mark.parametrize("model,preset", [("rigid-1dof-pd", "2.33"), ("flexible-1dof-pd", "5.58")])
def test_n0_gives_impedance_flow_and_zero_B_dis(model, preset):
    values, _, mats = numeric_model(model, preset=preset, overrides={"k_e": 3e4})
    A_dis, B_dis = period_function(model_function(model))(_vec(model, values), 0.02, 0.0)
    ref = sl.expm(mats["A_i"] * 0.02)
    S = mats["S_ia"] @ mats["S_ai"]
    assert np.allclose(S, np.eye(S.shape[0]))  # reset a -> i -> a is the identity
    assert np.linalg.norm(np.array(A_dis) - ref) <= 1e-13 * np.linalg.norm(ref)
    Bref = mats["S_ia"] @ mats["B_ai"]
    np.testing.assert_allclose(np.array(B_dis), Bref, atol=1e-14)
    np.testing.assert_allclose(np.array(B_dis), 0 * Bref, atol=1e-14)  # 3.5: B_dis = 0 at n=0


def _mp_rho(mats, delta, n):
    mp.mp.dps = 40
    M = {k: mp.matrix(v.tolist()) for k, v in mats.items()}
    A = M["S_ia"] * mp.expm(M["A_a"] * (n * delta)) * M["S_ai"] * mp.expm(
        M["A_i"] * ((1 - n) * delta))
    return float(max(abs(e) for e in mp.eig(A, left=False, right=False)))


@pytest.mark.parametrize("model,preset,ke,delta,n", [
    ("rigid-1dof", "2.33", 1e7, 0.05, 0.3),
    ("rigid-1dof", "2.33", 2e4, 0.1, 0.9),
    ("rigid-1dof", "3.26", 1e6, 0.01, 0.5),
    ("flexible-1dof", "5.58", 1e6, 0.01, 0.4),
])
def test_spectral_radius_vs_mpmath(model, preset, ke, delta, n):
    _, _, mats = numeric_model(model, preset=preset, overrides={"k_e": ke})
    ref = _mp_rho(mats, delta, n)
    got = spectral_radius(model, delta=delta, n=n, k_e=ke, preset=preset)
    assert got == pytest.approx(ref, rel=1e-10)


def test_des_eigenvalues_match_logm():
    pa = analyse_point("rigid-1dof", delta=0.05, n=0.5, k_e=1e4, preset="2.33")
    des = pa.des
    assert des.A_eq is not None and des.reason is None
    ev = np.sort_complex(np.linalg.eigvals(des.A_eq))
    np.testing.assert_allclose(ev, np.sort_complex(des.eig_A_eq), rtol=1e-9)
    np.testing.assert_allclose(sl.expm(des.A_eq * 0.05), pa.A_dis, rtol=1e-9, atol=1e-12)


def test_des_reports_singular_and_negative_eigenvalues():
    d = discrete_equivalent(np.array([[1.0, 0.0], [0.0, 0.0]]), 0.1)
    assert d.A_eq is None and "singular" in d.reason
    d = discrete_equivalent(np.array([[-0.5, 0.0], [0.0, 0.3]]), 0.1)
    assert d.A_eq is None and "negative real" in d.reason
    assert np.isclose(d.eig_A_eq[0], (np.log(0.5) + 1j * np.pi) / 0.1)


def test_closed_form_rho2():
    rng = np.random.default_rng(1)
    for _ in range(200):
        A = rng.normal(size=(2, 2))
        rho = closed_form_rho2(A[0, 0], A[0, 1], A[1, 0], A[1, 1])
        assert rho == pytest.approx(np.abs(np.linalg.eigvals(A)).max(), rel=1e-12)


@pytest.mark.parametrize("kw,word", [({"n": 1.2}, "[0, 1]"), ({"n": -0.1}, "[0, 1]"),
                                     ({"delta": 0.0}, "> 0"), ({"k_e": -1.0}, ">= 0")])
def test_validation(kw, word):
    with pytest.raises(StabilityInputError, match=word.replace("[", r"\[").replace("]", r"\]")):
        validate_inputs(**kw)
    args = {"delta": 0.05, "n": 0.5, "k_e": 1.0} | kw
    with pytest.raises(StabilityInputError):
        spectral_radius("rigid-1dof", **args)
