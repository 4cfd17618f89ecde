"""Time the generated C of the scheduled reset (estimate + table lookup + reset per sample).

Run on demand (not a test)::

    python benchmarks/bench_scheduled_c.py [--calls 100000] [--runs 5] [--schedule FILE]

The per-sample step of the scheduled hybrid controller (RLS ``k_e`` estimate with contact
hysteresis, the gain table looked up at the estimate at each period start with the dwell
time, the reset input ``v = K_switch . X_i + K_pa F``) is exported with
:func:`hybrid_opt.export.scheduled.export_scheduled_c` for a schedule file (default:
a 4-cell ``rigid-1dof-pd`` table designed here by ``design_schedule`` without certificate),
built with ``-O2`` and timed by its own harness (one ``clock_gettime`` pair per call over a
recorded free-space / contact / release signal; real-time priority where allowed).  The
harness checks the C against the numpy reference on that signal.  Baseline: the numpy
:meth:`RLSEstimator.update` + :meth:`GainSelector.update` + dot product per call, timed
in the same run.  Target: median under 5 us; the worst case is reported.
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
from hybrid_opt.adaptive.schedule import GainSelector, design_schedule, load_schedule  # noqa: E402
from hybrid_opt.export.estimator import recorded_signal  # noqa: E402
from hybrid_opt.export.reset_c import build_harness, run_harness  # noqa: E402
from hybrid_opt.export.scheduled import EXE, export_scheduled_c, sample_inputs  # noqa: E402


def python_times(s, sig: np.ndarray, calls: int, period: int) -> np.ndarray:
    """Per-call times (ns) of the numpy step (estimate, lookup at period starts, reset)."""
    est, sel = RLSEstimator(), GainSelector(s)
    xis = sample_inputs(sig, len(s.cells[0].k_switch))
    rows = [tuple(float(v) for v in r) for r in sig]
    state = {"k": 0.0, "g": sel.update(0.0)}

    def call(i: int) -> None:
        j = i % len(rows)
        if i % period == 0:
            state["g"] = sel.update(state["k"])
        e = est.update(*rows[j])
        float(np.ravel(state["g"].k_switch) @ xis[j])
        state["k"] = e.k_e

    return per_call_ns(call, calls)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=100_000)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--schedule", help="schedule JSON (default: designed here)")
    a = ap.parse_args()
    s = (load_schedule(a.schedule) if a.schedule else
         design_schedule("rigid-1dof-pd", ke_range=(0, 1e4), cells=4, delta=0.05,
                         certify=False))
    period = int(round(s.delta / 1e-3))
    sig = recorded_signal(k_e=float(s.cells[-1].ke_design))
    with tempfile.TemporaryDirectory() as tmp:
        export_scheduled_c(Path(tmp) / "c", s, signal=sig)
        exe = build_harness(Path(tmp) / "c", exe=EXE)
        c_runs = [run_harness(exe, a.calls) for _ in range(a.runs)]
    py_runs = [python_times(s, sig, min(a.calls, 50_000), period) for _ in range(a.runs)]
    st = summary(c_runs, py_runs)
    err = max(r["max_rel_error"] for r in c_runs)
    print(f"scheduled reset ({s.model}, {len(s.cells)} cells, latch every {period} samples), "
          f"{a.runs} runs x {a.calls} calls over a {len(sig)}-sample signal; C vs numpy: max "
          f"relative difference {err:.2g}, {c_runs[0]['cell_changes']:.0f} cell changes")
    print_lines(st)
    print(f"  target median < 5 us: {'met' if st['c_med'] < 5_000 else 'NOT met'}; worst "
          f"case {st['c_worst'] / 1e3:.2f} us (all runs), {st['c_quiet'] / 1e3:.2f} us "
          "(quiet run)")


if __name__ == "__main__":
    main()
