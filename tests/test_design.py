"""Switching-gain design (thesis 3.5.1-3.5.2, 5.2-5.2.2.3): K_h, K_ei, n -> 0, the CLI."""

import json

import numpy as np
import pytest
import scipy.linalg

import hybrid_opt
from hybrid_opt.cli import main
from hybrid_opt.design import (
    DesignError,
    UnboundedGainError,
    eigen_match_gain,
    moore_penrose_gain,
)
from hybrid_opt.design.eigen_match import ackermann, faddeev_leverrier, nlp_match
from hybrid_opt.models.inputs import StabilityInputError
from symbolic.numeric import numeric_model

pytestmark = [pytest.mark.usefixtures("vm_env"),
              pytest.mark.filterwarnings("ignore::RuntimeWarning")]


def reference(model, desired, *, delta, n, k_e, preset=None, **params):
    """A_dis, B_dis (3.46)-(3.47), W and W A_d by scipy expm from the float matrices."""
    _, _, M = numeric_model(model, preset=preset, overrides={**params, "k_e": k_e})
    Ea = scipy.linalg.expm(M["A_a"] * n * delta)
    A_dis = M["S_ia"] @ Ea @ M["S_ai"] @ scipy.linalg.expm(M["A_i"] * (1 - n) * delta)
    B_dis = M["S_ia"] @ Ea @ M["B_ai"]
    if model == "rigid-1dof-pd":
        W, WA_d = np.eye(2), scipy.linalg.expm(M["A_des"] * delta)
    elif desired == "passive":
        W, WA_d = np.eye(4), scipy.linalg.expm(M["A_des_passive"] * delta)
    else:
        W = M["C"]
        WA_d = np.hstack([scipy.linalg.expm(M["A_des_rigid_block"] * delta), np.zeros((2, 2))])
    return A_dis, B_dis, W, WA_d


CASES = [
    ("rigid-1dof-pd", None, dict(preset="3.26", delta=0.05, n=1.0, k_e=100.0)),
    ("rigid-1dof-pd", None, dict(preset="3.26", delta=0.05, n=0.3, k_e=1e4, m=2.5)),
    ("rigid-1dof-pd", None, dict(delta=0.01, n=0.7, k_e=10.0, m=0.4, m_hat=0.5)),
    ("flexible-1dof-pd", "passive", dict(delta=0.025, n=0.5, k_e=100.0)),
    ("flexible-1dof-pd", "passive", dict(delta=0.025, n=0.2, k_e=1000.0, m=5.0)),
    ("flexible-1dof-pd", "rigid", dict(delta=0.025, n=0.8, k_e=100.0)),
    ("flexible-1dof-pd", "rigid", dict(delta=0.01, n=0.4, k_e=500.0, m=2.0)),
]


@pytest.mark.parametrize(("model", "desired", "kw"), CASES)
def test_K_h_matches_numpy_pinv(model, desired, kw):
    r = moore_penrose_gain(model, desired=desired, **kw)
    A_dis, B_dis, W, WA_d = reference(model, desired or "rigid", **kw)
    np.testing.assert_allclose(r.A_dis, A_dis, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r.B_dis, B_dis.ravel(), rtol=1e-9, atol=1e-12)
    K = np.linalg.pinv(W @ B_dis) @ (WA_d - W @ A_dis)  # (3.58), (5.96), (5.109)
    np.testing.assert_allclose(r.K_h, K, rtol=1e-7, atol=1e-9 * np.abs(K).max())
    np.testing.assert_allclose(r.A_closed, A_dis + B_dis @ K, rtol=1e-7, atol=1e-9)
    assert r.spectral_radius_open == pytest.approx(np.abs(np.linalg.eigvals(A_dis)).max())
    assert not r.limit


def test_rigid_closed_loop_rho_at_n1():
    kw = dict(preset="3.26", delta=0.05, n=1.0, k_e=100.0)
    r = moore_penrose_gain("rigid-1dof-pd", **kw)
    A_dis, B_dis, _, A_d = reference("rigid-1dof-pd", "rigid", **kw)
    K = np.linalg.pinv(B_dis) @ (A_d - A_dis)
    rho = np.abs(np.linalg.eigvals(A_dis + B_dis @ K)).max()
    assert r.spectral_radius_closed == pytest.approx(rho, rel=1e-9)
    assert r.spectral_radius_closed < 1  # measured 0.70515 (open loop 0.71202)
    assert r.spectral_radius_desired == pytest.approx(np.abs(np.linalg.eigvals(A_d)).max())
    assert r.spectral_radius_closed == pytest.approx(0.7051489, abs=1e-6)


@pytest.mark.parametrize(("model", "desired", "kw"), [
    ("rigid-1dof-pd", None, dict(preset="3.26", delta=0.05, k_e=100.0)),
    ("rigid-1dof-pd", None, dict(preset="3.26", delta=0.05, k_e=100.0, m=2.0)),
    ("flexible-1dof-pd", "passive", dict(delta=0.025, k_e=100.0)),
])
def test_n0_limit_exists(model, desired, kw):
    r0 = moore_penrose_gain(model, n=0.0, desired=desired, **kw)
    assert r0.limit
    assert np.abs(r0.B_dis).max() == 0.0
    small = moore_penrose_gain(model, n=1e-5, desired=desired, **kw)
    np.testing.assert_allclose(r0.K_h, small.K_h, rtol=1e-3)


@pytest.mark.parametrize(("model", "desired", "kw"), [
    ("flexible-1dof-pd", "rigid", dict(delta=0.025, k_e=100.0)),
    ("rigid-1dof-pd", None, dict(preset="3.26", delta=0.05, k_e=100.0, m_hat=1.2)),
])
def test_n0_unbounded_raises(model, desired, kw):
    with pytest.raises(UnboundedGainError, match="unbounded"):
        moore_penrose_gain(model, n=0.0, desired=desired, **kw)
    a = np.abs(moore_penrose_gain(model, n=1e-2, desired=desired, **kw).K_h).max()
    b = np.abs(moore_penrose_gain(model, n=1e-3, desired=desired, **kw).K_h).max()
    assert b > 5 * a  # grows without bound as n -> 0 (thesis after (5.110))


def test_combined_gamma():
    kw = dict(delta=0.025, n=0.4, k_e=100.0)
    k1 = moore_penrose_gain("flexible-1dof-pd", desired="passive", **kw).K_h
    k2 = moore_penrose_gain("flexible-1dof-pd", desired="rigid", **kw).K_h
    for g in (0.0, 0.25, 1.0):
        r = moore_penrose_gain("flexible-1dof-pd", desired="combined", gamma=g, **kw)
        np.testing.assert_allclose(r.K_h, g * k1 + (1 - g) * k2, rtol=1e-12, atol=1e-9)
    r = moore_penrose_gain("flexible-1dof-pd", desired="combined", **kw)
    assert r.gamma == pytest.approx(0.36)  # (6.21)
    r0 = moore_penrose_gain("flexible-1dof-pd", desired="combined", delta=0.025, n=0.0,
                            k_e=100.0)
    np.testing.assert_allclose(
        r0.K_h, moore_penrose_gain("flexible-1dof-pd", delta=0.025, n=0.0, k_e=100.0).K_h)


def test_bad_design_inputs():
    with pytest.raises(DesignError, match="not defined for rigid-1dof-pd"):
        moore_penrose_gain("rigid-1dof-pd", delta=0.05, n=1, k_e=1, desired="passive")
    with pytest.raises(DesignError, match="desired must be one of"):
        moore_penrose_gain("flexible-1dof-pd", delta=0.05, n=1, k_e=1, desired="stiff")
    with pytest.raises(DesignError, match="gamma"):
        moore_penrose_gain("flexible-1dof-pd", delta=0.05, n=1, k_e=1, desired="combined",
                           gamma=1.5)
    with pytest.raises(DesignError, match="gamma is only"):
        moore_penrose_gain("flexible-1dof-pd", delta=0.05, n=1, k_e=1, gamma=0.5)
    with pytest.raises(DesignError, match="implemented for"):
        moore_penrose_gain("rigid-1dof", delta=0.05, n=1, k_e=1)
    with pytest.raises(StabilityInputError):
        moore_penrose_gain("rigid-1dof-pd", delta=0.05, n=1.5, k_e=1)
    with pytest.raises(DesignError, match="argument of its own"):
        eigen_match_gain("rigid-1dof-pd", delta=0.05, n=1, k_e=1, gamma=1)
    with pytest.raises(DesignError, match="method must be"):
        eigen_match_gain("rigid-1dof-pd", delta=0.05, n=1, k_e=1, method="place")
    assert hybrid_opt.moore_penrose_gain is moore_penrose_gain


def test_faddeev_leverrier_matches_poly():
    A = np.random.default_rng(0).normal(size=(4, 4))
    np.testing.assert_allclose(faddeev_leverrier(A), np.poly(A), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize(("model", "kw"), [
    ("rigid-1dof-pd", dict(preset="3.26", delta=0.05, n=0.5, k_e=100.0)),
    ("rigid-1dof-pd", dict(preset="3.26", delta=0.05, n=1.0, k_e=1e3, m=2.0)),
    ("flexible-1dof-pd", dict(delta=0.025, n=0.5, k_e=100.0)),
    ("flexible-1dof-pd", dict(delta=0.025, n=1.0, k_e=300.0)),
])
def test_eigen_match_nlp_vs_ackermann(model, kw):
    ra = eigen_match_gain(model, method="ackermann", **kw)
    rn = eigen_match_gain(model, method="nlp", **kw)
    assert ra.controllable and ra.exact and rn.exact
    want = ra.eig_desired
    scale = np.abs(want).max()
    for r in (ra, rn):
        assert np.abs(r.eig_closed - want).max() <= 1e-6 * scale
        got = np.linalg.eigvals(r.A_dis + np.outer(r.B_dis, r.K_ei))
        assert np.abs(np.sort_complex(got) - np.sort_complex(want)).max() <= 1e-6 * scale
    np.testing.assert_allclose(rn.K_ei, ra.K_ei, rtol=1e-5, atol=1e-6 * np.abs(ra.K_ei).max())
    assert eigen_match_gain(model, **kw).method == "ackermann"


def test_eigen_match_impossible_at_n0():
    kw = dict(delta=0.025, n=0.0, k_e=100.0)
    r = eigen_match_gain("flexible-1dof-pd", desired="rigid", **kw)
    assert r.method == "nlp" and not r.controllable and not r.exact
    np.testing.assert_allclose(r.K_ei, 0.0)  # B_dis = 0: the minimum-norm answer
    with pytest.raises(hybrid_opt.HybridOptError, match="not controllable"):
        eigen_match_gain("flexible-1dof-pd", desired="rigid", method="ackermann", **kw)
    with pytest.raises(DesignError, match="combined"):
        eigen_match_gain("flexible-1dof-pd", desired="combined", **kw)


def test_ackermann_and_nlp_small_example():
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([0.0, 1.0])
    poles = [0.5, 0.2]
    K = ackermann(A, B, poles)
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A + np.outer(B, K))), [0.2, 0.5])
    K2, res = nlp_match(A, B, poles)
    assert res < 1e-9
    np.testing.assert_allclose(K2, K, rtol=1e-6)


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json_one_point(capsys, tmp_path):
    f = tmp_path / "k.json"
    code, out, err = run(capsys, "design", "rigid-1dof-pd", "--method", "moore-penrose",
                         "--preset", "3.26", "--delta", "0.05", "--n", "1", "--ke", "100",
                         "--json", str(f))
    assert code == 0, err
    doc = json.loads(f.read_text())
    for k in ("model", "params", "delta", "n", "k_e", "K_h", "B_dis", "A_dis", "A_d",
              "spectral_radius_closed", "spectral_radius_desired"):
        assert k in doc
    assert doc["model"] == "rigid-1dof-pd" and len(doc["K_h"]) == 2
    assert np.shape(doc["A_dis"]) == (2, 2) and np.shape(doc["B_dis"]) == (2,)
    ref = moore_penrose_gain("rigid-1dof-pd", preset="3.26", delta=0.05, n=1, k_e=100)
    np.testing.assert_allclose(doc["K_h"], ref.K_h.ravel())
    assert doc["spectral_radius_closed"] == pytest.approx(ref.spectral_radius_closed)


def test_cli_grid_and_eigen(capsys):
    code, out, err = run(capsys, "design", "flexible-1dof-pd", "--method", "moore-penrose",
                         "--n", "0,0.5", "--ke", "10,100", "--desired", "combined",
                         "--set", "m=4", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert isinstance(doc, list) and len(doc) == 4
    assert [(d["n"], d["k_e"]) for d in doc] == [(0, 10), (0, 100), (0.5, 10), (0.5, 100)]
    assert doc[0]["params"]["m"] == 4.0 and len(doc[0]["K_h"]) == 4
    code, out, err = run(capsys, "design", "rigid-1dof-pd", "--method", "eigen-match",
                         "--preset", "3.26", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["exact"] and doc["solver"] == "ackermann" and len(doc["K_ei"]) == 2
    code, out, err = run(capsys, "design", "rigid-1dof-pd", "--method", "eigen-match")
    assert code == 0 and "K_ei=" in out


@pytest.mark.parametrize(("argv", "msg"), [
    (["--method", "kpa"], "designs K_pa (6.20) for lwr-joint"),
    (["--method", "nope"], "implemented methods"),
    (["--method", "moore-penrose", "--n", "2"], "n must lie in"),
    (["--method", "moore-penrose", "--n", "a"], "not a number"),
    (["--method", "moore-penrose", "--ke", "-1"], "k_e must be"),
    (["--method", "moore-penrose", "--delta", "0"], "delta"),
    (["--method", "moore-penrose", "--desired", "passive"], "not defined for rigid-1dof-pd"),
    (["--method", "moore-penrose", "--gamma", "0.5"], "only used with"),
    (["--method", "moore-penrose", "--set", "zz=1"], ""),
    (["--method", "moore-penrose", "--preset", "5.58"], ""),
    (["--method", "moore-penrose", "--json", "/nonexistent/dir/x.json"], "does not exist"),
])
def test_cli_bad_input(capsys, tmp_path, argv, msg):
    code, out, err = run(capsys, "design", "rigid-1dof-pd", *argv)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("hybrid-opt: error:")
    assert msg in err
    assert out == ""


def test_cli_unbounded_writes_nothing(capsys, tmp_path):
    f = tmp_path / "k.json"
    code, out, err = run(capsys, "design", "flexible-1dof-pd", "--method", "moore-penrose",
                         "--desired", "rigid", "--n", "0", "--json", str(f))
    assert code == 2 and "unbounded" in err and not f.exists()
    # issue 14: in a grid the unbounded point is a row (feasible false, the reason), exit 0
    code, out, err = run(capsys, "design", "flexible-1dof-pd", "--method", "moore-penrose",
                         "--desired", "rigid", "--n", "0,1", "--json", str(f))
    rows = json.loads(f.read_text())
    assert code == 0 and [r["feasible"] for r in rows if "feasible" in r] == [False]
    assert "unbounded" in rows[0]["reason"] and rows[1]["K_h"]
