"""A model that is not in the thesis, declared the same way: rigid 1-DOF, PID inner loop.

The admittance's position loop gets an integral term, F_a = K_p (x_d - x) - K_d xdot
+ K_i z with zdot = x_d - x; the integrator is cleared at each impedance -> admittance
switch, and x_d, xdot_d keep F and dF/dt continuous as in chapter 2.
"""

import numpy as np
import sympy as sp

from symbolic.engine import derive
from symbolic.model import Coord, Law, ModelSpec, Param, Reset
from symbolic.models import rigid as R


def pid_spec() -> ModelSpec:
    K_i = sp.Symbol("K_i", positive=True)
    z, e_z = sp.symbols("z e_z", real=True)
    params = R.rigid_params() + [Param("K_i", K_i, "N/(m s)", "positive", "integral gain", 1e5)]
    return ModelSpec(
        id="rigid-1dof-pid",
        section="(not in the thesis)",
        title="rigid 1-DOF, PID admittance loop",
        params=params,
        coords=[Coord(R.x, R.xdot, R.xddot)],
        eom=[R.m * R.xddot - (R.F + R.F_ext)],
        control=[R.F],
        impedance=Law("impedance", [R.F_IMPEDANCE]),
        admittance=Law("admittance", [R.K_p * (R.x_d - R.x) - R.K_d * R.xdot + K_i * z]),
        reference=R.REFERENCE,
        states_i=R.X_I,
        states_a=R.X_A + [(e_z, z)],
        reset=Reset(("force", "force_rate"), zero=(e_z,)),
        environment=-R.k_e * (R.x - R.x0),
        f_ext=[R.F_ext],
        integrators={z: R.x_d - R.x},
        estimates={R.m: R.m_hat},
    )


VALUES = {"m": 1.3, "m_hat": 1.3, "M_theta": 0.7, "D_theta": 9.0, "K_theta": 100.0,
          "K_p": 1e4, "K_d": 150.0, "k_e": 500.0, "K_i": 2e4}


def _numeric(derived):
    subs = {p.symbol: VALUES[p.name] for p in derived.spec.params}
    return {k: np.array(v.xreplace(subs).evalf(), dtype=float) for k, v in derived.matrices.items()}


def test_pid_closed_loop_matches_raw_laws():
    d = _numeric(derive(pid_spec()))
    v = VALUES
    rng = np.random.default_rng(0)
    for _ in range(5):
        e, ed, e_d, ed_d, z = rng.normal(size=5)
        f_ext = -v["k_e"] * e
        force = v["K_p"] * (e_d - e) - v["K_d"] * ed + v["K_i"] * z
        xdd = (force + f_ext) / v["m"]
        xdd_d = (f_ext - v["D_theta"] * ed_d - v["K_theta"] * e_d) / v["M_theta"]
        expected = [ed, xdd, ed_d, xdd_d, e_d - e]
        np.testing.assert_allclose(d["A_a"] @ [e, ed, e_d, ed_d, z], expected, rtol=1e-10)


def test_pid_reset_keeps_force_and_rate_continuous():
    d = _numeric(derive(pid_spec()))
    v = VALUES
    r = v["m_hat"] / v["M_theta"]
    for x_i in np.random.default_rng(1).normal(size=(5, 2)):
        e, ed = x_i
        f_ext = -v["k_e"] * e
        f_i = (r - 1) * f_ext - r * (v["D_theta"] * ed + v["K_theta"] * e)
        x_a = d["S_ai"] @ x_i
        assert x_a[4] == 0  # the integrator is cleared
        f_a = v["K_p"] * (x_a[2] - e) - v["K_d"] * ed + v["K_i"] * x_a[4]
        assert np.isclose(f_a, f_i, rtol=1e-10, atol=1e-10)
        # dF/dt along each flow, by the chain rule on the states
        xdot_i = d["A_i"] @ x_i
        xdot_a = d["A_a"] @ x_a
        df_i = ((r - 1) * -v["k_e"] - r * v["K_theta"]) * xdot_i[0] - r * v["D_theta"] * xdot_i[1]
        grad_a = np.array([-v["K_p"], -v["K_d"], v["K_p"], 0.0, v["K_i"]])
        assert np.isclose(grad_a @ xdot_a, df_i, rtol=1e-9, atol=1e-8)
