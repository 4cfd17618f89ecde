"""C export of the online k_e estimator (hybrid_opt.export.estimator)."""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest

from hybrid_opt.adaptive.estimator import RLS_PARAMS, RLS_STATE, ContactDetector, RLSEstimator
from hybrid_opt.export.estimator import (
    EXE,
    estimator_functions,
    export_estimator_c,
    recorded_signal,
)
from hybrid_opt.export.reset_c import ExportError, build_harness, run_harness
from hybrid_opt.runtime.codegen import find_compiler


@pytest.mark.parametrize("regressor", ["affine", "rate"])
def test_baked_and_parametrised_match_numpy(regressor):
    est = RLSEstimator(forgetting=0.97, regressor=regressor,
                       detector=ContactDetector(f_on=1.5, f_off=0.7, n_on=2, n_off=2))
    par, baked = estimator_functions(est)
    sig = recorded_signal(300, noise_f=0.3, seed=2)
    ref = est.run(sig[:, 0], sig[:, 1], sig[:, 2], engine="numpy")
    s_p = s_b = np.zeros(len(RLS_STATE))
    for k in range(sig.shape[0]):
        s_p, y_p = par(s_p, sig[k], est.params)
        s_b, y_b = baked(s_b, sig[k])
        y_p, y_b = np.array(y_p).ravel(), np.array(y_b).ravel()
        want = np.array([ref.k_e[k], ref.x_c[k], ref.contact[k]])
        np.testing.assert_allclose(y_p, want, rtol=1e-12, atol=1e-9, equal_nan=True)
        np.testing.assert_allclose(y_b, want, rtol=1e-12, atol=1e-9, equal_nan=True)
    assert 0 < ref.contact.mean() < 1  # the signal has free space and contact


def test_export_writes_a_complete_folder(tmp_path):
    files = export_estimator_c(tmp_path / "c", meta={"note": "test"})
    names = sorted(p.name for p in files)
    assert names == ["Makefile", "ke_estimator.c", "ke_estimator.h", "ke_estimator.json",
                     "ke_estimator_params.h", "main.c"]
    doc = json.loads((tmp_path / "c" / "ke_estimator.json").read_text())
    assert doc["note"] == "test" and doc["outputs"] == ["k_e", "x_c", "contact"]
    head = (tmp_path / "c" / "ke_estimator_params.h").read_text()
    assert "NAN" in head and "#define NSAMPLES 400" in head
    # trace_max = inf (bounded trace off) is written as C's INFINITY and JSON null
    export_estimator_c(tmp_path / "d", RLSEstimator(trace_max=np.inf))
    assert "INFINITY" in (tmp_path / "d" / "ke_estimator_params.h").read_text()
    params = json.loads((tmp_path / "d" / "ke_estimator.json").read_text())["params"]
    assert params[RLS_PARAMS.index("trace_max")] is None


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_harness_builds_checks_and_times(tmp_path):
    export_estimator_c(tmp_path / "c")
    out = run_harness(build_harness(tmp_path / "c", exe=EXE), calls=20_000)
    assert out["max_rel_error_baked"] < 1e-12 and out["max_rel_error_param"] < 1e-12
    assert out["calls"] == 20_000 and 0 < out["contact_fraction"] < 1
    assert 0 < out["best_ns"] <= out["median_ns"] <= out["worst_ns"]


def test_bad_export_input(tmp_path):
    with pytest.raises(ExportError, match="C identifier"):
        export_estimator_c(tmp_path / "c", name="not-an-id")
    with pytest.raises(ExportError, match=r"\(N, 3\) array"):
        export_estimator_c(tmp_path / "c", signal=np.zeros((5, 2)))
    with pytest.raises(ExportError, match="takes an RLSEstimator"):
        estimator_functions("rls")
    (tmp_path / "file").write_text("x")
    with pytest.raises(ExportError, match="exists and is not a folder"):
        export_estimator_c(tmp_path / "file")
    assert not (tmp_path / "c").exists()  # nothing half-written
    assert isinstance(estimator_functions(RLSEstimator())[1], ca.Function)
