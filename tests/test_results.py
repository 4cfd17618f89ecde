"""The result objects of the stability questions (issue 17 item 2): one call answers, the
result knows its rows, JSON, CSV and text, and still acts as the array it holds."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest

from hybrid_opt.analysis.results import BoundaryResult, StabilityMap
from hybrid_opt.analysis.stability import (
    analyse_point,
    boundary,
    spectral_radius,
    stability_map,
)
from hybrid_opt.models.inputs import StabilityInputError

PT = {"preset": "2.33"}


def test_map_is_its_array_and_its_rows():
    ns, kes = [0.2, 0.5], [100.0, 177828.0]
    m = stability_map("rigid-1dof", delta=0.05, n=ns, k_e=kes, **PT)
    assert isinstance(m, StabilityMap)
    ref = np.array([[spectral_radius("rigid-1dof", delta=0.05, n=a, k_e=b, **PT)
                     for b in kes] for a in ns])
    np.testing.assert_allclose(np.asarray(m), ref, rtol=1e-12)
    assert m.shape == (2, 2) and m[1, 0] == m.rho[1, 0]
    assert ((m < 1) == (ref < 1)).all() and np.max(m) == ref.max()
    rows = m.rows()
    assert [(r["n"], r["k_e"]) for r in rows] == [(a, b) for a in ns for b in kes]
    assert [r["stable"] for r in rows] == [bool(v < 1) for v in ref.ravel()]
    doc = json.loads(json.dumps(m.to_dict(), allow_nan=False))
    assert doc["analysis"] == "continuous" and doc["params"]["m"] == 1.0
    assert m.csv().splitlines()[0] == "n,k_e,spectral_radius,stable"
    assert len(m.csv().splitlines()) == 5 and len(m.lines()) == 4
    back = pickle.loads(pickle.dumps(m))
    np.testing.assert_array_equal(back.rho, m.rho)


def test_one_point_carries_its_eigenvalues():
    m = stability_map("rigid-1dof", delta=0.05, n=[0.5], k_e=[100.0], **PT)
    pa = analyse_point("rigid-1dof", delta=0.05, n=0.5, k_e=100.0, **PT)
    (row,) = m.rows()
    assert row["spectral_radius"] == pa.spectral_radius
    got = sorted((complex(*z) for z in row["eig_A_dis"] if z is not None),
                 key=lambda z: (z.real, z.imag))
    want = sorted((complex(z) for z in pa.des.eig_A_dis if np.isfinite(z)),
                  key=lambda z: (z.real, z.imag))
    np.testing.assert_allclose(got, want, rtol=1e-12)


@pytest.mark.parametrize("kw", [{"k_e": 1e308, "delta": 0.05}, {"k_e": 100.0, "delta": 1e308}])
def test_an_overflowing_point_is_unstable_not_an_error(kw):
    m = stability_map("rigid-1dof", n=[0.5], k_e=[kw["k_e"]], delta=kw["delta"], **PT)
    (row,) = m.rows()
    assert row["spectral_radius"] is None and row["stable"] is False
    assert math.isinf(float(m[0, 0]))
    json.dumps(m.to_dict(), allow_nan=False)


def test_the_digital_loop_is_the_same_call():
    m = stability_map("rigid-1dof", delta=0.05, n=[0.33], k_e=[100.0], sample_time=0.001,
                      delay=0.002, **PT)
    assert m.to_dict()["analysis"] == "sampled" and m.delay == pytest.approx(0.002)
    assert m.n[0] == pytest.approx(0.34)  # the whole-sample n used
    assert m[0, 0] == pytest.approx(spectral_radius(
        "rigid-1dof", delta=0.05, n=0.34, k_e=100.0, sample_time=0.001, delay=0.002, **PT),
        rel=1e-12)


def test_missing_or_superfluous_stiffness_is_refused():
    with pytest.raises(StabilityInputError, match="k_e is required"):
        stability_map("rigid-1dof", delta=0.05, n=[0.5], k_e=None, **PT)
    with pytest.raises(StabilityInputError, match="no environment stiffness"):
        stability_map("lwr-joint", delta=0.025, n=[0.5], k_e=[1.0], preset="6.5")


def test_a_model_without_stiffness_maps_over_n():
    m = stability_map("lwr-joint", delta=0.025, n=[0.2, 0.8], k_e=None, preset="6.5")
    assert m.shape == (2, 1) and [r["k_e"] for r in m.rows()] == [None, None]
    assert m[1, 0] == pytest.approx(spectral_radius("lwr-joint", delta=0.025, n=0.8,
                                                    preset="6.5"), rel=1e-12)


def test_boundary_result_is_a_list_that_knows_its_json():
    b = boundary("rigid-1dof", delta=0.05, n=[0.2], ke_range=(1.0, 1e6), **PT,
                 points_per_decade=50)
    assert isinstance(b, BoundaryResult) and len(b) == 1
    (one,) = b
    doc = b.to_dict()
    assert doc["results"][0]["critical_ke"] == one.critical_ke
    assert doc["ke_range"] == [1.0, 1e6] and doc["analysis"] == "continuous"
    assert b.lines()[0].startswith("n=0.2")


def test_the_whole_sample_n_is_said():
    m = stability_map("rigid-1dof", delta=0.02, n=[0.33, 0.5], k_e=[100.0], sample_time=0.001,
                      **PT)
    assert list(m.n) == pytest.approx([0.35, 0.5])
    assert m.rounding_note() == ("n = 0.33 is 6.6 of the 20 samples of a period; using the "
                                 "nearest whole-sample n = 0.35 (7 samples)")
    assert stability_map("rigid-1dof", delta=0.02, n=[0.5], k_e=[100.0], sample_time=0.001,
                         **PT).rounding_note() is None
