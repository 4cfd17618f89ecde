"""The sampled simulator and the lifted map are one definition: with noise, friction and
saturation off a sampled run lands on Phi^k X_0 (affine) at every period boundary."""

import numpy as np
import pytest

from hybrid_opt.digital.lifted import sampled_loop, schedule, step_matrices
from hybrid_opt.simulate import simulate

TS = 1e-3
DELTA = 0.05

CASES = [  # model, preset, k_e, sample time, period, periods
    ("rigid-1dof", "3.26", 1e3, TS, DELTA, 4),
    ("rigid-1dof", "2.34", 100.0, TS, DELTA, 2),      # diverges with delay: short
    ("rigid-1dof-pd", "3.26", 1e3, TS, DELTA, 4),
    ("rigid-1dof-measured", "2.34", 100.0, TS, DELTA, 2),
    # 5.58 needs 10 kHz, and diverges with 0.2 ms delay (rho ~ 1e13 over 50 ms): 5 ms periods
    ("flexible-1dof", "5.58", 100.0, 1e-4, 0.005, 3),
    ("flexible-1dof-pd", "5.58", 100.0, 1e-4, 0.005, 3),
    ("flexible-1dof-measured", "5.58", 1e3, 1e-4, 0.005, 3),
]


def _homogeneous(A, c):
    N = A.shape[0]
    M = np.eye(N + 1)
    M[:N, :N] = A
    M[:N, N] = c
    return M


def _period(model, preset, k_e, ts, d, n, delta=DELTA):
    lp = sampled_loop(model, preset)
    sch = schedule(delta, n, ts, d * ts)
    (Ai, R, Aa), (ci, cr, ca), _ = step_matrices(lp, k_e, ts, d, affine=True)
    Mi, Mr, Ma = _homogeneous(Ai, ci), _homogeneous(R, cr), _homogeneous(Aa, ca)
    M = np.linalg.matrix_power(Mi, sch.impedance)
    if sch.admittance:
        M = np.linalg.matrix_power(Ma, sch.admittance - 1) @ Mr @ M
    return lp, sch, M


def _x0(lp, d, x_init, f_init):
    laws = lp.laws
    z0 = np.zeros(laws.nz)
    z0[:laws.nz // 2] = x_init
    meas = np.concatenate([z0, [f_init]])
    return np.concatenate([z0, [x_init, 0.0], [0.0, f_init], np.tile(meas, d), [1.0]])


def _check(res, lp, sch, M, X0, periods, rtol):
    names = list(lp.laws.coord_names) + list(lp.laws.ref_names)
    sim = np.array([res.states[k] for k in names])
    steps_per_sample = round(sch.sample_time / (res.t[1] - res.t[0]))
    X = X0
    scale = 0.0
    worst = 0.0
    periods = min(periods, (sim.shape[1] - 1) // (sch.samples * steps_per_sample))
    assert periods >= 1  # a diverging run is truncated: compare the periods it has
    for j in range(1, periods + 1):
        X = M @ X
        got = sim[:, j * sch.samples * steps_per_sample]
        scale = max(scale, np.abs(X[:len(names)]).max())
        worst = max(worst, np.abs(got - X[:len(names)]).max())
    assert worst <= rtol * scale, (worst, scale)


@pytest.mark.parametrize("d", [0, 1, 2])
@pytest.mark.parametrize("model, preset, k_e, ts, delta, periods", CASES)
def test_sampled_run_lands_on_the_lifted_map(model, preset, k_e, ts, delta, periods, d):
    lp, sch, M = _period(model, preset, k_e, ts, d, 0.5, delta)
    x_init = 0.2
    X0 = _x0(lp, d, x_init, -k_e * x_init)
    res = simulate(model, controller="hybrid", n=0.5, delta=delta, k_e=k_e, preset=preset,
                   duration=periods * delta, dt=ts, sample_time=ts, delay=d * ts,
                   x_init=x_init, metrics=False, on_diverge="truncate")
    _check(res, lp, sch, M, X0, periods, 1e-10)


def test_output_steps_finer_than_the_sample_land_on_it_too():
    lp, sch, M = _period("rigid-1dof", "3.26", 1e3, TS, 2, 0.3)
    X0 = _x0(lp, 2, 0.2, -1e3 * 0.2)
    res = simulate("rigid-1dof", controller="hybrid", n=0.3, delta=DELTA, k_e=1e3,
                   preset="3.26", duration=3 * DELTA, dt=TS / 4, sample_time=TS,
                   delay=2 * TS, x_init=0.2, metrics=False)
    _check(res, lp, sch, M, X0, 3, 1e-10)


@pytest.mark.parametrize("d", [0, 1])
def test_lwr_joint_follows_its_linearisation_near_the_equilibrium(d):
    lp, sch, M = _period("lwr-joint", "6.5", None, TS, d, 0.5)
    zs = lp.z_lin
    eps = 1e-4
    X_lin = np.concatenate([zs, [zs[0], 0.0], [lp.u_lin, 0.0],
                            np.tile(np.concatenate([zs, [0.0]]), d), [0.0]])
    res = simulate("lwr-joint", controller="hybrid", n=0.5, delta=DELTA, preset="6.5",
                   duration=3 * DELTA, dt=TS, sample_time=TS, delay=d * TS,
                   environment="free", x0=zs[0], x_init=zs[0] + eps, metrics=False)
    z0 = np.array([res.states[k][0] for k in lp.laws.coord_names])
    X0 = np.concatenate([z0, [z0[0], 0.0], [0.0, 0.0],
                         np.tile(np.concatenate([z0, [0.0]]), d), [1.0]])
    names = list(lp.laws.coord_names) + list(lp.laws.ref_names)
    dev = X0.copy()
    dev[:-1] -= X_lin[:-1]
    A = M[:-1, :-1]
    for j in range(1, 4):
        dev[:-1] = A @ dev[:-1]
        got = np.array([res.states[k][j * sch.samples] for k in names]) - X_lin[:len(names)]
        # nonlinear (and Runge-Kutta) error: O(eps^2) against deviations O(eps)
        assert np.abs(got - dev[:len(names)]).max() <= 2e-2 * np.abs(dev[:len(names)]).max()
