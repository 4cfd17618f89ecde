"""Benchmark: N-DOF rho maps by the matrix route vs a naive scipy loop (run on demand).

    python benchmarks/bench_ndof_map.py [--size S] [--naive-points P] [--dofs 1,2,3,5,7,10,12]

``rigid-ndof-linear`` with full random SPD matrices (M, C, M_theta, D_theta, K_theta, K_p
of the model's default scales, K_d = 1.4 (M # K_p)), delta = 0.05 s, an S x S map (n uniform
in [0, 1], k_e log-spaced in [1, 1e6], k_e I) through
:func:`hybrid_opt.analysis.stability.stability_map`.

* cold: the first call for a new N in this process (the matrix route's derivation and the
  map; the first row also builds the compiled spectral-radius kernel of
  :mod:`hybrid_opt.numerics.rho_kernel` with gcc, in a fresh cache folder unless ``--cache DIR``;
  gcc runs in a child process, so its time is in the wall column, not the CPU one),
* warm: the same map again, per point,
* naive: two ``scipy.linalg.expm`` and one ``numpy.linalg.eigvals`` per point on the same
  matrices (model matrices not timed), on P random points of the grid, in the same run.

Times are CPU seconds of this process (``time.process_time``: on a shared machine wall
time counts other users' work) and wall seconds for the cold call.  The table also gives
the largest relative difference of rho between the two paths.  BLAS runs single-threaded
for both paths (``OPENBLAS_NUM_THREADS=1`` unless set): multi-threaded OpenBLAS spins on
these small matrices, which inflates the naive loop's CPU time ten- to a hundredfold.

Measured (2026-12-17, shared 2-core machine under load 8-11, compiled rho kernel of
:mod:`hybrid_opt.numerics.rho_kernel`; N = 7 rerun three more times: 14.8x, 17.5x, 15.2x)::

      N     A_a  cold wall s  cold cpu s  warm us/pt  naive us/pt   ratio  max rel diff
      1   4x4           4.92        0.08         6.6        329.5   50.1x       1.4e-13
      2   8x8           0.44        0.11        10.2        345.1   33.8x       2.8e-13
      3  12x12          0.76        0.18        17.4        432.2   24.8x       3.7e-13
      5  20x20          1.23        0.39        33.6        582.1   17.3x       1.7e-13
      7  28x28          2.16        0.70        64.0        775.9   12.1x       3.4e-13
     10  40x40          5.40        1.58       155.8       1507.1    9.7x       2.9e-13
     12  48x48          8.78        2.83       220.5       1839.0    8.3x       1.1e-12

(N = 1's cold wall includes the gcc build of the kernel.)
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402  (after the thread settings, which numpy reads at import)
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg as sl  # noqa: E402

from hybrid_opt.analysis.stability import stability_map  # noqa: E402
from hybrid_opt.models.ndof.resolve import ke_family  # noqa: E402

DELTA = 0.05


def spd(rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
    """A random SPD matrix with eigenvalues in [scale / 3, 3 scale]."""
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    a = (q * rng.uniform(scale / 3, 3 * scale, n)) @ q.T
    return (a + a.T) / 2


def parameters(n: int) -> dict:
    rng = np.random.default_rng(20261217 + n)
    return {"M": spd(rng, n, 1.0), "C": spd(rng, n, 0.5), "M_theta": spd(rng, n, 1.0),
            "D_theta": spd(rng, n, 20.0), "K_theta": spd(rng, n, 100.0),
            "K_p": spd(rng, n, 1e6)}


def naive(fam, ns, kes, idx) -> tuple[float, np.ndarray]:
    mats = {j: fam.at(kes[j]) for _, j in idx}
    out = []
    t = time.process_time()
    for i, j in idx:
        m = mats[j]
        A = m["S_ia"] @ sl.expm(m["A_a"] * (ns[i] * DELTA)) @ m["S_ai"] @ sl.expm(
            m["A_i"] * ((1 - ns[i]) * DELTA))
        out.append(np.abs(np.linalg.eigvals(A)).max())
    return (time.process_time() - t) / len(idx), np.array(out)


def bench(n: int, size: int, naive_points: int) -> dict:
    ns = np.linspace(0.0, 1.0, size)
    kes = np.geomspace(1.0, 1e6, size)
    p = parameters(n)
    w, c = time.perf_counter(), time.process_time()
    R = stability_map("rigid-ndof-linear", delta=DELTA, n=ns, k_e=kes, dof=n, **p)
    cold_wall, cold_cpu = time.perf_counter() - w, time.process_time() - c
    c = time.process_time()
    stability_map("rigid-ndof-linear", delta=DELTA, n=ns, k_e=kes, dof=n, **p)
    warm = (time.process_time() - c) / (size * size)
    fam = ke_family("rigid-ndof-linear", dof=n, overrides=p)
    rng = np.random.default_rng(0)
    idx = [(int(rng.integers(size)), int(rng.integers(size))) for _ in range(naive_points)]
    slow, ref = naive(fam, ns, kes, idx)
    err = max(abs(R[i, j] - r) / r for (i, j), r in zip(idx, ref, strict=True))
    return {"dof": n, "states": 4 * n, "cold_wall": cold_wall, "cold_cpu": cold_cpu,
            "warm_us": warm * 1e6, "naive_us": slow * 1e6, "ratio": slow / warm, "err": err}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=100)
    ap.add_argument("--naive-points", type=int, default=200)
    ap.add_argument("--dofs", default="1,2,3,5,7,10,12")
    ap.add_argument("--cache", default=None, help="cache folder (default: a fresh one)")
    args = ap.parse_args()
    fresh = None if args.cache else tempfile.TemporaryDirectory(prefix="bench-ndof-")
    os.environ["HYBRID_OPT_CACHE"] = args.cache or fresh.name
    print(f"rigid-ndof-linear, {args.size} x {args.size} rho map, delta = {DELTA} s, "
          f"naive on {args.naive_points} points")
    print(f"{'N':>3} {'A_a':>7} {'cold wall s':>12} {'cold cpu s':>11} {'warm us/pt':>11} "
          f"{'naive us/pt':>12} {'ratio':>7} {'max rel diff':>13}")
    for n in (int(v) for v in args.dofs.split(",")):
        r = bench(n, args.size, args.naive_points)
        print(f"{r['dof']:>3} {r['states']:>3}x{r['states']:<3} {r['cold_wall']:>12.2f} "
              f"{r['cold_cpu']:>11.2f} {r['warm_us']:>11.1f} {r['naive_us']:>12.1f} "
              f"{r['ratio']:>6.1f}x {r['err']:>13.1e}")


if __name__ == "__main__":
    main()
