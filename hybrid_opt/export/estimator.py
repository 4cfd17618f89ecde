"""The online ``k_e`` estimator as standalone C: one call per control sample.

:func:`export_estimator_c` generates, with CasADi's code generator, the RLS step of
:func:`hybrid_opt.adaptive.estimator.rls_step_function` (contact detector with hysteresis, restart
at the
onset, recursive least squares with forgetting and bounded trace) in two variants in one file:

* ``<name>(state[11], sample[3], params[12]) -> (state_next[11], out[3])``: the options as
  parameters (:data:`hybrid_opt.adaptive.estimator.RLS_PARAMS`);
* ``<name>_baked(state, sample) -> (state_next, out)``: the options baked in as constants.

``sample = [x, xdot, F]`` (the controller's delayed, noisy measurements), ``out = [k_e, x_c,
contact]`` (``k_e = 0`` and ``x_c = NaN`` in free space); the caller keeps ``state`` (start:
all zero, free space).  Alongside: ``<name>_params.h`` (parameters, a recorded test signal -
free space, contact, release - and the outputs of the numpy
:meth:`hybrid_opt.adaptive.estimator.RLSEstimator.update` on it), ``main.c`` (a harness that runs
both
variants over the test signal, reports their largest difference from the numpy outputs, and
times every call of the baked one with ``clock_gettime`` - median, 99.9 %, worst case),
a ``Makefile`` and ``<name>.json`` (metadata).  The folder is written atomically
(:func:`hybrid_opt.export.reset_c.write_export_folder`).
"""

from __future__ import annotations

import json
from pathlib import Path

import casadi as ca
import numpy as np

from hybrid_opt.adaptive.estimator import (
    RLS_PARAMS,
    RLS_STATE,
    RLSEstimator,
    recorded_signal,
    rls_step_function,
)
from hybrid_opt.export.reset_c import (
    ExportError,
    c_array,
    fill_harness,
    harness_makefile,
    write_export_folder,
)

__all__ = ["estimator_functions", "export_estimator_c", "recorded_signal", "EXE"]

#: name of the harness executable built by :func:`hybrid_opt.export.reset_c.build_harness`
EXE = "estimator_bench"


def estimator_functions(estimator: RLSEstimator,
                        name: str = "ke_estimator") -> tuple[ca.Function, ca.Function]:
    """The parametrised and the baked CasADi step of ``estimator`` (module doc).

    Parameters
    ----------
    estimator : RLSEstimator
        The estimator whose settings are baked in.
    name : str
        Name of the C function.
    """
    if not isinstance(estimator, RLSEstimator):
        raise ExportError("the C export takes an RLSEstimator")
    if not name.isidentifier():
        raise ExportError(f"name must be a C identifier, got {name!r}")
    par = rls_step_function(estimator.regressor, name)
    s = ca.SX.sym("state", len(RLS_STATE))
    u = ca.SX.sym("sample", 3)
    s_next, out = par(s, u, ca.DM(estimator.params))
    baked = ca.Function(f"{name}_baked", [s, u], [s_next, out], ["state", "sample"],
                        ["state_next", "out"])
    return par, baked


_HARNESS = r"""/* Harness of the generated k_e estimator @NAME@ (hybrid-opt): runs the baked and the
 * parametrised variants over a recorded signal, compares them with the numpy outputs, and
 * times the baked call (one call per control sample) with clock_gettime.
 * Usage: ./estimator_bench [CALLS]   (prints one JSON line) */
#define _GNU_SOURCE
#include <math.h>
#include <sched.h>
#include <sys/mman.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "@NAME@.h"
#include "@NAME@_params.h"

@CLOCK@

@DIFF@

#define SZ_ARG (@NAME@_SZ_ARG > @NAME@_baked_SZ_ARG ? @NAME@_SZ_ARG : @NAME@_baked_SZ_ARG)
#define SZ_RES (@NAME@_SZ_RES > @NAME@_baked_SZ_RES ? @NAME@_SZ_RES : @NAME@_baked_SZ_RES)
#define SZ_IW (@NAME@_SZ_IW > @NAME@_baked_SZ_IW ? @NAME@_SZ_IW : @NAME@_baked_SZ_IW)
#define SZ_W (@NAME@_SZ_W > @NAME@_baked_SZ_W ? @NAME@_SZ_W : @NAME@_baked_SZ_W)

int main(int argc, char** argv) {
  long calls = argc > 1 ? atol(argv[1]) : 100000;
  if (calls < 1) calls = 1;
  const casadi_real* arg[SZ_ARG + 1];
  casadi_real* res[SZ_RES + 1];
  casadi_int iw[SZ_IW + 1];
  casadi_real w[SZ_W + 1];
  casadi_real state[NS], next[NS], out[3];
  double err_baked = 0.0, err_param = 0.0;
  for (int variant = 0; variant < 2; ++variant) {
    memset(state, 0, sizeof state);
    for (long k = 0; k < NSAMPLES; ++k) {
      arg[0] = state; arg[1] = &SAMPLES[3 * k]; arg[2] = PARAMS;
      res[0] = next; res[1] = out;
      int rc = variant == 0 ? @NAME@_baked(arg, res, iw, w, 0) : @NAME@(arg, res, iw, w, 0);
      if (rc) return 1;
      memcpy(state, next, sizeof state);
      for (int j = 0; j < 3; ++j) {
        double d = diff(out[j], EXPECTED[3 * k + j]);
        if (variant == 0 && d > err_baked) err_baked = d;
        if (variant == 1 && d > err_param) err_param = d;
      }
    }
  }
  long long* t = (long long*)malloc(sizeof(long long) * (size_t)calls);
  if (!t) return 2;
@REALTIME@  memset(state, 0, sizeof state);
  res[0] = next; res[1] = out;
  for (long i = 0; i < 1000; ++i) {  /* warm-up */
    arg[0] = state; arg[1] = &SAMPLES[3 * (i % NSAMPLES)];
    @NAME@_baked(arg, res, iw, w, 0);
    memcpy(state, next, sizeof state);
  }
@OVERHEAD@  memset(state, 0, sizeof state);
  double contact_calls = 0.0;
  for (long i = 0; i < calls; ++i) {
    arg[0] = state; arg[1] = &SAMPLES[3 * (i % NSAMPLES)];
    long long a = now_ns();
    @NAME@_baked(arg, res, iw, w, 0);
    long long b = now_ns();
    memcpy(state, next, sizeof state);
    contact_calls += out[2];
    t[i] = b - a;
  }
@SORT@  printf("{\"calls\": %ld, \"worst_ns\": %lld, \"median_ns\": %lld, \"p999_ns\": %lld, "
         "\"best_ns\": %lld, \"clock_overhead_ns\": %lld, \"max_rel_error_baked\": %.3g, "
         "\"max_rel_error_param\": %.3g, \"contact_fraction\": %.4f, \"samples\": %d, "
         "\"realtime\": %d, \"mlocked\": %d}\n",
         calls, t[calls - 1], t[calls / 2], t[i999], t[0], overhead, err_baked, err_param,
         contact_calls / (double)calls, NSAMPLES, rt, locked);
  free(t);
  return 0;
}
"""

def export_estimator_c(out_dir, estimator: RLSEstimator | None = None, *,
                       name: str = "ke_estimator", signal=None,
                       meta: dict | None = None) -> list[Path]:
    """Write the C of the RLS ``k_e`` estimator and its harness into ``out_dir`` (module doc).

    Parameters
    ----------
    out_dir : path-like
        Destination folder; created if absent (its parent must exist).  Files of the same
        names are replaced; other files are left alone.
    estimator : RLSEstimator, optional
        The options to bake in (default ``RLSEstimator()``).
    name : str
        C name of the function (an identifier).
    signal : array_like, optional
        ``(N, 3)`` test samples ``[x, xdot, F]`` of the harness (default
        :func:`recorded_signal`).
    meta : dict, optional
        Extra metadata for ``<name>.json`` (JSON-serialisable).

    Returns
    -------
    list of pathlib.Path
        The files written (build with :func:`hybrid_opt.export.reset_c.build_harness`
        ``exe=EXE``, run with :func:`hybrid_opt.export.reset_c.run_harness`).
    """
    est = RLSEstimator() if estimator is None else estimator
    par, baked = estimator_functions(est, name)
    sig = recorded_signal() if signal is None else np.asarray(signal, dtype=float)
    if sig.ndim != 2 or sig.shape[1] != 3 or sig.shape[0] < 1 or not np.all(np.isfinite(sig)):
        raise ExportError("signal must be an (N, 3) array of finite [x, xdot, F] samples")
    trace = est.run(sig[:, 0], sig[:, 1], sig[:, 2], engine="numpy")
    est.reset()
    expected = np.column_stack([trace.k_e, trace.x_c, trace.contact])
    doc = {"name": name, "casadi": ca.__version__, "state": list(RLS_STATE),
           "params_names": list(RLS_PARAMS),
           "params": [float(v) if np.isfinite(v) else None for v in est.params],
           "regressor": est.regressor, "samples": int(sig.shape[0]),
           "inputs": ["x", "xdot", "F"], "outputs": ["k_e", "x_c", "contact"],
           "equations": "F_ext = -k_e (x - x_c), (2.35) about x_c; RLS with forgetting",
           **(meta or {})}
    try:
        text = json.dumps(doc, indent=1, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ExportError(f"metadata is not JSON-serialisable: {exc}") from None
    guard = f"{name.upper()}_PARAMS_H"
    header = (f"/* constants of {name} (hybrid-opt) */\n#ifndef {guard}\n#define {guard}\n"
              f"#include <math.h>\n#define NS {len(RLS_STATE)}\n#define NSAMPLES {sig.shape[0]}\n"
              + c_array("PARAMS", est.params) + c_array("SAMPLES", sig)
              + c_array("EXPECTED", expected) + "#endif\n")
    return write_export_folder(out_dir, name, [par, baked], {
        f"{name}_params.h": header, "main.c": fill_harness(_HARNESS, name),
        "Makefile": harness_makefile(name, EXE, "the k_e estimator"), f"{name}.json": text + "\n"})
