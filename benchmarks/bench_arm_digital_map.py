"""rigid-ndof-linear, N = 7: the digital map (T_s = 1 ms, delta = 50 ms, d = 2) per point,
hybrid_opt.digital.arms's reduced-state stacked powers against a naive loop (per-sample
ZOH by scipy.linalg.expm, the P full-state per-sample matrices multiplied in numpy,
eigvals), side by side. Usage: python benchmarks/bench_arm_digital_map.py [GRID]"""

import sys
import time

import numpy as np
import scipy.linalg

from hybrid_opt.digital import arms
from hybrid_opt.digital.lifted import sampled_stability_map, schedule

N, TS, DELTA, D = 7, 1e-3, 0.05, 2


def naive(lp, n, s):
    sch = schedule(DELTA, n, TS, D * TS)
    pc = lp.pieces
    X = np.eye(arms.arm_state_size(lp, D))
    Ai, R, Aa = arms.arm_step_matrices(lp, s, TS, D)
    for k in range(sch.samples):
        scipy.linalg.expm(np.block([[pc.plant(s)[0], pc.B_u],
                                    [np.zeros((N, 3 * N))]]) * TS)  # per-sample ZOH
        A = Ai if k < sch.impedance else (R if k == sch.impedance else Aa)
        X = A @ X
    idx = arms.arm_active(lp, D)
    return np.abs(np.linalg.eigvals(X[np.ix_(idx, idx)])).max()


def main():
    g = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    ns, kes = np.linspace(0, 1, g), np.geomspace(1e2, 1e6, g)
    t = time.perf_counter()
    sampled_stability_map("rigid-ndof-linear", delta=DELTA, n=ns, k_e=kes, sample_time=TS,
                          delay=D * TS, dof=N)
    fast = (time.perf_counter() - t) / g**2
    lp = arms.arm_loop("rigid-ndof-linear", dof=N)
    pts = [(ns[i], kes[j]) for i, j in [(3, 5), (g // 2, g // 3), (g - 2, g - 4)]]
    t = time.perf_counter()
    for n, s in pts:
        naive(lp, n, s)
    slow = (time.perf_counter() - t) / len(pts)
    print(f"{g} x {g}: {fast * 1e6:.0f} us/pt (total {fast * g * g:.1f} s); naive "
          f"{slow * 1e6:.0f} us/pt; ratio {slow / fast:.1f}x")


if __name__ == "__main__":
    main()
