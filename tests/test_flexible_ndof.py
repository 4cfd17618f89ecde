"""The N-DOF flexible-joint matrices against the raw laws of ``tests/flexible_ndof_laws.py``.

* linear, N = 2, random coupled SPD / general matrices, PD (5.60) and P (5.24) forms:
  ``Xdot = A X`` of the raw closed loop at random states, in both modes;
* resets: ``tau_m`` continuous at the switch for any free ``edot_d`` (PD), ``tau_m`` and
  ``dtau_m/dt`` (controller's model, ``M -> M_hat``) continuous (P);
* nonlinear (gravity), N = 2: a planar two-link arm with gravity (``laws.Dynamics``) at a
  random configuration; ``M = M(q*)``, ``G = dg/dq(q*)`` passed as parameters; the raw
  nonlinear loop (Newton's ``qbar``, Coriolis, ``M(q)``) linearised by central differences
  equals A_i, A_a, and the reset is continuous to first order;
* perturbed entries are caught.
"""

from __future__ import annotations

from functools import cache

import flexible_ndof_laws as fl
import laws
import numpy as np
import pytest
from test_raw_laws import assert_jacobian, check_flow, fd_jacobian

from symbolic.models.flexible_ndof import flexible_ndof_linear, flexible_ndof_nonlinear
from symbolic.numeric import derive_numeric, resolve, substitution

DOF = 2


def _numeric(spec, overrides):
    values = resolve(spec, None, overrides)
    derived, mats = derive_numeric(spec, substitution(spec, values))
    return values, derived, mats


@cache
def linear_case(admittance: str, index: int = 0):
    over = fl.random_parameters(index, DOF)
    values, derived, mats = _numeric(flexible_ndof_linear(DOF, admittance), over)
    rng = np.random.default_rng(laws.stable_seed("flex-ndof", admittance, index))
    impl = fl.FlexibleN(values, DOF, rng.uniform(-1, 1, DOF), admittance=admittance)
    return values, derived, mats, impl, rng


@cache
def gravity_case(index: int = 0):
    rng = np.random.default_rng(laws.stable_seed("flex-ndof-gravity", index))
    dyn = laws.Dynamics(DOF, rng)
    q0 = rng.uniform(-1.2, 1.2, DOF)
    G = np.column_stack([laws.directional(dyn.G, q0, np.eye(DOF)[k]) for k in range(DOF)])
    over = fl.random_parameters(index, DOF, gravity=True)
    over.update({"M": dyn.M(q0), "M_hat": dyn.M(q0) * 1.1, "G": (G + G.T) / 2})
    values, derived, mats = _numeric(flexible_ndof_nonlinear(DOF), over)
    impl = fl.FlexibleN(values, DOF, q0, dyn=dyn)
    return values, derived, mats, impl, rng, G


def _states(rng, n, count=8):
    return [rng.standard_normal(n) for _ in range(count)], [None] * count


@pytest.mark.slow
@pytest.mark.parametrize("admittance", ["pd", "p"])
def test_linear_flows(admittance):
    _, derived, mats, impl, rng = linear_case(admittance)
    assert [str(s) for s in derived.states["impedance"]] == impl.states_i
    assert [str(s) for s in derived.states["admittance"]] == impl.states_a
    assert derived.exact
    for mode in ("i", "a"):
        A = mats["A_" + mode]
        states, forces = _states(rng, A.shape[0])
        check_flow(getattr(impl, "xdot_" + mode), A, None, states, forces,
                   label=f"{admittance} A_{mode}")


def _post(mats, x_i, u):
    x_a = mats["S_ai"] @ x_i
    return x_a + mats["B_ai"] @ u if "B_ai" in mats else x_a


def _continuous(before, after, what, rtol=1e-9):
    before, after = np.asarray(before), np.asarray(after)
    scale = max(np.abs(before).max(), np.abs(after).max())
    if np.abs(after - before).max() > rtol * scale:
        raise AssertionError(f"{what} not continuous: {before} vs {after}")


def check_linear_reset(impl, mats, draws, *, rate: bool):
    for x_i, u in draws:
        x_a = _post(mats, x_i, u)
        _continuous(impl.force_i(x_i), impl.force_a(x_a), "tau_m")
        if rate:
            _continuous(impl.force_rate_i(x_i), impl.force_rate_a(x_a), "dtau_m/dt")


@pytest.mark.parametrize("admittance", ["pd", "p"])
def test_linear_reset(admittance):
    _, derived, mats, impl, rng = linear_case(admittance)
    ni, na = len(impl.states_i), len(impl.states_a)
    np.testing.assert_array_equal(mats["S_ia"], np.eye(ni, na))
    np.testing.assert_array_equal(mats["S_ai"][:ni], np.eye(ni))
    pd = admittance == "pd"
    assert ("B_ai" in mats) == pd
    draws = [(rng.standard_normal(ni), rng.uniform(-50, 50, DOF) if pd else None)
             for _ in range(6)]
    if pd:  # edot_d is the free input itself, any value keeps tau_m continuous
        np.testing.assert_array_equal(mats["B_ai"][ni + DOF:], np.eye(DOF))
        np.testing.assert_array_equal(mats["S_ai"][ni + DOF:], 0)
    check_linear_reset(impl, mats, draws, rate=not pd)
    # perturbed reset rows are caught
    for j in range(ni, na):
        row = mats["S_ai"][j]
        if not np.any(row):
            continue
        k = int(np.argmax(np.abs(row)))
        wrong = dict(mats, S_ai=mats["S_ai"].copy())
        wrong["S_ai"][j, k] *= 1 + 1e-3
        with pytest.raises(AssertionError, match="not continuous"):
            check_linear_reset(impl, wrong, draws, rate=not pd)
    if pd:
        wrong = dict(mats, B_ai=mats["B_ai"].copy())
        wrong["B_ai"][ni, 0] += 1e-3 * max(1.0, abs(wrong["B_ai"][ni, 0]))
        with pytest.raises(AssertionError, match="not continuous"):
            check_linear_reset(impl, wrong, draws, rate=False)


def test_linear_wrong_matrix_is_detected():
    _, _, mats, impl, rng = linear_case("pd")
    A = mats["A_a"].copy()
    i, j = np.unravel_index(np.argmax(np.abs(A)), A.shape)
    A[i, j] *= 1 + 1e-6
    states, forces = _states(rng, A.shape[0])
    with pytest.raises(AssertionError, match="raw flow"):
        check_flow(impl.xdot_a, A, None, states, forces)


def test_desired_rigid_block():
    """A_des_rigid_block: M_theta eddot + D_theta edot + (K_theta + k_e) e = 0 (5.100)."""
    values, _, mats, _, _ = linear_case("pd")
    Mt_inv = np.linalg.inv(values["M_theta"])
    block = np.block([[np.zeros((DOF, DOF)), np.eye(DOF)],
                      [-Mt_inv @ (values["K_theta"] + values["k_e"]), -Mt_inv @ values["D_theta"]]])
    np.testing.assert_allclose(mats["A_des_rigid_block"], block, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(mats["C"], np.eye(2 * DOF, 4 * DOF))


@pytest.mark.slow
def test_gravity_linearisation():
    values, derived, mats, impl, _, G = gravity_case()
    assert np.abs(G - G.T).max() <= 1e-9 * np.abs(G).max()  # g = grad V
    assert np.abs(values["G"]).max() > 1.0  # gravity matters here
    for mode, key in (("i", "A_i"), ("a", "A_a")):
        A = mats[key]
        n = A.shape[0]
        raw = getattr(impl, "xdot_" + mode)
        scale = np.abs(A).max(axis=1)
        assert np.all(np.abs(raw(np.zeros(n))) <= 1e-9 * scale)  # the equilibrium
        assert_jacobian(fd_jacobian(raw, n, 1e-6), A, f"gravity {key}")


def check_first_order_reset(impl, mats, rng, draws=4):
    """d/ds [tau_a(s X_a) - tau_i(s X_i)] = 0 at s = 0 (central differences)."""
    ni = len(impl.states_i)

    def slopes(x_i, u, h=1e-5):
        def jump(s):
            return impl.force_a(s * _post(mats, x_i, u)) - impl.force_i(s * x_i)

        def ref(s):
            return impl.force_i(s * x_i)

        return (jump(h) - jump(-h)) / (2 * h), (ref(h) - ref(-h)) / (2 * h)

    for _ in range(draws):
        d, s = slopes(rng.standard_normal(ni), rng.uniform(-5, 5, impl.n))
        if np.abs(d).max() > 1e-7 * np.abs(s).max():
            raise AssertionError(f"tau_m jumps to first order: {d} (scale {s})")


def test_gravity_reset_first_order():
    _, _, mats, impl, rng, _ = gravity_case()
    ni = len(impl.states_i)
    assert np.abs(impl.force_a(np.zeros(len(impl.states_a)))
                  - impl.force_i(np.zeros(ni))).max() < 1e-9  # q_d = q_0 at the equilibrium
    check_first_order_reset(impl, mats, rng)
    wrong = dict(mats, S_ai=mats["S_ai"].copy())
    k = int(np.argmax(np.abs(wrong["S_ai"][ni])))
    wrong["S_ai"][ni, k] *= 1 + 1e-3
    with pytest.raises(AssertionError, match="first order"):
        check_first_order_reset(impl, wrong, rng)


@pytest.mark.slow
def test_gravity_free_limit_is_linear():
    """G = 0 (and M constant): the gravity model's matrices are the linear model's."""
    values, _, lin, _, _ = linear_case("pd")
    over = {k: v for k, v in values.items()}
    _, _, grav = _numeric(flexible_ndof_nonlinear(DOF), {**over, "G": 0.0})
    for k in lin:
        np.testing.assert_allclose(grav[k], lin[k], rtol=1e-12, atol=1e-12 * np.abs(lin[k]).max(),
                                   err_msg=k)
