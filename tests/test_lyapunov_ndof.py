"""Lyapunov certificates (Theorem 2, (3.4)-(3.18)) of the N-DOF rigid model on the matrix route.

At ``n < 1`` the switch overwrites the reference states (``S_ai`` keeps only the plant's
``e, edot``), so ``A_dis`` has exactly zero columns there; the batched exponential leaves
~1e-16 of rounding in them.  The SDP's power-of-two balancing used to scale those states
by ~2^25, leaving ``P`` ~1e-15 on them in the original coordinates (not certified).  Here:

* the dof-3 certificate at ``n = 0.5`` is found (library and CLI);
* it is verified independently: ``A_dis`` rebuilt from the model's matrices with
  ``scipy.linalg.expm``, ``P > 0`` and ``A^T P A - P < 0`` by ``scipy.linalg.eigh`` and by
  Cholesky, and ``V`` decreasing along iterates; a perturbed ``P`` (the old failure: the
  reference block scaled to 1e-15) and a perturbed map fail.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.linalg

from hybrid_opt.cli import main
from hybrid_opt.design.lyapunov import certify_maps, lyapunov_certificate
from hybrid_opt.models.ndof.resolve import matrix_model

PT = {"delta": 0.05, "n": 0.5, "k_e": 100.0}
DOF = 3


@pytest.fixture(scope="module")
def cert():
    return lyapunov_certificate("rigid-ndof-linear", dof=DOF, **PT)


def _a_dis_scipy(dof: int, delta: float, n: float, k_e: float) -> np.ndarray:
    """(2.28) from the model's matrices, with scipy's expm (not the batched one)."""
    m = matrix_model("rigid-ndof-linear", dof=dof, k_e=k_e).matrices
    return (m["S_ia"] @ scipy.linalg.expm(m["A_a"] * n * delta) @ m["S_ai"]
            @ scipy.linalg.expm(m["A_i"] * (1.0 - n) * delta))


def _is_certificate(P: np.ndarray, A: np.ndarray) -> bool:
    """P > 0 and A^T P A - P < 0 with a relative margin, by eigh and by Cholesky."""
    P = 0.5 * (P + P.T)
    Q = A.T @ P @ A - P
    Q = 0.5 * (Q + Q.T)
    scale = np.abs(scipy.linalg.eigh(P, eigvals_only=True)).max()
    pos = scipy.linalg.eigh(P, eigvals_only=True).min() > 1e-9 * scale
    dec = scipy.linalg.eigh(Q, eigvals_only=True).max() < -1e-9 * scale
    if not (pos and dec):
        return False
    scipy.linalg.cholesky(P)  # raises LinAlgError if not positive definite
    scipy.linalg.cholesky(-Q)
    return True


def test_certifies_at_dof3_below_n1(cert):
    assert cert["certified"], cert["status"]
    assert cert["spectral_radius"] < 1
    P = cert["P"]
    assert P.shape == (4 * DOF, 4 * DOF)
    # the reference states (e_d, edot_d) no longer carry a ~1e-15 block
    ref = P[2 * DOF:, 2 * DOF:]
    assert np.linalg.eigvalsh(ref).min() > 1e-6 * np.abs(np.linalg.eigvalsh(P)).max()
    assert cert["p_margin_original"] > 1e-6
    # the reference columns of A_dis are rounding noise (exactly zero in exact arithmetic)
    A = cert["A_closed"]
    assert np.abs(A[:, 2 * DOF:]).max() < 1e-12 * np.abs(A).max()


def test_certificate_verified_independently(cert):
    A = _a_dis_scipy(DOF, PT["delta"], PT["n"], PT["k_e"])
    np.testing.assert_allclose(A, cert["A_closed"], atol=1e-10 * np.abs(A).max())
    P = cert["P"]
    assert _is_certificate(P, A)
    rng = np.random.default_rng(12)
    X = rng.standard_normal((4 * DOF, 5))
    for _ in range(20):  # V(X_{k+1}) < V(X_k) along the period map
        Xn = A @ X
        v0 = np.einsum("ik,ij,jk->k", X, P, X)
        v1 = np.einsum("ik,ij,jk->k", Xn, P, Xn)
        assert np.all(v1 < v0) or np.all(v0 < 1e-300)
        X = Xn / np.abs(Xn).max()
    # the failures are caught: the old P (reference block at 1e-15), an expanding map
    bad = P.copy()
    bad[2 * DOF:, :] *= 1e-15
    bad[:, 2 * DOF:] *= 1e-15
    assert not _is_certificate(bad, A)
    assert not _is_certificate(P, 1.5 * A)


def test_rounding_noise_column_not_balanced():
    """A dead state whose column is rounding noise is certified (scale left at 1)."""
    A = np.array([[0.5, 3.0, 1e-17], [0.0, 0.2, -2e-17], [0.1, 0.0, 3e-18]])
    r = certify_maps([A])
    assert r["certified"]
    assert r["scaling"][2] == 1.0
    assert r["p_margin_original"] > 1e-6


def test_cli_certifies_dof3(capsys):
    code = main(["design", "rigid-ndof-linear", "--method", "lyapunov", "--dof", str(DOF),
                 "--n", "0.5", "--json"])
    out = capsys.readouterr().out
    assert code == 0
    data = json.loads(out)
    row = data[0] if isinstance(data, list) else data
    assert row["certified"] is True
