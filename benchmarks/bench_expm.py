"""Time the compiled CasADi matrix exponential against a loop of ``scipy.linalg.expm``.

Run on demand (not a test)::

    python benchmarks/bench_expm.py [--n-mat 10000] [--repeat 5]

The 4x4 closed-loop matrices ``A(ke) * t`` (``ke`` log-spaced in [1, 1e7], ``t`` in
(0, 0.1]) are stacked horizontally into a 4 x 4N numpy array and fed to
``compiled(expm_function(4)).map(N)``; the same matrices go one by one through
``scipy.linalg.expm``.  The compilation (cached after the first run) is not timed.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sl

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hybrid_opt.numerics.expm import expm_function  # noqa: E402
from hybrid_opt.runtime.codegen import compiled  # noqa: E402


def matrices(n_mat: int, seed: int = 0) -> np.ndarray:
    """``n_mat`` 4x4 closed-loop state matrices times a time step, shape (n_mat, 4, 4)."""
    rng = np.random.default_rng(seed)
    ke = 10.0 ** rng.uniform(0.0, 7.0, n_mat)
    t = rng.uniform(1e-4, 0.1, n_mat)
    A = np.zeros((n_mat, 4, 4))
    A[:, 0, 1] = A[:, 2, 3] = 1.0
    A[:, 1, 0] = -(1e6 + ke)
    A[:, 1, 1] = -1400.0
    A[:, 1, 2] = 1e6
    A[:, 3, 0] = -ke
    A[:, 3, 2] = -100.0
    A[:, 3, 3] = -14.0
    return A * t[:, None, None]


def best_time(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-mat", type=int, default=10000, help="number of matrices")
    parser.add_argument("--repeat", type=int, default=5, help="repetitions (best is kept)")
    args = parser.parse_args(argv)
    N = args.n_mat
    mats = matrices(N)
    stacked = np.hstack(list(mats))  # 4 x 4N, the layout Function.map expects

    t0 = time.perf_counter()
    fun = compiled(expm_function(4))
    t_build = time.perf_counter() - t0
    batched = fun.map(N)
    out = {}

    def run_casadi() -> None:
        out["casadi"] = np.asarray(batched(stacked))

    def run_scipy() -> None:
        out["scipy"] = np.hstack([sl.expm(M) for M in mats])

    t_ca = best_time(run_casadi, args.repeat)
    t_sp = best_time(run_scipy, args.repeat)
    diff = out["casadi"] - out["scipy"]
    err = max(
        np.linalg.norm(diff[:, 4 * i : 4 * i + 4])
        / np.linalg.norm(out["scipy"][:, 4 * i : 4 * i + 4])
        for i in range(N)
    )
    kind = "compiled C" if fun.is_a("External") else "CasADi VM (no compiler)"
    print(f"expm 4x4, {N} matrices, best of {args.repeat}; {kind}, build/load {t_build:.2f} s")
    print(f"  casadi map : {1e6 * t_ca / N:8.3f} us per matrix")
    print(f"  scipy loop : {1e6 * t_sp / N:8.3f} us per matrix")
    print(f"  ratio      : {t_sp / t_ca:8.1f}x  (scipy / casadi)")
    print(f"  max rel. Frobenius difference: {err:.2e}")


if __name__ == "__main__":
    main()
