"""The measured-force reset u_p (3.99)-(3.101), (5.151)-(5.154) and its limit (6.20)."""

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from hybrid_opt.design import DesignError
from hybrid_opt.design.measured_reset import (
    constant_kpa,
    desired_response,
    discrete_weights,
    homogeneous_gain,
    period_response,
    reset_kernels,
    u_p_continuous,
)
from hybrid_opt.design.moore_penrose import moore_penrose_gain
from symbolic.errors import HybridOptError

FLEX = "flexible-1dof-measured"
# m_hat != M_theta so that K_ai and H_p (5.154) are not zero
CASES = [(FLEX, "passive", 0.6, {"m_hat": 3.0}), (FLEX, "rigid", 0.5, {}),
         (FLEX, "combined", 0.4, {}), (FLEX, "passive", 1.0, {}),
         ("rigid-1dof-measured", None, 0.5, {"m_hat": 0.8})]


def _kern(model, desired, n, extra, **kw):
    preset = "6.5" if model == FLEX else "3.26"
    return reset_kernels(model, delta=0.025, n=n, desired=desired, preset=preset, **extra, **kw)


def _ls_reset(k, x0, poly):
    """The least-squares reset over one period by augmented expm (independent path)."""
    a = period_response(k, x0, 0.0, poly)
    G = period_response(k, x0, 1.0, poly) - a
    return sum(w * np.linalg.lstsq((W @ G).reshape(-1, 1), d - W @ a, rcond=None)[0].item()
               for w, W, d in desired_response(k, x0, poly)), a, G


@pytest.mark.parametrize("model,desired,n,extra", CASES)
@pytest.mark.parametrize("poly", [[2.0], [2.0, 30.0]], ids=["constant", "ramp"])
def test_u_h_plus_u_p_is_the_one_period_least_squares_reset(model, desired, n, extra, poly):
    """(3.101): u_h + u_p equals the reset that minimises |W (X_des - X_i)(t_k + delta)|
    under a constant or ramp force, found independently by expm of the force-augmented
    loop; its residual is orthogonal to W B_dis (the best the one input can do)."""
    k = _kern(model, desired, n, extra)
    nx = k.G.size
    x0 = np.array([0.01, 0.1, 0.012, -0.05])[:nx]
    u_star, a, G = _ls_reset(k, x0, poly)
    u = (homogeneous_gain(k) @ x0).item() + u_p_continuous(
        k, lambda s: np.polyval([c for c in poly[::-1]], s) if len(poly) > 1 else poly[0])
    assert u == pytest.approx(u_star, rel=1e-8, abs=1e-10)
    if desired != "combined":
        (_, W, d), = desired_response(k, x0, poly)
        r = d - W @ (a + G * u)
        assert abs(float((W @ G) @ r)) <= 1e-9 * np.linalg.norm(W @ G) * np.linalg.norm(d)


def test_homogeneous_gain_matches_moore_penrose():
    """K_h of the measured model's map equals the Moore-Penrose gain of flexible-1dof-pd at
    k_e = 0 (the same A_i, A_a, S_ai)."""
    for desired in ("passive", "rigid", "combined"):
        k = reset_kernels(FLEX, delta=0.025, n=0.7, desired=desired, preset="6.5")
        mp = moore_penrose_gain("flexible-1dof-pd", delta=0.025, n=0.7, k_e=0.0,
                                desired=desired, preset="6.5")
        np.testing.assert_allclose(homogeneous_gain(k), mp.K_h, rtol=1e-9)


def test_switch_form_matches_thesis_5_152():
    """With u_h = K_h expm(-A_i T_i) X_i(t_k + T_i) (3.94), (6.16) the extra term of (5.152)
    makes the total reset the same least-squares reset."""
    k0 = _kern(FLEX, "passive", 0.6, {"m_hat": 3.0})
    Kh = homogeneous_gain(k0)
    ks = _kern(FLEX, "passive", 0.6, {"m_hat": 3.0}, homogeneous="switch", K_h=Kh)
    x0 = np.array([0.01, 0.1, 0.012, -0.05])
    poly = [2.0, 30.0]
    u_star, _, _ = _ls_reset(k0, x0, poly)
    M = k0.matrices
    # X_i at the switch (forced, by vector quadrature), mapped back by the homogeneous flow
    Ai, Bi, ti = M["A_i"], M["B_i"], k0.T_i
    xs = scipy.linalg.expm(Ai * ti) @ x0 + scipy.integrate.quad_vec(
        lambda s: scipy.linalg.expm(Ai * (ti - s)) @ Bi.ravel() * (2.0 + 30.0 * s), 0, ti)[0]
    uh = (Kh @ scipy.linalg.expm(-Ai * ti) @ xs).item()
    up = u_p_continuous(ks, lambda s: 2.0 + 30.0 * s)
    assert uh + up == pytest.approx(u_star, rel=1e-8)


@pytest.mark.parametrize("hold,order", [("zoh", 1), ("foh", 2)])
def test_discrete_weights_converge_to_the_integral(hold, order):
    """w . F(samples) -> the continuous u_p (5.151) as dt -> 0, at the hold's order."""
    k = _kern(FLEX, "passive", 0.6, {"m_hat": 3.0})

    def force(s):
        return 3.0 + 40.0 * s + 2.0 * np.sin(300.0 * s)

    exact = u_p_continuous(k, force)
    errs = []
    for dt in (0.0025, 0.00125, 0.000625, 0.0003125):
        w = discrete_weights(k, dt, hold=hold, span="period")
        f = force(np.arange(w.size) * dt)
        errs.append(abs(w @ f - exact))
    scale = float(np.abs(w * f).sum())  # int |F_p F|: exact is a small difference
    assert errs[-1] < (3e-2 if hold == "zoh" else 1e-4) * scale
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(rates > order - 0.3), rates


@pytest.mark.slow
def test_causal_weights_exact_for_force_held_over_admittance():
    """span="impedance": samples of the impedance phase only, the admittance-phase force
    predicted as F(T_i) (6.19); exact (foh) for a force linear in the impedance phase and
    constant after the switch."""
    k = _kern(FLEX, "combined", 0.4, {})
    ti = k.T_i

    def force(s):
        return 1.0 + 50.0 * min(s, ti)

    dt = 0.0005
    w = discrete_weights(k, dt, hold="foh", span="impedance")
    assert w.size == round(ti / dt) + 1
    assert w @ np.array([force(j * dt) for j in range(w.size)]) == pytest.approx(
        u_p_continuous(k, force), rel=1e-9)


@pytest.mark.parametrize("model,desired,n,extra", CASES)
def test_constant_kpa_is_the_kernel_integral(model, desired, n, extra):
    """(6.19)-(6.20): K_pa = int F_p + H_p, so u_p = K_pa F for a constant force; the
    quadrature of the kernel, the continuous u_p and the causal weights agree."""
    k = _kern(model, desired, n, extra)
    kpa = constant_kpa(k)
    pieces = sorted({0.0, k.T_i, k.delta})
    quad = sum(scipy.integrate.quad(k.F_p, a, b, epsrel=1e-12)[0]
               for a, b in zip(pieces[:-1], pieces[1:], strict=True) if b > a)
    assert kpa == pytest.approx(quad + k.H_p, rel=1e-9, abs=1e-14)
    assert u_p_continuous(k, lambda s: 7.0) == pytest.approx(7.0 * kpa, rel=1e-9, abs=1e-13)
    assert discrete_weights(k, 0.0005).sum() == pytest.approx(kpa, rel=1e-9, abs=1e-14)
    if extra:
        assert k.H_p != 0.0


def test_thesis_values_in_range_of_the_kernel_gain():
    """At the LWR parameters, n = 1, delta = 25 ms, passive desired, the kernel's constant
    force gain is -0.00512 rad/s per Nm: inside the thesis's hand-picked range (Fig 6.5)."""
    k = reset_kernels(FLEX, delta=0.025, n=1.0, desired="passive", preset="6.5")
    assert constant_kpa(k) == pytest.approx(-0.0051197, rel=1e-4)


@pytest.mark.parametrize("kw,msg", [
    ({"n": 0.0}, "n must be > 0"),
    ({"desired": "rigid", "model": "rigid-1dof-pd"}, "measured-force reset"),
    ({"desired": "bogus"}, "desired='bogus'"), ({"gamma": 0.5}, "gamma is only"),
    ({"homogeneous": "switch"}, "K_h is needed"), ({"homogeneous": "x"}, "homogeneous must"),
])
def test_bad_input_is_a_design_error(kw, msg):
    args = {"model": FLEX, "delta": 0.025, "n": 0.5, "preset": "6.5", **kw}
    model = args.pop("model")
    with pytest.raises(DesignError, match=msg):
        reset_kernels(model, **args)


def test_out_of_range_n_is_a_one_line_project_error():
    with pytest.raises(HybridOptError, match="n must lie in"):
        reset_kernels(FLEX, delta=0.025, n=1.5, preset="6.5")


def test_discrete_weights_reject_misaligned_dt():
    k = _kern(FLEX, "passive", 0.6, {})
    with pytest.raises(DesignError, match="whole number of samples"):
        discrete_weights(k, 0.0007)
    with pytest.raises(DesignError, match="hold must"):
        discrete_weights(k, 0.0005, hold="cubic")
