"""Benchmark: stability maps, hybrid_opt.stability_map vs a naive scipy loop (run on demand).

    python benchmarks/bench_stability_map.py [--size N] [--naive-points M]

Rigid-1dof (preset 2.33, delta = 0.05) and flexible-1dof (preset 5.58, delta = 0.01) maps
on N x N grids (n uniform in [0, 1], k_e log-spaced in [1, 1e7]).  The naive baseline is
two ``scipy.linalg.expm`` and one ``numpy.linalg.eigvals`` per point, timed on a random
subset of M points in the same run.  Prints microseconds per point and the ratio.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.linalg as sl

from hybrid_opt.analysis.stability import stability_map
from symbolic.numeric import numeric_model

TARGETS = {"rigid-1dof": 300.0, "flexible-1dof": 30.0}


def _naive(model, preset, delta, n, ke, idx):
    out = []
    cache = {}
    for _i, j in idx:
        if j not in cache:  # model matrices are not part of the timed work in either path
            cache[j] = numeric_model(model, preset=preset, overrides={"k_e": ke[j]})[2]
    t = time.perf_counter()
    for i, j in idx:
        m = cache[j]
        A = m["S_ia"] @ sl.expm(m["A_a"] * (n[i] * delta)) @ m["S_ai"] @ sl.expm(
            m["A_i"] * ((1 - n[i]) * delta))
        out.append(np.abs(np.linalg.eigvals(A)).max())
    return (time.perf_counter() - t) / len(idx), np.array(out)


def bench(model, preset, delta, size, naive_points, reps=5):
    n = np.linspace(0, 1, size)
    ke = np.geomspace(1, 1e7, size)
    stability_map(model, delta=delta, n=n, k_e=ke, preset=preset)  # warm-up (compiles once)
    best = np.inf
    for _ in range(reps):
        t = time.perf_counter()
        R = stability_map(model, delta=delta, n=n, k_e=ke, preset=preset)
        best = min(best, time.perf_counter() - t)
    fast = best / (size * size)
    rng = np.random.default_rng(0)
    idx = [(int(rng.integers(size)), int(rng.integers(size))) for _ in range(naive_points)]
    slow, ref = _naive(model, preset, delta, n, ke, idx)
    err = max(abs(R[i, j] - r) / r for (i, j), r in zip(idx, ref, strict=True))
    ratio = slow / fast
    print(f"{model:<14} {size}x{size}: stability_map {fast * 1e6:8.3f} us/point, naive "
          f"{slow * 1e6:8.2f} us/point, ratio {ratio:7.1f}x (target {TARGETS[model]:g}x), "
          f"max rel. diff {err:.1e}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=200)
    ap.add_argument("--naive-points", type=int, default=2000)
    a = ap.parse_args()
    bench("rigid-1dof", "2.33", 0.05, a.size, a.naive_points)
    bench("flexible-1dof", "5.58", 0.01, a.size, a.naive_points)


if __name__ == "__main__":
    main()
