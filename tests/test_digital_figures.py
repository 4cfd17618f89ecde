"""The digital-loop figures return their facts, re-checked at single points with
spectral_radius(..., sample_time=, delay=) (issue 11 item 3)."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_opt.analysis.delay_maps import critical_delay_map, gain_delay_map
from hybrid_opt.analysis.stability import spectral_radius, stability_map
from hybrid_opt.report.build import valid_ids

TS = 0.001


def test_gain_delay_map_matches_spectral_radius():
    kps = np.array([1e4, 3e5, 1e6])
    g = gain_delay_map("rigid-1dof", delta=0.05, n=0.5, k_e=100.0, sample_time=TS, k_p=kps,
                       delays=[0.0, 0.002], preset="2.34")
    for i, kp in enumerate(kps):
        for j, d in enumerate(g.delay):
            ref = spectral_radius("rigid-1dof", delta=0.05, n=0.5, k_e=100.0, preset="2.34",
                                  sample_time=TS, delay=float(d), K_p=float(kp),
                                  K_d=1.4 * np.sqrt(kp * 1.0))
            assert g.spectral_radius[i, j] == pytest.approx(ref, rel=1e-9)
    # the thesis point: stable without delay, unstable with 2 ms (issue 11's finding)
    assert g.spectral_radius[2, 0] < 1 < g.spectral_radius[2, 1]


def test_critical_delay_map_pointwise():
    m = critical_delay_map("rigid-1dof", delta=0.05, n=[0.1, 0.5], k_e=[100.0, 1e6],
                           sample_time=TS, max_delay=0.003, preset="2.34")
    for i, nv in enumerate(m.n_used):
        for j, ke in enumerate(m.k_e):
            rhos = [spectral_radius("rigid-1dof", delta=0.05, n=float(nv), k_e=float(ke),
                                    preset="2.34", sample_time=TS, delay=d * TS)
                    for d in range(4)]
            ok = [r < 1 for r in rhos]
            if not ok[0]:
                assert np.isnan(m.critical_delay[i, j])
                continue
            D = next((d - 1 for d in range(4) if not ok[d]), 3)
            assert m.critical_delay[i, j] == pytest.approx(D * TS)
            assert m.capped[i, j] == all(ok)
    # (2.34) point: stable at d = 0 only
    assert m.critical_delay[1, 0] == 0.0


def test_ids_sort_after_the_redrawn_figure():
    ids = valid_ids()
    for k in ("2.3-digital", "2.4-digital", "2.34-delay", "2.34-gain-delay"):
        assert k in ids
    assert ids.index("2.3") + 1 == ids.index("2.3-digital") < ids.index("2.4")
    assert ids.index("2.12") < ids.index("2.34-delay") < ids.index("3.1")


@pytest.mark.slow
def test_figures_facts(tmp_path):
    from hybrid_opt.figures.digital_loop import fig_2_4_digital, fig_gain_delay_map

    r = fig_gain_delay_map(tmp_path / "g.png", fast=True)
    assert (tmp_path / "g.png").stat().st_size > 0
    f = r["facts"]
    ref = spectral_radius("rigid-1dof", delta=0.05, n=0.5, k_e=100.0, preset="2.34",
                          sample_time=TS, delay=0.002)
    assert f["rho_at_thesis_gain"]["2ms"] == pytest.approx(ref, rel=1e-9)
    kp = f["largest_stable_k_p"]["2ms"]
    assert spectral_radius("rigid-1dof", delta=0.05, n=0.5, k_e=100.0, preset="2.34",
                           sample_time=TS, delay=0.002, K_p=kp,
                           K_d=1.4 * np.sqrt(kp)) < 1
    assert r["findings"]["measured"]
    r = fig_2_4_digital(tmp_path / "b.png", fast=True)
    fr = r["facts"]["stable_fraction_sampled"]
    assert fr["2ms"]["10ms"] < fr["0ms"]["10ms"] <= r["facts"]["stable_fraction_continuous"][
        "10ms"]


def test_whole_sample_edges_fig_2_4_claim():
    """n_edge on the whole-sample n (the Fig. 2.4 digital measure) against stability_map on
    the same n; with 2 ms delay 20 ms reaches a larger n_edge than 10 ms near 4e3 N/m (the
    claim of 2.7 on the digital loop), with no delay 10 ms is outermost there."""
    from hybrid_opt.continuous import regions
    from hybrid_opt.figures.digital_loop import whole_sample_edges

    ke = np.array([3.5e3, 4.5e3])
    e2 = whole_sample_edges((0.01, 0.02), 0.002, ke)
    for i, d in enumerate((0.01, 0.02)):
        P = round(d / TS)
        ns = np.arange(P + 1) / P
        r = stability_map("rigid-1dof", delta=d, n=ns, k_e=ke, preset="2.33", sample_time=TS,
                          delay=0.002)
        assert np.array_equal(regions.n_edge(r < 1, ns), e2[i])
    assert np.all(e2[1] > e2[0])
    e0 = whole_sample_edges((0.01, 0.02), 0.0, ke)
    assert np.all(e0[1] <= e0[0])


def test_gain_delay_crossings_are_exact():
    """Each whole-sample delay's rho(Phi) = 1 crossings in K_p, checked by
    spectral_radius just below and above (K_d = 1.4 sqrt(K_p m), preset 2.34 derives
    it); the issue's values (2.30e6, 5.74e5, 3.86e5, 3.13e5 for d = 0..3) as a check."""
    from hybrid_opt.analysis.delay_maps import gain_delay_crossings

    got = gain_delay_crossings("rigid-1dof", delta=0.05, n=0.5, k_e=100.0, sample_time=TS,
                               delays=[0.0, TS, 2 * TS, 3 * TS], kp_range=(1e3, 1e7),
                               preset="2.34", points_per_decade=20)
    crit = [c.critical_gain for c in got]
    assert crit == pytest.approx([2.30e6, 5.74e5, 3.86e5, 3.13e5], rel=5e-3)

    def rho(kp, d):
        return spectral_radius("rigid-1dof", delta=0.05, n=0.5, k_e=100.0, preset="2.34",
                               sample_time=TS, delay=d, K_p=kp, K_d=1.4 * np.sqrt(kp))

    for c in got:
        assert not c.capped and c.stable_intervals[0][0] == 1e3
        for k in c.crossings:
            below, above = rho(k * (1 - 1e-6), c.delay), rho(k * (1 + 1e-6), c.delay)
            assert (below - 1) * (above - 1) < 0, (c.delay, k, below, above)
    # one sample of delay: a stable window above the first crossing
    assert len(got[1].crossings) == 3 and rho(7.8e5, TS) < 1 < rho(6.5e5, TS)


def test_digital_section_states_the_mass_estimate():
    from hybrid_opt.report.digital_loop import mass_sentence

    text = mass_sentence([{"model": "rigid-1dof", "preset": "2.34"},
                          {"model": "flexible-1dof", "preset": "5.58"}])
    assert "rigid-1dof at 2.34: m_hat = 0.8 m" in text
    assert "flexible-1dof at 5.58: m_hat = m" in text and "exact mass" not in text
