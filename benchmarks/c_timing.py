"""Shared by the C-export benchmarks: a per-call timer of a Python baseline and the summary
of harness runs (:func:`hybrid_opt.export.reset_c.run_harness`) against it."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def per_call_ns(call: Callable[[int], object], calls: int, warmup: int = 1000) -> np.ndarray:
    """Times (ns) of ``call(i)`` for ``i < calls`` with ``time.perf_counter_ns``."""
    for i in range(warmup):
        call(i)
    t = np.empty(calls, dtype=np.int64)
    clock = time.perf_counter_ns
    for i in range(calls):
        a = clock()
        call(i)
        t[i] = clock() - a
    return t


def summary(c_runs: list[dict], py_runs: list[np.ndarray]) -> dict:
    """Medians, 99.9 %, worst and quiet-run worst (smallest per-run maximum) of both."""
    return {"c_med": float(np.median([r["median_ns"] for r in c_runs])),
            "c_worst": max(r["worst_ns"] for r in c_runs),
            "c_quiet": min(r["worst_ns"] for r in c_runs),
            "c_p999": max(r["p999_ns"] for r in c_runs),
            "py_med": float(np.median([np.median(t) for t in py_runs])),
            "py_worst": max(int(t.max()) for t in py_runs),
            "py_quiet": min(int(t.max()) for t in py_runs),
            "overhead": c_runs[0]["clock_overhead_ns"], "realtime": bool(c_runs[0]["realtime"])}


def print_lines(s: dict) -> None:
    """The C and numpy lines and the ratios of :func:`summary`."""
    print(f"  C (CasADi codegen, -O2)  median {s['c_med']:8.0f} ns   p99.9 {s['c_p999']:8.0f} ns"
          f"   worst {s['c_worst'] / 1e3:8.2f} us   quiet-run worst {s['c_quiet'] / 1e3:8.2f} "
          f"us   (clock pair overhead ~{s['overhead']} ns included; realtime {s['realtime']})")
    print(f"  numpy baseline           median {s['py_med']:8.0f} ns   "
          f"worst {s['py_worst'] / 1e3:8.2f} us   quiet-run worst {s['py_quiet'] / 1e3:8.2f} us")
    print(f"  ratio numpy / C: median {s['py_med'] / s['c_med']:.1f}x, quiet-run worst "
          f"{s['py_quiet'] / s['c_quiet']:.1f}x")
