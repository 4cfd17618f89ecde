"""Robust designs (widest stable k_e range, minimax tracking): optimum confirmed densely."""

import json

import casadi as ca
import numpy as np
import pytest

from hybrid_opt.analysis.stability import boundary
from hybrid_opt.cli import main
from hybrid_opt.continuous.period_map import period_function
from hybrid_opt.design import (
    DesignError,
    RobustSolveError,
    moore_penrose_gain,
    robust_minimax,
    robust_range,
)
from hybrid_opt.design.context import context
from hybrid_opt.design.robust import RobustModel as _Model

PD = dict(preset="3.26", delta=0.05)


@pytest.fixture(autouse=True)
def _env(vm_env):
    yield


@pytest.fixture(scope="module")
def widest():
    return robust_range("rigid-1dof-pd", n=0.5, n_bounds=(0.2, 1.0), points=12, ke_cap=1e5,
                        executor="serial", **PD)


def _rho_closed(K, n, delta, kes):
    """Independent of robust.py: period map (3.46)-(3.47) + numpy eigvals."""
    ctx = context("rigid-1dof-pd", "3.26", {})
    per = period_function(ctx.mf)
    out = []
    for k in kes:
        A, B = per(ca.DM(ctx.p(k)), delta, n)
        A = np.array(A) + np.outer(np.array(B).ravel(), K)
        out.append(np.abs(np.linalg.eigvals(A)).max())
    return np.array(out)


@pytest.mark.slow
def test_widest_range_is_stable_and_wider(widest):
    r = widest
    assert r.solver["success"] and r.solver["return_status"] == "Solve_Succeeded"
    assert r.verified and not r.shrunk
    b = r.baseline
    # the thesis design: Moore-Penrose gain (3.58) at n = 0.5, destabilised near 1.43e4
    assert 1.4e4 < b["k_max"] < 1.45e4
    assert moore_penrose_gain("rigid-1dof-pd", n=0.5, k_e=b["k_max"] * 1.001,
                              **PD).spectral_radius_closed >= 1.0
    assert moore_penrose_gain("rigid-1dof-pd", n=0.5, k_e=b["k_max"] * 0.999,
                              **PD).spectral_radius_closed < 1.0
    assert r.k_max > 5 * b["k_max"] and r.widening == pytest.approx(r.k_max / b["k_max"])
    assert 0.2 <= r.n <= 1.0
    # dense check, 20x finer than the design grid, independent code path
    kes = np.expm1(np.linspace(0.0, np.log1p(r.k_max), 20 * len(r.k_e)))
    assert _rho_closed(np.array(r.K_h), r.n, r.delta, kes).max() < 1.0
    assert len(r.k_e_fine) >= 10 * (len(r.k_e) - 1)
    assert r.tracking_nominal <= r.tracking_bound


def test_range_without_gain_matches_boundary():
    r = robust_range("rigid-1dof", n=0.5, points=12, ke_cap=1e5, preset="2.33", delta=0.05,
                     executor="serial")
    crit = boundary("rigid-1dof", delta=0.05, n=0.5, preset="2.33", ke_range=(1.0, 1e5))
    crit = (crit[0] if isinstance(crit, list) else crit).critical_ke
    assert r.K_h is None and r.verified
    assert r.k_max == pytest.approx(crit, rel=1e-4)
    assert r.baseline["k_max"] == pytest.approx(crit, rel=1e-4)


@pytest.mark.slow
def test_minimax_confirmed_densely():
    r = robust_minimax("rigid-1dof-pd", n=0.5, n_bounds=(0.05, 1.0), ke_range=(0.0, 1e4),
                       points=9, executor="serial", **PD)
    assert r.solver["success"] and r.verified
    m = _Model("rigid-1dof-pd", "3.26", {}, None, 20)
    kes = np.expm1(np.linspace(0.0, np.log1p(1e4), 30 * len(r.k_e)))
    J, rho = m.evaluate(np.array(r.K_h), r.n, r.delta, kes)
    assert J.max() <= r.worst * 1.01 and rho.max() < 1.0
    assert np.max(r.rho) <= 0.99 + 1e-9
    # better than every Moore-Penrose gain of the grid used as a fixed gain
    assert r.worst_fine < r.baseline["worst_fixed_fine"]
    assert r.improvement_fixed > 1.0


def test_failed_solve_is_refused():
    with pytest.raises(RobustSolveError, match="IPOPT failed"):
        robust_minimax("rigid-1dof-pd", n=0.5, ke_range=(0.0, 1e3), points=5,
                       executor="serial", ipopt={"max_iter": 1}, **PD)


def test_bad_input():
    with pytest.raises(DesignError, match="n_bounds"):
        robust_range("rigid-1dof-pd", n=0.5, n_bounds=(0.8, 0.2), **PD)
    with pytest.raises(DesignError, match="ke_cap"):
        robust_range("rigid-1dof-pd", n=0.5, ke_cap=-1.0, **PD)
    with pytest.raises(DesignError, match="minimax"):
        robust_minimax("rigid-1dof", n=0.5, preset="2.33", executor="serial")


def test_cli_json_and_errors(tmp_path, capsys):
    out = tmp_path / "r.json"
    code = main(["design", "rigid-1dof", "--preset", "2.33", "--method", "robust",
                 "--n", "0.5", "--ke-range", "0:1e5", "--json", str(out)])
    assert code == 0
    doc = json.loads(out.read_text())
    assert doc["method"] == "robust" and doc["objective"] == "range"
    assert doc["verified"] and doc["k_max"] > 2e4 and doc["baseline"]["k_max"] > 2e4
    capsys.readouterr()
    bad = tmp_path / "bad.json"
    for argv in (["--ke-range", "5:1e5"], ["--ke-range", "x"], ["--objective", "best"],
                 ["--ke", "100"], ["--n-bounds", "0.9:0.1"]):
        code = main(["design", "rigid-1dof-pd", "--preset", "3.26", "--method", "robust",
                     "--json", str(bad), *argv])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, argv
    assert not bad.exists()
    assert main(["design", "rigid-1dof-pd", "--method", "moore-penrose",
                 "--objective", "range"]) == 2


#: the delta-free range design of rigid-1dof at 2.33 (one IPOPT NLP per level), computed
#: once for the API test and the CLI test (whose --delta-bounds call must be exactly this)
FREE = dict(n=0.5, points=5, ke_cap=1e5, preset="2.33", delta=0.05)
FREE_BOUNDS = (0.01, 0.05)


@pytest.fixture(scope="module")
def delta_free():
    return robust_range("rigid-1dof", delta_bounds=FREE_BOUNDS, executor="pool", workers=2,
                        **FREE)


@pytest.mark.slow
def test_range_delta_free_confirmed_by_stability_map(delta_free):
    from hybrid_opt.analysis.stability import stability_map

    kw = FREE
    fixed = robust_range("rigid-1dof", executor="serial", **kw)
    free = delta_free
    assert free.solver["success"] and free.verified and not free.shrunk
    assert 0.01 <= free.delta <= 0.05 and free.settings["delta_bounds"] == [0.01, 0.05]
    # starts: the given delta and both bounds (here the given delta is the upper bound)
    assert sorted(s["delta_start"] for s in free.starts) == pytest.approx([0.01, 0.05])
    # independent dense map at the returned (n, delta): stable on [0, k_max], not beyond
    kes = np.expm1(np.linspace(0.0, np.log1p(free.k_max), 400))
    rho = stability_map("rigid-1dof", delta=free.delta, n=[free.n], k_e=kes,
                        preset="2.33")[0]
    assert rho.max() < 1.0
    assert stability_map("rigid-1dof", delta=free.delta, n=[free.n],
                         k_e=[free.k_max * 1.01], preset="2.33")[0][0] >= 1.0
    assert free.k_max >= fixed.k_max
    assert free.k_max > 1.2 * fixed.k_max  # the period is a real lever here (2.33)


@pytest.mark.slow
def test_cli_delta_bounds(tmp_path, capsys, monkeypatch, delta_free):
    """--delta-bounds reaches robust_range as delta_bounds (with --delta the start value)
    and the JSON is the design's to_json.  The design is the module's delta_free: the
    replaced robust_range checks that the CLI asks for exactly that design (model, every
    keyword, the pool of --workers 2) and returns it instead of solving it again."""
    from hybrid_opt.design import robust

    seen = {}

    def same(model, **k):  # the CLI has no --points: the shared design has points=5
        seen.update(k, model=model)
        assert model == "rigid-1dof" and k.pop("delta_bounds") == FREE_BOUNDS
        assert list(k.pop("n")) == [FREE["n"]]
        assert (k.pop("executor"), k.pop("workers")) == ("pool", 2)
        assert all(k.pop(name) == FREE[name] for name in ("preset", "delta", "ke_cap"))
        assert all(v is None for v in k.values()), k  # n_bounds, desired, scheduler
        return delta_free

    monkeypatch.setattr(robust, "robust_range", same)
    out = tmp_path / "d.json"
    code = main(["design", "rigid-1dof", "--preset", "2.33", "--method", "robust",
                 "--n", "0.5", "--delta", "0.05", "--delta-bounds", "0.01:0.05",
                 "--ke-range", "0:1e5", "--workers", "2", "--json", str(out)])
    assert code == 0 and seen["model"] == "rigid-1dof"
    doc = json.loads(out.read_text())
    assert doc == json.loads(json.dumps(robust.to_json(delta_free)))
    assert doc["settings"]["delta_bounds"] == [0.01, 0.05]
    assert 0.01 <= doc["delta"] <= 0.05 and doc["verified"] and doc["k_max"] > 2.5e4
    capsys.readouterr()
    bad = tmp_path / "bad.json"
    for argv in (["--delta-bounds", "0.2:0.01"], ["--delta-bounds", "0.1:0.1"],
                 ["--delta-bounds", "0:0.1"], ["--delta-bounds", "-1:0.1"],
                 ["--delta-bounds", "x"], ["--delta-bounds", "0.01:0.1:1"],
                 ["--delta-bounds", "0.01:inf"]):
        code = main(["design", "rigid-1dof-pd", "--preset", "3.26", "--method", "robust",
                     "--json", str(bad), *argv])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, argv
        assert "--delta-bounds" in err, argv
    assert not bad.exists()
    assert main(["design", "rigid-1dof-pd", "--method", "moore-penrose",
                 "--delta-bounds", "0.01:0.1"]) == 2
    assert "--delta-bounds" in capsys.readouterr().err
