"""The lifted map Phi of the arm models (hybrid_opt.digital.arms): against the 1-DOF
construction at N = 1 and against 1-DOF loops of a decoupled (simultaneously
diagonalisable, full SPD) arm, the full-state map against the reduced-state grid, the
nonlinear linearisation, bad input."""


import numpy as np
import pytest
from robot_data import needs_panda

from hybrid_opt.digital import arms
from hybrid_opt.digital.arm_laws import ArmInputError
from hybrid_opt.digital.lifted import (
    LiftedInputError,
    lifted_map,
    sampled_stability_map,
    schedule,
)
from symbolic.errors import HybridOptError

TS, DELTA = 1e-3, 0.05


def _rho1(model, n, ke, d, **p):
    return lifted_map(model, delta=DELTA, n=n, k_e=ke, sample_time=TS, delay=d * TS,
                      **p).spectral_radius


@pytest.mark.parametrize("model, one, d, n, ke", [
    ("rigid-ndof-linear", "rigid-1dof", 0, 0.2, 1e3),
    ("rigid-ndof-linear", "rigid-1dof", 1, 0.2, 1e4),
    ("rigid-ndof-linear", "rigid-1dof", 2, 0.0, 1e5),
    ("rigid-ndof-linear", "rigid-1dof", 2, 1.0, 1e2),
    ("flexible-ndof-linear", "flexible-1dof-pd", 0, 0.0, 1e5),
    ("flexible-ndof-linear", "flexible-1dof-pd", 1, 0.4, 1e3),
])
def test_n1_equals_the_1dof_model(model, one, d, n, ke):
    over = {"K_p": 3e4} if model.startswith("rigid") else {"K_p": 2e3, "K_T": 10.0,
                                                          "K_S": 1.0, "K_d": 30.0}
    want = _rho1(one, n, ke, d, **over)
    got = _rho1(model, n, ke, d, dof=1, **over)
    assert got == pytest.approx(want, rel=1e-11)


def _spd(V, d):
    a = V @ np.diag(d) @ V.T
    return (a + a.T) / 2


@pytest.mark.parametrize("N", [2, 7])
@pytest.mark.parametrize("d", [0, 2])
def test_rigid_decoupled_arm_splits_into_1dof_loops(N, d):
    rng = np.random.default_rng(N + 10 * d)
    V, _ = np.linalg.qr(rng.standard_normal((N, N)))
    m = rng.uniform(0.5, 3.0, N)
    Mt = rng.uniform(0.5, 2.0, N)
    Kt = rng.uniform(50, 300, N)
    Kp = rng.uniform(1e4, 5e4, N)
    e = rng.uniform(0.2, 1.0, N)
    over = {"M": _spd(V, m), "M_theta": _spd(V, Mt), "K_theta": _spd(V, Kt),
            "K_p": _spd(V, Kp)}
    s, n = 2e3, 0.3
    got = _rho1("rigid-ndof-linear", n, s, d, dof=N, ke_shape=_spd(V, e), **over)
    want = max(_rho1("rigid-1dof", n, s * e[i], d, m=m[i], M_theta=Mt[i], K_theta=Kt[i],
                     K_p=Kp[i]) for i in range(N))
    assert got == pytest.approx(want, rel=1e-10)
    grid, _ = sampled_stability_map("rigid-ndof-linear", delta=DELTA, n=[n], k_e=[s],
                                    sample_time=TS, delay=d * TS, dof=N,
                                    ke_shape=_spd(V, e), **over)
    assert grid[0, 0] == pytest.approx(want, rel=1e-10)


def test_flexible_decoupled_arm_splits_into_1dof_loops():
    N, d = 3, 1
    rng = np.random.default_rng(5)
    V, _ = np.linalg.qr(rng.standard_normal((N, N)))
    m = rng.uniform(2.0, 5.0, N)
    kp = rng.uniform(1e3, 3e3, N)
    over = {"M": _spd(V, m), "M_hat": _spd(V, 1.1 * m), "K_p": _spd(V, kp), "K_T": 10.0,
            "K_S": 1.0, "K_d": 30.0}
    s, n = 1e3, 0.4
    got = _rho1("flexible-ndof-linear", n, s, d, dof=N, **over)
    want = max(_rho1("flexible-1dof-pd", n, s, d, m=m[i], m_hat=1.1 * m[i], K_p=kp[i],
                     K_T=10.0, K_S=1.0, K_d=30.0) for i in range(N))
    assert got == pytest.approx(want, rel=1e-10)


def _full_spd(rng, N, scale):
    a = rng.standard_normal((N, N))
    return scale * (a @ a.T / N + np.eye(N))


@pytest.mark.slow
@pytest.mark.parametrize("model", ["rigid-ndof-linear", "rigid-ndof-nonlinear",
                                   "flexible-ndof-linear", "flexible-ndof-nonlinear"])
def test_full_state_map_and_reduced_grid_agree_at_n7(model):
    """Two constructions: the full-state per-sample matrices multiplied by repeated
    squaring, and the reduced-state stacked powers of the grid."""
    N, d = 7, 2
    rng = np.random.default_rng(7)
    over = {"M": _full_spd(rng, N, 1.0)}
    if model == "rigid-ndof-nonlinear":
        over |= {"M_hat": 1.2 * over["M"], "G": _full_spd(rng, N, 5.0), "K_p": 2e4}
    elif model == "rigid-ndof-linear":
        over |= {"K_p": 2e4}
    else:
        over |= {"K_p": 2e3, "K_T": 10.0, "K_S": 1.0, "K_d": 30.0}
        if model == "flexible-ndof-nonlinear":
            over["G"] = -_full_spd(rng, N, 20.0)
    E = _full_spd(rng, N, 1.0)
    ns, kes = [0.0, 0.3, 1.0], [1e2, 1e4]
    grid, _ = sampled_stability_map(model, delta=DELTA, n=ns, k_e=kes, sample_time=TS,
                                    delay=d * TS, dof=N, ke_shape=E, **over)
    for i, n in enumerate(ns):
        for j, ke in enumerate(kes):
            lm = lifted_map(model, delta=DELTA, n=n, k_e=ke, sample_time=TS, delay=d * TS,
                            dof=N, ke_shape=E, **over)
            assert grid[i, j] == pytest.approx(lm.spectral_radius, rel=1e-9)
    nz = 4 * N if model.startswith("flex") else 2 * N
    assert lm.phi.shape == (nz + 4 * N + d * (nz + N),) * 2


@pytest.mark.slow
def test_nonlinear_linearisation_with_exact_model_matches_the_cancelling_continuous_limit():
    """With M_hat = M the computed-torque loop is M-independent in continuous time; as
    T_s -> 0 the digital rho tends to the continuous one for any M, G."""
    from hybrid_opt.analysis.stability import spectral_radius

    rng = np.random.default_rng(3)
    N = 2
    over = {"M": _full_spd(rng, N, 2.0), "G": _full_spd(rng, N, 3.0), "K_p": 1e4}
    cont = spectral_radius("rigid-ndof-nonlinear", delta=DELTA, n=0.5, k_e=1e3, dof=N,
                           K_p=1e4)
    fine = lifted_map("rigid-ndof-nonlinear", delta=DELTA, n=0.5, k_e=1e3,
                      sample_time=DELTA / 2000, dof=N, **over).spectral_radius
    assert fine == pytest.approx(cont, rel=2e-3)
    off = lifted_map("rigid-ndof-nonlinear", delta=DELTA, n=0.5, k_e=1e3, sample_time=TS,
                     dof=N, m_hat=1.5, **over).spectral_radius
    exact = lifted_map("rigid-ndof-nonlinear", delta=DELTA, n=0.5, k_e=1e3, sample_time=TS,
                       dof=N, **over).spectral_radius
    assert abs(off - exact) > 1e-3  # model error shows


@needs_panda
def test_panda_arm_keywords_and_limit_warning():
    pytest.importorskip("pinocchio")
    lm = lifted_map("rigid-ndof-linear", delta=DELTA, n=0.7, k_e=1e6, sample_time=TS,
                    robot="panda", ke_cartesian=(0, 0, 1), K_p=1e4)
    assert lm.dof == 7 and lm.spectral_radius > 1  # the continuous map says 0.804
    with pytest.warns(UserWarning, match="panda_joint4"):
        arms.arm_loop("rigid-ndof-linear", robot="panda", q=(0, 0, 0, 0.5, 0, 1, 0))


@pytest.mark.parametrize("kw, match", [
    ({"delay": 1.5e-3}, "whole number of samples"),
    ({"delta": 0.0505}, "whole multiple"),
    ({"m_hat": 2.0}, "m_hat"),
    ({"dof": 13}, "dof"),
    ({"k_h": np.zeros((2, 8))}, "k_h"),
    ({"q": (0.1, 0.2)}, "robot"),
    ({"M": -np.eye(2)}, "positive definite"),
])
def test_bad_input_one_line(kw, match):
    args = {"delta": DELTA, "n": 0.5, "k_e": 1e3, "sample_time": TS, "dof": 2} | kw
    model = "rigid-ndof-nonlinear" if "M" in kw else "rigid-ndof-linear"
    with pytest.raises(HybridOptError, match=match) as exc:
        lifted_map(model, **args)
    assert "\n" not in str(exc.value)


def test_errors_are_lifted_or_arm_errors():
    assert issubclass(ArmInputError, HybridOptError)
    with pytest.raises(LiftedInputError):
        schedule(DELTA, 0.5, TS, 1.5e-3)
