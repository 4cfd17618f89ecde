"""K_pa of (6.20) by a bounded search over simulated soft and hard contact (Figs 6.5-6.14)."""

import json
import math

import numpy as np
import pytest

from hybrid_opt.cli import main
from hybrid_opt.design import DesignError, KpaSolveError, optimal_kpa
from hybrid_opt.design.kpa import THESIS_KPA, KpaObjective, linear_matrices, linear_rho


@pytest.fixture(scope="module")
def passive():
    return optimal_kpa(desired="passive")


@pytest.mark.slow
def test_search_succeeds_and_beats_every_thesis_value(passive):
    r = passive
    assert r.solver["success"] and r.bounds[0] <= r.k_pa <= r.bounds[1]
    assert math.isfinite(r.objective)
    assert [t["k_pa"] for t in r.thesis] == list(THESIS_KPA)
    assert all(r.objective <= t["objective"] for t in r.thesis)
    # the closest thesis value is the hand-picked -0.001 of Fig 6.5 / 6.7
    best_thesis = min(r.thesis, key=lambda t: t["objective"])
    assert best_thesis["k_pa"] == -0.001
    assert r.k_pa == pytest.approx(-0.00104, abs=1.5e-4)
    # J of the kernel's constant-force gain (6.20) is evaluated on the same objective
    assert r.k_pa_model == pytest.approx(-0.0051197, rel=1e-4)
    assert r.model["objective"] > r.objective


@pytest.mark.slow
def test_brute_force_scan_confirms_the_optimum(passive):
    """An independent grid (offset from the search's) finds nothing better, near and far."""
    r = passive
    kern, K_h = linear_matrices("passive", None, 1.0, 0.025, "6.5", {})
    obj = KpaObjective(n=1.0, delta=0.025, environments=r.environments, K_h=K_h,
                       duration=3.0, preset="6.5")
    scale = obj.scale(kern.params)
    near = np.linspace(r.k_pa - 0.002, r.k_pa + 0.002, 81) + 1.3e-6
    far = np.linspace(-0.0199, 0.0199, 37)
    vals = np.array([obj(float(v), scale)[0] for v in np.concatenate([near, far])])
    assert r.objective <= vals.min() * 1.01, (vals.min(), r.objective)


@pytest.mark.slow
def test_linear_bilateral_model_is_unstable_in_hard_contact(passive):
    """Why the search runs on the nonlinear simulation: the bilateral linear one-period map
    has rho > 1 for hard contact at every thesis K_pa (the vibration of Fig 6.7), rho < 1
    for soft contact."""
    kern, K_h = linear_matrices("passive", None, 1.0, 0.025, "6.5", {})
    for v in THESIS_KPA:
        assert linear_rho(kern, K_h, 5.0e4, v) > 1.0
        assert linear_rho(kern, K_h, 500.0, v) < 1.0


def test_failed_searches_are_refused(monkeypatch):
    """Every run diverging, or a bounded solve that reports failure, raises (docs/architecture.rst,
    Numerics)."""
    import scipy.optimize

    import hybrid_opt.design.kpa as K

    small = dict(scan_points=3, environments={"soft": 500.0}, duration=0.25)
    real = K.KpaObjective.__call__
    monkeypatch.setattr(K.KpaObjective, "__call__", lambda self, v, s: (math.inf, {}))
    with pytest.raises(KpaSolveError, match="diverges"):
        optimal_kpa(**small)
    monkeypatch.setattr(K.KpaObjective, "__call__", real)
    monkeypatch.setattr(K.scipy.optimize, "minimize_scalar", lambda *a, **k:
                        scipy.optimize.OptimizeResult(x=0.0, fun=1.0, success=False,
                                                      message="forced failure", nfev=1))
    with pytest.raises(KpaSolveError, match="forced failure"):
        optimal_kpa(**small)


@pytest.mark.parametrize("kw,msg", [
    ({"bounds": (0.01, -0.01)}, "LO < HI"), ({"desired": "x"}, "desired must"),
    ({"environments": {"soft": -1.0}}, "k_e of 'soft'"), ({"scan_points": 2}, "scan_points"),
    ({"n": 0.0}, "n must be > 0"), ({"environments": {}}, "at least one"),
])
def test_bad_input_is_a_design_error(kw, msg):
    with pytest.raises(DesignError, match=msg):
        optimal_kpa(**kw)


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
def test_cli_json_plot_and_export(capsys, tmp_path):
    js, png, cdir = tmp_path / "k.json", tmp_path / "k.png", tmp_path / "c"
    code, out, err = run(capsys, "design", "lwr-joint", "--method", "kpa", "--json", str(js),
                         "--plot", str(png), "--export-c", str(cdir))
    assert code == 0, err
    doc = json.loads(js.read_text())
    for key in ("k_pa", "objective", "rms_deg", "rho_linear", "k_pa_model", "thesis",
                "solver", "scan", "K_h", "environments", "params", "export_c", "plot"):
        assert key in doc
    assert doc["solver"]["success"] and doc["thesis_figures"] == ["6.5", "6.7"]
    assert png.stat().st_size > 10_000
    meta = json.loads((cdir / "hybrid_reset.json").read_text())
    assert meta["k_pa"] == doc["k_pa"] and meta["weights"][-1] == doc["k_pa"]
    assert {p.name for p in cdir.iterdir()} >= {"hybrid_reset.c", "hybrid_reset.h", "main.c"}


@pytest.mark.parametrize("argv,msg", [
    (["flexible-1dof-pd", "--method", "kpa"], "designs K_pa (6.20) for lwr-joint"),
    (["lwr-joint", "--method", "kpa", "--kpa-range", "1:0"], "--kpa-range"),
    (["lwr-joint", "--method", "kpa", "--n", "0.5,1"], "one --n"),
    (["lwr-joint", "--method", "kpa", "--u-max", "1"], "--u-max is not"),
    (["lwr-joint", "--method", "kpa", "--export-c", "/nonexistent/dir/c"], "--export-c"),
    (["flexible-1dof-pd", "--method", "lyapunov", "--export-c", "X"],
     "--export-c is for --method kpa, moore-penrose"),
    (["flexible-1dof-pd", "--method", "moore-penrose", "--plot", "/nonexistent/dir/X.png"],
     "--plot: folder of"),
])
def test_cli_bad_input_one_line_exit_2(capsys, tmp_path, argv, msg):
    js = tmp_path / "out.json"
    code, out, err = run(capsys, "design", *argv, "--json", str(js))
    assert code == 2
    assert msg in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not js.exists() and list(tmp_path.iterdir()) == []
