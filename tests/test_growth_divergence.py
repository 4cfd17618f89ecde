"""Unbounded growth below the absolute bound is reported as divergence
(hybrid_opt.simulate.schedule.growth_divergence, applied to the flexible arm's runs)."""

import numpy as np
import pytest

from hybrid_opt.simulate.schedule import growth_divergence


def _run(rho, periods=30, P=50):
    t = np.arange(periods * P + 1)
    return (rho ** (t / P) * np.sin(2 * np.pi * t / 7.3))[None] * 1e-3


def test_growth_at_rho_above_one_is_divergence_and_decay_is_not():
    assert growth_divergence(_run(1.3), 50) is not None
    assert growth_divergence(_run(0.9), 50) is None
    assert growth_divergence(np.ones((2, 2000)), 50) is None  # at rest
    k = growth_divergence(_run(2.0), 50)
    assert k == pytest.approx(50 * (np.log(100) / np.log(2) + 2), abs=100)
