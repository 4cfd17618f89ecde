"""``gravity_compensation=False``: the lwr-joint controller without its gravity terms.

The controller's laws (6.7)-(6.11) and reset (6.14) with g = 0 in the controller are
re-implemented here in closed form (with g = 0, h_l of (6.9)-(6.10) is linear, so
qbar_l (6.8) has a closed form); the plant (6.1)-(6.3) keeps g(q) = -g_0 sin q (6.5).
"""

from __future__ import annotations

import laws as ref
import numpy as np
import pytest
from scipy.optimize import brentq

from hybrid_opt.cli import main
from hybrid_opt.digital.laws import CONTROLLER_GRAVITY, model_laws
from hybrid_opt.simulate import kernels, simulate
from hybrid_opt.simulate.options import SimulationInputError
from symbolic.models import get_spec
from symbolic.numeric import resolve

MODEL = "lwr-joint"
Q0 = float(np.deg2rad(10.0))


def _values(rng: np.random.Generator) -> dict:
    """Preset 6.5 with q_0, m_hat and the feedback gains drawn (m_hat != M_theta)."""
    over = {"q_0": rng.uniform(-1, 1), "m_hat": rng.uniform(2.5, 4.5),
            "K_T": rng.uniform(-1, 1), "K_S": rng.uniform(-0.01, 0.01)}
    return resolve(get_spec(MODEL), "6.5", over)


def _p(values: dict, g_controller: float) -> np.ndarray:
    names = model_laws(MODEL).param_names
    return np.array([g_controller if n == CONTROLLER_GRAVITY else values[n] for n in names])


class GravityFree:
    """(6.7), (6.11), (6.14) with every controller gravity term zero (closed form)."""

    def __init__(self, v: dict) -> None:
        self.v = v
        self.R = v["B"] / v["B_theta"]
        self.r = v["m_hat"] / v["M_theta"]

    def qbar(self, th: float) -> float:  # h_l(q) = q - K_theta (q - q_0) / K_m = theta
        v = self.v
        return (th - v["K_theta"] * v["q_0"] / v["K_m"]) / (1.0 - v["K_theta"] / v["K_m"])

    def law_i(self, q, th, thd, f) -> float:  # (6.7) without g(qbar_l)
        v, tau = self.v, self.v["K_m"] * (th - q)
        inner = self.r * (-v["K_theta"] * (self.qbar(th) - v["q_0"]) - v["D_theta"] * thd)
        return self.R * (inner + (self.r - 1.0) * f) + (1.0 - self.R) * tau

    def law_a(self, q, th, qd, thd, q_d, qd_d) -> float:  # (6.11) without g(q_d)
        v, tau = self.v, self.v["K_m"] * (th - q)
        inner = (-v["K_p"] * th - v["K_d"] * thd - v["K_T"] * (th - q)
                 - v["K_S"] * (thd - qd) + v["K_p"] * q_d + v["K_d"] * qd_d)
        return self.R * inner + (1.0 - self.R) * tau

    def reset_qd(self, q, th, qd, thd, f, qd_d) -> float:  # (6.14) with g = 0, solved
        v, tau = self.v, self.v["K_m"] * (th - q)
        target = (self.law_i(q, th, thd, f) - (1.0 - self.R) * tau) / self.R
        return (target + v["K_p"] * th + v["K_d"] * thd + v["K_T"] * (th - q)
                + v["K_S"] * (thd - qd) - v["K_d"] * qd_d) / v["K_p"]


def test_controller_without_gravity_matches_closed_form_at_random_states():
    laws = model_laws(MODEL)
    rng = np.random.default_rng(ref.stable_seed("gravity-free laws"))
    for _ in range(5):
        v = _values(rng)
        gf, full = GravityFree(v), ref.LwrJoint(v)
        p0, pg = _p(v, 0.0), _p(v, v["g_0"])
        for _ in range(8):
            q, th = rng.uniform(-1.5, 1.5, 2)
            qd, thd, f, q_d, qd_d, kh = rng.uniform(-3, 3, 6)
            z = np.array([q, th, qd, thd])
            w = np.array([q_d, qd_d])
            ui = float(laws.law_i(z, f, p0))
            ua = float(laws.law_a(z, w, f, p0))
            assert ui == pytest.approx(gf.law_i(q, th, thd, f), rel=1e-9, abs=1e-8)
            assert ua == pytest.approx(gf.law_a(q, th, qd, thd, q_d, qd_d), rel=1e-9, abs=1e-8)
            # with compensation: the laws with gravity (tests/laws.py), i.e. unchanged
            assert float(laws.law_i(z, f, pg)) == pytest.approx(
                full.law_i(q, qd, th, thd, f), rel=1e-9, abs=1e-8)
            assert float(laws.law_a(z, w, f, pg)) == pytest.approx(
                full.law_a(q, qd, th, thd, q_d, qd_d), rel=1e-9, abs=1e-8)
            # reset (6.14) without gravity: q_d solves the gravity-free continuity
            w1 = np.array(laws.reset(z, f, [kh], 0.0, p0)).ravel()
            assert w1[1] == kh
            assert w1[0] == pytest.approx(gf.reset_qd(q, th, qd, thd, f, kh), rel=1e-9,
                                          abs=1e-9)
            # X_i: the controller's equilibrium motor angle is q_0 (no g(q_0)/K_m)
            xi = np.array(laws.states_i(z, p0)).ravel()
            assert xi[2] == pytest.approx(th - v["q_0"], abs=1e-12)
            # the plant keeps its gravity whatever the controller's amplitude
            assert np.allclose(np.array(laws.plant(z, ua, f, p0)),
                               np.array(laws.plant(z, ua, f, pg)), rtol=0, atol=0)


def _free(controller: str, comp: bool, duration: float = 4.0):
    return simulate(MODEL, controller=controller, k_e=0.0, environment="free",
                    duration=duration, dt=0.001, sample_time=0.001, preset="6.5", x0=Q0,
                    x_init=0.0, metrics=False, gravity_compensation=comp)


def test_free_space_sag_without_compensation_and_none_with_it():
    g0, k_theta, k_m, k_p, k_t = 73.0, 100.0, 24000.0, 6732.78, -0.402
    # impedance: tau = g(q) = -K_theta (q - q_0) at rest, the gravity torque on K_theta
    q_imp = brentq(lambda q: k_theta * (q - Q0) - g0 * np.sin(q), Q0, Q0 + g0 / k_theta)
    # admittance: the gravity torque on the position loop (K_p) in series with K_m
    c = (1.0 + k_t / k_m) / k_p + 1.0 / k_m
    q_adm = brentq(lambda q: q - Q0 - c * g0 * np.sin(q), Q0 - 0.5, Q0 + 0.5)
    assert np.rad2deg(q_imp - Q0) == pytest.approx(22.43, abs=0.01)  # large sag
    assert np.rad2deg(q_adm - Q0) == pytest.approx(0.140, abs=0.001)  # virtually none
    imp, adm = _free("impedance", False, 6.0), _free("admittance", False)
    assert imp.states["q"][-1] == pytest.approx(q_imp, abs=np.deg2rad(0.02))
    assert adm.states["q"][-1] == pytest.approx(q_adm, abs=np.deg2rad(1e-4))
    for c_name in ("impedance", "admittance"):
        r = _free(c_name, True)
        assert abs(np.rad2deg(r.states["q"][-1] - Q0)) < 1e-3
        assert r.params["gravity_compensation"] is True
    assert imp.params["gravity_compensation"] is False


def test_one_kernel_serves_both_settings():
    _free("impedance", True, 0.05)
    before = kernels._accumulator.cache_info()
    _free("impedance", False, 0.05)
    after = kernels._accumulator.cache_info()
    assert after.misses == before.misses and after.hits > before.hits


@pytest.mark.parametrize("model", ["rigid-1dof", "flexible-1dof-pd"])
def test_option_rejected_without_gravity(model):
    with pytest.raises(SimulationInputError) as info:
        simulate(model, controller="impedance", duration=0.01, gravity_compensation=False)
    msg = str(info.value)
    assert "\n" not in msg and "gravity" in msg and model in msg
    simulate(model, controller="impedance", duration=0.01, gravity_compensation=True)


def test_option_must_be_bool():
    with pytest.raises(SimulationInputError, match="gravity_compensation"):
        simulate(MODEL, controller="impedance", duration=0.01, preset="6.5",
                 gravity_compensation="no")


def test_cli_flag(capsys):
    assert main(["simulate", "rigid-1dof", "--duration", "0.01",
                 "--no-gravity-compensation"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "gravity" in err[0]
    assert main(["simulate", MODEL, "--preset", "6.5", "--controller", "admittance", "--free",
                 "--x0", str(Q0), "--duration", "4", "--no-gravity-compensation",
                 "--json"]) == 0
    import json

    doc = json.loads(capsys.readouterr().out)
    assert doc["params"]["gravity_compensation"] is False
    assert np.rad2deg(doc["states"]["q"][-1] - Q0) == pytest.approx(0.140, abs=0.002)
