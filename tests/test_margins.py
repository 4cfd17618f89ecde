"""Margins of the digital loop (hybrid_opt.analysis.margins), each checked on lifted_map itself,
with
K_d recomputed by the parameter resolution (not by the margins module's own rule)."""

import pytest

from hybrid_opt.analysis.margins import margins
from hybrid_opt.analysis.stability import spectral_radius
from hybrid_opt.digital.lifted import LiftedInputError, lifted_map

TS = 1e-3
DELTA = 0.05


def rho(model, preset, **kw):
    args = dict(delta=DELTA, n=0.5, k_e=100.0, sample_time=TS, delay=0.0, preset=preset) | kw
    return lifted_map(model, **args).spectral_radius


def test_thesis_point_2_34_is_unstable_with_any_delay():
    m = margins("rigid-1dof", delta=DELTA, n=0.5, k_e=100.0, sample_time=TS, delay=2e-3,
                preset="2.34")
    assert m.continuous_spectral_radius == spectral_radius(
        "rigid-1dof", delta=DELTA, n=0.5, k_e=100.0, preset="2.34") < 1
    assert m.sampled_spectral_radius == rho("rigid-1dof", "2.34", delay=2e-3) > 1
    assert (m.critical_delay, m.first_unstable_delay) == (0.0, 1e-3)
    assert rho("rigid-1dof", "2.34") < 1 < rho("rigid-1dof", "2.34", delay=1e-3)
    assert m.k_d_rule == "derived" and m.gain_interval is None
    (kc,) = m.gain_crossings
    assert m.critical_gain == kc == m.largest_stable_gain
    below, above = (rho("rigid-1dof", "2.34", delay=2e-3, K_p=kc * f) for f in
                    (1 - 1e-7, 1 + 1e-7))
    assert below < 1 < above
    assert m.max_sample_time is None  # no T_s = delta / P' (P' <= 100) realises it


def test_delay_cap_and_largest_sample_time():
    m = margins("rigid-1dof", delta=DELTA, n=0.5, k_e=1e3, sample_time=TS, delay=0.0,
                preset="3.26", max_delay=5e-3)
    assert m.delay_capped and m.critical_delay == 5e-3 and m.first_unstable_delay is None
    assert all(rho("rigid-1dof", "3.26", k_e=1e3, delay=d * TS) < 1 for d in range(6))
    # K_p = 1e4: stable up to T_s = delta / 2 (one impedance, one reset sample)
    assert m.max_sample_time == m.largest_stable_sample_time == DELTA / 2


def test_sample_time_margin():
    m = margins("rigid-1dof", delta=DELTA, n=0.5, k_e=100.0, sample_time=TS, preset="2.34",
                kp_points_per_decade=10)
    # stable from T_s up to the margin, unstable at the next candidate (n P' whole)
    Pm = round(DELTA / m.max_sample_time)
    assert 2 < Pm < 50 and Pm % 2 == 0
    for P in range(Pm, 51, 2):
        assert rho("rigid-1dof", "2.34", sample_time=DELTA / P) < 1
    assert rho("rigid-1dof", "2.34", sample_time=DELTA / (Pm - 2)) >= 1
    assert m.largest_stable_sample_time == DELTA / 2  # the degenerate P' = 2


def test_every_gain_crossing_of_the_lwr_joint():
    m = margins("lwr-joint", delta=DELTA, n=0.5, k_e=None, sample_time=TS, delay=1e-3,
                preset="6.5", kp_range=(10.0, 1e5), kp_points_per_decade=50)
    assert m.k_d_rule == "fixed" and len(m.gain_crossings) >= 2
    for k in m.gain_crossings:
        lo, hi = (rho("lwr-joint", "6.5", k_e=None, delay=1e-3, K_p=k * f)
                  for f in (1 - 1e-7, 1 + 1e-7))
        assert (lo - 1) * (hi - 1) < 0
    a, b = m.gain_interval
    assert a <= 6732.78 <= b
    assert (m.critical_delay, m.first_unstable_delay) == (1e-3, 2e-3)


@pytest.mark.parametrize("kw, msg", [
    (dict(kp_range=(0.0, 1e3)), "kp_range"),
    (dict(kp_points_per_decade=3), "kp_points_per_decade"),
    (dict(max_delay=1.5e-3), "not a whole number"),
    (dict(sample_time=-1.0), "sample_time must be > 0"),
])
def test_bad_input(kw, msg):
    args = dict(delta=DELTA, n=0.5, k_e=100.0, sample_time=TS, preset="3.26") | kw
    with pytest.raises(LiftedInputError, match=msg):
        margins("rigid-1dof", **args)
