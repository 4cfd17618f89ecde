"""Certificate map/figure: a common Lyapunov certificate (Theorem 2) against the spectral radius."""

import json

import matplotlib
import numpy as np
import pytest

from hybrid_opt.cli import main
from hybrid_opt.design import DesignError, lyapunov_certificate
from hybrid_opt.figures.design_figures import certificate_figure, certificate_map, save_figure

matplotlib.use("Agg")
CM = dict(delta=0.05, n=[0.3, 0.9], ke_range=(10.0, 1e5), preset="3.26", steps=4,
          ke_count=40, executor="serial")


@pytest.fixture(scope="module")
def cmap():
    return certificate_map("rigid-1dof-pd", **CM)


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


def test_robust_figure(tmp_path, vm_env):
    from hybrid_opt.design import robust_range
    from hybrid_opt.figures.design_figures import robust_figure

    r = robust_range("rigid-1dof", n=0.5, points=8, ke_cap=1e5, preset="2.33", delta=0.05,
                     executor="serial")
    path = tmp_path / "robust.png"
    save_figure(robust_figure(r), path)
    assert path.stat().st_size > 5000
