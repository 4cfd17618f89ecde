"""The scheduled reset in C (issue 13 item 5): RLS estimate, table lookup with the dwell
time, reset input; one call per sample, checked against the numpy reference (the
estimator's ``update`` and :class:`GainSelector`) in CasADi and in the built harness."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_scenario import TUNED, table

from hybrid_opt.adaptive.estimator import RLS_STATE
from hybrid_opt.adaptive.schedule import schedule_from_dict
from hybrid_opt.export.estimator import recorded_signal
from hybrid_opt.export.reset_c import ExportError, build_harness, run_harness
from hybrid_opt.export.scheduled import (
    EXE,
    export_scheduled_c,
    reference_outputs,
    sample_inputs,
    scheduled_functions,
)
from hybrid_opt.runtime.codegen import find_compiler

SCHED = schedule_from_dict(table(TUNED))
SIG = recorded_signal(k_e=3000.0)


def casadi_outputs(fun, sig, period, ni):
    st = np.zeros(len(RLS_STATE) + 2)
    st[-2] = -1
    xis = sample_inputs(sig, ni)
    out = []
    for i, u in enumerate(sig):
        s1, o = fun(st, u, xis[i], float(i % period == 0))
        st = np.asarray(s1).ravel()
        out.append(np.asarray(o).ravel())
    return np.array(out)


@pytest.mark.parametrize("dwell", [None, 3])
def test_casadi_step_matches_numpy_reference(dwell):
    fun = scheduled_functions(SCHED, dwell=dwell)
    got = casadi_outputs(fun, SIG, 20, 2)
    want = reference_outputs(SCHED, SIG, 20, dwell=dwell)
    assert np.allclose(got, want, rtol=1e-12, atol=1e-12, equal_nan=True)
    assert len(set(want[:, 3])) >= 2  # the signal crosses cells
    # the dwell time holds the cell: a perturbed dwell gives another cell sequence
    other = reference_outputs(SCHED, SIG, 20, dwell=50)
    assert not np.array_equal(other[:, 3], want[:, 3])


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_harness_builds_checks_and_times(tmp_path):
    files = export_scheduled_c(tmp_path / "c", SCHED, period=20, signal=SIG)
    assert {p.name for p in files} >= {"scheduled_reset.c", "main.c", "Makefile"}
    out = run_harness(build_harness(tmp_path / "c", exe=EXE), calls=20_000)
    assert out["max_rel_error"] < 1e-12 and out["cell_changes"] >= 1
    assert out["median_ns"] > 0 and out["worst_ns"] >= out["median_ns"]
    meta = json.loads((tmp_path / "c" / "scheduled_reset.json").read_text())
    assert meta["cells"] == 4 and meta["period_samples"] == 20


def test_bad_export_input(tmp_path):
    with pytest.raises(ExportError, match="GainSchedule"):
        scheduled_functions({"cells": []})
    with pytest.raises(ExportError, match="C identifier"):
        scheduled_functions(SCHED, name="no good")
    with pytest.raises(ExportError, match=r"\(N, 3\)"):
        export_scheduled_c(tmp_path / "c", SCHED, signal=np.zeros((4, 2)))
