"""Certificate map/figure: a common Lyapunov certificate (Theorem 2) against the spectral radius."""

import json

import matplotlib
import numpy as np
import pytest

from hybrid_opt.cli import main
from hybrid_opt.design import DesignError, lyapunov_certificate
from hybrid_opt.figures.designs import certificate_figure, certificate_map, save_figure

matplotlib.use("Agg")
CM = dict(delta=0.05, n=[0.3, 0.9], ke_range=(10.0, 1e5), preset="3.26", steps=4,
          ke_count=40, executor="serial")


@pytest.fixture(scope="module")
def cmap():
    return certificate_map("rigid-1dof-pd", **CM)


@pytest.mark.slow
def test_certificate_inside_spectral_stability(cmap, vm_env):
    assert cmap.rho.shape == (2, 40) and cmap.gain == "none"
    for n, k in zip(cmap.n, cmap.k_cert, strict=True):
        assert 10.0 <= k <= 1e5
        res = lyapunov_certificate("rigid-1dof-pd", delta=0.05, n=float(n), k_e=(0.0, k),
                                   preset="3.26", ke_points=11)
        assert res["certified"]  # the plotted band really is certified
        assert res["spectral_radius_max"] < 1.0
    # a common certificate implies stability at every k_e of [0, k_cert]
    assert np.all(cmap.k_cert <= cmap.k_rho)
    # n = 0.9 destabilises near 1.4e4 (rho map), n = 0.3 does not below 1e5
    assert 1e4 < cmap.k_rho[1] < 2e4 and cmap.k_rho[0] == 1e5


@pytest.mark.slow
def test_figure_and_cli(cmap, tmp_path, capsys, vm_env):
    fig = certificate_figure(cmap, mark=(0.3, 1e3))
    path = tmp_path / "cert.png"
    save_figure(fig, path)
    assert path.stat().st_size > 5000 and path.read_bytes()[:4] == b"\x89PNG"
    png, js = tmp_path / "cli.png", tmp_path / "cli.json"
    code = main(["design", "rigid-1dof-pd", "--preset", "3.26", "--method", "lyapunov",
                 "--n", "0.3,0.9", "--ke-range", "10:1e5", "--workers", "1",
                 "--plot", str(png), "--json", str(js)])
    assert code == 0 and png.stat().st_size > 5000
    doc = json.loads(js.read_text())
    assert doc["n"] == [0.3, 0.9] and len(doc["k_cert"]) == 2
    capsys.readouterr()
    bad = tmp_path / "bad.png"
    assert main(["design", "rigid-1dof-pd", "--method", "lyapunov", "--ke-range", "0:1e5",
                 "--plot", str(bad)]) == 2
    assert capsys.readouterr().err.count("\n") == 1 and not bad.exists()
    with pytest.raises(DesignError, match="ke_range"):
        certificate_map("rigid-1dof-pd", delta=0.05, n=[0.5], ke_range=(0.0, 1.0))


@pytest.mark.slow
def test_robust_figure(tmp_path, vm_env):
    from hybrid_opt.design import robust_range
    from hybrid_opt.figures.designs import robust_figure

    r = robust_range("rigid-1dof", n=0.5, points=8, ke_cap=1e5, preset="2.33", delta=0.05,
                     executor="serial")
    path = tmp_path / "robust.png"
    save_figure(robust_figure(r), path)
    assert path.stat().st_size > 5000


# ------------------------------------------------- --plot for the other design methods
PLOT_CASES = {
    "moore-penrose": ["rigid-1dof-pd", "--preset", "3.26", "--n", "0.3,0.9",
                      "--ke", "0,100,1e4"],
    "eigen-match": ["flexible-1dof-pd", "--n", "0.2,0.6", "--ke", "100"],
    "bounded": ["flexible-1dof-pd", "--u-max", "50", "--n", "0.5", "--ke", "10,1000"],
    "gamma": ["flexible-1dof-pd", "--n", "0.3,0.7", "--ke", "0,100", "--workers", "1"],
    "montecarlo": ["rigid-1dof-pd", "--preset", "3.26", "--n", "0.5,0.9",
                   "--ke", "10,1e3,1e5", "--samples", "3", "--workers", "1"],
}


def _design(method, *extra):
    model, *rest = PLOT_CASES[method]
    return main(["design", model, "--method", method, *rest, *extra])


@pytest.mark.parametrize("method", list(PLOT_CASES))
@pytest.mark.slow
def test_plot_every_method(method, tmp_path, capsys, vm_env):
    png, js = tmp_path / "fig.png", tmp_path / "out.json"
    assert _design(method, "--plot", str(png), "--json", str(js)) == 0
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000
    assert json.loads(js.read_text())  # the JSON is still written
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_file()) == ["fig.png", "out.json"]


@pytest.mark.parametrize("method", list(PLOT_CASES))
def test_plot_missing_folder(method, tmp_path, capsys, vm_env, monkeypatch):
    from hybrid_opt.figures import designs as design_figures

    def boom(*a, **k):  # the check comes before any computation or drawing
        raise AssertionError("computed before the --plot folder check")

    monkeypatch.setattr(design_figures, "save_figure", boom)
    for name in ("moore_penrose_gain", "eigen_match_gain"):
        monkeypatch.setattr(f"hybrid_opt.design.{name}", boom)
    monkeypatch.setattr("hybrid_opt.design.bounded.bounded_gain", boom)
    monkeypatch.setattr("hybrid_opt.design.gamma.optimal_gamma", boom)
    monkeypatch.setattr("hybrid_opt.design.montecarlo.montecarlo_robustness", boom)
    bad = tmp_path / "missing" / "fig.png"
    js = tmp_path / "out.json"
    capsys.readouterr()
    assert _design(method, "--plot", str(bad), "--json", str(js)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--plot: folder of" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == [] or [p.name for p in tmp_path.iterdir()] == ["cache"]


@pytest.mark.slow
def test_gain_figure_data_equals_json(tmp_path, capsys, vm_env, monkeypatch):
    """The closed-loop rho lines of the moore-penrose figure are the JSON's numbers."""
    from hybrid_opt.figures import designs as design_figures

    figs, real = [], design_figures.save_figure

    def keep(fig, path):
        figs.append(fig)
        real(fig, path)

    monkeypatch.setattr(design_figures, "save_figure", keep)
    png, js = tmp_path / "mp.png", tmp_path / "mp.json"
    assert _design("moore-penrose", "--plot", str(png), "--json", str(js)) == 0
    doc = json.loads(js.read_text())
    rho_ax, gain_ax = figs[0].axes
    lines = [ln for ln in rho_ax.get_lines() if ln.get_gid() == "rho_closed"]
    assert len(lines) == 2  # one per n
    for ln, nv in zip(lines, (0.3, 0.9), strict=True):
        want = sorted((d["k_e"], d["spectral_radius_closed"]) for d in doc if d["n"] == nv)
        np.testing.assert_array_equal(ln.get_xdata(), [k for k, _ in want])
        np.testing.assert_array_equal(ln.get_ydata(), [v for _, v in want])
        assert ln.get_label() == f"closed loop, n={nv:g}"
    k0 = [ln for ln in gain_ax.get_lines() if ln.get_gid() == "K_h[0]"][0]
    np.testing.assert_array_equal(k0.get_ydata(), [d["K_h"][0] for d in doc if d["n"] == 0.3])
    assert rho_ax.get_xscale() == "symlog"  # k_e = 0 with decades: symlog


@pytest.mark.slow
def test_figures_direct(tmp_path, vm_env):
    """gamma_figure / montecarlo_figure on results (line plot for a single n)."""
    from hybrid_opt.design.montecarlo import montecarlo_robustness
    from hybrid_opt.figures.designs import montecarlo_figure

    r = montecarlo_robustness("rigid-1dof-pd", delta=0.05, n=0.5, k_e=[10.0, 1e3, 1e5],
                              samples=3, preset="3.26", executor="serial")
    fig = montecarlo_figure(r)
    ln = [x for x in fig.axes[1].get_lines() if x.get_gid() == "rho_max"][0]
    np.testing.assert_array_equal(ln.get_ydata(), r.rho_max[0])
    assert fig.axes[0].get_xscale() == "log"
    save_figure(fig, tmp_path / "mc.png")
    assert (tmp_path / "mc.png").stat().st_size > 1000


@pytest.mark.parametrize("argv", [
    ["simulate", "rigid-1dof"],
    ["stability", "rigid-1dof", "--delta", "0.05", "--n", "0.5", "--ke", "100"],
    ["design", "lwr-joint", "--method", "kpa"],
    ["design", "rigid-1dof-pd", "--method", "robust"],
    ["design", "rigid-1dof-pd", "--method", "moore-penrose"],
])
def test_unknown_plot_format_is_refused_before_computing(argv, tmp_path, capsys, monkeypatch):
    import hybrid_opt.design.kpa as kpa
    import hybrid_opt.design.robust as robust

    def boom(*a, **k):
        raise AssertionError("computed before checking --plot")

    monkeypatch.setattr(kpa, "optimal_kpa", boom)
    monkeypatch.setattr(robust, "robust_range", boom)
    from hybrid_opt.cli import main

    assert main(argv + ["--plot", str(tmp_path / "out.bad")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown image format '.bad'" in err[0] and "png" in err[0]
    assert not list(tmp_path.iterdir())
