"""Online k_e estimation (hybrid_opt.adaptive.estimator): RLS against batch least squares, the
CasADi
step against the numpy update, the Kalman filter against the RLS, the contact detector, the
sensor model and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_opt.adaptive.estimator import (
    RLS_PARAMS,
    RLS_STATE,
    ContactDetector,
    EstimatorError,
    KalmanEstimator,
    RLSEstimator,
    rls_step_function,
    sensor_samples,
)
from symbolic.errors import HybridOptError

K_E, X_C, DT = 2000.0, 0.5, 1e-3


def signal(n: int = 300, *, noise: float = 0.0, seed: int = 0, bounce: bool = False):
    """Approach, contact (spring about X_C), release; optionally a second contact."""
    t = np.arange(n) * DT
    x = X_C - 0.01 + 0.03 * np.sin(np.pi * t / t[-1]) ** 2
    if bounce:
        x = X_C - 0.01 + 0.03 * np.sin(2 * np.pi * t / t[-1]) ** 2
    v = np.gradient(x, DT)
    f = -K_E * np.maximum(x - X_C, 0.0)
    f = f + noise * np.random.default_rng(seed).standard_normal(n)
    return x, v, f


def used_samples(est: RLSEstimator, x, f):
    """Replay the detector: the onset reference and the samples the RLS updates with."""
    d = est.detector
    contact, count = False, 0
    onset, used = None, []
    for k in range(x.size):
        contact, count, changed = d.step(contact, count, abs(f[k]))
        if changed and contact:
            assert onset is None, "one contact in this signal"
            onset = k
        if contact and abs(f[k]) >= d.f_off:
            used.append(k)
        if changed and not contact:
            break
    return onset, used


@pytest.mark.parametrize("lam", [1.0, 0.95])
def test_rls_equals_batch_weighted_least_squares(lam):
    x, v, f = signal(noise=0.3)
    est = RLSEstimator(forgetting=lam, trace_max=np.inf, k_std=3e3, f_std=2.0, dx_min=0.0,
                       r_max=np.inf)
    onset, used = used_samples(est, x, f)
    last = used[-1]
    for k in range(last + 1):
        est.update(x[k], v[k], f[k])
    theta = est.state[5:7]
    # reference: the minimiser of sum lambda^(N-k) e_k^2 + lambda^N |theta - theta0|^2_P0^-1
    x_r, f_r = x[onset - 1], f[onset - 1]  # |F| >= f_off on the sample before the onset
    assert abs(f_r) >= est.detector.f_off
    th0 = np.array([0.0, f_r])
    P0inv = np.diag([1 / 3e3 ** 2, 1 / 2.0 ** 2])
    N = len(used)

    def ref(weights, prior_w):
        A, b = prior_w * P0inv, prior_w * P0inv @ th0
        for w, k in zip(weights, used, strict=True):
            phi = np.array([-(x[k] - x_r), 1.0])
            A, b = A + w * np.outer(phi, phi), b + w * phi * f[k]
        return np.linalg.solve(A, b)

    w = lam ** (N - 1 - np.arange(N))
    np.testing.assert_allclose(theta, ref(w, lam ** N), rtol=1e-9)
    assert abs(theta[0] - K_E) / K_E < 0.02
    if lam < 1:  # the check can fail: another forgetting factor is another answer
        lw = lam ** 0.5
        assert not np.allclose(theta, ref(lw ** (N - 1 - np.arange(N)), lw ** N), rtol=1e-6)


@pytest.mark.parametrize("regressor", ["affine", "rate"])
def test_casadi_step_matches_numpy_update(regressor):
    x, v, f = signal(500, noise=0.4, seed=3, bounce=True)
    est = RLSEstimator(forgetting=0.97, regressor=regressor,
                       detector=ContactDetector(f_on=2.0, f_off=1.0, n_on=2, n_off=3))
    a = est.run(x, v, f, engine="numpy")
    b = est.run(x, v, f, engine="casadi")
    np.testing.assert_array_equal(a.contact, b.contact)
    np.testing.assert_allclose(a.k_e, b.k_e, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(a.x_c, b.x_c, rtol=1e-12, equal_nan=True)
    assert np.count_nonzero(np.diff(a.contact) > 0) == 2  # two contacts, two restarts
    # free space: k_e = 0, x_c undefined
    free = a.contact == 0
    assert np.all(a.k_e[free] == 0) and np.all(np.isnan(a.x_c[free]))


def test_step_function_shapes_and_names():
    fun = rls_step_function("affine")
    assert fun.name_in() == ["state", "sample", "params"]
    assert fun.size1_in(0) == len(RLS_STATE) == 11 and fun.size1_in(2) == len(RLS_PARAMS) == 12
    assert fun.size1_out(1) == 3


@pytest.mark.parametrize("make", [
    lambda: RLSEstimator(forgetting=0.99),
    lambda: RLSEstimator(forgetting=1.0, regressor="rate", k_std=1e6),  # small regressor
    lambda: KalmanEstimator(sigma_f=0.05),
])
def test_noiseless_estimate_is_exact_within_a_few_samples(make):
    x, v, f = signal()
    tr = make().run(x, v, f)
    k = np.flatnonzero(tr.contact)
    assert k.size > 100
    # within 5 samples of the detection the estimate is within 1 %, and it stays
    rel = np.abs(tr.k_e[k[5]:k[-1]] - K_E) / K_E
    assert rel.max() < 1e-2
    mid = k[k.size // 2]
    assert abs(tr.k_e[mid] - K_E) / K_E < 1e-5
    assert abs(tr.x_c[mid] - X_C) < 1e-6


def test_kalman_without_process_noise_is_rls_without_forgetting():
    """Bayesian linear regression two ways: KF (Q = 0, R = s^2) and RLS (lambda = 1)."""
    x, v, f = signal(noise=0.5, seed=1)
    s = 0.5
    kf = KalmanEstimator(q_k=0.0, q_c=0.0, sigma_f=s, k_std=s * 4e3, f_std=s * 1.5)
    rls = RLSEstimator(forgetting=1.0, trace_max=np.inf, k_std=4e3, f_std=1.5, r_max=np.inf)
    a, b = kf.run(x, v, f), rls.run(x, v, f, engine="numpy")
    np.testing.assert_array_equal(a.contact, b.contact)
    np.testing.assert_allclose(a.k_e, b.k_e, rtol=1e-9, atol=1e-6)
    # with process noise the filter tracks more and is a different estimate
    c = KalmanEstimator(q_k=1e4, sigma_f=s, k_std=s * 4e3, f_std=s * 1.5).run(x, v, f)
    assert np.max(np.abs(c.k_e - b.k_e)) > 1.0


def test_contact_detector_hysteresis():
    d = ContactDetector(f_on=2.0, f_off=1.0, n_on=2, n_off=2)
    f = [0, 3, 0, 3, 3, 1.5, 0.5, 1.5, 0.5, 0.5, 1.5, 3]
    #    -  1  reset 1  on  stay  1   reset  1   off  -    -    1
    np.testing.assert_array_equal(d.run(f), [0, 0, 0, 0, 1, 1, 1, 1, 1, 0, 0, 0])
    # the RLS reports k_e = 0 exactly where the detector says free space
    est = RLSEstimator(detector=d)
    out = [est.update(0.5 + 1e-3 * i, 0.0, -v) for i, v in enumerate(f)]
    assert [o.contact for o in out] == [bool(c) for c in d.run(f)]
    assert all(o.k_e == 0.0 for o in out if not o.contact)


def test_sensor_samples_delay_and_seeded_noise():
    x, v, f = signal(50)
    xs, vs, fs = sensor_samples(x, v, f, delay_x=2, delay_f=3)
    np.testing.assert_array_equal(xs[2:], x[:-2])
    np.testing.assert_array_equal(fs[3:], f[:-3])
    assert xs[0] == x[0] and fs[0] == f[0]
    a = sensor_samples(x, v, f, noise_f=0.1, noise_x=1e-4, seed=7)
    b = sensor_samples(x, v, f, noise_f=0.1, noise_x=1e-4, seed=7)
    c = sensor_samples(x, v, f, noise_f=0.1, noise_x=1e-4, seed=8)
    np.testing.assert_array_equal(a[2], b[2])
    assert not np.array_equal(a[2], c[2])


def test_equal_delay_shifts_mismatched_delay_biases():
    x, v, f = signal(400)
    est = RLSEstimator(forgetting=0.995)
    now = est.run(x, v, f)
    same = est.run(*sensor_samples(x, v, f, delay_x=3, delay_f=3))
    # an equal delay on every channel only shifts the data: the same estimate, 3 samples late
    np.testing.assert_array_equal(same.k_e[3:], now.k_e[:-3])
    lag = est.run(*sensor_samples(x, v, f, delay_x=0, delay_f=3))
    k = np.flatnonzero(lag.contact)
    late = k[k.size // 4:3 * k.size // 4]
    assert np.max(np.abs(now.k_e[late] - K_E)) / K_E < 1e-3
    assert np.max(np.abs(lag.k_e[late] - K_E)) / K_E > 0.05  # force lagging position: bias


@pytest.mark.parametrize("call, text", [
    (lambda: RLSEstimator(forgetting=0.0), "forgetting factor must lie in (0, 1]"),
    (lambda: RLSEstimator(forgetting=1.5), "forgetting factor must lie in (0, 1]"),
    (lambda: RLSEstimator(forgetting=float("nan")), "forgetting must be finite"),
    (lambda: RLSEstimator(k_prior=-1.0), "k_prior (stiffness) must be >= 0"),
    (lambda: RLSEstimator(regressor="cubic"), "regressor must be one of affine, rate"),
    (lambda: RLSEstimator(trace_max=0.0), "trace_max must be > 0"),
    (lambda: KalmanEstimator(k_prior=-5.0), "k_prior (stiffness) must be >= 0"),
    (lambda: KalmanEstimator(sigma_f=0.0), "sigma_f must be > 0"),
    (lambda: KalmanEstimator(q_k=-1.0), "q_k must be >= 0"),
    (lambda: ContactDetector(f_on=1.0, f_off=1.0), "hysteresis needs 0 <= f_off < f_on"),
    (lambda: ContactDetector(n_on=0), "n_on must be an integer >= 1"),
    (lambda: sensor_samples([0, 1], [0, 0], [0, 0], delay_f=-1), "delay_f must be a whole"),
    (lambda: sensor_samples([0, 1], [0, 0], [0]), "f has 1 samples, x has 2"),
    (lambda: RLSEstimator().run([0, np.nan], [0, 0], [0, 0]), "x must be a non-empty array"),
    (lambda: RLSEstimator().run([0, 1], [0, 0], [0, 0], engine="jit"), "engine must be"),
])
def test_bad_input_is_one_line(call, text):
    with pytest.raises(EstimatorError) as exc:
        call()
    assert isinstance(exc.value, HybridOptError)
    msg = str(exc.value)
    assert text in msg and "\n" not in msg


def test_offline_run_in_chunks_carries_the_state():
    """A signal longer than FOLD_CHUNK runs in several folds; the result is one run."""
    from hybrid_opt.adaptive.estimator import FOLD_CHUNK

    x, v, f = signal(2 * FOLD_CHUNK + 77, noise=0.2, seed=4, bounce=True)
    est = RLSEstimator(forgetting=0.99)
    a, b = est.run(x, v, f, engine="numpy"), est.run(x, v, f)
    np.testing.assert_array_equal(a.contact, b.contact)
    np.testing.assert_allclose(a.k_e, b.k_e, rtol=1e-11, atol=1e-8)


@pytest.mark.parametrize("make", [lambda: RLSEstimator(), lambda: KalmanEstimator(sigma_f=0.05)])
def test_contact_from_the_other_side(make):
    """Approach from above: F = -k_e (x - x_c) > 0 for x < x_c, the same model."""
    x, v, f = signal()
    x2 = 2 * X_C - x  # mirror: penetrates downwards, force positive
    f2 = -f
    tr = make().run(x2, -v, f2)
    k = np.flatnonzero(tr.contact)
    mid = k[k.size // 2]
    assert abs(tr.k_e[mid] - K_E) / K_E < 1e-5 and abs(tr.x_c[mid] - X_C) < 1e-6
    assert np.all(f2 >= 0)
