"""Moore-Penrose ``K_h`` of ``rigid-ndof-linear`` with ``edot_d`` freed
(:mod:`hybrid_opt.design.arms.rigid`, issue 12 item 1), against this suite's own laws.

* the freed reset keeps the torque (4.5) continuous for every ``edot_d`` (4.21) and its
  rate only at the thesis's value (4.22): checked on ``tests/laws.py``'s implementation;
* ``A_dis' + B_dis K_h`` is the raw closed loop over one period: the laws integrated by
  ``scipy.integrate.solve_ivp`` with the reset ``edot_d = K_h X_i(t_k)`` applied;
* ``K_h`` minimises ``|W A_closed - A_d W|_F`` (a perturbed gain does worse);
* the CLI prints the library's gain; N = 12 works.
"""

from __future__ import annotations

import json

import laws
import numpy as np
import pytest
import scipy.integrate

from hybrid_opt.cli import main
from hybrid_opt.design import DesignError
from hybrid_opt.design.arms.rigid import rigid_ndof_gain
from hybrid_opt.models.ndof.resolve import matrix_model

DOF, DELTA, N_ADM = 3, 0.05, 0.6


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / max(np.abs(a).max(), np.abs(b).max(), 1e-300))


@pytest.fixture(scope="module")
def case():
    values = laws.random_parameters("rigid-ndof-linear", 1, DOF)
    over = {k: v for k, v in values.items() if k != "k_e"}
    over["K_p"] = laws.spd(np.random.default_rng(3), DOF, 1e3, 1e4)  # a few steps per period
    r = rigid_ndof_gain(delta=DELTA, n=N_ADM, k_e=values["k_e"], dof=DOF, overrides=over)
    rng = np.random.default_rng(laws.stable_seed("rigid-ndof-gain", DOF))
    impl = laws.implementation("rigid-ndof-linear", r.values, dof=DOF, rng=rng)
    return r, impl, rng


def test_free_reset_keeps_the_torque_not_its_rate(case):
    r, impl, rng = case
    free = np.flatnonzero(r.B_ai.any(axis=1))
    for _ in range(3):
        X, u = rng.standard_normal(4 * DOF), rng.standard_normal(DOF)
        Xa = r.S_ai_free @ X + r.B_ai @ u
        assert _rel(impl.force_i(X), impl.force_a(Xa)) < 1e-9  # (4.21)
        assert _rel(impl.force_rate_i(X), impl.force_rate_a(Xa)) > 1e-6  # (4.22) dropped
        S_ai = matrix_model("rigid-ndof-linear", dof=DOF, overrides=r.values).matrices["S_ai"]
        u_thesis = (S_ai @ X)[free]
        Xt = r.S_ai_free @ X + r.B_ai @ u_thesis
        assert _rel(impl.force_rate_i(X), impl.force_rate_a(Xt)) < 1e-8


def test_closed_map_is_the_raw_loop_over_one_period(case):
    r, impl, rng = case
    X0 = rng.standard_normal(4 * DOF)
    opts = {"method": "DOP853", "rtol": 1e-11, "atol": 1e-13}
    Xs = scipy.integrate.solve_ivp(lambda t, x: impl.xdot_i(x), (0.0, (1 - N_ADM) * DELTA),
                                   X0, **opts).y[:, -1]
    Xa = r.S_ai_free @ Xs + r.B_ai @ (r.K_h @ X0)  # edot_d = K_h X_i(t_k) (3.59)
    X1 = scipy.integrate.solve_ivp(lambda t, x: impl.xdot_a(x), (0.0, N_ADM * DELTA), Xa,
                                   **opts).y[:, -1]  # S_ia = I (4.30)
    assert _rel(X1, r.A_closed @ X0) < 1e-7
    assert _rel(X1, r.A_dis @ X0) > 1e-4  # not the thesis's map
    # the switch-time form of the gain (3.94) gives the same reset
    assert _rel(r.K_switch @ Xs, r.K_h @ X0) < 1e-8


def test_gain_is_the_least_squares_minimiser(case):
    r, _, rng = case
    W = np.eye(4 * DOF)[: 2 * DOF]

    def residual(K):
        return np.linalg.norm(W @ (r.A_free + r.B_dis @ K) - r.A_d @ W)

    best = residual(r.K_h)
    for _ in range(3):
        assert residual(r.K_h + 1e-3 * rng.standard_normal(r.K_h.shape)) > best
    assert r.spectral_radius_closed < 1


def test_cli_prints_the_library_gain(capsys):
    code = main(["design", "rigid-ndof-linear", "--method", "moore-penrose", "--dof", "2",
                 "--n", "0.5", "--ke", "1000", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    doc = json.loads(out)
    ref = rigid_ndof_gain(delta=0.05, n=0.5, k_e=1000.0, dof=2)
    np.testing.assert_allclose(np.array(doc["K_h"]), ref.K_h, rtol=1e-12, atol=1e-12)
    assert doc["spectral_radius_thesis"] == pytest.approx(ref.spectral_radius_thesis)


def test_dof_12_and_bad_input():
    r = rigid_ndof_gain(delta=0.05, n=0.7, k_e=1e3, dof=12)
    assert r.K_h.shape == (12, 48) and np.isfinite(r.spectral_radius_closed)
    with pytest.raises(DesignError, match="n must be > 0"):
        rigid_ndof_gain(delta=0.05, n=0.0, dof=2)
    with pytest.raises(DesignError, match="rigid-ndof-linear"):
        rigid_ndof_gain("rigid-ndof-nonlinear", delta=0.05, n=0.5, dof=2)
