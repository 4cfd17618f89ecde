"""Stability maps (both evaluation paths) and boundaries (every crossing, tightly bisected)."""


import numpy as np
import pytest
import scipy.optimize

from hybrid_opt.analysis.stability import boundary, max_real_part, spectral_radius, stability_map

pytestmark = [pytest.mark.usefixtures("vm_env"),
              pytest.mark.filterwarnings("ignore::RuntimeWarning")]


@pytest.mark.parametrize("model,preset", [("rigid-1dof", "2.33"), ("flexible-1dof", "5.58")])
def test_uniform_grid_path_matches_pointwise(model, preset):
    n = np.linspace(0, 1, 12)
    ke = np.geomspace(1, 1e7, 9)
    fast = stability_map(model, delta=0.02, n=n, k_e=ke, preset=preset)
    slow = stability_map(model, delta=0.02, n=n[::-1], k_e=ke, preset=preset)[::-1]
    assert fast.shape == (12, 9)
    np.testing.assert_allclose(fast, slow, rtol=1e-9)
    one = spectral_radius(model, delta=0.02, n=n[5], k_e=ke[4], preset=preset)
    assert one == pytest.approx(fast[5, 4], rel=1e-9)


def test_convex_map_is_the_hurwitz_test():
    n = np.array([0.0, 0.5, 1.0])
    ke = np.array([10.0, 1e5])
    rho = stability_map("rigid-1dof-convex", delta=0.05, n=n, k_e=ke, preset="2.33")
    x = max_real_part("rigid-1dof-convex", n=n, k_e=ke, preset="2.33")
    np.testing.assert_allclose(rho, np.exp(0.05 * x), rtol=1e-12)
    assert ((rho < 1) == (x < 0)).all()


def test_boundary_crossings_are_roots():
    delta, n = 0.05, 0.2
    (b,) = boundary("rigid-1dof", delta=delta, n=n, ke_range=(1e3, 1e5), preset="2.33",
                    points_per_decade=400)
    assert len(b.crossings) >= 2

    def f(k):
        return spectral_radius("rigid-1dof", delta=delta, n=n, k_e=k, preset="2.33") - 1

    for r in b.crossings:
        assert abs(f(r)) < 1e-8
        ref = scipy.optimize.brentq(f, r * (1 - 1e-6), r * (1 + 1e-6), xtol=1e-14, rtol=1e-14)
        assert abs(r - ref) <= 1e-10 * ref
    assert b.critical_ke == b.crossings[0]
    for a, c in b.stable_intervals:
        mid = np.sqrt(a * c)
        assert f(mid) < 0
    assert b.stable_intervals[0][0] == 1e3


def test_boundary_finds_a_window_narrower_than_the_scan():
    """With a coarse scan the refinement at near-1 extrema still finds both edges."""
    fine = boundary("rigid-1dof", delta=0.05, n=0.2, ke_range=(5e4, 8e4), preset="2.33",
                    points_per_decade=4000)[0]
    coarse = boundary("rigid-1dof", delta=0.05, n=0.2, ke_range=(5e4, 8e4), preset="2.33",
                      points_per_decade=10, band=0.5)[0]
    assert len(fine.crossings) == len(coarse.crossings)
    np.testing.assert_allclose(fine.crossings, coarse.crossings, rtol=1e-10)
