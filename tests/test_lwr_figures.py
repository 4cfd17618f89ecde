"""Chapter-6 LWR figures (hybrid_opt.figures.lwr_figures), fast mode."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_opt.figures import lwr_figures as lf


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    out = tmp_path_factory.mktemp("lwr")
    return {k: f(out / f"fig-{k}.png", fast=True) for k, f in lf.FIGURES.items()}


@pytest.mark.parametrize("number", list(lf.FIGURES))
def test_figure_writes_png_and_caption_names_number(made, number):
    r = made[number]
    with open(r["path"], "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    assert f"Figure {number}:" in r["caption"]
    assert f"Figure {number}:" in lf.CAPTIONS[number]
    assert "Thesis:" in r["caption"] and "Simulation:" in r["caption"]


def test_gravity_free_figures_are_declared_unavailable():
    assert set(lf.UNAVAILABLE) == {"6.4", "6.11"}
    assert not set(lf.UNAVAILABLE) & set(lf.FIGURES)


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
