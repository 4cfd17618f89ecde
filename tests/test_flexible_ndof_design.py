"""Moore-Penrose K_h of the N-DOF flexible arm (:mod:`hybrid_opt.design.arms.flexible`).

* N = 1 equals :func:`moore_penrose_gain` of ``flexible-1dof-pd`` (passive, rigid,
  combined) at the 5.58 joint and at a random set;
* N = 2, random coupled matrices: ``A_dis`` / ``B_dis`` are the one-period map of the raw
  laws (``tests/flexible_ndof_laws.py``) integrated by scipy through impedance, reset and
  admittance; ``K_h`` satisfies the least-squares normal equations and any perturbation
  raises the residual; ``combined`` is the gamma-weighted sum (5.111);
* bad input is one line.
"""

from __future__ import annotations

import flexible_ndof_laws as fl
import laws
import numpy as np
import pytest
from scipy.integrate import solve_ivp

pytest.importorskip("hybrid_opt.models.ndof.resolve")

from hybrid_opt.design.arms.flexible import flexible_ndof_gain  # noqa: E402
from hybrid_opt.design.moore_penrose import moore_penrose_gain  # noqa: E402
from symbolic.errors import HybridOptError  # noqa: E402

DELTA, N = 0.01, 0.4


@pytest.mark.parametrize("desired", ["passive", "rigid", "combined"])
@pytest.mark.parametrize("pset", ["5.58", "random"])
def test_n1_equals_flexible_1dof_pd(desired, pset):
    over, one = {}, {}
    if pset == "random":
        over = {k: float(v[0, 0]) for k, v in fl.random_parameters(2, 1).items()
                if k != "k_e"}
        one = {("m" if k == "M" else k.replace("M_hat", "m_hat")): v for k, v in over.items()}
    preset = "5.58" if pset == "5.58" else None
    ours = flexible_ndof_gain(delta=DELTA, n=N, k_e=500.0, desired=desired, dof=1,
                              preset=preset, overrides=over)
    theirs = moore_penrose_gain("flexible-1dof-pd", delta=DELTA, n=N, k_e=500.0,
                                desired=desired, preset=preset, **one)
    scale = np.abs(theirs.K_h).max()
    np.testing.assert_allclose(ours.K_h, theirs.K_h, rtol=1e-7, atol=1e-9 * scale)
    np.testing.assert_allclose(ours.A_dis, theirs.A_dis, rtol=1e-9, atol=1e-12)
    assert abs(ours.spectral_radius_closed - theirs.spectral_radius_closed) < 1e-8


def _period_by_integration(impl, x_i, u, mats, n, delta):
    """X_i(t_k + delta) of the raw laws: impedance, reset (S_ai, B_ai), admittance, S_ia."""
    opts = dict(rtol=1e-11, atol=1e-13, method="DOP853")
    mid = solve_ivp(lambda t, x: impl.xdot_i(x), (0, (1 - n) * delta), x_i, **opts).y[:, -1]
    x_a = mats["S_ai"] @ mid + mats["B_ai"] @ u
    end = solve_ivp(lambda t, x: impl.xdot_a(x), (0, n * delta), x_a, **opts).y[:, -1]
    return mats["S_ia"] @ end


def test_period_map_and_least_squares_at_n2():
    over = fl.random_parameters(4, 2)
    over["K_p"] = over["K_p"] / 50  # a slower joint keeps the integration short
    gain = flexible_ndof_gain(delta=DELTA, n=N, desired="passive", dof=2, overrides=over)
    from hybrid_opt.models.ndof.resolve import matrix_model

    mats = matrix_model("flexible-ndof-linear", dof=2, overrides=over).matrices
    rng = np.random.default_rng(laws.stable_seed("design period"))
    impl = fl.FlexibleN(gain.values, 2, rng.uniform(-1, 1, 2))
    for _ in range(2):
        x_i, u = rng.standard_normal(8), rng.uniform(-1, 1, 2)
        got = _period_by_integration(impl, x_i, u, mats, N, DELTA)
        want = gain.A_dis @ x_i + gain.B_dis @ u
        assert np.abs(got - want).max() <= 1e-7 * np.abs(want).max()
    # K_h: normal equations of min |A_d - A_dis - B_dis K|_F, and a minimiser
    resid = gain.A_d - gain.A_dis - gain.B_dis @ gain.K_h
    assert np.abs(gain.B_dis.T @ resid).max() <= 1e-9 * np.abs(gain.B_dis).max() * np.abs(
        gain.A_d - gain.A_dis).max() * 8
    base = np.linalg.norm(resid)
    for _ in range(5):
        dK = rng.standard_normal(gain.K_h.shape) * 1e-3 * np.abs(gain.K_h).max()
        assert np.linalg.norm(gain.A_d - gain.A_dis - gain.B_dis @ (gain.K_h + dK)) > base
    assert gain.K_h.shape == (2, 8) and gain.K_switch.shape == (2, 8)


def test_combined_is_the_gamma_sum_and_rigid_matches_link_rows():
    kw = dict(delta=DELTA, n=N, dof=2, k_e=[300.0, 800.0])
    p = flexible_ndof_gain(desired="passive", **kw)
    r = flexible_ndof_gain(desired="rigid", **kw)
    c = flexible_ndof_gain(desired="combined", gamma=0.3, **kw)
    np.testing.assert_allclose(c.K_h, 0.3 * p.K_h + 0.7 * r.K_h, rtol=1e-12)
    d = flexible_ndof_gain(desired="combined", **kw)
    assert d.gamma == pytest.approx((1 - N) ** 2)
    # rigid: W = C = [I 0]; the motor rows of A_d are zero and not matched
    assert np.all(r.A_d[4:] == 0)
    C = np.eye(4, 8)
    res = C @ (r.A_d - r.A_closed)
    assert np.linalg.norm(res) <= np.linalg.norm(C @ (r.A_d - r.A_dis))


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"desired": "stiff"}, "desired must be one of"),
    ({"gamma": 0.5}, "gamma is only used"),
    ({"desired": "combined", "gamma": 1.5}, r"gamma must lie in \[0, 1\]"),
    ({"n": 0.0}, "n must be > 0"),
    ({"model": "rigid-ndof-linear"}, "N-DOF flexible design is for"),
])
def test_bad_input(kwargs, match):
    args = dict(delta=DELTA, n=N, dof=2) | kwargs
    with pytest.raises(HybridOptError, match=match):
        flexible_ndof_gain(**args)
