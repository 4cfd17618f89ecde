"""The flexible N-DOF arm on the matrix route (:mod:`hybrid_opt.models.ndof.flexible`).

* N = 1: the route's matrices equal ``flexible-1dof-pd``'s (PD) and ``flexible-1dof``'s
  (P, force-rate reset) at 40 random parameter sets each (``m != M_theta``, ``m_hat != m``);
* N = 2, 3, 7, random coupled matrices: ``Xdot = A X`` of the raw laws of
  ``tests/flexible_ndof_laws.py`` in both modes, ``tau_m`` (and its rate) continuous
  across the reset, ``A_des_passive`` the raw impedance flow with ``M_hat = M``;
* gravity, N = 2: the raw nonlinear two-link arm linearised by central differences, the
  reset continuous to first order;
* N = 7 is a 28-state impedance / 42-state admittance model derived in well under a second.
"""

from __future__ import annotations

import flexible_ndof_laws as fl
import laws
import numpy as np
import pytest
from test_flexible_ndof import check_first_order_reset, check_linear_reset
from test_raw_laws import assert_jacobian, check_flow, fd_jacobian

pytest.importorskip("hybrid_opt.models.ndof.resolve")

from hybrid_opt.models.ndof.flexible import declare  # noqa: E402, I001
from hybrid_opt.models.ndof.resolve import matrix_model, parameter_spec  # noqa: E402
from hybrid_opt.models.ndof.route import derive_matrices  # noqa: E402
from symbolic.numeric import numeric_model, resolve  # noqa: E402

N_SETS = 40


def _route(values, dof, admittance="pd", gravity=False):
    return derive_matrices(declare(values, dof, gravity=gravity, admittance=admittance))


@pytest.mark.parametrize(("admittance", "model"), [("pd", "flexible-1dof-pd"),
                                                    ("p", "flexible-1dof")])
def test_n1_equals_flexible_1dof(admittance, model):
    spec = parameter_spec("flexible-ndof-linear", 1)
    for index in range(N_SETS):
        over = fl.random_parameters(index, 1)
        one = {("m" if k == "M" else k.replace("M_hat", "m_hat")): float(v[0, 0])
               for k, v in over.items()}
        assert one["m"] != one["M_theta"] and one["m_hat"] != one["m"]
        _, _, theirs = numeric_model(model, overrides=one)
        ours = _route(resolve(spec, None, over), 1, admittance)
        common = set(ours) & set(theirs)
        assert {"A_i", "A_a", "S_ai", "S_ia", "A_des_passive", "A_des_rigid", "C"} <= common
        assert ("B_ai" in ours) == ("B_ai" in theirs) == (admittance == "pd")
        for k in common:
            scale = np.abs(theirs[k]).max()
            np.testing.assert_allclose(ours[k], theirs[k], rtol=1e-11, atol=1e-12 * scale,
                                       err_msg=f"{model} {k} set {index}")


def _case(dof, admittance, index=0):
    spec = parameter_spec("flexible-ndof-linear", dof)
    values = resolve(spec, None, fl.random_parameters(index, dof))
    rng = np.random.default_rng(laws.stable_seed("route", dof, admittance, index))
    impl = fl.FlexibleN(values, dof, rng.uniform(-1, 1, dof), admittance=admittance)
    return values, _route(values, dof, admittance), impl, rng


@pytest.mark.parametrize("dof", [2, 3, 7])
@pytest.mark.parametrize("admittance", ["pd", "p"])
def test_raw_laws(dof, admittance):
    values, mats, impl, rng = _case(dof, admittance)
    ni, na = 4 * dof, 6 * dof
    assert mats["A_i"].shape == (ni, ni) and mats["A_a"].shape == (na, na)
    for mode in ("i", "a"):
        A = mats["A_" + mode]
        states = [rng.standard_normal(A.shape[0]) for _ in range(6)]
        check_flow(getattr(impl, "xdot_" + mode), A, None, states, [None] * 6,
                   label=f"N={dof} {admittance} A_{mode}")
    pd = admittance == "pd"
    draws = [(rng.standard_normal(ni), rng.uniform(-50, 50, dof) if pd else None)
             for _ in range(4)]
    check_linear_reset(impl, mats, draws, rate=not pd)
    # the desired passive behaviour: the raw impedance flow with the model exact
    exact = fl.FlexibleN({**values, "M_hat": values["M"]}, dof, impl.q0, admittance=admittance)
    states = [rng.standard_normal(ni) for _ in range(4)]
    check_flow(exact.xdot_i, mats["A_des_passive"], None, states, [None] * 4,
               label="A_des_passive")
    with pytest.raises(AssertionError, match="raw flow"):  # M_hat != M: not the desired one
        check_flow(impl.xdot_i, mats["A_des_passive"], None, states, [None] * 4)


def test_gravity_route_linearises_the_two_link_arm():
    rng = np.random.default_rng(laws.stable_seed("route gravity"))
    dyn = laws.Dynamics(2, rng)
    q0 = rng.uniform(-1.2, 1.2, 2)
    G = np.column_stack([laws.directional(dyn.G, q0, np.eye(2)[k]) for k in range(2)])
    over = fl.random_parameters(5, 2, gravity=True)
    over.update({"M": dyn.M(q0), "M_hat": dyn.M(q0) * 0.9, "G": (G + G.T) / 2})
    mm = matrix_model("flexible-ndof-nonlinear", dof=2, overrides=over)
    impl = fl.FlexibleN(mm.values, 2, q0, dyn=dyn)
    for key, raw in (("A_i", impl.xdot_i), ("A_a", impl.xdot_a)):
        A = mm.matrices[key]
        assert_jacobian(fd_jacobian(raw, A.shape[0], 1e-6), A, f"route gravity {key}")
    check_first_order_reset(impl, mm.matrices, rng)  # tau_m continuous to first order
    lin = matrix_model("flexible-ndof-linear", dof=2,
                       overrides={k: v for k, v in over.items() if k != "G"})
    assert np.abs(lin.matrices["A_i"] - mm.matrices["A_i"]).max() > 1.0  # gravity matters


def test_n7_defaults():
    mm = matrix_model("flexible-ndof-linear", dof=7)
    assert mm.matrices["A_a"].shape == (42, 42) and mm.matrices["B_ai"].shape == (42, 7)
    assert mm.states["admittance"][-1] == "edot_d_7"
    # default parameters are the 5.58 joint on every axis: block-diagonal copies of N = 1
    one = matrix_model("flexible-ndof-linear", dof=1).matrices["A_a"]
    idx = [k * 7 + 3 for k in range(6)]  # joint 4's states
    np.testing.assert_allclose(mm.matrices["A_a"][np.ix_(idx, idx)], one, rtol=1e-12)
