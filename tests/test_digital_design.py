"""gamma(n), K_pa and the robust k_e range designed on the digital loop's Phi (issue 11
item 4), each beside the continuous design applied to the same loop, checked by independent
paths: the T_s -> 0 limit (gamma tends to the continuous optimum), rho(Phi) recomputed by
lifted_map at the designed gains, the digital design never less stable than the continuous
one on Phi, and perturbed conventions that change the answer."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

import hybrid_opt.design.digital.gamma as dg
from hybrid_opt.cli import main
from hybrid_opt.design.digital.gamma import digital_optimal_gamma
from hybrid_opt.design.digital.kpa import digital_kpa
from hybrid_opt.design.digital.robust import digital_robust_range
from hybrid_opt.design.gamma import optimal_gamma
from hybrid_opt.design.kpa import switch_kh
from hybrid_opt.design.measured_reset import homogeneous_gain, reset_kernels
from hybrid_opt.design.moore_penrose import moore_penrose_gain
from hybrid_opt.digital.lifted import lifted_map

FLEX = dict(delta=0.025, k_e=[0.0], periods=5)


@pytest.fixture(scope="module")
def flex_continuous():
    """The continuous gamma designs at n = 0.6 and 0.2 (computed once)."""
    return {n: optimal_gamma("flexible-1dof-pd", n=[n], executor="serial", **FLEX)
            for n in (0.6, 0.2)}


def _gamma(cont, ts, d=0.0, n=0.6):
    return digital_optimal_gamma("flexible-1dof-pd", sample_time=ts, delay=d, n=[n],
                                 continuous=cont[n], **FLEX)


def test_gamma_tends_to_the_continuous_optimum(flex_continuous):
    errs = []
    for ts in (1e-4, 1e-5):
        r = _gamma(flex_continuous, ts)
        assert r.feasible[0] and r.n[0] == 0.6
        errs.append(abs(r.gamma_digital[0] - r.gamma_continuous[0]))
        # both designs on the same Phi: the digital one tracks at least as well, and its
        # objective J is never above that of the continuous point (issue 21)
        assert r.tracking_digital[0] <= r.tracking_continuous_design[0] * (1 + 1e-9)
        assert r.family[0] in ("digital", "continuous")
        if r.rho_continuous_design[0] <= 0.99:
            assert r.objective_digital[0] <= r.objective_continuous_design[0] * (1 + 1e-12)
    assert errs[1] < 2e-3 and errs[1] < 0.3 * errs[0]


def test_gamma_perturbed_penalty_coordinates_change_the_answer(monkeypatch, flex_continuous):
    """The gain penalty on the digital gain itself (not on X_i(t_k)) moves gamma away from
    the continuous optimum even at T_s = 10 us: the coordinates matter."""
    good = _gamma(flex_continuous, 1e-5)
    monkeypatch.setattr(dg, "penalty_coordinates", lambda st: np.eye(st["L"].shape[0]))
    bad = _gamma(flex_continuous, 1e-5)
    assert abs(bad.gamma_digital[0] - good.gamma_continuous[0]) > \
        20 * abs(good.gamma_digital[0] - good.gamma_continuous[0])


def test_gamma_with_delay_beats_the_continuous_gamma_on_phi(flex_continuous):
    """One sample of delay at 5 kHz: the continuous gamma(n) applied to Phi diverges, the
    digital one is stable; rho recomputed by lifted_map with the digital gain."""
    r = _gamma(flex_continuous, 2e-4, 2e-4, n=0.2)
    assert r.rho_digital[0] < 1.0 < r.rho_continuous_design[0]
    g = r.gamma_digital[0]
    # the digital combined gain: gamma K_1 + (1 - gamma) K_2 of the Phi Moore-Penrose gains
    from hybrid_opt.design.digital.moore_penrose import digital_moore_penrose_gain

    k1, k2 = (digital_moore_penrose_gain("flexible-1dof-pd", delta=0.025, n=0.2, k_e=0.0,
                                         sample_time=2e-4, delay=2e-4, desired=d).K_h
              for d in ("passive", "rigid"))
    K = g * k1 + (1 - g) * k2
    rho = lifted_map("flexible-1dof-pd", delta=0.025, n=0.2, k_e=0.0, sample_time=2e-4,
                     delay=2e-4, k_h=np.ravel(K)).spectral_radius
    assert rho == pytest.approx(r.rho_digital[0], rel=1e-7)


RIGID = dict(delta=0.02, n=0.5, preset="3.26", ke_cap=1e5, points=4)


@pytest.fixture(scope="module")
def rigid_continuous():
    """A continuous gain standing in for the robust design (the Moore-Penrose gain at
    k_e = 0 on X_i(t_k)): the digital machinery without the continuous NLP's cost."""
    K = moore_penrose_gain("rigid-1dof-pd", delta=0.02, n=0.5, k_e=0.0, preset="3.26").K_h
    return SimpleNamespace(n=0.5, delta=0.02, K_h=[float(v) for v in np.ravel(K)],
                           k_max=float("nan"))


@pytest.mark.parametrize("d", [1])
def test_robust_range_on_phi(rigid_continuous, d):
    r = digital_robust_range("rigid-1dof-pd", sample_time=1e-3, delay=d * 1e-3,
                             continuous=rigid_continuous, **RIGID)
    assert r.k_max_digital >= r.k_max_continuous_design
    assert r.rho_digital < 1.0
    # independent path: lifted_map at the digital gain, inside and beyond the range
    def rho(k):
        return lifted_map("rigid-1dof-pd", delta=0.02, n=0.5, k_e=k, sample_time=1e-3,
                          delay=d * 1e-3, preset="3.26", k_h=np.array(r.K_h)).spectral_radius
    assert rho(0.999 * r.k_max_digital) < 1.0
    if r.k_max_digital < RIGID["ke_cap"]:
        assert rho(1.01 * r.k_max_digital) >= 1.0

    # like with like: the continuous gain in its switch form on the continuous loop,
    # independently: A_i from the SymPy model, A_dis and B_dis from moore_penrose_gain
    import scipy.linalg

    from symbolic.numeric import numeric_model

    Kc = np.asarray(r.K_continuous, dtype=float)

    def rho_switch(k):
        A_i = numeric_model("rigid-1dof-pd", preset="3.26", overrides={"k_e": k})[2]["A_i"]
        mp = moore_penrose_gain("rigid-1dof-pd", delta=0.02, n=0.5, k_e=k, preset="3.26")
        K_eq = Kc @ scipy.linalg.expm(A_i * 0.5 * 0.02)  # on X_i(t_k): (3.94) undone at k
        return max(abs(np.linalg.eigvals(mp.A_dis + np.outer(mp.B_dis, K_eq))))

    ks = r.k_max_continuous_switch_loop
    assert 0 < ks <= RIGID["ke_cap"] and rho_switch(0.999 * ks) < 1.0
    if ks < RIGID["ke_cap"]:
        assert rho_switch(1.01 * ks) >= 1.0
    # at k_nominal = 0 the two forms are one feedback
    K0 = np.asarray(rigid_continuous.K_h, dtype=float)
    mp0 = moore_penrose_gain("rigid-1dof-pd", delta=0.02, n=0.5, k_e=0.0, preset="3.26")
    assert rho_switch(0.0) == pytest.approx(
        max(abs(np.linalg.eigvals(mp0.A_dis + np.outer(mp0.B_dis, K0)))), rel=1e-9)


def test_robust_rejects_a_continuous_design_at_another_n(rigid_continuous):
    from hybrid_opt.design import DesignError

    with pytest.raises(DesignError, match="continuous"):
        digital_robust_range("rigid-1dof-pd", sample_time=1e-3, continuous=rigid_continuous,
                             **{**RIGID, "n": 0.3})


@pytest.fixture(scope="module")
def kpa_continuous():
    """The continuous K_pa design's reset (passive K_h at n = 1, the thesis's K_pa = -0.001
    standing in for its simulated optimum) without the simulation search."""
    kern = reset_kernels("flexible-1dof-measured", delta=0.025, n=1.0, desired="passive",
                         preset="6.5")
    Ks = switch_kh(kern, homogeneous_gain(kern))
    return SimpleNamespace(n=1.0, environments={"soft": 500.0, "hard": 5.0e4},
                           bounds=(-0.02, 0.02), K_switch=[float(v) for v in np.ravel(Ks)],
                           k_pa=-0.001, params=dict(kern.params), desired="passive",
                           objective=float("nan"), rho_linear={})


def test_kpa_on_phi_is_at_least_as_stable(kpa_continuous):
    r = digital_kpa(sample_time=1e-3, continuous=kpa_continuous, duration=0.2,
                    scan_points=5)
    d, c = r.digital, r.continuous_applied
    assert d["spectral_radius"] <= c["spectral_radius"] + 1e-12
    # independent path: lifted_map per environment at the digital K_pa
    for name, k in r.environments.items():
        rho = lifted_map("flexible-1dof-measured", delta=0.025, n=1.0, k_e=k,
                         sample_time=1e-3, preset="6.5", k_h=np.array(r.K_switch),
                         k_pa=d["k_pa"]).spectral_radius
        assert rho == pytest.approx(d["rho_env"][name], rel=1e-9)
    # at 1 kHz without delay the digital K_pa stabilises the bilateral hard contact
    assert d["spectral_radius"] < 1.0 < c["spectral_radius"]
    # a perturbed K_pa is less stable (the optimum is a minimum of the worst rho)
    from hybrid_opt.design.digital.kpa import phi_rho_kpa

    for dk in (-2e-4, 2e-4):
        w = phi_rho_kpa(d["k_pa"] + dk, K_switch=r.K_switch, environments=r.environments,
                        delta=0.025, n=1.0, sample_time=1e-3, delay=0, preset="6.5")
        assert max(w.values()) > d["spectral_radius"]


def test_tracking_error_output_rows_default():
    import casadi as ca

    from hybrid_opt.design.nlp import tracking_error

    rng = np.random.default_rng(1)
    A = 0.3 * rng.normal(size=(4, 4))
    Ad = 0.5 * np.eye(2)
    x0 = rng.normal(size=(4, 2))
    a = float(tracking_error(ca.DM(A), Ad, x0, 6))
    assert float(tracking_error(ca.DM(A), Ad, x0, 6, np.eye(2, 4))) == pytest.approx(a,
                                                                                   rel=1e-12)
    P = np.eye(4)[2:]  # other rows: another answer
    assert float(tracking_error(ca.DM(A), Ad, x0, 6, P)) != pytest.approx(a, rel=1e-3)


@pytest.mark.parametrize("argv, msg", [
    (["rigid-1dof-pd", "--method", "eigen-match", "--sample-time", "0.001"],
     "are for --method moore-penrose, gamma, kpa, robust and schedule"),
    (["rigid-1dof-pd", "--method", "robust", "--sample-time", "0.001", "--kpa-range", "0:1"],
     "--kpa-range is not used by --method robust"),
    (["rigid-1dof-pd", "--method", "robust", "--sample-time", "0.001", "--n", "0.2,0.5"],
     "one --n value"),
    (["rigid-1dof-pd", "--method", "gamma", "--delay", "0.001"], "--delay needs --sample-time"),
])
def test_cli_bad_input(capsys, argv, msg):
    assert main(["design", *argv]) == 2
    err = capsys.readouterr().err
    assert msg in err and len(err.strip().splitlines()) == 1


def test_cli_moore_penrose_plot_and_json(tmp_path, capsys):
    png, js = tmp_path / "mp.png", tmp_path / "mp.json"
    assert main(["design", "rigid-1dof-pd", "--method", "moore-penrose", "--preset", "3.26",
          "--delta", "0.02", "--n", "0.5", "--ke", "1000", "--sample-time", "0.001",
          "--delay", "0.001", "--plot", str(png), "--json", str(js)]) == 0
    assert png.stat().st_size > 1000
    r = json.loads(js.read_text())
    assert r["analysis"] == "sampled" and r["rho_digital"] <= r["rho_continuous_design"]


def test_report_design_rows_fast():
    """The report's design facts (--fast: Moore-Penrose at 1 kHz, 0/1/2 ms) are the design's
    own numbers, structured per delay."""
    from hybrid_opt.design.digital.moore_penrose import digital_moore_penrose_gain
    from hybrid_opt.report.digital_designs import DELAYS, MP_CASE, design_subsection

    sec = design_subsection(True)
    assert sec["status"] == "ok" and len(sec["points"]) == len(DELAYS) == len(sec["rows"])
    p = sec["points"][2]
    assert p["design"] == "moore-penrose" and p["delay"] == 0.002
    c = MP_CASE
    r = digital_moore_penrose_gain(c["model"], delta=c["delta"], n=c["n"], k_e=c["k_e"],
                                   sample_time=1e-3, delay=0.002, preset=c["preset"])
    assert p["digital"]["spectral_radius"] == r.rho_digital
    assert p["continuous_applied"]["tracking"] == r.tracking_continuous_design
    assert p["digital"]["spectral_radius"] <= p["continuous_applied"]["spectral_radius"]
