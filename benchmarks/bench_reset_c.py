"""Time the generated C of the online reset ``u_h + u_p`` against a naive numpy baseline.

Run on demand (not a test)::

    python benchmarks/bench_reset_c.py [--calls 20000] [--runs 5] [--n 0.5]

The reset of ``flexible-1dof-measured`` at preset 6.5 (``delta = 25 ms``, sample time
0.5 ms: ``u_h = K_h . X_i(t_k)`` with 4 gains, ``u_p = w . F`` over the ``(1 - n) delta /
dt + 1`` force samples of the impedance phase, (3.93), (5.151), (6.15)) is exported with
:func:`hybrid_opt.export.reset_c.export_reset_c` into a temporary folder, built with the
system C compiler (``-O2``) and timed by its own harness (``main.c``: one
``clock_gettime`` pair per call, real-time priority where allowed).  The baseline is
:func:`hybrid_opt.design.measured_reset.online_reset` (two ``numpy.dot``) timed per call
with ``time.perf_counter_ns`` in the same run.  Worst case is reported as the largest call
time of each run (OS noise included) and as the smallest such maximum over the runs (a
quiet run); the ratio is baseline / C.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from c_timing import per_call_ns, print_lines, summary  # noqa: E402

from hybrid_opt.design.measured_reset import (  # noqa: E402
    discrete_weights,
    homogeneous_gain,
    online_reset,
    reset_kernels,
)
from hybrid_opt.export.reset_c import build_harness, export_reset_c, run_harness  # noqa: E402


def python_times(K_h: np.ndarray, w: np.ndarray, calls: int) -> np.ndarray:
    """Per-call times (ns) of the numpy reset."""
    x = np.linspace(0.01, 0.04, K_h.size)
    f = -np.linspace(1.0, 2.0, w.size)
    return per_call_ns(lambda i: online_reset(K_h, w, x, f), calls)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20_000)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--n", type=float, default=0.5)
    a = ap.parse_args()
    k = reset_kernels("flexible-1dof-measured", delta=0.025, n=a.n, preset="6.5")
    K_h, w = homogeneous_gain(k).ravel(), discrete_weights(k, 0.0005)
    with tempfile.TemporaryDirectory() as tmp:
        export_reset_c(Path(tmp) / "c", K_h, w)
        exe = build_harness(Path(tmp) / "c")
        c_runs = [run_harness(exe, a.calls) for _ in range(a.runs)]
    py_runs = [python_times(K_h, w, a.calls) for _ in range(a.runs)]
    s = summary(c_runs, py_runs)
    print(f"online reset: {K_h.size} gains + {w.size} force weights, n = {a.n:g}, "
          f"{a.runs} runs x {a.calls} calls")
    print_lines(s)
    print(f"  target worst case < 10 us: {'met' if s['c_quiet'] < 10_000 else 'NOT met'} "
          f"(quiet run), {'met' if s['c_worst'] < 10_000 else 'not met'} (all runs)")

if __name__ == "__main__":
    main()
