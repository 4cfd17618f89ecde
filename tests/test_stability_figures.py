"""Stability figures 2.3, 2.4, 3.1, 3.2, 3.3: PNGs written, captions numbered, facts true.

Each figure's facts are rechecked at single points with :func:`hybrid_opt.spectral_radius`,
independently of the map and boundary code the figure used.
"""

import math

import numpy as np
import pytest

from hybrid_opt import spectral_radius
from hybrid_opt.figures import stability as sf

PNG = b"\x89PNG\r\n\x1a\n"


pytestmark = [pytest.mark.usefixtures("vm_env"),
              pytest.mark.filterwarnings("ignore::RuntimeWarning")]


def _draw(num, tmp_path):
    out = tmp_path / f"fig_{num}.png"
    res = sf.FIGURES[num](out, fast=True)
    assert res["path"] == str(out)
    data = out.read_bytes()
    assert data.startswith(PNG) and len(data) > 10_000
    assert f"Fig. {num}" in res["caption"]
    assert res["caption"].startswith(sf.CAPTIONS[num])
    assert "Measured" in res["caption"]
    return res["facts"]


def _rho(model, delta, n, k_e, preset):
    return spectral_radius(model, delta=delta, n=n, k_e=k_e, preset=preset)


def _straddles(model, delta, n, k, preset, rel=1e-6):
    """rho < 1 just below k and > 1 just above it (a stable -> unstable crossing)."""
    return (_rho(model, delta, n, k * (1 - rel), preset) < 1
            < _rho(model, delta, n, k * (1 + rel), preset))


def test_registry():
    assert set(sf.FIGURES) == {"2.3", "2.4", "3.1", "3.2", "3.3"}
    assert set(sf.CAPTIONS) == set(sf.FIGURES)
    assert "60 ms" in sf.CAPTIONS["3.3"] and "50 ms" in sf.CAPTIONS["3.3"]


@pytest.mark.slow
def test_fig_2_3(tmp_path):
    f = _draw("2.3", tmp_path)
    for key, k in f["critical_ke_n1"].items():
        delta = float(key[:-2]) * 1e-3
        assert _straddles("rigid-1dof", delta, 1.0, k, "2.33")
    adm = f["admittance_alone_critical_ke"]
    # the convex model at n = 1 is the admittance loop alone: rho = 1 there
    assert _rho("rigid-1dof-convex", 1.0, 1.0, adm, "2.33") == pytest.approx(1.0, abs=1e-9)
    assert min(f["critical_ke_n1"].values()) > adm  # the reset (2.24) moves the boundary


@pytest.mark.slow
def test_fig_2_4(tmp_path):
    f = _draw("2.4", tmp_path)
    ex = f["example"]
    assert ex is not None and ex["n_edge"] > ex["n_edge_10ms"]
    dn = 1.0 / (sf.N_FAST - 1)
    # [0, n_edge] stable at the larger delta; 10 ms unstable at its next grid n
    for nv in np.arange(0.0, ex["n_edge"] + dn / 2, dn):
        assert _rho("rigid-1dof", ex["delta_s"], float(nv), ex["k_e"], "2.33") < 1
    assert _rho("rigid-1dof", 0.01, ex["n_edge_10ms"] + dn, ex["k_e"], "2.33") >= 1


@pytest.mark.slow
def test_fig_3_1(tmp_path):
    f = _draw("3.1", tmp_path)
    n = f["n_probe"]
    assert _straddles("rigid-1dof-convex", sf.DELTA_CONVEX, n, f["critical_ke_convex_at_probe"],
                      "2.33")
    assert _straddles("rigid-1dof", 0.01, n, f["critical_ke_switching_10ms_at_probe"], "2.33")
    assert f["critical_ke_convex_at_probe"] < f["critical_ke_switching_10ms_at_probe"]
    assert f["stable_fraction_convex"] < f["stable_fraction_switching_10ms"]


@pytest.mark.slow
def test_fig_3_2(tmp_path):
    f = _draw("3.2", tmp_path)
    ks = [sf.KE_LO, *f["crossings_n1"], sf.KE_HI]
    assert len(ks) > 4
    for j, (a, b) in enumerate(zip(ks, ks[1:], strict=False)):
        mid = math.sqrt(a * b)
        assert (_rho("rigid-1dof", 0.01, 1.0, mid, "3.26") < 1) == (j % 2 == 0)


@pytest.mark.slow
def test_fig_3_3(tmp_path):
    f = _draw("3.3", tmp_path)
    assert f["delta_s"] == 0.06
    iv = f["stable_intervals_at_probe"]
    assert len(iv) >= 2
    n = f["n_probe"]
    for a, b in iv:
        assert _rho("rigid-1dof", 0.06, n, math.sqrt(a * b), "3.26") < 1
    for (_, b), (c, _) in zip(iv, iv[1:], strict=False):
        assert _rho("rigid-1dof", 0.06, n, math.sqrt(b * c), "3.26") > 1
    assert f["at_60ms"]["detached_above_split"] > 0
