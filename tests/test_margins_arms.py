"""Margins of the arms' digital loop (hybrid_opt.analysis.margins on the arm models): at
N = 1 equal to the 1-DOF model's margins (the gain as a scale of K_p), and for a decoupled
N = 2 arm (simultaneously diagonalisable full SPD matrices, where Phi splits into 1-DOF
loops) the smallest of its loops' margins; each margin checked on lifted_map itself."""

import numpy as np
import pytest

from hybrid_opt.analysis.margins import margins
from hybrid_opt.digital.lifted import lifted_map

TS, DELTA = 1e-3, 0.05
POINT = dict(delta=DELTA, n=0.2, k_e=1e4, sample_time=TS, delay=TS)


@pytest.mark.slow
def test_n1_arm_margins_equal_the_1dof_margins():
    kp0 = 3e4
    one = margins("rigid-1dof", kp_range=(kp0 * 10, kp0 * 100), kp_points_per_decade=10,
                  K_p=kp0, **POINT)
    arm = margins("rigid-ndof-linear", dof=1, kp_range=(10, 100), kp_points_per_decade=10,
                  K_p=kp0, **POINT)
    assert arm.gain_variable == "K_p scale" and arm.dof == 1 and arm.k_p == 1.0
    assert arm.sampled_spectral_radius == pytest.approx(one.sampled_spectral_radius,
                                                        rel=1e-11)
    assert arm.continuous_spectral_radius == pytest.approx(one.continuous_spectral_radius,
                                                           rel=1e-11)
    for f in ("critical_delay", "first_unstable_delay", "max_sample_time",
              "largest_stable_sample_time"):
        assert getattr(arm, f) == getattr(one, f), f
    assert one.critical_gain is not None and len(one.gain_crossings) == 1
    assert arm.critical_gain * kp0 == pytest.approx(one.critical_gain, rel=1e-9)
    # the crossing is one: stable just below, unstable just above (lifted_map itself)
    c = arm.critical_gain
    for f, below in ((0.999, True), (1.001, False)):
        r = lifted_map("rigid-ndof-linear", dof=1, K_p=c * f * kp0, **POINT).spectral_radius
        assert (r < 1) == below


def _spd(V, d):
    a = V @ np.diag(d) @ V.T
    return (a + a.T) / 2


@pytest.mark.slow
def test_decoupled_n2_arm_margins_are_its_weakest_loop():
    rng = np.random.default_rng(3)
    V, _ = np.linalg.qr(rng.standard_normal((2, 2)))
    m = np.array([1.0, 2.5])
    kp = np.array([2e4, 6e4])
    e = np.array([1.0, 0.4])
    over = {"M": _spd(V, m), "K_p": _spd(V, kp)}
    arm = margins("rigid-ndof-linear", dof=2, ke_shape=_spd(V, e), kp_range=(3, 300),
                  kp_points_per_decade=10, **over, **POINT)
    loops = [margins("rigid-1dof", **(POINT | {"k_e": POINT["k_e"] * e[i]}), m=m[i],
                     K_p=kp[i], kp_range=(3 * kp[i], 300 * kp[i]), kp_points_per_decade=10)
             for i in range(2)]
    assert arm.sampled_spectral_radius == pytest.approx(
        max(lo.sampled_spectral_radius for lo in loops), rel=1e-10)
    assert arm.critical_delay == min(lo.critical_delay for lo in loops)
    assert arm.max_sample_time == min(lo.max_sample_time for lo in loops)
    want = min(lo.critical_gain / k for lo, k in zip(loops, kp, strict=True))
    assert arm.critical_gain == pytest.approx(want, rel=1e-8)
    # and the delay margin on lifted_map: stable at the critical delay, not one sample on
    for d, stable in ((arm.critical_delay, True), (arm.first_unstable_delay, False)):
        r = lifted_map("rigid-ndof-linear", dof=2, ke_shape=_spd(V, e), **over,
                       **(POINT | {"delay": d})).spectral_radius
        assert (r < 1) == stable
