"""Sampled simulations of the rigid arms land on the lifted map Phi (hybrid_opt.digital.arms):
the linear model at period boundaries to 1e-9 relative, the nonlinear two-link arm (the
plant integrated by Runge-Kutta, M(q), C, g(q) of its own SymPy form) with the growth rate
of rho(Phi) and Phi^k X_0 along the run."""

import numpy as np
import pytest
import sympy as sp

from hybrid_opt.digital.lifted import lifted_map
from hybrid_opt.simulate import simulate
from hybrid_opt.simulate.ndof_laws import ARM_DEFAULTS, two_link_arm

TS, DELTA, P = 1e-3, 0.05, 50


def _x0(lm, N, z0, ke_mat, d):
    """The loop state at t = 0 as the simulator starts it: reference at the plant, nothing
    held, the buffer filled with the first measurement."""
    X = np.zeros(len(lm.state_names))
    f0 = -ke_mat @ z0[:N]
    X[:2 * N], X[2 * N:4 * N], X[5 * N:6 * N] = z0, z0, f0
    for j in range(d):
        X[6 * N + 3 * N * j:6 * N + 3 * N * (j + 1)] = np.r_[z0, f0]
    return X


def _states(r, N):
    keys = [f"{s}_{i + 1}" for s in ("q", "qdot", "q_d", "qdot_d") for i in range(N)]
    return np.array([r.states[k] for k in keys])


@pytest.mark.parametrize("N, d", [(2, 2), pytest.param(7, 1, marks=pytest.mark.slow)])
def test_linear_arm_lands_on_phi(N, d):
    rng = np.random.default_rng(N)
    a = rng.standard_normal((N, N))
    M = a @ a.T / N + np.eye(N)
    n, ke = 0.3, 1e3
    kw = {"M": M, "K_p": 2e4}
    lm = lifted_map("rigid-ndof-linear", delta=DELTA, n=n, k_e=ke, sample_time=TS,
                    delay=d * TS, dof=N, **kw)
    r = simulate("rigid-ndof-linear", controller="hybrid", n=n, delta=DELTA, k_e=ke,
                 duration=10 * DELTA, dt=TS, sample_time=TS, delay=d * TS, dof=N,
                 overrides=kw, x_init=0.01, x0=0.0, metrics=False)
    S = _states(r, N)
    X = _x0(lm, N, np.r_[np.full(N, 0.01), np.zeros(N)], ke * np.eye(N), d)
    for k in range(1, 11):
        X = lm.phi @ X
        assert np.abs(S[:, k * P] - X[:4 * N]).max() <= 1e-9 * np.abs(X[:4 * N]).max()


def _two_link_at(qs):
    q, qd = sp.symbols("q1 q2"), sp.symbols("qd1 qd2")
    M, _, G = two_link_arm(list(q), list(qd), {k: sp.Float(v) for k, v in ARM_DEFAULTS.items()})
    at = dict(zip(q, qs, strict=True))
    return np.array(M.subs(at), dtype=float), np.array(G.jacobian(q).subs(at), dtype=float)


@pytest.mark.parametrize("n, ke, kp, m_hat, d", [(0.1, 1e5, 1e4, 1.2, 0),
                                                 (0.5, 1e5, 1e5, 1.2, 0)])
def test_nonlinear_two_link_grows_at_rho_phi(n, ke, kp, m_hat, d):
    qs = np.array([0.3, 0.5])
    M, G = _two_link_at(qs)  # the linearisation at q*, from the arm's own SymPy form
    lm = lifted_map("rigid-ndof-nonlinear", delta=DELTA, n=n, k_e=ke, sample_time=TS,
                    delay=d * TS, dof=2, M=M, G=G, m_hat=m_hat, K_p=kp)
    assert lm.spectral_radius > 1
    r = simulate("rigid-ndof-nonlinear", controller="hybrid", n=n, delta=DELTA, k_e=ke,
                 duration=20 * DELTA, dt=TS, sample_time=TS, delay=d * TS, dof=2,
                 m_hat=m_hat, overrides={"K_p": kp}, x0=qs, env_rest=qs, x_init=qs + 1e-9,
                 metrics=False)
    S = _states(r, 2) - np.r_[qs, 0, 0, qs, 0, 0][:, None]
    norm = np.linalg.norm(S[:2, ::P], axis=0)
    growth = (norm[20] / norm[10]) ** 0.1
    assert growth == pytest.approx(lm.spectral_radius, rel=0.02)
    X = _x0(lm, 2, np.r_[1e-9, 1e-9, 0, 0], ke * np.eye(2), d)
    X = np.linalg.matrix_power(lm.phi, 20) @ X
    assert np.abs(S[:, 20 * P] - X[:8]).max() <= 1e-4 * np.abs(X[:8]).max()
