"""Chapter-6 LWR figures (hybrid_opt.figures.lwr), fast mode."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_opt.figures import lwr as lf


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    out = tmp_path_factory.mktemp("lwr")
    return {k: f(out / f"fig-{k}.png", fast=True) for k, f in lf.FIGURES.items()}


@pytest.mark.parametrize("number", list(lf.FIGURES))
@pytest.mark.slow
def test_figure_writes_png_and_caption_names_number(made, number):
    r = made[number]
    with open(r["path"], "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    assert f"Figure {number}:" in r["caption"]
    assert f"Figure {number}:" in lf.CAPTIONS[number]
    assert "Thesis:" in r["caption"] and "Simulation:" in r["caption"]


def test_every_chapter6_figure_is_made():
    assert lf.UNAVAILABLE == {}
    assert set(lf.FIGURES) == {f"6.{k}" for k in range(3, 17)}


@pytest.mark.parametrize("number", ["6.4", "6.11"])
@pytest.mark.slow
def test_gravity_free_figures_report_measured_sag(made, number):
    """6.4, 6.11: controller without gravity terms; the caption gives the measured sag."""
    r = made[number]
    g = r["facts"]["gravity"]
    step = float(np.rad2deg(lf.STEP))
    assert "ignoring gravity" in r["caption"] and "Meaning taken" in r["caption"]
    assert "g(qbar_l) in (6.7)" in r["caption"] and "(6.14)" in r["caption"]
    imp, adm = g["q_final_deg"]["impedance"], g["q_final_deg"]["admittance"]
    assert f"impedance {imp - step:.4g} deg simulated" in r["caption"]
    assert f"admittance {adm - step:.4g} deg" in r["caption"]
    # large sag of the passive impedance law, virtually none of the admittance law, as in
    # the thesis; the hand-computed static equilibria agree
    assert imp - step == pytest.approx(g["static_deg"]["impedance"] - step, abs=0.3)
    assert imp - step > 20.0 and 0.0 < adm - step < 0.2
    assert adm == pytest.approx(g["static_deg"]["admittance"], abs=0.01)
    for c in ("impedance", "admittance"):
        assert abs(g["compensated"][c]["q_final_deg"] - step) < 0.01
    # the n = 0 hybrid run is the impedance run (no admittance phase)
    assert g["hybrid_q_final_deg"]["0"] == pytest.approx(imp, abs=1e-9)


@pytest.mark.slow
def test_fact_matches_independent_simulation(made):
    """q(T) of the soft-contact run n = 1, K_pa = -0.005 (Fig. 6.5), recomputed directly."""
    import hybrid_opt
    from hybrid_opt.design.moore_penrose import moore_penrose_gain

    fact = made["6.5"]["facts"]["runs"]["hybrid K_pa = -0.005"]
    g = moore_penrose_gain("flexible-1dof-pd", delta=0.025, n=1.0, k_e=0.0,
                           desired="passive", preset="6.5")
    r = hybrid_opt.simulate("lwr-joint", controller="hybrid", n=1.0, delta=0.025,
                            k_e=lf.K_SOFT, duration=lf.DURATION[True], dt=0.0005,
                            sample_time=0.0005, preset="6.5", x0=np.deg2rad(10.0),
                            x_init=0.0, environment="surface", surface=0.0,
                            k_h=tuple(g.K_h.ravel()), k_pa=-0.005, metrics=False)
    assert r.diverged_at is None and fact["diverged_at"] is None
    assert fact["q_final_deg"] == pytest.approx(float(np.rad2deg(r.states["q"][-1])), rel=1e-9)
    # the contact holds the link short of the 10 degree command
    assert 0.0 < fact["q_final_deg"] < 10.0
