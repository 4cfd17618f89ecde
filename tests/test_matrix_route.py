"""The matrix route (hybrid_opt.models.ndof.route) against the symbolic route and the raw laws.

* N = 1, 2, 3 against the symbolic route: ``tests/test_matrix_route_symbolic.py``.
* N = 7 and 10 with random SPD matrices: the flows ``A_i X``, ``A_a X`` equal this suite's
  own numpy implementation of the laws (``tests/laws.py``), and the reset ``S_ai`` makes
  the control torque and its rate continuous there (for the nonlinear model with random
  M(q), C, G, r, q_0(t) at every draw); a perturbed matrix fails.
* ``ke_family`` is affine in ``s`` (k_e = s E) and refuses bad input in one line.
"""

from __future__ import annotations

import laws
import numpy as np
import pytest

from hybrid_opt.models.ndof.resolve import MAX_DOF, check_dof, ke_family, matrix_model
from hybrid_opt.models.ndof.route import DerivationError
from symbolic.errors import HybridOptError


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(np.abs(a).max(), np.abs(b).max(), 1e-300))


class Oracle:
    """Random draws of states (and nonlinear instants) on tests/laws.py's implementation."""

    def __init__(self, model_id: str, dof: int, index: int) -> None:
        self.values = laws.random_parameters(model_id, index, dof)
        self.mm = matrix_model(model_id, dof=dof, overrides=self.values)
        self.rng = np.random.default_rng(laws.stable_seed("matrix-route", model_id, dof))
        self.impl = laws.implementation(model_id, self.mm.values, dof=dof, rng=self.rng)
        self.nonlinear = isinstance(self.impl, laws.RigidNNonlinear)

    def draw(self):
        if self.nonlinear:
            self.impl.new_instant(self.rng)
        return self.rng.standard_normal(self.mm.matrices["A_i"].shape[0])

    def flow_error(self, key: str, A: np.ndarray) -> float:
        raw = self.impl.xdot_i if key == "A_i" else self.impl.xdot_a
        err = 0.0
        for _ in range(3):
            X = self.draw()
            err = max(err, _rel(raw(X), A @ X))
        return err

    def reset_error(self, S_ai: np.ndarray) -> float:
        err = 0.0
        for _ in range(3):
            X = self.draw()
            Xa = S_ai @ X
            err = max(err, _rel(self.impl.force_i(X), self.impl.force_a(Xa)),
                      _rel(self.impl.force_rate_i(X), self.impl.force_rate_a(Xa)))
        return err


@pytest.mark.parametrize("model_id", ["rigid-ndof-linear", "rigid-ndof-nonlinear"])
@pytest.mark.parametrize(("dof", "index"), [(7, 0), (10, 1)])
def test_raw_laws_at_large_dof(model_id, dof, index):
    o = Oracle(model_id, dof, index)
    m = o.mm.matrices
    assert m["A_i"].shape == (4 * dof, 4 * dof)
    for key in ("A_i", "A_a"):
        assert o.flow_error(key, m[key]) < 1e-9, key
    assert o.reset_error(m["S_ai"]) < 1e-9
    np.testing.assert_array_equal(m["S_ia"], np.eye(4 * dof))
    # a perturbed matrix is caught
    bad = m["A_a"].copy()
    bad[dof + 1, 2] += 1e-3 * np.abs(bad[dof + 1]).max()
    assert o.flow_error("A_a", bad) > 1e-7
    bad = m["S_ai"].copy()
    bad[3 * dof, dof] += 1e-3 * max(1.0, abs(bad[3 * dof, dof]))
    assert o.reset_error(bad) > 1e-7


def test_desired_impedance():
    """A_des on (e, edot): M_theta eddot + D_theta edot + (K_theta + k_e) e = 0 (4.2)."""
    o = Oracle("rigid-ndof-linear", 7, 0)
    v, n = o.mm.values, 7
    A = o.mm.matrices["A_des"]
    X = o.rng.standard_normal(2 * n)
    e, ed = X[:n], X[n:]
    edd = np.linalg.solve(v["M_theta"], -v["D_theta"] @ ed - (v["K_theta"] + v["k_e"]) @ e)
    assert _rel(A @ X, np.concatenate([ed, edd])) < 1e-12


def test_ke_family_is_affine_in_s():
    E = laws.spd(np.random.default_rng(3), 4, 0.5, 2.0)
    fam = ke_family("rigid-ndof-linear", dof=4, ke_shape=E)
    direct = matrix_model("rigid-ndof-linear", dof=4, k_e=2.5e3 * E).matrices
    for k, want in direct.items():
        assert _rel(fam.at(2.5e3)[k], want) < 1e-12, k
    assert fam.stack("A_a", [0.0, 1.0]).shape == (2, 16, 16)


@pytest.mark.parametrize("bad", [0, 13, 2.5, True])
def test_dof_range(bad):
    with pytest.raises(HybridOptError, match=f"1..{MAX_DOF}"):
        check_dof(bad)


def test_bad_input_one_line():
    with pytest.raises(HybridOptError, match="positive-definite"):
        matrix_model("rigid-ndof-linear", dof=3, overrides={"M": -np.eye(3)})
    with pytest.raises(HybridOptError, match="3x3"):
        matrix_model("rigid-ndof-linear", dof=3, k_e=np.ones((2, 2)))
    with pytest.raises(HybridOptError, match="no matrix route"):
        matrix_model("rigid-1dof", dof=1)
    assert issubclass(DerivationError, HybridOptError)


def test_expm_stack_against_scipy():
    """Pade-13 on stacks (own squaring count per matrix) = scipy.linalg.expm, one by one."""
    import scipy.linalg

    from hybrid_opt.continuous.ndof_rho import expm_stack

    fam = ke_family("rigid-ndof-linear", dof=5)
    rng = np.random.default_rng(7)
    stacks = [fam.stack("A_a", np.geomspace(1.0, 1e7, 6)) * 0.03,
              fam.stack("A_i", [0.0, 1e3, 1e6]) * 0.05,
              rng.standard_normal((4, 9, 9)) * [[[0.1]], [[1.0]], [[10.0]], [[100.0]]],
              np.zeros((2, 3, 3))]
    for A in stacks:
        got = expm_stack(A)
        for a, g in zip(A, got, strict=True):
            want = scipy.linalg.expm(a)
            assert np.abs(g - want).max() <= 1e-12 * max(1.0, np.abs(want).max())
    a = stacks[0][2]
    assert np.abs(expm_stack(a * 1.0001) - scipy.linalg.expm(a)).max() > 1e-8
