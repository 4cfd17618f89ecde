"""The arms' Moore-Penrose K_h designed on Phi (hybrid_opt.design.digital.arm_gain): at N = 1
the flexible arm's gain is flexible-1dof-pd's digital gain; at N = 2 Phi(K) of the affine
formula is lifted_map's full loop with that reset gain, the gain minimises the one-period
error of lifted_map's Phi (perturbed gains do worse), and the rigid gain tends to the
continuous gain at the switch (3.94) as T_s -> 0; the CLI prints the library's gain."""

from dataclasses import replace

import numpy as np
import pytest

from hybrid_opt.cli import main
from hybrid_opt.design import DesignError
from hybrid_opt.design.digital.arm_gain import (
    arm_closed_rho,
    arm_digital_gain,
    arm_gain_structure,
)
from hybrid_opt.design.digital.moore_penrose import digital_moore_penrose_gain
from hybrid_opt.digital import arms
from hybrid_opt.digital.arm_laws import reset_input
from hybrid_opt.digital.lifted import lifted_map, sampled_loop, schedule

TS, DELTA = 1e-3, 0.05
FLEX = {"K_p": 2e3, "K_T": 10.0, "K_S": 1.0, "K_d": 30.0}


@pytest.mark.slow
@pytest.mark.parametrize("d, desired", [(0, "passive"), (2, "combined"), (1, "rigid")])
def test_n1_flexible_equals_the_1dof_digital_gain(d, desired):
    kw = dict(delta=DELTA, n=0.4, k_e=1e3, sample_time=TS, delay=d * TS, desired=desired)
    one = digital_moore_penrose_gain("flexible-1dof-pd", **kw, **FLEX)
    arm = arm_digital_gain("flexible-ndof-linear", dof=1, **kw, **FLEX)
    assert np.ravel(arm.K_h) == pytest.approx(np.ravel(one.K_h), rel=1e-8)
    assert np.ravel(arm.K_continuous) == pytest.approx(np.ravel(one.K_continuous), rel=1e-8)
    for f in ("rho_digital", "rho_continuous_design", "rho_open", "tracking_digital",
              "tracking_continuous_design", "rho_continuous_closed"):
        assert getattr(arm, f) == pytest.approx(getattr(one, f), rel=1e-8), f


def _spd(rng, N, scale):
    a = rng.standard_normal((N, N))
    return scale * (a @ a.T / N + np.eye(N))


@pytest.mark.slow
def test_n2_flexible_gain_on_lifted_map_and_minimal():
    rng = np.random.default_rng(11)
    over = FLEX | {"M": _spd(rng, 2, 2.0)}
    E = _spd(rng, 2, 1.0)
    kw = dict(delta=DELTA, n=0.4, k_e=1e3, sample_time=TS, delay=TS)
    r = arm_digital_gain("flexible-ndof-linear", dof=2, ke_shape=E, desired="rigid", **kw,
                         **over)
    assert r.K_h.shape == (2, 8)

    def full(K):  # the full loop with the reset gain K (not the affine formula)
        return lifted_map("flexible-ndof-linear", dof=2, ke_shape=E, k_h=K, **kw, **over)

    assert full(r.K_h).spectral_radius == pytest.approx(r.rho_digital, rel=1e-8)
    assert full(r.K_continuous).spectral_radius == pytest.approx(r.rho_continuous_design,
                                                                 rel=1e-8)
    lp = sampled_loop("flexible-ndof-linear", dof=2, ke_shape=E, **over)
    sch = schedule(DELTA, 0.4, TS, TS)
    st = arm_gain_structure(lp, 1e3, sch)
    from hybrid_opt.design.digital.arm_gain import _targets  # the design's own target
    from hybrid_opt.models.ndof.resolve import matrix_model

    mats = matrix_model("flexible-ndof-linear", dof=2, k_e=1e3 * E,
                        overrides={k: v for k, v in lp.values.items() if k != "k_e"}).matrices
    W, Y = _targets("flexible-ndof-linear", mats, DELTA, "rigid", 8)
    act = st["active"]

    def err(K):
        phi = full(K).phi
        return np.linalg.norm((W @ st["Tx"] @ phi - Y @ st["Tx"])[:, act])

    best = err(r.K_h)
    assert best / np.linalg.norm((Y @ st["Tx"])[:, act]) == pytest.approx(r.tracking_digital,
                                                                          rel=1e-6)
    for _ in range(4):
        dK = rng.standard_normal(r.K_h.shape) * 1e-3 * np.abs(r.K_h).max()
        assert err(r.K_h + dK) > best


def test_n2_rigid_gain_full_loop_and_the_fast_sampling_limit():
    over = {"K_p": 3e4, "M": np.array([[1.5, 0.3], [0.3, 0.8]])}
    kw = dict(delta=DELTA, n=0.5, k_e=1e3)
    gaps = []
    for ts in (1e-3, 1e-4):
        r = arm_digital_gain("rigid-ndof-linear", dof=2, sample_time=ts, **kw, **over)
        gaps.append(np.abs(r.K_h - r.K_continuous).max() / np.abs(r.K_continuous).max())
    assert gaps[1] < 0.2 * gaps[0] and gaps[1] < 5e-3
    # Phi(K) of the affine formula against the full-state loop with the reset w = (R_0 +
    # B_w K T_z) z_m: K on the plant columns (its reference columns are small and set to 0
    # on both paths; the full-state reset reads the measurement only)
    r = arm_digital_gain("rigid-ndof-linear", dof=2, sample_time=TS, delay=TS, **kw, **over)
    assert np.abs(r.K_h[:, 4:]).max() < 1e-5 * np.abs(r.K_h).max()
    K = r.K_h.copy()
    K[:, 4:] = 0.0
    lp = sampled_loop("rigid-ndof-linear", dof=2, **over)
    sch = schedule(DELTA, 0.5, TS, TS)
    want = arm_closed_rho(arm_gain_structure(lp, 1e3, sch), K)
    assert want == pytest.approx(r.rho_digital, rel=1e-4)
    ri = reset_input("rigid-ndof-linear", 2, lp.values, lp.pieces.E)
    pc = replace(lp.pieces, R_0=ri.R_0 + ri.B_w @ K @ ri.T_z, R_1=ri.R_1)
    loop = arms.ArmLoop(lp.model, pc, lp.values)
    phi = arms.arm_period_map(*arms.arm_step_matrices(loop, 1e3, TS, 1), sch)
    act = arms.arm_active(loop, 1)
    rho = np.abs(np.linalg.eigvals(phi[np.ix_(act, act)])).max()
    assert rho == pytest.approx(want, rel=1e-9)


def test_cli_prints_the_library_gain_and_bad_input(capsys):
    import json

    code = main(["design", "rigid-ndof-linear", "--method", "moore-penrose", "--dof", "2",
                 "--set", "K_p=3e4", "--n", "0.5", "--ke", "1000", "--sample-time", "0.001",
                 "--delay", "0.001", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    doc = json.loads(out)
    r = arm_digital_gain("rigid-ndof-linear", dof=2, K_p=3e4, delta=DELTA, n=0.5, k_e=1e3,
                         sample_time=TS, delay=TS)
    assert np.array(doc["K_h"]) == pytest.approx(r.K_h, rel=1e-12)
    assert doc["rho_digital"] == r.rho_digital and doc["analysis"] == "sampled"
    for argv, msg in (
            (["design", "flexible-ndof-nonlinear", "--method", "moore-penrose",
              "--sample-time", "0.001"], "rigid-ndof-linear, flexible-ndof-linear"),
            (["design", "rigid-ndof-linear", "--method", "moore-penrose", "--sample-time",
              "0.001", "--desired", "passive"], "impedance"),
            (["design", "rigid-ndof-linear", "--method", "moore-penrose", "--sample-time",
              "0.001", "--n", "0.001"], "admittance sample"),
            (["design", "rigid-ndof-linear", "--method", "moore-penrose", "--delay",
              "0.001"], "--delay needs --sample-time")):
        code = main(argv)
        _, err = capsys.readouterr()
        assert code == 2 and err.count("\n") == 1 and msg in err, err
    with pytest.raises(DesignError, match="not rigid-ndof-nonlinear"):
        arm_digital_gain("rigid-ndof-nonlinear", delta=DELTA, n=0.5, k_e=1.0,
                         sample_time=TS)
