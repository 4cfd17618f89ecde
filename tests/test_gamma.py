"""Optimal weight gamma(n) of the combined switching gain (5.111), thesis (6.21)."""

import json
import warnings

import numpy as np
import pytest

import hybrid_opt
from hybrid_opt.cli import main
from hybrid_opt.design import DesignError, GammaSolveError
from hybrid_opt.design.context import context
from hybrid_opt.design.gamma import fit_law, gamma_problem

NS = (0.3, 0.6)
KE = (0.0, 100.0, 1000.0)


@pytest.fixture(autouse=True)
def _env(monkeypatch, tmp_path):
    monkeypatch.setenv("HYBRID_OPT_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("HYBRID_OPT_NO_COMPILE", "1")
    warnings.simplefilter("ignore")


@pytest.fixture(scope="module")
def result():
    return hybrid_opt.optimal_gamma("flexible-1dof-pd", delta=0.025, n=NS, k_e=KE)


@pytest.mark.slow
def test_brute_force_scan(result):
    ctx = context("flexible-1dof-pd", None, {})
    grid = np.linspace(0.0, 1.0, 2001)
    step = grid[1] - grid[0]
    for i, n in enumerate(NS):
        prob = gamma_problem(ctx, delta=0.025, n=n, k_e=KE)
        J, r = prob(grid)
        ok = r.max(axis=1) <= 0.99  # the surrogate bound used in the NLP
        j = np.flatnonzero(ok)[np.argmin(J[ok])]
        assert abs(result.gamma[i] - grid[j]) <= step
        assert result.objective[i] <= J[j] + 1e-12
        assert prob(result.gamma[i])[0][0] == pytest.approx(result.objective[i], rel=1e-12)


@pytest.mark.slow
def test_better_than_thesis_and_stable(result):
    assert np.all(result.objective <= result.objective_thesis_gamma + 1e-14)
    assert np.all(result.feasible) and np.all(result.spectral_radius <= 0.99)
    assert np.all(result.surrogate >= result.spectral_radius - 1e-12)  # r_P >= rho
    assert np.allclose(result.gamma_thesis, (1 - np.array(NS)) ** 2)
    assert np.all((result.gamma >= 0) & (result.gamma <= 1))
    # smooth law: boundary values exact, fit objective no better than the per-n optima
    assert fit_law(result.fit_coefficients, [0.0, 1.0]) == pytest.approx([1.0, 0.0])
    assert np.all(result.objective <= result.objective_fit + 1e-12)
    assert np.all(result.feasible_fit)


def test_boundary_n0_fixed():
    r = hybrid_opt.optimal_gamma(n=[0.0], k_e=(0.0,))
    assert r.fixed[0] and r.gamma[0] == 1.0 and r.fit_coefficients.size == 0


def test_failed_solve_raises():
    with pytest.raises(GammaSolveError, match="IPOPT failed"):
        hybrid_opt.optimal_gamma(n=[0.3], k_e=(100.0,), ipopt={"max_iter": 0})


def test_bad_input():
    with pytest.raises(DesignError, match="flexible-1dof-pd only"):
        hybrid_opt.optimal_gamma("rigid-1dof-pd", n=[0.5])
    with pytest.raises(DesignError, match="periods"):
        hybrid_opt.optimal_gamma(n=[0.5], periods=0)


@pytest.mark.slow
def test_cli_json(capsys, tmp_path):
    f = tmp_path / "g.json"
    # --workers 1: the NLPs in this process, whose derived model the other tests built (a
    # pool's workers would each derive it again); pool and Dask give identical numbers
    # (test_executor)
    code = main(["design", "flexible-1dof-pd", "--method", "gamma", "--n", "0.3,0.6",
                 "--ke", "0,100", "--workers", "1", "--json", str(f)])
    assert code == 0
    doc = json.loads(f.read_text())
    for key in ("n", "gamma", "objective", "objective_thesis_gamma", "spectral_radius",
                "gain_norm", "spectral_radius_thesis", "gain_norm_thesis", "gamma_fit",
                "objective_fit", "spectral_radius_fit", "feasible"):
        assert len(doc[key]) == 2, key
    assert doc["n"] == [0.3, 0.6] and doc["k_e"] == [0.0, 100.0] and doc["delta"] == 0.025
    assert doc["method"] == "gamma" and len(doc["fit_coefficients"]) == 2
    assert all(a <= b + 1e-14 for a, b in zip(doc["objective"], doc["objective_thesis_gamma"],
                                              strict=True))
    capsys.readouterr()
    assert main(["design", "flexible-1dof-pd", "--method", "gamma", "--n", "0.5",
                 "--ke", "100", "--workers", "1"]) == 0
    assert "smooth fit" in capsys.readouterr().out
    assert main(["design", "flexible-1dof-pd", "--method", "gamma", "--desired",
                 "passive"]) == 2
    assert "drop --gamma" in capsys.readouterr().err
