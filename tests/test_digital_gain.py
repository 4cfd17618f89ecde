"""The Moore-Penrose K_h designed on the digital loop's Phi (issue 11 item 4), checked by
independent paths: the sampled simulator with that gain lands on Phi(K), Phi(K) built by
lifted_map is minimal in the one-period error (perturbed gains are worse), and the gain
tends to the continuous gain at the switch (3.94) as T_s -> 0."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_opt.design import DesignError
from hybrid_opt.design.digital.moore_penrose import (
    digital_moore_penrose_gain,
    lifted_gain_structure,
)
from hybrid_opt.digital.lifted import lifted_map, sampled_loop, schedule, step_matrices
from hybrid_opt.simulate import simulate

MODEL, PRESET, DELTA, KE, N = "rigid-1dof-pd", "3.26", 0.05, 100.0, 0.5
TS = 1e-3


def _error(K, d, st) -> float:
    """One-period error of Phi(K) from lifted_map (not the affine formula)."""
    phi = lifted_map(MODEL, delta=DELTA, n=N, k_e=KE, sample_time=TS, delay=d * TS,
                     preset=PRESET, k_h=np.ravel(K)).phi
    from hybrid_opt.design.context import context, point_matrices

    m = point_matrices(context(MODEL, PRESET, {}), "rigid", delta=DELTA, n=st["schedule"].n,
                       k_e=KE)
    nz = st["T"].shape[1]
    TEz = st["T"] @ np.eye(phi.shape[0])[:nz]
    act = st["active"]
    return float(np.linalg.norm((m["W"] @ TEz @ phi - m["W"] @ m["A_d"] @ TEz)[:, act]))


@pytest.mark.parametrize("d", [0, 2])
def test_gain_minimises_the_period_error(d):
    r = digital_moore_penrose_gain(MODEL, delta=DELTA, n=N, k_e=KE, sample_time=TS,
                                   delay=d * TS, preset=PRESET)
    st = lifted_gain_structure(MODEL, delta=DELTA, n=N, k_e=KE, sample_time=TS, delay=d * TS,
                               preset=PRESET)
    # the affine structure Phi(K) = Phi_0 + g K L agrees with lifted_map at the gain
    phi = lifted_map(MODEL, delta=DELTA, n=N, k_e=KE, sample_time=TS, delay=d * TS,
                     preset=PRESET, k_h=np.ravel(r.K_h)).phi
    assert np.allclose(phi, st["phi0"] + np.outer(st["g"], np.ravel(r.K_h) @ st["L"]),
                       rtol=1e-9, atol=1e-9 * np.abs(phi).max())
    e0 = _error(r.K_h, d, st)
    rng = np.random.default_rng(0)
    for _ in range(4):
        dk = rng.normal(size=r.K_h.shape) * 0.05 * np.abs(r.K_h).max()
        assert _error(r.K_h + dk, d, st) > e0
    # the continuous design applied to the digital loop tracks worse
    assert r.tracking_digital < r.tracking_continuous_design
    assert _error(r.K_continuous, d, st) > e0


def test_sampled_simulation_with_the_gain_lands_on_phi():
    d = 1
    r = digital_moore_penrose_gain(MODEL, delta=DELTA, n=N, k_e=KE, sample_time=TS,
                                   delay=d * TS, preset=PRESET)
    K = np.ravel(r.K_h)
    lp = sampled_loop(MODEL, PRESET, k_h=K)
    sch = schedule(DELTA, N, TS, d * TS)
    (Ai, R, Aa), (ci, cr, ca), _ = step_matrices(lp, KE, TS, d, affine=True)

    def hom(A, c):
        M = np.eye(A.shape[0] + 1)
        M[:-1, :-1], M[:-1, -1] = A, c
        return M

    M = (np.linalg.matrix_power(hom(Aa, ca), sch.admittance - 1) @ hom(R, cr)
         @ np.linalg.matrix_power(hom(Ai, ci), sch.impedance))
    x_init = 0.2
    laws = lp.laws
    z0 = np.zeros(laws.nz)
    z0[:laws.nz // 2] = x_init
    f0 = -KE * x_init
    X0 = np.concatenate([z0, [x_init, 0.0], [0.0, f0], np.tile(np.concatenate([z0, [f0]]), d),
                         [1.0]])
    periods = 3
    res = simulate(MODEL, controller="hybrid", n=N, delta=DELTA, k_e=KE, preset=PRESET,
                   duration=periods * DELTA, dt=TS, sample_time=TS, delay=d * TS,
                   x_init=x_init, metrics=False, k_h=K)
    names = list(laws.coord_names) + list(laws.ref_names)
    sim = np.array([res.states[k] for k in names])
    X = X0
    for j in range(1, periods + 1):
        X = M @ X
        got = sim[:, j * sch.samples]
        assert np.abs(got - X[:len(names)]).max() <= 1e-9 * np.abs(X[:len(names)]).max()
    # and the gain matters: the run without it differs
    res0 = simulate(MODEL, controller="hybrid", n=N, delta=DELTA, k_e=KE, preset=PRESET,
                    duration=DELTA, dt=TS, sample_time=TS, delay=d * TS, x_init=x_init,
                    metrics=False)
    assert abs(res0.states[names[0]][sch.samples] - (M @ X0)[0]) > 1e-6


def test_tends_to_the_continuous_switch_gain():
    diffs = []
    for ts in (1e-3, 1e-4):
        r = digital_moore_penrose_gain(MODEL, delta=DELTA, n=N, k_e=KE, sample_time=ts,
                                       preset=PRESET)
        diffs.append(np.abs(r.K_h - r.K_continuous).max() / np.abs(r.K_continuous).max())
    assert diffs[1] < diffs[0] / 5 and diffs[1] < 0.02


def test_bad_input():
    with pytest.raises(DesignError, match="admittance sample"):
        digital_moore_penrose_gain(MODEL, delta=DELTA, n=0.0, k_e=KE, sample_time=TS,
                                   preset=PRESET)
    with pytest.raises(DesignError, match="free reset input"):
        lifted_gain_structure("rigid-1dof", delta=DELTA, n=N, k_e=KE, sample_time=TS,
                              preset="2.34")


def test_cli_design_sampled(capsys):
    import json

    from hybrid_opt.cli import main

    code = main(["design", MODEL, "--method", "moore-penrose", "--preset", PRESET, "--n", "0.5",
                 "--ke", "100", "--sample-time", "0.001", "--delay", "0.002", "--json"])
    out = capsys.readouterr()
    assert code in (0, None), out.err
    doc = json.loads(out.out)
    r = digital_moore_penrose_gain(MODEL, delta=DELTA, n=N, k_e=KE, sample_time=TS,
                                   delay=0.002, preset=PRESET)
    assert doc["analysis"] == "sampled" and doc["delay"] == pytest.approx(0.002)
    assert doc["K_h"] == pytest.approx(list(np.ravel(r.K_h)), rel=1e-12)
    assert doc["rho_digital"] == pytest.approx(r.rho_digital, rel=1e-12)
    for argv, msg in ((["--delay", "0.002"], "--delay needs --sample-time"),
                      (["--sample-time", "0.001", "--delay", "0.0015"], "whole number"),
                      (["--sample-time", "-1"], "--sample-time must be > 0")):
        code = main(["design", MODEL, "--method", "moore-penrose", "--preset", PRESET, *argv])
        err = capsys.readouterr().err
        assert code == 2 and msg in err and len(err.strip().splitlines()) == 1, err
    code = main(["design", MODEL, "--method", "eigen-match", "--sample-time", "0.001"])
    assert code == 2 and "gamma, kpa, robust and schedule" in capsys.readouterr().err
