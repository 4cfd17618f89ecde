"""The scheduled reset as standalone C: estimate, table lookup and reset, one call per sample.

Per control sample the scheduled hybrid controller (:mod:`hybrid_opt.adaptive.compare`)

1. updates the ``k_e`` estimate from the delayed, noisy sample ``[x, xdot, F]`` (the RLS
   step of :func:`hybrid_opt.adaptive.estimator.rls_step_function`: contact detection with
   hysteresis, recursive least squares with forgetting);
2. at the first sample of a period (``latch = 1``) looks the gain table up at the estimate
   *before* this sample's update (the estimate after the previous period's last sample, as
   :func:`hybrid_opt.adaptive.runner.scenario_run`): piecewise constant per cell
   (:meth:`hybrid_opt.adaptive.schedule.GainSchedule.cell_index`), with the dwell time of
   :class:`~hybrid_opt.adaptive.schedule.GainSelector` (a change only ``dwell`` periods
   after the last one);
3. returns the reset input of the held cell, ``v = K_switch . X_i + K_pa F`` (3.94),
   (6.15), (6.20) - applied by the caller at the switch sample - with the cell's ``n``.

:func:`scheduled_functions` builds ``<name>(state[12], sample[3], x_i[n_i], latch) ->
(state_next[12], out[6])`` with the table baked in; ``state = [RLS state (10), cell,
periods since the last change]`` (start: zeros and ``cell = -1``: the first lookup takes
the estimate's cell), ``out = [k_hat, x_c, contact, cell, n, v]``.  :func:`export_scheduled_c`
writes it with a harness (``main.c``: checks the C against the numpy reference
:func:`reference_outputs` on a recorded free-space / contact / release signal, then times
every call - median, 99.9 %, worst) through
:func:`hybrid_opt.export.reset_c.write_export_folder`.
"""

from __future__ import annotations

import json
from pathlib import Path

import casadi as ca
import numpy as np

from hybrid_opt.adaptive.estimator import RLS_STATE, RLSEstimator, rls_step_function
from hybrid_opt.adaptive.schedule import GainSchedule, GainSelector
from hybrid_opt.export.estimator import recorded_signal
from hybrid_opt.export.reset_c import (
    ExportError,
    c_array,
    fill_harness,
    harness_makefile,
    write_export_folder,
)

__all__ = ["scheduled_functions", "reference_outputs", "export_scheduled_c", "sample_inputs",
           "EXE",
           "OUTPUTS"]

#: harness executable
EXE = "scheduled_bench"
#: the outputs of one call
OUTPUTS = ("k_hat", "x_c", "contact", "cell", "n", "v")


def _table(s: GainSchedule):
    if not isinstance(s, GainSchedule):
        raise ExportError("the scheduled export takes a GainSchedule")
    edges = np.asarray(s.edges, dtype=float)
    n = np.array([c.n for c in s.cells])
    K = np.array([c.k_switch for c in s.cells], dtype=float)
    kpa = np.array([0.0 if c.k_pa is None else c.k_pa for c in s.cells])
    return edges, n, K, kpa


def scheduled_functions(s: GainSchedule, estimator: RLSEstimator | None = None, *,
                        dwell: int | None = None, name: str = "scheduled_reset") -> ca.Function:
    """The per-sample step of the module doc as a CasADi function (table baked in).

    Parameters
    ----------
    s : GainSchedule
        The schedule (its table baked in).
    estimator : RLSEstimator, optional
        The online ``k_e`` estimator folded into the step.
    dwell : int, optional
        Periods a cell change must wait (default the schedule's dwell, at least 1).
    name : str
        Name of the C function.
    """
    if not name.isidentifier():
        raise ExportError(f"name must be a C identifier, got {name!r}")
    est = RLSEstimator() if estimator is None else estimator
    edges, n_c, K, kpa = _table(s)
    ncell, ni = K.shape
    dw = 1 if dwell is None else max(int(dwell), 1)  # as GainSelector: 1 by default
    rls = rls_step_function(est.regressor, f"{name}_rls")
    st = ca.SX.sym("state", len(RLS_STATE) + 2)
    u = ca.SX.sym("sample", 3)
    xi = ca.SX.sym("x_i", ni)
    latch = ca.SX.sym("latch")
    s_rls, out_rls = rls(st[:len(RLS_STATE)], u, ca.DM(est.params))
    k_prev = ca.if_else(st[0] > 0.5, ca.fmax(st[5], 0), 0)  # the estimate before this sample
    want = 0
    for e in edges[1:-1]:
        want = want + ca.if_else(k_prev >= float(e), 1, 0)
    cell, since = st[len(RLS_STATE)], st[len(RLS_STATE) + 1]
    since1 = since + 1
    change = ca.logic_or(cell < -0.5, ca.logic_and(want != cell, since1 >= dw))
    new_cell = ca.if_else(latch > 0.5, ca.if_else(change, want, cell), cell)
    first = cell < -0.5  # the first lookup is no change (GainSelector): the dwell starts full
    new_since = ca.if_else(latch > 0.5, ca.if_else(first, dw, ca.if_else(change, 0, since1)),
                           since)
    n_out, v = 0, 0
    for j in range(ncell):
        on = ca.if_else(ca.fabs(new_cell - j) < 0.5, 1, 0)
        n_out = n_out + on * float(n_c[j])
        v = v + on * (ca.dot(ca.DM(K[j]), xi) + float(kpa[j]) * u[2])
    s_next = ca.vertcat(s_rls, new_cell, new_since)
    out = ca.vertcat(out_rls[0], out_rls[1], out_rls[2], new_cell, n_out, v)
    return ca.Function(name, [st, u, xi, latch], [s_next, out],
                       ["state", "sample", "x_i", "latch"], ["state_next", "out"])


def sample_inputs(sig: np.ndarray, ni: int) -> np.ndarray:
    """A deterministic impedance-state test input per sample (position and velocity, then
    their scaled copies).

    Parameters
    ----------
    sig : numpy.ndarray
        The ``(samples, 3)`` test signal ``[x, xdot, F]``.
    ni : int
        Impedance states per sample.
    """
    base = np.column_stack([sig[:, 0], sig[:, 1]])
    return np.tile(base, (1, -(-ni // 2)))[:, :ni] * (1 + np.arange(ni) / 10)


def reference_outputs(s: GainSchedule, sig: np.ndarray, period: int, *,
                      estimator: RLSEstimator | None = None,
                      dwell: int | None = None) -> np.ndarray:
    """The numpy reference of every call over ``sig`` (``latch`` every ``period`` samples):
    :meth:`RLSEstimator.update` and :class:`GainSelector` (rows :data:`OUTPUTS`).

    Parameters
    ----------
    s : GainSchedule
        The schedule.
    sig : numpy.ndarray
        The ``(samples, 3)`` test signal.
    period : int
        Samples per switching period (a latch each).
    estimator : RLSEstimator, optional
        The online estimator.
    dwell : int, optional
        Dwell periods of the selector.
    """
    est = RLSEstimator() if estimator is None else estimator
    est.reset()
    sel = GainSelector(s, dwell)
    _, _, K, _ = _table(s)
    xis = sample_inputs(sig, K.shape[1])
    out = np.empty((sig.shape[0], len(OUTPUTS)))
    k_prev, g = 0.0, None
    for i, (x, xd, f) in enumerate(sig):
        if i % period == 0:
            g = sel.update(k_prev)
        e = est.update(float(x), float(xd), float(f))
        kpa = 0.0 if g.k_pa is None else g.k_pa
        v = float(np.ravel(g.k_switch) @ xis[i] + kpa * f)
        out[i] = [e.k_e, e.x_c, float(e.contact), g.cell, g.n, v]
        k_prev = e.k_e
    est.reset()
    return out


_HARNESS = r"""/* Harness of the generated scheduled reset @NAME@ (hybrid-opt): estimate, table
 * lookup and reset per control sample; checks against the numpy outputs, then times every
 * call with clock_gettime.  Usage: ./scheduled_bench [CALLS]   (prints one JSON line) */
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

static void start(casadi_real* state) {
  memset(state, 0, sizeof(casadi_real) * NS);
  state[NS - 2] = -1.0;  /* no cell yet */
}

int main(int argc, char** argv) {
  long calls = argc > 1 ? atol(argv[1]) : 100000;
  if (calls < 1) calls = 1;
  const casadi_real* arg[@NAME@_SZ_ARG + 1];
  casadi_real* res[@NAME@_SZ_RES + 1];
  casadi_int iw[@NAME@_SZ_IW + 1];
  casadi_real w[@NAME@_SZ_W + 1];
  casadi_real state[NS], next[NS], out[NOUT], latch;
  double err = 0.0;
  start(state);
  res[0] = next; res[1] = out;
  for (long k = 0; k < NSAMPLES; ++k) {
    latch = (k % PERIOD) == 0;
    arg[0] = state; arg[1] = &SAMPLES[3 * k]; arg[2] = &XI[NI * k]; arg[3] = &latch;
    if (@NAME@(arg, res, iw, w, 0)) return 1;
    memcpy(state, next, sizeof state);
    for (int j = 0; j < NOUT; ++j) {
      double d = diff(out[j], EXPECTED[NOUT * k + j]);
      if (d > err) err = d;
    }
  }
  long long* t = (long long*)malloc(sizeof(long long) * (size_t)calls);
  if (!t) return 2;
@REALTIME@  start(state);
  for (long i = 0; i < 1000; ++i) {  /* warm-up */
    latch = (i % PERIOD) == 0;
    arg[0] = state; arg[1] = &SAMPLES[3 * (i % NSAMPLES)]; arg[2] = &XI[NI * (i % NSAMPLES)];
    @NAME@(arg, res, iw, w, 0);
    memcpy(state, next, sizeof state);
  }
@OVERHEAD@  start(state);
  double changes = 0.0;
  for (long i = 0; i < calls; ++i) {
    long k = i % NSAMPLES;
    latch = (i % PERIOD) == 0;
    arg[0] = state; arg[1] = &SAMPLES[3 * k]; arg[2] = &XI[NI * k];
    long long a = now_ns();
    @NAME@(arg, res, iw, w, 0);
    long long b = now_ns();
    changes += next[NS - 2] != state[NS - 2];
    memcpy(state, next, sizeof state);
    t[i] = b - a;
  }
@SORT@  printf("{\"calls\": %ld, \"worst_ns\": %lld, \"median_ns\": %lld, \"p999_ns\": %lld, "
         "\"best_ns\": %lld, \"clock_overhead_ns\": %lld, \"max_rel_error\": %.3g, "
         "\"cell_changes\": %.0f, \"samples\": %d, \"realtime\": %d, \"mlocked\": %d}\n",
         calls, t[calls - 1], t[calls / 2], t[i999], t[0], overhead, err, changes, NSAMPLES,
         rt, locked);
  free(t);
  return 0;
}
"""


def export_scheduled_c(out_dir, s: GainSchedule, estimator: RLSEstimator | None = None, *,
                       dwell: int | None = None, period: int | None = None,
                       name: str = "scheduled_reset", signal=None) -> list[Path]:
    """Write the C of the scheduled reset and its harness into ``out_dir`` (module doc).

    Parameters
    ----------
    out_dir : path-like
        Destination folder (its parent must exist).
    s : GainSchedule
        The gain table (baked in).
    estimator : RLSEstimator, optional
        The estimator options (default ``RLSEstimator()``).
    dwell : int, optional
        Periods between gain changes (default 1, as :class:`GainSelector`).
    period : int, optional
        Samples per period of the harness's ``latch`` (default ``delta / 1 ms``).
    name : str
        C name of the function.
    signal : array_like, optional
        ``(N, 3)`` test samples ``[x, xdot, F]`` (default: a recorded signal whose contact
        stiffness crosses cells).

    Returns
    -------
    list of pathlib.Path
        The files written (build with :func:`hybrid_opt.export.reset_c.build_harness`
        ``exe=EXE``).
    """
    est = RLSEstimator() if estimator is None else estimator
    fun = scheduled_functions(s, est, dwell=dwell, name=name)
    P = int(round(s.delta / 1e-3)) if period is None else int(period)
    if P < 1:
        raise ExportError(f"period must be a whole number of samples >= 1, got {period!r}")
    if signal is None:
        sig = recorded_signal(k_e=float(s.cells[-1].ke_design))
    else:
        sig = np.asarray(signal, dtype=float)
    if sig.ndim != 2 or sig.shape[1] != 3 or not np.all(np.isfinite(sig)):
        raise ExportError("signal must be an (N, 3) array of finite [x, xdot, F] samples")
    ni = len(s.cells[0].k_switch)
    expected = reference_outputs(s, sig, P, estimator=est, dwell=dwell)
    doc = {"name": name, "casadi": ca.__version__, "model": s.model, "cells": len(s.cells),
           "edges": [float(e) for e in s.edges], "n": [c.n for c in s.cells],
           "k_switch": [list(c.k_switch) for c in s.cells], "period_samples": P,
           "dwell_periods": GainSelector(s, dwell).dwell, "outputs": list(OUTPUTS),
           "inputs": ["state", "sample [x, xdot, F]", "x_i", "latch"],
           "equations": "RLS on F = -k_e (x - x_c); cell of k_hat; v = K_switch . X_i + "
                        "K_pa F (3.94), (6.15), (6.20)"}
    guard = f"{name.upper()}_PARAMS_H"
    header = (f"/* constants of {name} (hybrid-opt) */\n#ifndef {guard}\n#define {guard}\n"
              f"#include <math.h>\n#define NS {len(RLS_STATE) + 2}\n#define NOUT {len(OUTPUTS)}\n"
              f"#define NI {ni}\n#define PERIOD {P}\n#define NSAMPLES {sig.shape[0]}\n"
              + c_array("SAMPLES", sig) + c_array("XI", sample_inputs(sig, ni))
              + c_array("EXPECTED", expected) + "#endif\n")
    return write_export_folder(out_dir, name, [fun], {
        f"{name}_params.h": header, "main.c": fill_harness(_HARNESS, name),
        "Makefile": harness_makefile(name, EXE, "the scheduled reset"),
        f"{name}.json": json.dumps(doc, indent=1) + "\n"})
