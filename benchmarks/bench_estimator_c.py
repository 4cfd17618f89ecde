"""Time the generated C of the online k_e estimator against the numpy estimator.

Run on demand (not a test)::

    python benchmarks/bench_estimator_c.py [--calls 100000] [--runs 5] [--regressor affine]

The RLS estimator of :mod:`hybrid_opt.adaptive.estimator` (contact detector with hysteresis, restart
at the contact onset, recursive least squares with forgetting 0.98 and bounded trace on
``F = -k_e (x - x_c)``) is exported with
:func:`hybrid_opt.export.estimator.export_estimator_c` into a temporary folder, built
with the system C compiler (``-O2``) and timed by its own harness (``main.c``: one
``clock_gettime`` pair per call, one call per control sample, cycling through a recorded
free-space / contact / release signal of 400 samples; real-time priority where allowed).
The harness also checks both C variants against the numpy outputs on that signal.  The
baseline is :meth:`hybrid_opt.adaptive.estimator.RLSEstimator.update` timed per call with
``time.perf_counter_ns`` in the same run.  Worst case is reported as the largest call time
of each run (OS noise included) and as the smallest such maximum over the runs (a quiet
run); the ratio is baseline / C.  Target: median under 5 us.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from c_timing import per_call_ns, print_lines, summary  # noqa: E402

from hybrid_opt.adaptive.estimator import RLSEstimator  # noqa: E402
from hybrid_opt.export.estimator import EXE, export_estimator_c, recorded_signal  # noqa: E402
from hybrid_opt.export.reset_c import build_harness, run_harness  # noqa: E402


def python_times(est: RLSEstimator, sig: np.ndarray, calls: int) -> np.ndarray:
    """Per-call times (ns) of the numpy estimator over the cycled signal."""
    rows = [tuple(float(v) for v in r) for r in sig]
    est.reset()
    return per_call_ns(lambda i: est.update(*rows[i % len(rows)]), calls)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=100_000)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--regressor", choices=("affine", "rate"), default="affine")
    a = ap.parse_args()
    est = RLSEstimator(forgetting=0.98, regressor=a.regressor)
    sig = recorded_signal()
    with tempfile.TemporaryDirectory() as tmp:
        export_estimator_c(Path(tmp) / "c", est, signal=sig)
        exe = build_harness(Path(tmp) / "c", exe=EXE)
        c_runs = [run_harness(exe, a.calls) for _ in range(a.runs)]
    py_runs = [python_times(est, sig, min(a.calls, 50_000)) for _ in range(a.runs)]
    s = summary(c_runs, py_runs)
    err = max(max(r["max_rel_error_baked"], r["max_rel_error_param"]) for r in c_runs)
    print(f"k_e estimator ({a.regressor} RLS + contact hysteresis), {a.runs} runs x {a.calls} "
          f"calls over a {len(sig)}-sample signal ({c_runs[0]['contact_fraction']:.0%} in "
          f"contact); C vs numpy outputs: max relative difference {err:.2g}")
    print_lines(s)
    print(f"  target median < 5 us: {'met' if s['c_med'] < 5_000 else 'NOT met'}")

if __name__ == "__main__":
    main()
