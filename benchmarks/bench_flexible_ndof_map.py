"""rho maps of the N-DOF flexible arm on the matrix route (run on demand:
``python benchmarks/bench_flexible_ndof_map.py``).

For ``flexible-ndof-linear`` (PD form: 4N impedance / 6N admittance states) at N = 1, 2,
3, 5, 7 a 20 x 20 (n x k_e) map of ``rho(A_dis)`` (5.83) with ``edot_d = 0``: each N in a
fresh process ("cold": imports, the matrix route's three derivations of the k_e family and
the batched map, :func:`scipy.linalg.expm` on stacks), then the same map again in that
process ("warm", per point), against a naive loop of two ``scipy.linalg.expm`` and one
``eigvals`` per point measured in the same run. The two ``A_dis`` must agree to 1e-10
(relative); the largest rho difference is printed.
"""

import subprocess
import sys
import time

CHILD = r"""
import time
t0 = time.perf_counter()
import numpy as np
import scipy.linalg
from hybrid_opt.models.ndof.resolve import ke_family

N, DELTA = {dof}, 0.01
ns = np.linspace(0.0, 1.0, 20)
kes = np.logspace(0, 5, 20)

def batched(fam):
    Ai, Aa = fam.stack("A_i", kes), fam.stack("A_a", kes)
    S_ia, S_ai = fam.base["S_ia"], fam.stack("S_ai", kes)  # S_ai depends on k_e
    nn = ns[:, None, None, None]
    Ea = scipy.linalg.expm(Aa[None] * (nn * DELTA))
    Ei = scipy.linalg.expm(Ai[None] * ((1 - nn) * DELTA))
    A = S_ia @ Ea @ S_ai @ Ei
    return np.abs(np.linalg.eigvals(A)).max(axis=-1), A

fam = ke_family("flexible-ndof-linear", dof=N)
rho, A = batched(fam)
cold = time.perf_counter() - t0
t = time.perf_counter(); rho, A = batched(fam); warm = time.perf_counter() - t
t = time.perf_counter()
naive = np.empty_like(rho)
for i, n in enumerate(ns):
    for j, s in enumerate(kes):
        m = fam.at(s)
        Ad = (m["S_ia"] @ scipy.linalg.expm(m["A_a"] * n * DELTA) @ m["S_ai"]
              @ scipy.linalg.expm(m["A_i"] * (1 - n) * DELTA))
        naive[i, j] = np.abs(np.linalg.eigvals(Ad)).max()
        assert np.abs(Ad - A[i, j]).max() <= 1e-10 * np.abs(Ad).max()
slow = time.perf_counter() - t
drho = np.abs(rho - naive).max()
print(f"{{cold:.2f}} {{warm / rho.size * 1e6:.0f}} {{slow / rho.size * 1e6:.0f}} {{drho:.1e}}")
"""


def main() -> None:
    print("flexible-ndof-linear, 20 x 20 (n x k_e) map of rho(A_dis)")
    print(f"{'N':>3} {'states i/a':>11} {'cold total s':>13} {'warm us/pt':>11} "
          f"{'naive us/pt':>12} {'ratio':>6} {'max |drho|':>10}")
    for dof in (1, 2, 3, 5, 7):
        t = time.perf_counter()
        out = subprocess.run([sys.executable, "-c", CHILD.format(dof=dof)], check=True,
                             capture_output=True, text=True).stdout.split()
        cold, warm, naive, drho = float(out[0]), float(out[1]), float(out[2]), out[3]
        wall = time.perf_counter() - t
        print(f"{dof:>3} {f'{4 * dof}/{6 * dof}':>11} {cold:>8.2f} ({wall:4.1f}) {warm:>11.0f} "
              f"{naive:>12.0f} {naive / warm:>6.1f} {drho:>10}")


if __name__ == "__main__":
    main()
