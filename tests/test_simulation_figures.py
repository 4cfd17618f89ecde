"""Simulation figures of 2.8, 3.4 and 5.1.6: every figure is written, captioned with its
number, and one measured fact per chapter agrees with an independent simulator run."""

import math

import pytest

import hybrid_opt
from hybrid_opt.figures.simulation import CAPTIONS, FIGURES

NUMBERS = ["2.5", "2.6", "2.7", "2.8", "2.9", "2.10", "2.11", "2.12", "3.4", "3.5",
           "5.3", "5.4", "5.5", "5.6", "5.7", "5.8"]
# the settings of the figures, restated here (thesis (2.34), (3.27), (5.58) and the
# module's documented choices: noise 0.5 N, seed 0, friction (1, 0.5), fast run 1 s)
COMMON = dict(delta=0.05, duration=1.0, noise=0.5, seed=0, on_diverge="truncate")


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    out = tmp_path_factory.mktemp("figs")
    return {k: (FIGURES[k](out / f"fig_{k}.png", fast=True), out / f"fig_{k}.png")
            for k in NUMBERS}


def test_registry_covers_every_figure():
    assert list(FIGURES) == NUMBERS and set(CAPTIONS) == set(NUMBERS)
    assert all(f"Figure {k}" in CAPTIONS[k] for k in NUMBERS)


@pytest.mark.parametrize("number", NUMBERS)
@pytest.mark.slow
def test_figure_writes_png_and_captions_its_number(made, number):
    result, path = made[number]
    assert result["path"] == str(path)
    data = path.read_bytes()
    assert len(data) > 1000 and data[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"Figure {number}:" in result["caption"]
    assert "Thesis:" in result["caption"] and "Simulation:" in result["caption"]
    runs = result["facts"]["runs"]
    assert {"ideal", "impedance", "admittance"} <= set(runs)
    assert any(k.startswith("hybrid n = ") for k in runs)


@pytest.mark.slow
def test_chapter2_admittance_blow_up_time_matches_rerun(made):
    facts = made["2.5"][0]["facts"]
    r = hybrid_opt.simulate("rigid-1dof", controller="admittance", k_e=100.0, preset="2.34",
                            m_hat=0.8, delay=0.002, **COMMON)
    assert r.diverged_at is not None
    assert facts["runs"]["admittance"]["diverged_at"] == pytest.approx(r.diverged_at)
    # and the caption says so
    assert f"admittance diverges at t = {r.diverged_at:.3g} s" in made["2.5"][0]["caption"]


@pytest.mark.slow
def test_chapter3_hybrid_steady_state_error_matches_rerun(made):
    facts = made["3.5"][0]["facts"]
    r = hybrid_opt.simulate("rigid-1dof", controller="hybrid", n=0.5, k_e=100.0,
                            preset="2.34", overrides={"K_p": 1e4}, m_hat=0.8, delay=0.002,
                            **COMMON)
    assert r.diverged_at is None
    got = facts["runs"]["hybrid n = 0.5"]["steady_state_error"]
    assert got == pytest.approx(r.metrics["steady_state_error"], rel=1e-9, abs=1e-12)


@pytest.mark.slow
def test_chapter5_impedance_without_delay_matches_rerun(made):
    facts = made["5.6"][0]["facts"]
    flex = dict(k_e=1000.0, preset="5.58", m_hat=0.8 * 3.6, friction=(1.0, 0.5))
    with_delay = hybrid_opt.simulate("flexible-1dof", controller="impedance", delay=0.002,
                                     **flex, **COMMON)
    no_delay = hybrid_opt.simulate("flexible-1dof", controller="impedance", delay=0.0,
                                   **flex, **COMMON)
    assert facts["runs"]["impedance"]["diverged_at"] == pytest.approx(with_delay.diverged_at)
    got = facts["no_delay"]["impedance"]["rms_vs_ideal"]
    assert no_delay.diverged_at is None and math.isfinite(got)
    assert got == pytest.approx(no_delay.metrics["rms_vs_ideal"], rel=1e-9)
