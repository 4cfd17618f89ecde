"""In-kernel 4 x 4 spectral radius (hybrid_opt.numerics.spectral) against numpy eigvals, with
fallback."""

import numpy as np
import pytest

from hybrid_opt.analysis.stability import _context, _rho_grid, _rho_points
from hybrid_opt.continuous import kernels as ev
from hybrid_opt.numerics.spectral import rho4_numpy

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")


def _eig_rho(A):
    return np.abs(np.linalg.eigvals(A)).max(axis=1)


def _blocks(rng, m, r1, t1, r2, t2):
    L = np.zeros((m, 4, 4))
    for k, (r, t) in enumerate(((r1, t1), (r2, t2))):
        L[:, 2 * k, 2 * k] = L[:, 2 * k + 1, 2 * k + 1] = r * np.cos(t)
        L[:, 2 * k, 2 * k + 1] = r * np.sin(t)
        L[:, 2 * k + 1, 2 * k] = -r * np.sin(t)
    X = rng.standard_normal((m, 4, 4))
    return X @ L @ np.linalg.inv(X)


def _cases():
    rng = np.random.default_rng(7)
    m = 4000
    D = 10.0 ** rng.uniform(-4, 4, (m, 4))
    lam = rng.uniform(-1, 1, (m, 4))
    lam[:, 1] = lam[:, 0] * (1 + 10.0 ** rng.uniform(-12, -2, m))
    X = rng.standard_normal((m, 4, 4))
    near_double = X @ (lam[:, :, None] * np.eye(4)) @ np.linalg.inv(X)
    u = rng.uniform
    return {
        "randn": rng.standard_normal((m, 4, 4)),
        "scaled": rng.standard_normal((m, 4, 4)) * D[:, :, None] / D[:, None, :],
        "near_double": near_double,
        "two_pairs": _blocks(rng, m, u(0.5, 1.5, m), u(0, np.pi, m), u(0.5, 1.5, m),
                             u(0, np.pi, m)),
        "rho_near_1": _blocks(rng, m, 1 + u(-1e-6, 1e-6, m), u(0, np.pi, m),
                              1 + u(-1e-6, 1e-6, m), u(0, np.pi, m)),
        "near_real_pair": _blocks(rng, m, u(0.5, 1.5, m), 10.0 ** u(-9, -1, m), u(0.1, 0.5, m),
                                  u(0, np.pi, m)),
        "degenerate": np.stack([np.zeros((4, 4)), np.eye(4), np.diag([1.0, 1, -1, -1]),
                                np.ones((4, 4)), 1e-200 * np.eye(4), 1e100 * np.ones((4, 4))]),
    }


@pytest.mark.parametrize("name", list(_cases()))
def test_estimate_bounds_the_error(name):
    A = _cases()[name]
    rho, est = rho4_numpy(A)
    ref = _eig_rho(A)
    ok = est <= ev.RHO4_TOL
    rel = np.abs(rho[ok] - ref[ok]) / ref[ok]
    assert (rel <= 1e-12).all(), rel.max()
    # what callers see: accepted fast values, eigvals elsewhere
    mixed = ev.rho_from_vec(A.transpose(0, 2, 1).reshape(len(A), 16).T, 4)
    np.testing.assert_allclose(mixed, ref, rtol=1e-12, atol=0)


@pytest.mark.slow
def test_flexible_map_matches_eigvals_and_mostly_takes_the_fast_path(vm_env):
    ctx = _context("flexible-1dof", "5.58", {})
    n = np.linspace(0, 1, 15)
    ke = np.geomspace(1, 1e7, 23)
    R = _rho_grid(ctx, 0.01, n, ke)
    per = ctx.mf
    from hybrid_opt.continuous.period_map import period_function

    f = period_function(per)
    ref = np.empty_like(R)
    for i, nv in enumerate(n):
        for j, k in enumerate(ke):
            p = ctx.p0.copy()
            p[ctx.ke_index] = k
            ref[i, j] = np.abs(np.linalg.eigvals(np.array(f(p, 0.01, nv)[0]))).max()
    np.testing.assert_allclose(R, ref, rtol=1e-12, atol=0)
    pts = _rho_points(ctx, 0.01, n[[3, 7]], ke[[5, 11]])
    np.testing.assert_allclose(pts, ref[[3, 7], [5, 11]], rtol=1e-12, atol=0)
    buf, rows = ev.grid_kernel(ctx.mf, n.size, True)
    assert rows == 1 and isinstance(buf, ev.RhoChecked)


def test_fallback_is_taken_where_the_estimate_fails():
    A = np.diag([1.0, 1.0, 0.5, 0.2])[None]  # double dominant root: estimate is infinite
    rho, est = rho4_numpy(A)
    assert not est[0] <= ev.RHO4_TOL
    assert ev.rho_from_vec(A[0].T.reshape(16, 1), 4)[0] == pytest.approx(1.0, rel=1e-15)
