"""Switched one-period maps (hybrid_opt.adaptive.switching): common certificate, dwell time,
brute-force verification, the estimator's error, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_opt.adaptive.switching import (
    cell_certificates,
    certify_switching,
    common_certificate,
    dwell_time,
    dwell_time_lmi,
    induced_norm,
    rerated_dwell,
    verify_dwell,
)
from hybrid_opt.design.context import DesignError

# two Jordan-like maps, each with spectral radius 0.6, whose alternation diverges:
# rho(A1 A2) = 1.64, so no common quadratic (or any) Lyapunov function exists
A1 = np.array([[0.6, 1.0], [0.0, 0.6]])
A2 = A1.T.copy()


def periodic_min_dwell(A, B, tau_max=50):
    """Least tau with rho(B^tau A^tau) < 1: every valid dwell bound is at least this."""
    for tau in range(1, tau_max):
        M = np.linalg.matrix_power(B, tau) @ np.linalg.matrix_power(A, tau)
        if np.abs(np.linalg.eigvals(M)).max() < 1:
            return tau
    return None


def test_contractive_maps_have_a_common_certificate():
    rng = np.random.default_rng(0)
    maps = [0.9 * M / np.linalg.norm(M, 2) for M in rng.standard_normal((3, 3, 3))]
    res = certify_switching(maps)
    assert res["certified"] and res["dwell_periods"] is None
    c = res["common"]
    assert c["margin"] > 0 and c["contraction"] < 1
    # independent: V = x^T P x decreases along a random product of the maps
    P = c["P"]
    x = rng.standard_normal(3)
    for j in rng.integers(3, size=200):
        y = maps[j] @ x
        assert y @ P @ y < x @ P @ x
        x = y


def test_no_common_certificate_but_a_dwell_time():
    assert common_certificate([A1, A2])["certified"] is False
    res = certify_switching([A1, A2], lmi_tau_max=8)
    assert res["certified"] is False
    tau = res["dwell_periods"]
    lower = periodic_min_dwell(A1, A2)
    assert lower == 4
    assert tau is not None and lower <= tau <= res["dwell"]["closed_form"]
    assert res["dwell"]["factor"] < 1
    assert res["verification"]["stable"]
    # brute force: switching at every period, or every lower - 1 periods, diverges
    assert verify_dwell([A1, A2], 1, sequences=20)["growth_rate"] > 0
    assert verify_dwell([A1, A2], lower - 1, sequences=20)["periodic_radius"] > 1
    assert verify_dwell([A1, A2], tau, sequences=100, seed=5)["growth_rate"] < 0


def test_dwell_bound_holds_along_switching_sequences():
    """V_i at the end of each stay <= factor * V_j at its start, the inequality behind tau."""
    dw = dwell_time([A1, A2])
    tau, mu = dw["dwell_periods"], np.array(dw["mu_ij"])
    P = [c["P"] for c in dw["certificates"]]
    rng = np.random.default_rng(2)
    x, j = rng.standard_normal(2), 0
    for _ in range(30):
        stay = tau + int(rng.integers(3))
        i = 1 - j
        v0 = x @ P[j] @ x
        x = np.linalg.matrix_power([A1, A2][j], stay) @ x
        assert x @ P[i] @ x <= mu[i, j] * (x @ P[j] @ x) * (1 + 1e-9)
        assert x @ P[i] @ x < dw["factor"] * v0 * (1 + 1e-9)
        x, j = x / np.linalg.norm(x), i


def test_random_pairs_dwell_is_valid():
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(4):
        maps = []
        for _ in range(2):
            M = rng.standard_normal((2, 2)) * 2
            maps.append(0.8 * M / np.abs(np.linalg.eigvals(M)).max())
        dw = dwell_time(maps)
        tau = dw["dwell_periods"]
        assert tau is not None  # both maps are stable: some dwell time works
        lower = periodic_min_dwell(*maps)
        assert lower is not None and tau >= lower
        assert verify_dwell(maps, tau, sequences=40, seed=checked)["stable"]
        checked += 1
    assert checked == 4


def test_unstable_cell_has_neither():
    bad = np.array([[1.05, 0.0], [0.0, 0.5]])
    res = certify_switching([A1, bad], lmi_tau_max=4)
    assert res["certified"] is False and res["dwell_periods"] is None
    assert cell_certificates([bad])[0]["certified"] is False


def test_estimator_error_on_both():
    rng = np.random.default_rng(4)
    maps = [0.7 * M / np.linalg.norm(M, 2) for M in rng.standard_normal((2, 2, 2))]
    # small error: neighbours still contractive, the certificate survives
    near = [[m + 0.01 * rng.standard_normal((2, 2))] for m in maps]
    res = certify_switching(maps, neighbours=near)
    assert res["certified"] and res["with_error"]["certified"]
    # error that makes a neighbour unstable: nothing survives
    far = [[np.diag([1.1, 0.2])], []]
    res = certify_switching(maps, neighbours=far, lmi_tau_max=4)
    assert res["certified"] and not res["with_error"]["certified"]
    assert res["with_error"]["dwell_periods"] is None
    # the Jordan pair: its dwell time grows with the neighbours (a multi-map cell bound)
    res = certify_switching([A1, A2], neighbours=[[0.98 * A1], [0.98 * A2]], lmi_tau_max=8)
    assert res["with_error"]["dwell_periods"] >= res["dwell_periods"]
    assert res["with_error"]["verification"]["stable"]


def test_induced_norm_against_sampling():
    rng = np.random.default_rng(1)
    A = rng.standard_normal((3, 3))
    L = rng.standard_normal((3, 3))
    P = L @ L.T + 0.1 * np.eye(3)
    xs = rng.standard_normal((20000, 3))
    ratio = np.sqrt(np.einsum("ni,ij,nj->n", xs @ A.T, P, xs @ A.T)
                    / np.einsum("ni,ij,nj->n", xs, P, xs))
    n = induced_norm(A, P)
    assert ratio.max() <= n * (1 + 1e-12) and ratio.max() > 0.95 * n


@pytest.mark.parametrize("cells, text", [
    ([], "cells must be a non-empty list"),
    ([np.eye(2), np.eye(3)], "every map must be square of one size"),
    ([np.ones((2, 3))], "every map must be square"),
    ([np.array([[np.nan, 0], [0, 0]])], "non-finite"),
    ([[]], "cell 0 has no map"),
])
def test_bad_cells_are_one_line(cells, text):
    with pytest.raises(DesignError) as exc:
        certify_switching(cells)
    assert text in str(exc.value) and "\n" not in str(exc.value)


def test_bad_options():
    with pytest.raises(DesignError, match="neighbours must have one entry per cell"):
        certify_switching([A1, A2], neighbours=[[A1]])
    with pytest.raises(DesignError, match="tau must be an integer >= 1"):
        verify_dwell([A1], 0)
    with pytest.raises(DesignError, match="min_margin must be a finite number > 0"):
        common_certificate([A1], min_margin=-1)


def test_lmi_dwell_is_tight_on_the_jordan_pair():
    """(b') finds the periodic lower bound 4 itself; (b) is more conservative (5)."""
    res = certify_switching([A1, A2], lmi_tau_max=8)
    assert res["dwell_lmi"]["dwell_periods"] == periodic_min_dwell(A1, A2) == 4
    assert res["dwell"]["dwell_periods"] == 5 and res["dwell_periods"] == 4
    assert res["verification"]["tau"] == 4 and res["verification"]["stable"]
    assert dwell_time_lmi([A1, A2], tau_max=3)["dwell_periods"] is None
    with pytest.raises(DesignError, match="one map per cell"):
        dwell_time_lmi([[A1, A2], A2])


def test_rerated_dwell_holds_on_the_maps_between_the_grid_points():
    """Certificates found on a coarse grid of each cell (A1, A2 scaled by 0.9 and 0.95), then
    checked on a finer grid that adds a map contracting less (scale 1.0): the coarse rates
    fail there, the re-measured ones hold and give a dwell time at least as long, which the
    brute-force check confirms on the fine maps; a fine map that does not contract in its
    cell's P gives none."""
    coarse = [[0.9 * A1, 0.95 * A1], [0.9 * A2, 0.95 * A2]]
    fine = [[0.9 * A1, 0.95 * A1, 1.0 * A1], [0.9 * A2, 0.95 * A2, 1.0 * A2]]
    certs = cell_certificates(coarse)
    base = dwell_time(coarse, certificates=certs)
    assert base["dwell_periods"] is not None
    assert any(induced_norm(A, c["P"]) > c["rate"] for c, f in zip(certs, fine, strict=True)
               for A in f)
    got = rerated_dwell(fine, certs)
    assert got["dwell_periods"] >= base["dwell_periods"]
    assert all(max(induced_norm(A, c["P"]) for A in f) <= r * (1 + 1e-12)
               for c, f, r in zip(certs, fine, got["rates"], strict=True))
    assert verify_dwell(fine, got["dwell_periods"], sequences=50, seed=1)["stable"]
    bad = [[*f, 2.0 * f[0]] for f in fine]
    assert rerated_dwell(bad, certs)["dwell_periods"] is None
