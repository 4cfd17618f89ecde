"""The digital loop's rho(Phi) map against a naive loop (run on demand:
``python benchmarks/bench_lifted_map.py``).

A 200 x 200 map (n x k_e) of ``rigid-1dof`` (preset 2.34) at T_s = 1 ms, delta = 50 ms,
a 2-sample delay, by :func:`hybrid_opt.digital.lifted.sampled_rho_grid` (per-sample maps once per
k_e in batched calls, period maps by repeated squaring once per distinct whole-sample n,
batched eigenvalues), side by side with the naive loop a user would write: per point,
build the 50 per-sample matrices with ``scipy.linalg.expm`` (plant ZOH and reference ZOH
per sample) and the law gains, multiply them in numpy, then ``eigvals``. The naive loop is
timed on a random subset of the grid and scaled to the full grid (said in the output); its
law and reset gains are computed once per k_e outside the timing (in its favour). Both
sides run single-threaded BLAS (set below, before numpy is imported), so a loaded machine
does not punish either side with thread oversubscription. Also: ``margins`` for one point,
warm.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import time  # noqa: E402

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402

from hybrid_opt.analysis.margins import margins  # noqa: E402
from hybrid_opt.digital.laws import model_laws  # noqa: E402
from hybrid_opt.digital.lifted import sampled_loop, sampled_rho_grid, schedule  # noqa: E402

MODEL, PRESET = "rigid-1dof", "2.34"
TS, DELTA, D = 1e-3, 0.05, 2
N_GRID = np.linspace(0.0, 1.0, 200)
KE_GRID = np.geomspace(1.0, 1e7, 200)
SUBSET = 200


def _gains(lp, k_e):
    """Law and reset gains (the linear parts) from the model's laws, once per k_e."""
    laws = model_laws(MODEL)
    p, _ = lp.at(k_e)
    z, w, f = ca.SX.sym("z", 2), ca.SX.sym("w", 2), ca.SX.sym("f")
    ui = laws.law_i(z, f, p)
    ua = laws.law_a(z, w, f, p)
    wr = laws.reset(z, f, ca.SX(0, 1), k_e, p)
    jac = ca.Function("g", [z, w, f], [ca.jacobian(ui, ca.vertcat(z, f)),
                                       ca.jacobian(ua, ca.vertcat(z, w, f)),
                                       ca.jacobian(wr, ca.vertcat(z, f))])
    gi, ga, gr = (np.array(m, dtype=float) for m in jac(0, 0, 0))
    return gi.ravel(), ga.ravel(), gr


def _naive_rho(lp, values, n, k_e, g):
    m, Mt, Dt, Kt = (values[k] for k in ("m", "M_theta", "D_theta", "K_theta"))
    gi, ga, gr = g
    sch = schedule(DELTA, n, TS, D * TS)
    N = 6 + 3 * D
    phi = np.eye(N)
    for k in range(sch.samples):
        adm = k >= sch.impedance
        reset = k == sch.impedance
        ep = scipy.linalg.expm(np.array([[0, 1, 0], [-k_e / m, 0, 1 / m], [0, 0, 0]]) * TS)
        er = scipy.linalg.expm(np.array([[0, 1, 0], [-Kt / Mt, -Dt / Mt, 1 / Mt],
                                         [0, 0, 0]]) * TS)
        meas = np.zeros((3, N))
        meas[:, 6:9] = np.eye(3)  # (x, xdot, F) of sample k - 2
        w0 = gr @ meas if reset else np.eye(N)[2:4]
        if adm:
            u = ga[:2] @ meas[:2] + ga[2:4] @ w0 + ga[4] * meas[2]
        else:
            u = gi[:2] @ meas[:2] + gi[2] * meas[2]
        A = np.zeros((N, N))
        A[0:2, 0:2] = ep[:2, :2]
        A[0:2] += np.outer(ep[:2, 2], u)
        A[2:4] = er[:2, :2] @ w0 + np.outer(er[:2, 2], meas[2]) if adm else w0
        A[4] = u
        A[5] = meas[2]
        A[6:9, 9:12] = np.eye(3)
        A[9, 0], A[10, 1], A[11, 0] = 1.0, 1.0, -k_e
        phi = A @ phi
    keep = [0, 1] + list(range(6, N))
    return np.abs(np.linalg.eigvals(phi[np.ix_(keep, keep)])).max()


def main() -> None:
    lp = sampled_loop(MODEL, PRESET)
    sampled_rho_grid(lp, DELTA, N_GRID[:5], KE_GRID[:5], TS, D)  # build the functions
    t = time.perf_counter()
    R, _ = sampled_rho_grid(lp, DELTA, N_GRID, KE_GRID, TS, D)
    fast = time.perf_counter() - t
    rng = np.random.default_rng(0)
    pts = [(int(i), int(j)) for i, j in zip(rng.integers(0, 200, SUBSET),
                                             rng.integers(0, 200, SUBSET), strict=True)]
    gains = {j: _gains(lp, KE_GRID[j]) for _, j in pts}
    t = time.perf_counter()
    naive = [_naive_rho(lp, lp.values, N_GRID[i], KE_GRID[j], gains[j]) for i, j in pts]
    per_point = (time.perf_counter() - t) / SUBSET
    slow = per_point * N_GRID.size * KE_GRID.size
    ref = np.array([R[i, j] for i, j in pts])
    finite = np.isfinite(ref) & (ref < 1e12)
    dev = np.max(np.abs(np.array(naive)[finite] / ref[finite] - 1))
    print(f"rho(Phi) map {N_GRID.size} x {KE_GRID.size} of {MODEL} ({PRESET}), T_s = {TS:g} "
          f"s, delta = {DELTA:g} s, d = {D}")
    print(f"  lifted (batched, repeated squaring): {fast:8.3f} s")
    print(f"  naive loop (50 expm products + eigvals): {per_point * 1e3:.2f} ms per point on "
          f"{SUBSET} random points, scaled to the grid: {slow:8.1f} s")
    print(f"  ratio {slow / fast:7.0f}x   (max relative difference of rho on the subset, "
          f"rho < 1e12: {dev:.1e})")
    kw = dict(delta=DELTA, n=0.5, k_e=100.0, sample_time=TS, delay=D * TS, preset=PRESET)
    margins(MODEL, **kw)
    t = time.perf_counter()
    margins(MODEL, **kw)
    print(f"margins, one point, warm: {time.perf_counter() - t:.3f} s")


if __name__ == "__main__":
    main()
