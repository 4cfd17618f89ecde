"""The switch-time gain (3.94): the simulator's ``k_h`` multiplies ``X_i`` at the switch
``t_k + (1 - n) delta``, so a ``K_h`` of (3.59), (5.96) on ``X_i(t_k)`` is passed as
``K_switch = K_h expm(-A_i (1 - n) delta)``; then the simulated state at ``t = k delta`` is
``(A_dis + B_dis K_h)^k X_0``, and with ``K_h`` itself it is not."""

import numpy as np
import pytest

from hybrid_opt.design import moore_penrose_gain, switch_gain
from hybrid_opt.simulate import simulate

DELTA, K_E, DT = 0.05, 100.0, 5e-5

CASES = [
    ("rigid-1dof-pd", "3.26", ("x", "xdot")),
    ("flexible-1dof-pd", "5.58", ("x", "xdot", "y", "ydot")),
]


def _states(model, preset, names, n, k_h):
    # the derived matrices use F_ext = -k_e (x - x_0): the spring rests at x_0 = 1 here
    r = simulate(model, controller="hybrid", n=n, delta=DELTA, k_e=K_E, duration=4 * DELTA,
                 dt=DT, preset=preset, sample_time=0, env_rest=1.0, x0=1.0, x_init=0.0,
                 substeps=1, k_h=tuple(np.ravel(k_h)), metrics=False)
    X = np.array([r.states[k] for k in names])
    X[0] -= 1.0
    if len(names) == 4:
        X[2] -= 1.0  # e_theta = y - x_0
    return X


def _errors(X, A_closed):
    period = round(DELTA / DT)
    out = []
    for k in range(1, 5):
        ref = np.linalg.matrix_power(A_closed, k) @ X[:, 0]
        out.append(np.linalg.norm(X[:, k * period] - ref) / np.linalg.norm(ref))
    return np.array(out)


@pytest.mark.parametrize("model, preset, names", CASES)
def test_switch_gain_lands_on_the_closed_loop_powers(model, preset, names):
    g = moore_penrose_gain(model, delta=DELTA, n=0.5, k_e=K_E, preset=preset)
    K_sw = switch_gain(model, g.K_h, delta=DELTA, n=0.5, k_e=K_E, preset=preset)
    np.testing.assert_allclose(K_sw, g.K_switch, rtol=1e-13, atol=0)
    assert not np.allclose(K_sw, g.K_h, rtol=1e-3)
    good = _errors(_states(model, preset, names, 0.5, K_sw), g.A_closed)
    assert good.max() <= 1e-8, good
    # the unconverted gain is the wrong feedback at n < 1: far from (A_dis + B_dis K_h)^k
    bad = _errors(_states(model, preset, names, 0.5, g.K_h), g.A_closed)
    assert bad.max() > 1e-3, bad


@pytest.mark.parametrize("model, preset, names", CASES)
def test_switch_gain_is_k_h_at_n_1(model, preset, names):
    g = moore_penrose_gain(model, delta=DELTA, n=1.0, k_e=K_E, preset=preset)
    assert np.array_equal(g.K_switch, g.K_h)
    assert np.array_equal(switch_gain(model, g.K_h, delta=DELTA, n=1.0, k_e=K_E,
                                      preset=preset), g.K_h)


def test_switch_gain_uses_a_i_at_k_e():
    g = moore_penrose_gain("rigid-1dof-pd", delta=DELTA, n=0.3, k_e=K_E, preset="3.26")
    other = switch_gain("rigid-1dof-pd", g.K_h, delta=DELTA, n=0.3, k_e=0.0, preset="3.26")
    assert not np.allclose(other, g.K_switch, rtol=1e-6)
