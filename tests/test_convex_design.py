"""Bounded switching gain (cvxpy QP) and Lyapunov certificates (SDP) of Theorem 2."""

import json

import numpy as np
import pytest

import hybrid_opt
from hybrid_opt.cli import main
from hybrid_opt.design import DesignError, moore_penrose_gain, verify_certificate
from hybrid_opt.design.lyapunov import ke_grids

PT = {"delta": 0.05, "n": 0.5}


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# ---------------------------------------------------------------- bounded K_h (3.57)

@pytest.mark.parametrize(("model", "preset", "k_e"), [
    ("rigid-1dof-pd", "3.26", 1e5), ("rigid-1dof-pd", "3.26", 100.0),
    ("flexible-1dof-pd", "5.58", 100.0)])
@pytest.mark.slow
def test_bounded_inactive_is_moore_penrose(model, preset, k_e):
    r = hybrid_opt.bounded_gain(model, preset=preset, k_e=k_e, u_max=1e12, **PT)
    mp = moore_penrose_gain(model, preset=preset, k_e=k_e, **PT)
    assert not r.active
    np.testing.assert_allclose(r.K_h, mp.K_h, rtol=1e-8, atol=0)
    assert r.solver_deviation < 1e-6  # the QP itself finds the same minimiser
    assert r.residual == pytest.approx(r.residual_mp, rel=1e-12)


@pytest.mark.parametrize(("model", "preset", "u"), [
    ("rigid-1dof-pd", "3.26", 100.0), ("rigid-1dof-pd", "3.26", 1.0),
    ("flexible-1dof-pd", "5.58", 1.0), ("flexible-1dof-pd", "5.58", 1e-3)])
def test_bounded_active_entry_bound(model, preset, u):
    r = hybrid_opt.bounded_gain(model, preset=preset, k_e=1e5, u_max=u, **PT)
    assert r.active and r.residual > r.residual_mp * (1 + 1e-6)
    assert np.abs(r.K_h).max() <= u * (1 + 1e-9)
    # one reset input: |D - B K|^2 = |B|^2 |K - K_mp|^2 + const, so the solution of the entry
    # bound is the clipped Moore-Penrose gain, and the residual follows the identity
    np.testing.assert_allclose(r.K_h, np.clip(r.K_mp, -u, u), rtol=0, atol=1e-8 * u)
    b2 = float(np.sum(r.B_dis ** 2))
    assert r.residual ** 2 == pytest.approx(
        r.residual_mp ** 2 + b2 * np.sum((r.K_h - r.K_mp) ** 2), rel=1e-8)
    np.testing.assert_allclose(r.A_closed, r.A_dis + np.outer(r.B_dis, r.K_h), rtol=1e-12)


def test_bounded_states_and_box():
    S = np.array([[0.1, 1.0], [0.05, -3.0]])
    r = hybrid_opt.bounded_gain("rigid-1dof-pd", preset="3.26", k_e=1e5, u_max=100.0,
                                states=S, **PT)
    assert r.active and np.abs(S @ r.K_h.ravel()).max() <= 100.0 * (1 + 1e-9)
    rb = hybrid_opt.bounded_gain("rigid-1dof-pd", preset="3.26", k_e=1e5, u_max=100.0,
                                 box=[0.1, 10.0], **PT)
    assert rb.active and np.abs(rb.K_h.ravel()) @ [0.1, 10.0] <= 100.0 * (1 + 1e-9)
    for bad in ({"u_max": -1.0}, {"u_max": 1.0, "box": [1.0]},
                {"u_max": 1.0, "desired": "combined"}):
        model = "flexible-1dof-pd" if "desired" in bad else "rigid-1dof-pd"
        with pytest.raises(DesignError):
            hybrid_opt.bounded_gain(model, k_e=100.0, **PT, **bad)


# ---------------------------------------------------------------- Lyapunov (Theorem 2)

@pytest.mark.slow
def test_stable_point_certified_and_independent_check():
    rho = hybrid_opt.spectral_radius("rigid-1dof", preset="2.33", k_e=100.0, **PT)
    assert rho < 1
    r = hybrid_opt.lyapunov_certificate("rigid-1dof", preset="2.33", k_e=100.0, **PT)
    assert r["certified"] and r["spectral_radius"] == pytest.approx(rho, rel=1e-9)
    P, A = np.asarray(r["P"]), np.asarray(r["A_closed"])
    np.testing.assert_allclose(P, P.T, rtol=0, atol=0)
    assert np.linalg.eigvalsh(P).min() > 0
    Q = A.T @ P @ A - P
    assert np.linalg.eigvalsh(0.5 * (Q + Q.T)).max() < -1e-6 * np.linalg.eigvalsh(P).max()
    # V decreases along a trajectory
    x = np.array([1.0, -3.0])
    for _ in range(20):
        y = A @ x
        assert y @ P @ y < x @ P @ x
        x = y


@pytest.mark.slow
def test_unstable_point_not_certified():
    rho = hybrid_opt.spectral_radius("rigid-1dof", preset="2.33", k_e=1e5, **PT)
    assert rho > 1
    r = hybrid_opt.lyapunov_certificate("rigid-1dof", preset="2.33", k_e=1e5, **PT)
    assert not r["certified"]


@pytest.mark.parametrize(("model", "preset"), [("rigid-1dof-pd", "3.26"),
                                               ("flexible-1dof-pd", "5.58")])
def test_point_with_moore_penrose_gain(model, preset):
    mp = moore_penrose_gain(model, preset=preset, k_e=100.0, **PT)
    r = hybrid_opt.lyapunov_certificate(model, preset=preset, k_e=100.0,
                                        gain="moore-penrose", **PT)
    np.testing.assert_allclose(r["A_closed"], mp.A_closed, rtol=1e-12)
    assert r["certified"] == (mp.spectral_radius_closed < 1)
    assert verify_certificate(r["P"], [mp.A_closed])["certified"]
    given = hybrid_opt.lyapunov_certificate(model, preset=preset, k_e=100.0, gain=mp.K_h, **PT)
    np.testing.assert_allclose(given["A_closed"], mp.A_closed, rtol=1e-9, atol=1e-12)


@pytest.mark.slow
def test_common_p_small_range_and_verification():
    r = hybrid_opt.lyapunov_certificate("rigid-1dof-pd", preset="3.26", k_e=(0.0, 100.0),
                                        gain="moore-penrose", ke_points=11, **PT)
    assert r["spectral_radius_max"] < 1
    assert r["certified"], r["status"]  # measured: certified, worst margin ~0.2
    assert r["k_e_fine_count"] == 101 and r["margin_fine"] <= r["margin"] + 1e-15
    P = np.asarray(r["P"])
    A = [moore_penrose_gain("rigid-1dof-pd", preset="3.26", k_e=k, **PT).A_closed
         for k in r["k_e"]]
    v = verify_certificate(P, A)
    assert v["certified"] and min(v["margins"]) > 0
    for Aj in A:  # the per-point inequality of Theorem 2 at each grid k_e
        Q = Aj.T @ P @ Aj - P
        assert np.linalg.eigvalsh(0.5 * (Q + Q.T)).max() < 0
    # deliberately wrong certificates are rejected
    assert not verify_certificate(-P, A)["certified"]
    assert not verify_certificate(np.diag([1.0, 1e-9]), A)["certified"]
    assert not verify_certificate(np.full((2, 2), np.nan), A)["certified"]
    assert not verify_certificate(P, [2.0 * A[0]])["certified"]


@pytest.mark.slow
def test_common_p_fails_where_pointwise_stable():
    """[0, 1e3] with K_h(k_e): every A is stable (rho <= 0.71) yet no common quadratic P."""
    r = hybrid_opt.lyapunov_certificate("rigid-1dof-pd", preset="3.26", k_e=(0.0, 1e3),
                                        gain="moore-penrose", ke_points=11, **PT)
    assert r["spectral_radius_max"] < 1
    assert not r["certified"] and r["P"] is None


def test_ke_grids():
    g, f = ke_grids((0.0, 1e5), 5)
    assert g[0] == 0 and g[-1] == 1e5 and g.size == 5 and f.size == 41
    np.testing.assert_array_equal(f[::10], g)
    assert np.all(np.diff(f) > 0)
    g, f = ke_grids([10.0, 1.0], 5)
    np.testing.assert_array_equal(g, [1.0, 10.0])
    for bad in ((5.0, 1.0), [-1.0]):
        with pytest.raises(DesignError):
            ke_grids(bad)
    with pytest.raises(DesignError, match="no free reset"):
        hybrid_opt.lyapunov_certificate("rigid-1dof", k_e=1.0, gain="moore-penrose", **PT)


# ---------------------------------------------------------------- CLI

def test_cli_lyapunov_json(capsys, tmp_path):
    f = tmp_path / "p.json"
    code, out, err = run(capsys, "design", "rigid-1dof", "--method", "lyapunov", "--preset",
                         "2.33", "--n", "0.5", "--delta", "0.05", "--ke", "100", "--json",
                         str(f))
    assert code == 0, err
    doc = json.loads(f.read_text())
    assert doc["certified"] is True and doc["method"] == "lyapunov"
    assert np.shape(doc["P"]) == (2, 2) and np.shape(doc["A_closed"]) == (2, 2)
    assert verify_certificate(doc["P"], [doc["A_closed"]])["certified"]
    code, out, err = run(capsys, "design", "rigid-1dof-pd", "--method", "lyapunov",
                         "--preset", "3.26", "--n", "0.5", "--ke-range", "0:1e3:6",
                         "--gain", "moore-penrose", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert len(doc["k_e"]) == 6 and doc["P"] is None and doc["certified"] is False
    code, out, err = run(capsys, "design", "rigid-1dof-pd", "--method", "lyapunov",
                         "--preset", "3.26", "--n", "0.5", "--ke", "0,50,100")
    assert code == 0 and "certified=yes" in out


def test_cli_bounded(capsys):
    code, out, err = run(capsys, "design", "rigid-1dof-pd", "--method", "bounded", "--u-max",
                         "100", "--preset", "3.26", "--n", "0.5", "--ke", "1e5", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["active"] is True and doc["K_h"][0] == pytest.approx(-100.0, rel=1e-12)
    code, out, err = run(capsys, "design", "rigid-1dof-pd", "--method", "bounded", "--u-max",
                         "100")
    assert code == 0 and "K_h=" in out


@pytest.mark.parametrize(("argv", "msg"), [
    (["--method", "bounded"], "--u-max"),
    (["--method", "bounded", "--u-max", "-1"], "--u-max"),
    (["--method", "moore-penrose", "--u-max", "1"], "--u-max is for"),
    (["--method", "lyapunov", "--ke-range", "5:1"], "--ke-range"),
    (["--method", "lyapunov", "--ke-range", "a:b"], "--ke-range"),
    (["--method", "lyapunov", "--ke", "1", "--ke-range", "0:1"], "not both"),
    (["--method", "lyapunov", "--n", "0.1,0.2"], "one admittance fraction"),
    (["--method", "lyapunov", "--gain", "x"], "invalid choice"),
    (["--method", "lyapunov", "--u-max", "1"], "not used"),
    (["--method", "lyapunov", "--ke", "-1"], "k_e must be"),
])
def test_cli_bad_input(capsys, argv, msg):
    code, out, err = run(capsys, "design", "rigid-1dof-pd", *argv)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("hybrid-opt: error:")
    assert msg in err and out == ""
