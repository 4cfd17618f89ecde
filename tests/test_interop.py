"""python-control interop (hybrid_opt.models.interop) and cross-checks against python-control.

* the modes as continuous systems, the one-period maps as discrete ones (``dt = delta``);
* ``StateSpace.sample`` (ZOH) against the period map (2.28) and the simulator's ZOH pieces;
* ``control.dlyap`` against the Lyapunov certificate (Theorem 2, SDP);
* ``control.acker`` / ``control.place`` against eigenvalue matching (3.55).
"""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest

import hybrid_opt as ho
from hybrid_opt.design import lyapunov_certificate, verify_certificate
from hybrid_opt.digital.laws import model_laws
from hybrid_opt.digital.steps import n_sim, plant_linearisation
from hybrid_opt.models import interop
from hybrid_opt.simulate.run import zoh_discretisation
from symbolic.models import get_spec
from symbolic.numeric import mode_stability, numeric_model, resolve

control = pytest.importorskip("control")

PD = dict(delta=0.05, n=0.5, k_e=100.0, preset="3.26")
pytestmark = pytest.mark.usefixtures("vm_env")  # the CasADi VM: no C compile


def test_modes_are_continuous_systems_with_the_derived_matrices() -> None:
    systems = interop.mode_statespaces("rigid-1dof-measured", preset="3.26", k_e=250.0)
    _, _, mats = numeric_model("rigid-1dof-measured", preset="3.26", overrides={"k_e": 250.0})
    assert set(systems) == {"impedance", "admittance"}
    for mode, (a, b) in (("impedance", ("A_i", "B_i")), ("admittance", ("A_a", "B_a"))):
        sys_ = systems[mode]
        assert sys_.isctime() and not sys_.isdtime()
        np.testing.assert_array_equal(sys_.A, mats[a])
        np.testing.assert_array_equal(sys_.B, mats[b])
        np.testing.assert_array_equal(sys_.C, np.eye(mats[a].shape[0]))
        assert sys_.input_labels == ["F_ext"]
        ev = np.array([complex(*v) for v in mode_stability(mats)[mode]["eigenvalues"]])
        np.testing.assert_allclose(np.sort_complex(sys_.poles()), np.sort_complex(ev),
                                   rtol=1e-9)
    assert systems["admittance"].state_labels == ["e", "edot", "e_d", "edot_d"]
    convex = interop.mode_statespaces("rigid-1dof-convex", preset="2.33", n=0.5)
    assert list(convex) == ["convex"] and convex["convex"].ninputs == 0
    ndof = interop.mode_statespaces("rigid-ndof-linear", dof=2)
    assert ndof["impedance"].nstates == 8 and ndof["impedance"].ninputs == 0


def test_sampled_modes_compose_to_the_period_map() -> None:
    """S_ia (A_a sampled at n delta) S_ai (A_i sampled at (1-n) delta) is A_dis (2.28)."""
    for model, kw in (("rigid-1dof-pd", {**PD, "n": 0.3}),
                      ("flexible-1dof-pd", dict(delta=0.025, n=0.3, k_e=1000.0, preset="5.58"))):
        delta, n, k_e, preset = kw["delta"], kw["n"], kw["k_e"], kw["preset"]
        _, _, mats = numeric_model(model, preset=preset, overrides={"k_e": k_e})
        modes = interop.mode_statespaces(model, preset=preset, k_e=k_e)
        Ei = modes["impedance"].sample((1 - n) * delta, method="zoh").A
        Ea = modes["admittance"].sample(n * delta, method="zoh").A
        A_dis = mats["S_ia"] @ Ea @ mats["S_ai"] @ Ei
        B_dis = mats["S_ia"] @ Ea @ mats["B_ai"]
        point = ho.analyse_point(model, delta=delta, n=n, k_e=k_e, preset=preset)
        np.testing.assert_allclose(point.A_dis, A_dis, rtol=1e-9, atol=1e-11)
        np.testing.assert_allclose(point.B_dis.reshape(-1, 1), B_dis, rtol=1e-9, atol=1e-11)
        des = point.to_statespace()
        assert des.isdtime() and des.dt == delta
        np.testing.assert_array_equal(des.A, point.A_dis)
        assert des.input_labels == ["edot_d"]
        # the phase lengths swapped is a different map: the check can fail
        wrong = mats["S_ia"] @ modes["admittance"].sample((1 - n) * delta).A @ mats["S_ai"] \
            @ modes["impedance"].sample(n * delta).A
        assert not np.allclose(wrong, A_dis, rtol=1e-6)


def test_discrete_response_is_the_map_iterated() -> None:
    point = ho.analyse_point("rigid-1dof", delta=0.05, n=0.2, k_e=100.0, preset="2.33")
    des = point.to_statespace()
    x0 = np.array([1.0, -0.5])
    resp = control.initial_response(des, T=np.arange(6) * 0.05, X0=x0)
    expect = np.column_stack([np.linalg.matrix_power(point.A_dis, k) @ x0 for k in range(6)])
    np.testing.assert_allclose(resp.states, expect, rtol=1e-12, atol=1e-14)


def test_statespace_sample_matches_the_simulators_zoh_pieces() -> None:
    """control's ZOH of the linear plant (with its affine term as a held input) against
    ``zoh_discretisation``, the Phi, Gamma the sampled simulator applies."""
    model, k_e, rest, dt = "flexible-1dof", 1000.0, 0.3, 0.001
    laws = model_laws(model)
    values = resolve(get_spec(model), "5.58", {"k_e": k_e})
    p = np.array([values.get(nm, 1.0) for nm in laws.param_names])
    s = np.zeros(n_sim(laws))
    s[0], s[1] = k_e, rest
    a, b, c0 = (np.array(m) for m in plant_linearisation(model)(np.zeros(laws.nz), 0.0, p, s))
    assert np.abs(c0).max() > 0  # the spring's rest position: an affine term
    nz = laws.nz
    e = zoh_discretisation(a, b, c0, dt)
    phi = e[:nz * nz].reshape((nz, nz), order="F")
    gamma = e[nz * nz:].reshape((nz, -1), order="F")
    d = control.ss(a, np.column_stack([b, c0]), np.eye(nz), 0).sample(dt, method="zoh")
    np.testing.assert_allclose(phi, d.A, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(gamma, d.B, rtol=1e-10, atol=1e-13)
    # and a wrong hold (first-order hold) differs, so the comparison can fail
    foh = control.ss(a, np.column_stack([b, c0]), np.eye(nz), 0).sample(dt, method="foh")
    assert not np.allclose(gamma, foh.B, rtol=1e-8, atol=0)


def test_dlyap_reproduces_the_sdp_certificate() -> None:
    """The SDP's P solves A^T P A - P + Q = 0 with its own Q > 0; dlyap recovers P."""
    cert = lyapunov_certificate("rigid-1dof-pd", **PD, gain="moore-penrose")
    assert cert["certified"]
    A, P = cert["A_closed"], np.asarray(cert["P"])
    Q = P - A.T @ P @ A
    Q = 0.5 * (Q + Q.T)
    assert np.linalg.eigvalsh(Q).min() > 0
    np.testing.assert_allclose(control.dlyap(A.T, Q), P, rtol=1e-8,
                               atol=1e-10 * np.abs(P).max())
    # dlyap's own certificate (Q = I) passes the project's verification
    assert verify_certificate(control.dlyap(A.T, np.eye(A.shape[0])), [A])["certified"]


def test_dlyap_common_certificate_over_a_range() -> None:
    cert = lyapunov_certificate("rigid-1dof-pd", delta=0.05, n=0.5, k_e=(0.0, 500.0),
                                preset="3.26", gain="moore-penrose", ke_points=5)
    assert cert["certified"]
    P = np.asarray(cert["P"])
    for k_e in cert["k_e"]:
        A = ho.moore_penrose_gain("rigid-1dof-pd", delta=0.05, n=0.5, k_e=k_e,
                                  preset="3.26").A_closed
        Q = P - A.T @ P @ A
        np.testing.assert_allclose(control.dlyap(A.T, 0.5 * (Q + Q.T)), P, rtol=1e-7,
                                   atol=1e-9 * np.abs(P).max())


def test_dlyap_has_no_certificate_where_the_loop_is_unstable() -> None:
    point = ho.analyse_point("rigid-1dof", delta=0.05, n=0.2, k_e=177828.0, preset="2.33")
    assert point.spectral_radius > 1
    cert = lyapunov_certificate("rigid-1dof", delta=0.05, n=0.2, k_e=177828.0, preset="2.33")
    assert not cert["certified"]
    X = control.dlyap(point.A_dis.T, np.eye(2))  # exists (no eigenvalue pair with product 1)
    assert np.linalg.eigvalsh(0.5 * (X + X.T)).min() < 0  # but it is not positive definite
    assert not verify_certificate(X, [point.A_dis])["certified"]


@pytest.mark.parametrize("model,kw", [
    ("rigid-1dof-pd", PD),
    ("flexible-1dof-pd", dict(delta=0.025, n=0.5, k_e=1000.0, preset="5.58")),
])
def test_acker_and_place_agree_with_eigen_match(model: str, kw: dict) -> None:
    g = ho.eigen_match_gain(model, method="ackermann", **kw)
    A, B = g.A_dis, g.B_dis.reshape(-1, 1)
    poles = np.linalg.eigvals(g.A_d)
    K_acker = -np.asarray(control.acker(A, B, poles)).reshape(-1)  # control: A - B K
    K_ei = g.K_ei.reshape(-1)
    scale = np.abs(K_ei).max()
    np.testing.assert_allclose(K_ei, K_acker, rtol=1e-6, atol=1e-8 * scale)
    if len(set(np.round(poles, 9))) == len(poles):  # place needs distinct poles
        K_place = -np.asarray(control.place(A, B, poles)).reshape(-1)
        np.testing.assert_allclose(K_ei, K_place, rtol=1e-5, atol=1e-7 * scale)
    closed = g.to_statespace(closed=True)
    assert closed.ninputs == 0 and closed.dt == kw["delta"]
    np.testing.assert_allclose(np.sort_complex(closed.poles()), np.sort_complex(poles),
                               rtol=1e-6, atol=1e-9)
    # another pole set gives another gain: the comparison can fail
    K_other = -np.asarray(control.acker(A, B, 0.9 * poles)).reshape(-1)
    assert not np.allclose(K_ei, K_other, rtol=1e-3)


def test_design_result_open_and_closed() -> None:
    g = ho.moore_penrose_gain("rigid-1dof-pd", **PD)
    open_ = g.to_statespace()
    np.testing.assert_array_equal(open_.A, g.A_dis)
    np.testing.assert_array_equal(open_.B.reshape(-1), g.B_dis.reshape(-1))
    closed = control.feedback(open_, control.ss([], [], [], g.K_h.reshape(1, -1), dt=PD["delta"]),
                              sign=1)  # u = K_h X: positive feedback of the full state
    np.testing.assert_allclose(closed.A, g.A_closed, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(g.to_statespace(closed=True).A, g.A_closed)


def test_lifted_map_object_is_a_discrete_system() -> None:
    phi = np.diag([0.5, 0.25, 0.0])
    lifted = types.SimpleNamespace(phi=phi, delta=0.05, state_names=("x", "xdot", "u_held"))
    sys_ = interop.to_statespace(lifted)
    assert sys_.dt == 0.05 and sys_.state_labels == ["x", "xdot", "u_held"]
    np.testing.assert_array_equal(sys_.A, phi)


def test_lifted_map_of_the_digital_loop() -> None:
    lifted_mod = pytest.importorskip("hybrid_opt.digital.lifted")  # issue 11 (branch i11a)
    lm = lifted_mod.lifted_map("rigid-1dof", delta=0.05, n=0.5, k_e=100.0, sample_time=0.001,
                               preset="2.33")
    sys_ = interop.to_statespace(lm)
    assert sys_.dt == 0.05
    np.testing.assert_array_equal(sys_.A, lm.phi)
    np.testing.assert_array_equal(lm.to_statespace().A, lm.phi)


def test_bad_input_and_missing_control(monkeypatch) -> None:
    with pytest.raises(interop.InteropError, match="no state-space form"):
        interop.to_statespace(3.0)
    with pytest.raises(interop.InteropError, match="delta must be > 0"):
        interop.period_statespace(np.eye(2), delta=0.0)
    point = ho.analyse_point("rigid-1dof", delta=0.05, n=0.5, k_e=100.0)
    with pytest.raises(interop.InteropError, match="no closed loop"):
        interop.to_statespace(point, closed=True)
    monkeypatch.setitem(sys.modules, "control", None)  # import control -> ImportError
    with pytest.raises(interop.InteropError, match=r"pip install 'hybrid-opt\[control\]'"):
        interop.statespace(np.eye(2))
    assert isinstance(interop.InteropError("x"), ho.HybridOptError)


def test_mode_stability_breaks_real_part_ties_by_the_imaginary_part():
    """Equal real parts (a conjugate pair, or two joints with the same impedance): the
    slowest eigenvalue is the one with the larger imaginary part whatever order LAPACK
    returns them in (the golden N-DOF output flipped between builds before)."""
    from symbolic.numeric import mode_stability

    block = np.array([[0.0, 1.0], [-200.0, -14.0]])  # -7 +- 12.29j
    other = np.array([[0.0, 1.0], [-100.0, -14.0]])  # -7 +- 7.14j
    z = np.zeros((2, 2))
    for A in (np.block([[block, z], [z, other]]), np.block([[other, z], [z, block]])):
        s = mode_stability({"A_i": A})["impedance"]
        assert s["slowest_eigenvalue"] == pytest.approx([-7.0, np.sqrt(151.0)])
        assert s["fastest_eigenvalue"] == pytest.approx([-7.0, -np.sqrt(151.0)])
