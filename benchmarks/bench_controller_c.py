"""Time ``hc_step`` of the exported controller (``hybrid-opt export``): 1-DOF and N = 7.

Run on demand (not a test)::

    python benchmarks/bench_controller_c.py [--calls 1000000] [--runs 3] [--dof 7]

Two libraries are exported into a temporary folder with
:func:`hybrid_opt.export.controller.controller_c`: ``rigid-1dof-pd`` with the Moore-Penrose
reset at ``T_s = 1 ms``, ``delta = 50 ms``, ``n = 0.5``, and ``rigid-ndof-linear`` with
``--dof`` joints at the same schedule.  Each is built with the system compiler (``-O2
-std=c99``) together with a harness (``main.c`` here) that calls ``hc_step`` ``--calls``
times on a cycle of 1024 varied measurements (every sample kind: impedance, reset,
admittance in their proportions), one ``clock_gettime`` pair per call, real-time priority
and locked memory where allowed, and prints the median, 99.9 % and worst call time.  The
naive baseline is the same controller sample evaluated by the CasADi virtual machine from
Python (the step's own graph, :attr:`ControllerExport.functions`), timed per call with
``time.perf_counter_ns`` in the same run; the ratio is baseline / C.  The machine's load
average is printed with the numbers: the worst case is the OS's, not the controller's.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from c_timing import per_call_ns  # noqa: E402

from hybrid_opt.export.controller import controller_c, controller_export  # noqa: E402
from hybrid_opt.export.reset_c import HARNESS_PIECES  # noqa: E402
from hybrid_opt.runtime.codegen import find_compiler  # noqa: E402

_MAIN = r"""/* timing harness of hc_step (benchmarks/bench_controller_c.py) */
#define _GNU_SOURCE
#include <math.h>
#include <sched.h>
#include <sys/mman.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "hybrid_controller.h"

@CLOCK@

#define CYCLE 1024

int main(int argc, char** argv) {
  long calls = argc > 1 ? atol(argv[1]) : 1000000;
  static hc_measurement_t m[CYCLE];
  hc_params_t par;
  hc_state_t st;
  hc_output_t out;
  double sink = 0.0;
  long i, j;
  long long* t = (long long*)malloc(sizeof(long long) * (size_t)calls);
  if (!t) return 2;
  for (i = 0; i < CYCLE; ++i)
    for (j = 0; j < HC_NQ; ++j) {
      m[i].position[j] = 0.4 + 0.1 * sin(0.01 * (double)(i + j));
      m[i].velocity[j] = 0.05 * cos(0.013 * (double)(i + 3 * j));
      if (j < HC_NF) m[i].force[j] = -40.0 - 5.0 * sin(0.007 * (double)(i + j));
    }
  hc_default_params(&par);
  par.saturation = 1e6;
  if (hc_init(&st, &par)) return 1;
@REALTIME@  for (i = 0; i < 10000; ++i) hc_step(&st, &m[i % CYCLE], &out);  /* warm-up */
  hc_reset(&st);
@OVERHEAD@  for (i = 0; i < calls; ++i) {
    long long a = now_ns();
    hc_step(&st, &m[i % CYCLE], &out);
    long long b = now_ns();
    t[i] = b - a;
    sink += out.command[0];
  }
@SORT@  printf("{\"calls\": %ld, \"worst_ns\": %lld, \"median_ns\": %lld, \"p999_ns\": %lld, "
         "\"best_ns\": %lld, \"clock_overhead_ns\": %lld, \"realtime\": %d, \"mlocked\": %d, "
         "\"sink\": %.3g}\n", calls, t[calls - 1], t[calls / 2], t[i999], t[0], overhead,
         rt, locked, sink);
  free(t);
  return 0;
}
"""


def _harness() -> str:
    text = _MAIN
    for k, v in HARNESS_PIECES.items():
        text = text.replace(k, v)
    return text


def _build(folder: Path, cc: str) -> Path:
    (folder / "main.c").write_text(_harness(), encoding="utf-8")
    exe = folder / "hc_bench"
    subprocess.run([cc, "-O2", "-std=c99", "-o", str(exe), "main.c", "hybrid_controller.c",
                    "-lm"], cwd=folder, check=True)
    return exe


def _baseline(ce, calls: int) -> np.ndarray:
    """Per-call ns of one sample on the CasADi VM from Python (the step's own graph)."""
    kinds = ce.schedule
    seq = ["impedance"] * kinds.impedance + ["reset"] + ["admittance"] * (kinds.admittance - 1)
    c = ce.constants
    lay = ce.layout
    rng = np.random.default_rng(0)
    ys = 0.4 + 0.1 * rng.standard_normal((64, lay.nm))
    w = np.zeros(lay.nw)
    funs = ce.functions

    def call(i: int):
        return funs[seq[i % len(seq)]](ys[i % 64], w, 1e6, c["p"], c["s"], c["e"])

    return per_call_ns(call, calls, warmup=200)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=1_000_000)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--dof", type=int, default=7)
    ap.add_argument("--baseline-calls", type=int, default=20_000)
    a = ap.parse_args()
    cc = find_compiler()
    if cc is None:
        sys.exit("no C compiler")
    cases = [("1-DOF rigid-1dof-pd", "rigid-1dof-pd", {"design": "moore-penrose"}),
             (f"N = {a.dof} rigid-ndof-linear", "rigid-ndof-linear", {"dof": a.dof})]
    common = dict(sample_time=1e-3, delta=0.05, n=0.5, k_e=100.0)
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()}")
    with tempfile.TemporaryDirectory(prefix="hc-bench-") as tmp:
        for label, model, kw in cases:
            folder = Path(tmp) / model
            controller_c(model, folder, **common, **kw)
            exe = _build(folder, cc)
            runs = [json.loads(subprocess.run([str(exe), str(a.calls)], capture_output=True,
                                              text=True, check=True).stdout)
                    for _ in range(a.runs)]
            base = _baseline(controller_export(model, **common, **kw), a.baseline_calls)
            med = float(np.median([r["median_ns"] for r in runs]))
            p999 = max(r["p999_ns"] for r in runs)
            worst = max(r["worst_ns"] for r in runs)
            quiet = min(r["worst_ns"] for r in runs)
            print(f"{label}: hc_step over {a.calls:.0e} calls x {a.runs} runs")
            print(f"  C (-O2)              median {med:8.0f} ns   p99.9 {p999:8.0f} ns   worst "
                  f"{worst / 1e3:8.2f} us   quiet-run worst {quiet / 1e3:8.2f} us   (clock pair "
                  f"~{runs[0]['clock_overhead_ns']} ns included; realtime "
                  f"{bool(runs[0]['realtime'])})")
            print(f"  CasADi VM baseline   median {np.median(base):8.0f} ns   p99.9 "
                  f"{np.percentile(base, 99.9):8.0f} ns")
            print(f"  ratio baseline / C: median {np.median(base) / med:.1f}x; load average "
                  f"now {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
