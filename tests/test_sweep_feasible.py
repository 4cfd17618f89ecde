"""Sweeps report an infeasible point as a row (feasible false, reason, best rho) and go on;
a run that does not fit in memory is refused in one line (issue 14 item 6)."""

import json

import numpy as np
import pytest

from hybrid_opt.cli import main
from hybrid_opt.design import GammaSolveError, optimal_gamma
from hybrid_opt.simulate import simulate
from hybrid_opt.simulate.options import SimulationInputError
from hybrid_opt.simulate.schedule import MAX_OUTPUT_BYTES, output_bytes

GAMMA = dict(delta=0.05, k_e=(100.0, 1000.0), preset="5.58", executor="serial")


@pytest.fixture(scope="module")
def sweep():
    return optimal_gamma("flexible-1dof-pd", n=(0.5, 0.8), **GAMMA)


def test_gamma_infeasible_point_is_a_row(sweep):
    assert list(sweep.feasible) == [True, False]
    assert sweep.reason[0] is None and "n=0.8: no gamma" in sweep.reason[1]
    # the best rho reached at n = 0.8 is above 1 (the reason of the infeasibility)
    assert sweep.spectral_radius[1] > 1.0 > sweep.spectral_radius[0]
    alone = optimal_gamma("flexible-1dof-pd", n=(0.5,), **GAMMA)
    assert alone.gamma[0] == pytest.approx(sweep.gamma[0], abs=1e-9)  # unaffected


def test_gamma_sweep_with_no_feasible_point_raises():
    with pytest.raises(GammaSolveError, match="n=0.8"):
        optimal_gamma("flexible-1dof-pd", n=(0.8,), **GAMMA)


def test_gain_grid_with_an_infeasible_point(tmp_path, capsys):
    out = tmp_path / "g.json"
    argv = ["design", "flexible-1dof-pd", "--preset", "5.58", "--method", "bounded",
            "--u-max", "1", "--n", "0,0.5", "--ke", "100"]
    assert main([*argv, "--json", str(out)]) == 0
    rows = json.loads(out.read_text())
    assert rows[0]["feasible"] is False and "n = 0" in rows[0]["reason"]
    assert "feasible" not in rows[1] and np.isfinite(rows[1]["spectral_radius_closed"])
    argv[argv.index("0,0.5")] = "0"
    assert main(argv) == 2  # the only point fails: the one-line error
    assert "use n > 0" in capsys.readouterr().err


def test_output_size_estimate_and_refusal(capsys):
    assert output_bytes(10**6, 2) == 8 * 36 * (10**6 + 1)
    with pytest.raises(SimulationInputError, match="limit"):
        simulate("rigid-1dof-pd", duration=1e9, dt=0.001)
    assert main(["simulate", "rigid-1dof-pd", "--duration", "1e9"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "288 TB" in err and "--duration" in err
    # just under the limit is accepted by the check (not run here)
    assert output_bytes(MAX_OUTPUT_BYTES // (8 * 36) - 2, 2) <= MAX_OUTPUT_BYTES


def test_gamma_export_skips_the_infeasible_point(sweep, tmp_path):
    from hybrid_opt.export.design_reset import export_points_c, gamma_gains

    gains = gamma_gains(sweep, preset="5.58")
    assert [(g.n, g.k_e) for g in gains] == [(0.5, 100.0), (0.5, 1000.0)]
    assert all(g.gamma == pytest.approx(sweep.gamma[0]) for g in gains)
    export_points_c(gains, tmp_path / "c", method="gamma")
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["n=0.5_ke=100",
                                                                  "n=0.5_ke=1000"]


# --- an overflowing one-period map (delta = 500 s on flexible-1dof: the admittance mode
# grows like exp(8.56 * 500)) is the infeasible point of every other sweep ---------------

FLEX = ["--preset", "5.58", "--delta", "500"]


def test_eigen_match_grid_with_an_overflowing_point(tmp_path, capsys):
    out = tmp_path / "em.json"
    argv = ["design", "flexible-1dof-pd", "--method", "eigen-match", *FLEX, "--ke", "100"]
    assert main([*argv, "--n", "0,1", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())
    assert "feasible" not in rows[0] and rows[0]["K_ei"] == [0.0] * 4  # n = 0: A_d = A_dis
    assert rows[1]["feasible"] is False and "overflows at delta=500" in rows[1]["reason"]
    assert main([*argv, "--n", "0,1"]) == 0
    text = capsys.readouterr().out.splitlines()
    assert text[1].startswith("n=1") and "infeasible: n=1, k_e=100" in text[1]
    assert main([*argv, "--n", "1"]) == 2  # the only point: one line, exit 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "use a smaller delta" in err and "Traceback" not in err


def test_montecarlo_overflowing_point_is_a_row(tmp_path, capsys):
    from hybrid_opt import spectral_radius
    from hybrid_opt.design import montecarlo_robustness

    r = montecarlo_robustness("flexible-1dof", delta=500, n=(0.0, 1.0), k_e=(100.0,),
                              preset="5.58", samples=2, executor="serial")
    assert [row["n"] for row in r.infeasible] == [1.0]
    assert "2 of 2 samples" in r.infeasible[0]["reason"]
    assert r.stable_fraction.tolist() == [[1.0], [0.0]]  # overflow counts as unstable
    assert r.rho_max[0, 0] == pytest.approx(spectral_radius(
        "flexible-1dof", delta=500, n=0.0, k_e=100.0, preset="5.58"), abs=1e-12)
    doc = r.to_dict()
    assert doc["rho_max"][1] == [None] and doc["infeasible"][0]["feasible"] is False
    json.dumps(doc, allow_nan=False)
    argv = ["design", "flexible-1dof", "--method", "montecarlo", *FLEX, "--ke", "100",
            "--samples", "2", "--workers", "1"]
    assert main([*argv, "--n", "0,1"]) == 0
    assert "n=1        k_e=100        infeasible:" in capsys.readouterr().out
    assert main([*argv, "--n", "0.9,1"]) == 2  # no point could be evaluated
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no point of the Monte Carlo grid" in err


@pytest.mark.slow
def test_robust_start_that_fails_is_a_row():
    from hybrid_opt import spectral_radius
    from hybrid_opt.cli.design.robust import summary
    from hybrid_opt.design import RobustSolveError, robust_range

    kw = dict(delta=0.05, preset="5.58", points=6, ke_cap=1e4, executor="serial")
    r = robust_range("flexible-1dof", n=[0.0, 1.0], **kw)
    failed = [s for s in r.starts if s.get("feasible") is False]
    assert [s["n_start"] for s in failed] == [1.0] and r.n == 0.0
    assert "even at k_e = 0" in failed[0]["reason"] == failed[0]["error"]
    # best rho reached: the start design's (here the open map's) rho at k_e = 0
    assert failed[0]["spectral_radius_best"] == pytest.approx(spectral_radius(
        "flexible-1dof", delta=0.05, n=1.0, k_e=0.0, preset="5.58"), rel=1e-9)
    assert "start n=1: infeasible:" in summary(r)
    with pytest.raises(RobustSolveError, match="n=1"):
        robust_range("flexible-1dof", n=[1.0], **kw)


def test_certificate_map_overflowing_n_is_a_row():
    from hybrid_opt.design import DesignError
    from hybrid_opt.design.certificate_map import certificate_map

    kw = dict(delta=500, ke_range=(10.0, 1e3), preset="5.58", ke_points=3, steps=1,
              ke_count=3, executor="serial")
    cm = certificate_map("flexible-1dof", n=[0.0, 1.0], **kw)
    doc = cm.to_dict()
    assert doc["k_cert"] == [1e3, None] and doc["rho"][1] == [None] * 3
    assert [row["n"] for row in doc["infeasible"]] == [1.0]
    assert "overflows" in doc["infeasible"][0]["reason"]
    json.dumps(doc, allow_nan=False)  # plain JSON
    with pytest.raises(DesignError, match="overflows"):
        certificate_map("flexible-1dof", n=[1.0], **kw)


def test_rho_of_an_overflowing_map_is_inf():
    from hybrid_opt.continuous.kernels import rho_from_vec

    rng = np.random.default_rng(3)
    mats = rng.normal(size=(3, 4, 4))
    mats[1, 2, 0] = np.inf
    vecs = mats.transpose(0, 2, 1).reshape(3, 16).T  # columns vec(A), column-major
    rho = rho_from_vec(vecs, 4)
    assert rho[1] == np.inf
    ref = [np.abs(np.linalg.eigvals(mats[i])).max() for i in (0, 2)]
    assert rho[[0, 2]] == pytest.approx(ref, rel=1e-9)


def test_stability_grid_with_an_overflowing_point(tmp_path, capsys):
    out = tmp_path / "s.json"
    argv = ["stability", "flexible-1dof", *FLEX, "--n", "0,1", "--ke", "100"]
    assert main([*argv, "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["points"]
    assert rows[0]["stable"] and rows[1] == {"n": 1.0, "k_e": 100.0, "spectral_radius": None,
                                             "stable": False}
    assert main(argv) == 0
    assert "rho=inf UNSTABLE" in capsys.readouterr().out.splitlines()[1]
