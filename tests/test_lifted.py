"""The lifted period map Phi of the digital loop (hybrid_opt.digital.lifted): an independent mpmath
construction, the T_s -> 0 limit, perturbed conventions, the API keywords, bad input."""

import math

import numpy as np
import pytest
from lifted_reference import flexible_rho, rigid_rho

import hybrid_opt as ho
from hybrid_opt.analysis.stability import boundary, spectral_radius, stability_map
from hybrid_opt.digital.lifted import LiftedInputError, lifted_map, schedule
from symbolic.errors import HybridOptError
from symbolic.models import get_spec
from symbolic.numeric import resolve

TS = 1e-3
DELTA = 0.05


def _values(model, preset, **over):
    return resolve(get_spec(model), preset, over)


@pytest.mark.parametrize("model, preset, over, d, n, ke", [
    ("rigid-1dof", "2.34", {}, 2, 0.5, 100.0),     # K_p = 1e6, m != M_theta, unstable
    ("rigid-1dof", "2.34", {}, 1, 0.3, 1e4),
    ("rigid-1dof", "2.34", {}, 0, 0.7, 1e3),
    ("rigid-1dof", "2.34", {"K_p": 3e4}, 2, 0.3, 1e4),
    ("rigid-1dof", "3.26", {}, 2, 1.0, 1e3),
    ("rigid-1dof-pd", "2.34", {}, 2, 0.5, 100.0),
    ("rigid-1dof-pd", "3.26", {}, 1, 0.0, 100.0),
])
def test_rho_matches_an_independent_mpmath_construction(model, preset, over, d, n, ke):
    want = rigid_rho(_values(model, preset, **over), pd=model.endswith("pd"), delta=DELTA,
                     n=n, k_e=ke, sample_time=TS, delay=d)
    got = lifted_map(model, delta=DELTA, n=n, k_e=ke, sample_time=TS, delay=d * TS,
                     preset=preset, **over).spectral_radius
    assert got == pytest.approx(float(want), rel=1e-11)


@pytest.mark.parametrize("model, preset, over, ts, delta, d, n, ke", [
    ("flexible-1dof", "5.58", {}, 1e-4, 0.005, 2, 0.5, 100.0),
    ("flexible-1dof", "5.58", {}, 1e-3, DELTA, 1, 0.3, 1e4),        # rho ~ 2e6
    ("flexible-1dof", "6.5", {}, 1e-3, DELTA, 2, 0.5, 100.0),
    ("flexible-1dof-pd", "5.58", {}, 1e-4, 0.005, 2, 0.5, 100.0),
    ("flexible-1dof-pd", "5.58", {"m_hat": 3.0, "K_p": 2e4}, 1e-3, DELTA, 2, 0.3, 1e4),
])
def test_flexible_rho_matches_an_independent_construction(model, preset, over, ts, delta, d,
                                                          n, ke):
    want = flexible_rho(_values(model, preset, **over), pd=model.endswith("pd"), delta=delta,
                        n=n, k_e=ke, sample_time=ts, delay=d)
    got = lifted_map(model, delta=delta, n=n, k_e=ke, sample_time=ts, delay=d * ts,
                     preset=preset, **over).spectral_radius
    assert got == pytest.approx(want, rel=1e-10)


@pytest.mark.parametrize("variant", ["late_reset", "current_force"])
def test_a_perturbed_convention_changes_rho(variant):
    vals = _values("rigid-1dof", "3.26")
    kw = dict(pd=False, delta=DELTA, n=0.5, k_e=1e3, sample_time=TS, delay=2)
    ours = lifted_map("rigid-1dof", delta=DELTA, n=0.5, k_e=1e3, sample_time=TS,
                      delay=2 * TS, preset="3.26").spectral_radius
    assert ours == pytest.approx(float(rigid_rho(vals, **kw)), rel=1e-11)
    other = float(rigid_rho(vals, **kw, variant=variant))
    assert abs(other / ours - 1) > 1e-5


@pytest.mark.parametrize("model, preset, ke, ratios", [
    ("rigid-1dof", "2.34", 100.0, (50, 500, 5000)),
    ("rigid-1dof-pd", "3.26", 1e3, (50, 500, 5000)),
    # 5.58 at 1 kHz is far from the limit (rho ~ 1e22, see the report): start at 10 kHz
    ("flexible-1dof-pd", "5.58", 100.0, (500, 5000, 50000)),
    ("lwr-joint", "6.5", None, (50, 500, 5000)),
])
def test_rho_converges_to_the_continuous_rho_at_first_order(model, preset, ke, ratios):
    want = spectral_radius(model, delta=DELTA, n=0.5, k_e=ke, preset=preset)
    err = [abs(spectral_radius(model, delta=DELTA, n=0.5, k_e=ke, preset=preset,
                               sample_time=DELTA / r, delay=0.0) - want) for r in ratios]
    rates = [math.log10(err[i] / err[i + 1]) for i in range(2)]
    assert err[-1] < 1e-3 * want
    # error ~ C T_s: a factor 10 per decade of T_s (measured: 0.997, 1.000 for rigid-1dof
    # 2.34; 1.16, 1.02 for the PD model; 1.002, 1.000 flexible-pd; 0.973, 0.998 lwr-joint)
    assert rates[0] == pytest.approx(1.0, abs=0.2)
    assert rates[1] == pytest.approx(1.0, abs=0.03)


def test_state_names_schedule_and_unpacking():
    L = lifted_map("flexible-1dof", delta=DELTA, n=0.333, k_e=100.0, sample_time=TS,
                   delay=2e-3, preset="5.58")
    phi, names = L
    assert phi.shape == (len(names),) * 2 == (18, 18)
    assert names[:8] == ("x", "y", "xdot", "ydot", "x_d", "xdot_d", "u_held", "F_held")
    assert names[8:13] == ("x[k-2]", "y[k-2]", "xdot[k-2]", "ydot[k-2]", "F_ext[k-2]")
    assert (L.samples, L.admittance_samples, L.impedance_samples, L.delay_samples) == (
        50, 17, 33, 2)
    assert L.n == 0.34 and L.n_requested == 0.333
    # the held command, held force and the reset reference are dead columns of Phi
    assert np.all(phi[:, 4:8] == 0)
    assert L.spectral_radius == pytest.approx(np.abs(np.linalg.eigvals(phi)).max(),
                                              rel=1e-8)


def test_api_keywords_dispatch_to_the_lifted_map():
    kw = dict(delta=DELTA, preset="3.26", sample_time=TS, delay=TS)
    one = spectral_radius("rigid-1dof", n=0.5, k_e=1e3, **kw)
    grid = stability_map("rigid-1dof", n=[0.3, 0.5], k_e=[100.0, 1e3], **kw)
    assert grid[1, 1] == one == lifted_map("rigid-1dof", n=0.5, k_e=1e3, **kw).spectral_radius
    assert grid[0, 0] == pytest.approx(spectral_radius("rigid-1dof", n=0.3, k_e=100.0, **kw),
                                       rel=1e-12)
    assert ho.spectral_radius("rigid-1dof", n=0.5, k_e=1e3, delta=DELTA, preset="3.26") != one
    (b,) = boundary("rigid-1dof", n=0.505, ke_range=(1e3, 2e4), points_per_decade=200, **kw)
    assert b.n == 0.5 and b.crossings
    for k in b.crossings:
        lo, hi = (spectral_radius("rigid-1dof", n=0.5, k_e=k * f, **kw) for f in
                  (1 - 1e-7, 1 + 1e-7))
        assert (lo - 1) * (hi - 1) < 0


def test_lwr_joint_is_linearised_about_its_equilibrium():
    L = lifted_map("lwr-joint", delta=DELTA, n=0.5, k_e=None, sample_time=TS, delay=TS,
                   preset="6.5", q_0=0.7)
    assert len(L.state_names) == 4 + 2 + 2 + 5 and np.isfinite(L.spectral_radius)
    with pytest.raises(HybridOptError, match="omit k_e"):
        lifted_map("lwr-joint", delta=DELTA, n=0.5, k_e=1.0, sample_time=TS, preset="6.5")


@pytest.mark.parametrize("kw, msg", [
    (dict(sample_time=0.0), "sample_time must be > 0"),
    (dict(sample_time=-1e-3), "sample_time must be > 0"),
    (dict(sample_time=3e-3), "delta = 0.05 s is not a whole number of samples"),
    (dict(delay=-1e-3), "delay must be >= 0"),
    (dict(delay=1.5e-3), "delay = 0.0015 s is not a whole number of samples"),
    (dict(delay=10.0), "delay of 10000 samples makes the loop state 30006 long"),
    (dict(n=1.5), "n must lie in"),
    (dict(k_e=None), "needs k_e"),
])
def test_bad_input_is_one_line(kw, msg):
    args = dict(delta=DELTA, n=0.5, k_e=100.0, sample_time=TS, delay=0.0) | kw
    with pytest.raises(LiftedInputError, match=msg) as err:
        lifted_map("rigid-1dof", **args)
    assert "\n" not in str(err.value)


def test_delay_without_sample_time_and_unsupported_models_are_refused():
    with pytest.raises(HybridOptError, match="delay needs sample_time"):
        spectral_radius("rigid-1dof", delta=DELTA, n=0.5, k_e=1.0, delay=0.002)
    with pytest.raises(HybridOptError, match="delay needs sample_time"):
        stability_map("rigid-1dof", delta=DELTA, n=[0.5], k_e=[1.0], delay=0.002)
    with pytest.raises(HybridOptError, match="delay needs sample_time"):
        boundary("rigid-1dof", delta=DELTA, n=[0.5], delay=0.002)
    with pytest.raises(HybridOptError, match="supports"):
        spectral_radius("rigid-1dof-convex", delta=DELTA, n=0.5, k_e=1.0, sample_time=TS)
    with pytest.raises(HybridOptError, match="grid of"):
        from hybrid_opt.digital.lifted import sampled_loop, sampled_rho_grid

        sampled_rho_grid(sampled_loop("rigid-1dof"), DELTA, np.linspace(0, 1, 10**5),
                         np.ones(10**6), TS, 0)


def test_whole_sample_n_is_the_nearest():
    assert schedule(0.05, 0.511, 1e-3).n == 0.52 and schedule(0.05, 0.509, 1e-3).n == 0.5
    assert schedule(0.05, 0.0, 1e-3).admittance == 0
    assert schedule(0.05, 1.0, 1e-3).impedance == 0
