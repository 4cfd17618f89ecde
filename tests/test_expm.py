"""Accuracy and differentiability of :mod:`hybrid_opt.numerics.expm`.

References are ``scipy.linalg.expm`` on a grid of closed-loop state matrices and
``mpmath.expm`` (50 digits) on stiff points and wherever scipy disagrees with us;
derivatives are checked against mpmath central differences.
"""

from __future__ import annotations

import casadi as ca
import mpmath as mp
import numpy as np
import pytest
import scipy.linalg as sl

from hybrid_opt.numerics.expm import expm, expm_function

TOL = 1e-12
KES = np.logspace(0, 7, 15)
TS = (0.0, 1e-3, 1e-2, 5e-2, 0.1)


def _rows(n: int, ke):
    """Closed-loop state matrices of the models, as nested lists (ke float or SX)."""
    if n == 2:  # 1-DOF impedance, mass 1
        return [[0, 1], [-(100 + ke) / 1.0, -28]]
    if n == 4:  # 1-DOF with a stiff actuator mode
        return [[0, 1, 0, 0], [-(1e6 + ke), -1400, 1e6, 0], [0, 0, 0, 1], [-ke, 0, -100, -14]]
    if n == 6:  # flexible joint
        m = 0.34
        return [
            [0, 1, 0, 0, 0, 0],
            [-(22000 + ke) / 3.6, 0, 22000 / 3.6, 0, 0, 0],
            [0, 0, 0, 1, 0, 0],
            [
                (22000 + 119470) / m,
                3076 / m,
                -(22000 + 113580 + 119470) / m,
                -(3076 + 361) / m,
                113580 / m,
                361 / m,
            ],
            [0, 0, 0, 0, 0, 1],
            [-ke / 3.63, 0, 0, 0, -100 / 3.63, -23.9 / 3.63],
        ]
    if n == 8:  # 2-DOF: two coupled 4x4 blocks
        rows = [[0] * 8 for _ in range(8)]
        for off, k in ((0, ke), (4, 0.3 * ke)):
            for i, row in enumerate(_rows(4, k)):
                rows[off + i][off : off + 4] = row
        rows[1][4], rows[5][0], rows[7][2] = 1e5, 2e5, -0.5 * ke
        return rows
    raise ValueError(n)


def num(n: int, ke: float) -> np.ndarray:
    return np.array(_rows(n, float(ke)), dtype=float)


def sym(n: int, ke) -> ca.SX:
    return ca.vertcat(*[ca.horzcat(*row) for row in _rows(n, ke)])


def rel(X, R) -> float:
    return float(np.linalg.norm(np.asarray(X) - R) / np.linalg.norm(R))


def mp_expm(M: np.ndarray) -> np.ndarray:
    """exp(M) of the exact double matrix M with 50 significant digits."""
    with mp.workdps(50):
        return np.array(mp.expm(mp.matrix(M.tolist())).tolist(), dtype=float)


@pytest.mark.parametrize("n", [2, 4, 6, 8])
def test_grid_vs_scipy(n):
    worst_scipy = worst_mp = 0.0
    for ke in KES:
        for t in TS:
            M = num(n, ke) * t
            X = expm(M)
            err = rel(X, sl.expm(M))
            if err > TOL:  # scipy may be the inaccurate one: arbitrate with mpmath
                R = mp_expm(M)
                worst_mp = max(worst_mp, rel(X, R))
                assert rel(X, R) <= TOL, (n, ke, t, err, rel(X, R), rel(sl.expm(M), R))
            else:
                worst_scipy = max(worst_scipy, err)
    assert worst_scipy <= TOL and worst_mp <= TOL


STIFF = [
    (2, 1e7, 0.1),
    (2, 1e5, 0.1),
    (4, 1e7, 0.1),
    (4, 31.622776601683793, 0.01),
    (6, 1e7, 0.1),
    (6, 31622.776601683792, 0.1),  # norm-based scaling loses 3 digits here
    (8, 1.0, 0.01),  # scipy is off by ~1e-12 here
    (8, 1e7, 0.05),
]


@pytest.mark.parametrize(("n", "ke", "t"), STIFF)
def test_stiff_vs_mpmath(n, ke, t):
    M = num(n, ke) * t
    R = mp_expm(M)
    assert rel(expm(M), R) <= TOL
    if n <= 6:  # the Taylor path is accurate too
        assert rel(expm(M, method="taylor18"), R) <= TOL


@pytest.mark.parametrize("w", [0.5, 3.0, 100.0])
def test_rotation_closed_form(w):
    X = expm(np.array([[0.0, w], [-w, 0.0]]))
    R = np.array([[np.cos(w), np.sin(w)], [-np.sin(w), np.cos(w)]])
    assert rel(X, R) <= TOL


def test_scalar_and_empty():
    for a in (-50.0, -1.0, 0.0, 3.7):
        assert abs(expm([[a]])[0, 0] / np.exp(a) - 1) <= 1e-15
    assert expm(np.zeros((0, 0))).shape == (0, 0)


def test_both_approximants_on_random_matrices():
    rng = np.random.default_rng(1)
    for n in (1, 2, 3, 5, 6):
        for scale in (1e-3, 1.0, 30.0):
            M = rng.standard_normal((n, n)) * scale
            ref = mp_expm(M)  # scipy is off by 5e-12 on one of these
            assert rel(expm(M, method="pade13"), ref) <= 1e-12
            assert rel(expm(M, method="taylor18"), ref) <= 1e-12


def test_types_sx_mx_dm_numpy():
    M = num(4, 1e4) * 0.01
    ref = mp_expm(M)
    assert isinstance(expm(M), np.ndarray) and rel(expm(M), ref) <= TOL
    assert isinstance(expm(M.tolist()), np.ndarray)
    D = expm(ca.DM(M))
    assert isinstance(D, ca.DM) and rel(np.array(D), ref) <= TOL
    S = ca.SX.sym("S", 4, 4)
    ES = expm(S)
    assert isinstance(ES, ca.SX) and ES.shape == (4, 4)
    assert rel(np.array(ca.Function("fs", [S], [ES])(M)), ref) <= TOL
    X = ca.MX.sym("X", 4, 4)
    EX = expm(X)
    assert isinstance(EX, ca.MX) and EX.shape == (4, 4)
    assert rel(np.array(ca.Function("fx", [X], [EX])(M)), ref) <= TOL


def test_expm_function():
    for kind in ("SX", "MX"):
        f = expm_function(6, kind)
        assert f.name() == "expm6" and f.size_in(0) == (6, 6) and f.size_out(0) == (6, 6)
        M = num(6, 1e3) * 0.05
        assert rel(np.array(f(M)), mp_expm(M)) <= TOL
    # map over a batch of matrices stacked horizontally
    mats = [num(2, ke) * 0.01 for ke in (1.0, 1e3, 1e6)]
    out = np.array(expm_function(2).map(3)(np.hstack(mats)))
    for i, M in enumerate(mats):
        assert rel(out[:, 2 * i : 2 * i + 2], sl.expm(M)) <= TOL
    assert expm_function(3) is expm_function(3)


def test_bad_input():
    with pytest.raises(ValueError):
        expm(np.zeros((2, 3)))
    with pytest.raises(ValueError):
        expm(np.zeros(3))
    with pytest.raises(ValueError):
        expm(np.eye(2), max_squarings=-1)
    with pytest.raises(ValueError):
        expm(np.eye(8), method="pade13")
    with pytest.raises(ValueError):
        expm(np.eye(2), method="magic")
    with pytest.raises(ValueError):
        expm_function(2, "DM")


def test_max_squarings_is_the_cap():
    M = num(2, 1e7) * 0.1  # ||M||_1 = 1e6 but eta = 316: needs 6 squarings, not 18
    R = mp_expm(M)
    assert rel(expm(M, max_squarings=2), R) > 1e-3
    assert rel(expm(M, max_squarings=6), R) <= TOL


# --- derivatives ---------------------------------------------------------------------------


def _mp_fd_jacobian(n: int, kev: float, tv: float) -> np.ndarray:
    """d[trace E, E[n-1, 0]]/d[ke, t] of E = expm(A(ke) t), central differences in mpmath.

    A is affine in ke: A = A0 + ke * A1 with A1 its exact derivative.
    """
    k = ca.SX.sym("k")
    A = sym(n, k)
    A0, A1 = (np.array(v) for v in ca.Function("a", [k], [A, ca.jacobian(A, k)])(0.0))
    A1 = A1.reshape(n, n, order="F")
    with mp.workdps(40):
        mA0, mA1 = mp.matrix(A0.tolist()), mp.matrix(A1.tolist())

        def g(kk, tt):
            X = mp.expm((mA0 + kk * mA1) * tt)
            return [sum(X[i, i] for i in range(n)), X[n - 1, 0]]

        J = np.zeros((2, 2))
        for j in range(2):
            h = mp.mpf(10) ** -15 * (1 + abs(kev) if j == 0 else 1)
            dk, dt = (h, 0) if j == 0 else (0, h)
            gp = g(mp.mpf(kev) + dk, mp.mpf(tv) + dt)
            gm = g(mp.mpf(kev) - dk, mp.mpf(tv) - dt)
            J[:, j] = [float((a - b) / (2 * h)) for a, b in zip(gp, gm, strict=True)]
    return J


@pytest.mark.parametrize("method", ["auto", "taylor18"])
@pytest.mark.parametrize("n", [2, 4, 6])
@pytest.mark.slow
def test_gradients_vs_mpmath_finite_differences(n, method):
    ke, t = ca.SX.sym("ke"), ca.SX.sym("t")
    E = expm(sym(n, ke) * t, method=method)
    out = ca.vertcat(ca.trace(E), E[n - 1, 0])
    F = ca.Function("F", [ke, t], [ca.jacobian(out, ca.vertcat(ke, t))])
    for kev in (1.0, 1e3, 1e5, 1e7):
        for tv in (0.0, 1e-3, 1e-2, 0.1):
            J = np.array(F(kev, tv))
            Jref = _mp_fd_jacobian(n, kev, tv)
            assert np.all(np.isfinite(J))
            scale = np.abs(Jref).max(axis=0)
            scale[scale == 0] = 1.0
            assert np.all(np.abs(J - Jref) <= 1e-10 * scale), (kev, tv, J, Jref)


def test_gradient_wrt_t_on_taylor_path():
    """d/dt expm(A t) = A expm(A t), also for the 8x8 (Taylor-18) path."""
    t = ca.SX.sym("t")
    A = num(8, 1e5)
    E = expm(ca.DM(A) * t)
    F = ca.Function("F", [t], [ca.jacobian(ca.vec(E), t)])
    for tv in (0.0, 1e-3, 0.05):
        dE = np.array(F(tv)).reshape(8, 8, order="F")
        ref = A @ mp_expm(A * tv)
        assert rel(dE, ref) <= 1e-11


def test_mx_gradient_matches_sx():
    ke = ca.MX.sym("ke")
    t = 0.01
    E = expm(ca.vertcat(*[ca.horzcat(*row) for row in _rows(4, ke)]) * t)
    J = ca.Function("J", [ke], [ca.jacobian(ca.trace(E), ke)])(1e4)
    Jref = _mp_fd_jacobian(4, 1e4, t)[0, 0]
    assert abs(float(J) - Jref) <= 1e-10 * abs(Jref)


def test_zero_time_identity_and_finite_derivatives():
    t = ca.SX.sym("t")
    A = num(6, 1e4)
    E = expm(ca.DM(A) * t)
    tr = ca.trace(E)
    F = ca.Function("F", [t], [E, ca.jacobian(ca.vec(E), t), ca.hessian(tr, t)[0]])
    E0, dE0, h0 = (np.array(v) for v in F(0.0))
    assert np.array_equal(E0, np.eye(6))
    assert np.all(np.isfinite(dE0)) and np.all(np.isfinite(h0))
    assert rel(dE0.reshape(6, 6, order="F"), A) <= 1e-14
    assert abs(h0.item() - np.trace(A @ A)) <= 1e-12 * abs(np.trace(A @ A))


def test_derivative_at_zero_matrix_is_identity_map():
    """The Fréchet derivative of exp at 0 is the identity: d vec(e^X) / d vec(X) = I."""
    rng = np.random.default_rng(2)
    for n in (2, 4, 6, 8):
        X = ca.SX.sym("X", n, n)
        D = rng.standard_normal((n, n))
        E = ca.vec(expm(X))
        jv = ca.jtimes(E, ca.vec(X), ca.vec(ca.DM(D)))  # forward mode
        vj = ca.jtimes(E, ca.vec(X), ca.vec(ca.DM(D)), True)  # reverse mode
        fwd, rev = (np.array(v) for v in ca.Function("J", [X], [jv, vj])(0))
        for v in (fwd, rev):
            assert np.all(np.isfinite(v)) and np.allclose(
                v, D.reshape(-1, 1, order="F"), atol=1e-14
            )
