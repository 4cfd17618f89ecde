"""Convergence / bias table of the k_e estimators (hybrid_opt.adaptive.estimator_study)."""

from __future__ import annotations

import pytest

from hybrid_opt.adaptive.estimator import EstimatorError, KalmanEstimator
from hybrid_opt.adaptive.estimator_study import (
    contact_signal,
    convergence_table,
    format_table,
    make_estimator,
)


def test_synthetic_table_rows_and_trends():
    kw = dict(k_e=(2000.0,), source="synthetic", methods=("rls-affine", "kalman"),
              noise=((0.0, 0.0), (2.0, 5e-4)), delays=((0, 0), (3, 3), (0, 3)), seeds=2)
    rows = convergence_table(**kw)
    assert len(rows) == 2 * 2 * 3
    assert rows == convergence_table(**kw)  # seeded: deterministic
    by = {(r["method"], r["noise_f"], r["delay_x"], r["delay_f"]): r for r in rows}
    for m in ("rls-affine", "kalman"):
        clean, late = by[(m, 0.0, 0, 0)], by[(m, 0.0, 3, 3)]
        assert clean["converged"] == 1 and clean["converge_s"] < 0.02
        assert abs(clean["bias"]) < 1e-3
        # an equal delay on all channels shifts everything by 3 samples, no bias
        assert late["converge_s"] == pytest.approx(clean["converge_s"] + 0.003, abs=1e-9)
        assert late["detect_s"] == pytest.approx(clean["detect_s"] + 0.003, abs=1e-9)
        assert abs(late["bias"]) < 1e-3
        # force lagging position biases the estimate
        assert abs(by[(m, 0.0, 0, 3)]["bias"]) > 0.01
        # noise: larger error
        assert by[(m, 2.0, 0, 0)]["rms"] > 10 * clean["rms"]
    text = format_table(rows)
    assert len(text.splitlines()) == len(rows) + 1 and "conv ms" in text


def test_simulated_contact_converges_within_a_few_samples():
    sig = contact_signal(1000.0, source="simulate")
    assert sig.onset > 0 and sig.x_c == 0.5
    row, = convergence_table(k_e=(1000.0,), methods=("rls-affine",), noise=((0.0, 0.0),),
                             delays=((0, 0),), seeds=1)
    assert row["source"] == "simulate" and row["converge_s"] <= 0.005


def test_make_estimator_thresholds_above_noise():
    est = make_estimator("kalman", 2.0, 1e-4)
    assert isinstance(est, KalmanEstimator) and est.detector.f_on == 10.0
    assert est.detector.f_off == 5.0 and est.sigma_x == 1e-4


@pytest.mark.parametrize("call, text", [
    (lambda: contact_signal(-1.0), "k_e must be a finite stiffness > 0"),
    (lambda: contact_signal(1.0, source="lab"), "source must be simulate or synthetic"),
    (lambda: make_estimator("lms", 0, 0), "method must be one of"),
    (lambda: convergence_table(seeds=0), "seeds must be an integer >= 1"),
    (lambda: convergence_table(tol=1.5), "tol must lie in (0, 1)"),
    (lambda: convergence_table(methods=("x",)), "method must be one of"),
    (lambda: convergence_table(forgetting=1.2), "forgetting factor must lie in"),
])
def test_bad_input(call, text):
    with pytest.raises(EstimatorError) as exc:
        call()
    assert text in str(exc.value) and "\n" not in str(exc.value)
