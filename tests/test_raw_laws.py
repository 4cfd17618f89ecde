"""Independent check of the derived closed-loop matrices against the raw laws.

For every model and parameter set, the state derivative computed from this suite's
own numpy implementation of the plant and the control laws (``tests/laws.py``: law
evaluated, substituted into the EOM, accelerations solved, Xdot formed in the thesis's
state order) must equal ``A X (+ B F_ext)`` of :func:`symbolic.numeric.numeric_model`
at random states. The nonlinear N-DOF model is checked with random M(q), C(q, qdot),
G(q), reference solution r of (4.45) and virtual trajectory q_0(t): its error
dynamics are exactly linear. The LWR joint (nonlinear) is checked by central finite
differences of its raw closed loop about the equilibrium.
"""

from __future__ import annotations

import laws
import numpy as np
import pytest

RTOL = 1e-9  # raw flow vs A X, relative to the row's size sum_k |A_rk X_k| + |B_r f|
FD_RTOL = 1e-6  # LWR: finite-difference Jacobian vs the derived linearisation
N_STATES = 6


def _cases():
    out = []
    for model in laws.RIGID_1DOF:
        out += [(model, p, None) for p in laws.PRESETS["rigid"] + ("random0", "random1")]
    for model in laws.FLEXIBLE:
        out += [(model, p, None) for p in laws.PRESETS["flexible"] + ("random0", "random1")]
    for dof in (1, 2, 3):
        out += [("rigid-ndof-linear", p, dof)
                for p in laws.PRESETS["rigid"] + ("random0", "random1")]
    for dof in (1, 2):
        out += [("rigid-ndof-nonlinear", p, dof)
                for p in laws.PRESETS["rigid"] + ("random0", "random1")]
    out.append(("rigid-ndof-nonlinear", "random0", 3))  # ~6 s to derive: one set
    return out


def _param(m, p, d):
    # minutes (N = 3 nonlinear) or seconds (random N-DOF sets) to derive: the slow tier
    big = 2 if m == "rigid-ndof-nonlinear" else 3
    slow = (m, d) == ("rigid-ndof-nonlinear", 3) or (
        m.startswith("rigid-ndof") and p.startswith("random") and d >= big)
    return pytest.param(m, p, d, marks=pytest.mark.slow) if slow else (m, p, d)


CASES = [_param(*c) for c in _cases()]
IDS = [f"{m}-{p}" + (f"-dof{d}" if d else "") for m, p, d in _cases()]


def check_flow(raw, A, B, states, forces, *, rtol=RTOL, label=""):
    """Assert raw(X, f) == A X + B f at every (X, f), row-wise relative to the row size."""
    for X, f in zip(states, forces, strict=True):
        lin = A @ X
        size = np.abs(A) @ np.abs(X)
        if B is not None:
            lin = lin + B[:, 0] * f
            size = size + np.abs(B[:, 0] * f)
        got = np.asarray(raw(X, f), dtype=float)
        size = np.maximum(size, np.abs(got))
        bad = np.abs(got - lin) > rtol * size
        if bad.any():
            rows = np.flatnonzero(bad)
            raise AssertionError(
                f"{label}: raw flow != A X (+ B F_ext) in rows {rows.tolist()}: "
                f"raw {got[rows]}, linear {lin[rows]}, X = {X}, F_ext = {f}"
            )


def column_matrix(raw, n, f=None):
    """The matrix of an affine raw flow, column by column (diagnostics only)."""
    base = np.asarray(raw(np.zeros(n), f), dtype=float)
    return np.column_stack([np.asarray(raw(np.eye(n)[k], f), dtype=float) - base
                            for k in range(n)])


def _draws(rng, n, measured, count=N_STATES):
    states = [rng.standard_normal(n) for _ in range(count)]
    forces = [rng.uniform(-20, 20) if measured else None for _ in range(count)]
    return states, forces


@pytest.mark.parametrize(("model_id", "pset", "dof"), CASES, ids=IDS)
def test_flow_equals_linear_model(model_id, pset, dof):
    values, derived, mats = laws.model_case(model_id, pset, dof)
    rng = np.random.default_rng(laws.stable_seed("flow", model_id, pset, dof))
    impl = laws.implementation(model_id, values, dof=dof, rng=rng)
    measured = model_id in laws.MEASURED

    if model_id == "rigid-1dof-convex":
        assert [str(s) for s in derived.states["convex"]] == impl.states_a
        states, _ = _draws(rng, 4, False)
        check_flow(lambda X, f: impl.xdot_convex(X), mats["A"], None, states,
                   [None] * len(states), label=f"{model_id} A")
        return

    assert [str(s) for s in derived.states["impedance"]] == impl.states_i
    assert [str(s) for s in derived.states["admittance"]] == impl.states_a
    for mode, key in (("i", "A_i"), ("a", "A_a")):
        A = mats[key]
        B = mats.get("B_" + mode) if measured else None
        assert A.shape == (A.shape[0], A.shape[0])
        raw = getattr(impl, "xdot_" + mode)
        if model_id == "rigid-ndof-nonlinear":  # new r, q_0(t), q_ext at every state

            def raw(X, f, _raw=raw):
                impl.new_instant(rng)
                return _raw(X, f)

        states, forces = _draws(rng, A.shape[0], measured)
        check_flow(raw, A, B, states, forces, label=f"{model_id} {pset} {key}")


@pytest.mark.parametrize("pset", ["5.58", "random0"])
def test_flexible_columns_entrywise(pset):
    """Entry-by-entry form of the flow check (an affine flow's columns are A's)."""
    values, _, mats = laws.model_case("flexible-1dof", pset)
    impl = laws.implementation("flexible-1dof", values)
    for mode, key in (("i", "A_i"), ("a", "A_a")):
        A = mats[key]
        cols = column_matrix(lambda X, f, m=mode: getattr(impl, "xdot_" + m)(X, f), A.shape[0])
        scale = np.abs(A).max(axis=1, keepdims=True)
        assert np.all(np.abs(cols - A) <= 1e-9 * scale)


# -- the nonlinear LWR joint: finite differences about the equilibrium --------------------


def fd_jacobian(fun, n, h):
    return np.column_stack([(fun(h * np.eye(n)[k]) - fun(-h * np.eye(n)[k])) / (2 * h)
                            for k in range(n)])


def assert_jacobian(fd, exact, label, rtol=FD_RTOL):
    scale = np.maximum(np.abs(exact).max(axis=1, keepdims=True), 1e-300)
    err = np.abs(fd - exact)
    bad = err > rtol * np.maximum(scale, np.abs(exact))
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise AssertionError(f"{label}[{i},{j}]: finite differences {fd[i, j]!r}, "
                             f"derived {exact[i, j]!r}")


@pytest.mark.slow
@pytest.mark.parametrize("pset", ["6.5", "random0", "random1"])
def test_lwr_linearisation(pset):
    values, derived, mats = laws.model_case("lwr-joint", pset)
    impl = laws.implementation("lwr-joint", values)
    assert [str(s) for s in derived.states["impedance"]] == impl.states_i
    assert [str(s) for s in derived.states["admittance"]] == impl.states_a
    assert -1 <= values["q_0"] <= 1
    assert abs(impl.qbar(impl.theta_star) - impl.q0) < 1e-14  # qbar_l(h_l(q_0)) = q_0
    for theta in impl.theta_star + np.array([-0.3, 0.01, 0.2]):  # Newton converged
        assert abs(impl.h_l(impl.qbar(theta)) - theta) <= 1e-15 * max(1.0, abs(theta)) * 4
    for mode, key in (("i", "A_i"), ("a", "A_a")):
        A, B = mats[key], mats["B_" + mode]
        n = A.shape[0]
        raw = getattr(impl, "xdot_" + mode)
        # the origin (free space) is an equilibrium of the raw closed loop
        assert np.all(np.abs(raw(np.zeros(n), 0.0)) <= 1e-9 * np.abs(A).max(axis=1))
        assert_jacobian(fd_jacobian(lambda X, r=raw: r(X, 0.0), n, 1e-6), A, f"lwr {key}")
        fd_b = (raw(np.zeros(n), 1e-3) - raw(np.zeros(n), -1e-3)) / 2e-3
        assert_jacobian(fd_b[:, None], B, f"lwr B_{mode}")


# -- the checks can fail ---------------------------------------------------------------


@pytest.mark.parametrize(("model_id", "key"), [("rigid-1dof", "A_a"), ("flexible-1dof-pd", "A_i"),
                                               ("rigid-1dof-measured", "B_a"),
                                               ("rigid-ndof-linear", "A_i")])
def test_wrong_matrix_is_detected(model_id, key):
    dof = 2 if model_id in laws.NDOF else None
    values, _, mats = laws.model_case(model_id, "random0", dof)
    rng = np.random.default_rng(laws.stable_seed("mutant", model_id, key))
    impl = laws.implementation(model_id, values, dof=dof, rng=rng)
    mode = key[-1]
    A = mats["A_" + mode].copy()
    B = mats["B_" + mode].copy() if model_id in laws.MEASURED else None
    raw = getattr(impl, "xdot_" + mode)
    states, forces = _draws(rng, A.shape[0], B is not None)
    check_flow(raw, A, B, states, forces)  # the true matrices pass
    target = B if key.startswith("B") else A
    i, j = np.unravel_index(np.argmax(np.abs(target)), target.shape)
    target[i, j] *= 1 + (1e-3 if key.startswith("B") else 1e-6)
    with pytest.raises(AssertionError, match="raw flow"):
        check_flow(raw, A, B, states, forces)


def test_lwr_wrong_linearisation_is_detected():
    values, _, mats = laws.model_case("lwr-joint", "6.5")
    impl = laws.implementation("lwr-joint", values)
    A = mats["A_i"].copy()
    A[3, 2] *= 1 + 1e-4
    fd = fd_jacobian(lambda X: impl.xdot_i(X, 0.0), 4, 1e-6)
    with pytest.raises(AssertionError, match="finite differences"):
        assert_jacobian(fd, A, "lwr A_i")
