"""The time simulator: actual laws against the derived one-period map, integrator order,
the ideal response in closed form, input validation, seeded noise, the CLI."""

import json

import numpy as np
import pytest
import scipy.linalg

from hybrid_opt.cli import main
from hybrid_opt.simulate import (
    SimulationDivergedError,
    SimulationInputError,
    model_laws,
    simulate,
)
from symbolic.errors import HybridOptError
from symbolic.numeric import numeric_model


def _a_dis(model, preset, n, delta, k_e):
    _, _, m = numeric_model(model, preset=preset, overrides={"k_e": k_e})
    return (m["S_ia"] @ scipy.linalg.expm(m["A_a"] * n * delta) @ m["S_ai"]
            @ scipy.linalg.expm(m["A_i"] * (1 - n) * delta))


@pytest.mark.parametrize("model, preset, names, n", [
    ("rigid-1dof", "2.33", ("x", "xdot"), 0.5),
    ("rigid-1dof", "2.33", ("x", "xdot"), 1.0),
    ("flexible-1dof-pd", "5.58", ("x", "xdot", "y", "ydot"), 0.3),
])
def test_continuous_mode_lands_on_a_dis_powers(model, preset, names, n):
    delta, k_e, dt = 0.05, 100.0, 5e-5
    a_dis = _a_dis(model, preset, n, delta, k_e)
    # the derived matrices use F_ext = -k_e (x - x_0): the spring rests at x_0 here
    r = simulate(model, controller="hybrid", n=n, delta=delta, k_e=k_e, duration=4 * delta,
                 dt=dt, preset=preset, sample_time=0, env_rest=1.0, x0=1.0, x_init=0.0,
                 substeps=1)
    X = np.array([r.states[k] for k in names])
    X[0] -= 1.0
    if len(names) == 4:
        X[2] -= 1.0  # e_theta = y - x_0
    period = round(delta / dt)
    for k in range(1, 5):
        ref = np.linalg.matrix_power(a_dis, k) @ X[:, 0]
        assert np.linalg.norm(X[:, k * period] - ref) <= 1e-8 * np.linalg.norm(ref)


@pytest.mark.parametrize("method, order, dt0", [("dp5", 5, 2.5e-3), ("rk4", 4, 1.25e-3)])
def test_step_halving_converges_at_the_integrator_order(method, order, dt0):
    finals = []
    for dt in (dt0, dt0 / 2, dt0 / 4):
        r = simulate("rigid-1dof", controller="hybrid", n=0.5, delta=0.05, k_e=100.0,
                     duration=0.2, dt=dt, preset="3.26", sample_time=0, substeps=1,
                     method=method)
        finals.append(np.array([r.states["x"][-1], r.states["xdot"][-1]]))
    e1 = np.linalg.norm(finals[0] - finals[1])
    e2 = np.linalg.norm(finals[1] - finals[2])
    assert abs(np.log2(e1 / e2) - order) < 0.4


def test_ideal_is_the_closed_form_of_2_2():
    k_e, x0, rest = 100.0, 1.0, 0.0
    r = simulate("rigid-1dof", controller="ideal", k_e=k_e, duration=1.0, dt=1e-3,
                 preset="2.34", x0=x0, env_rest=rest, x_init=0.0)
    m, d, k = (r.params[p] for p in ("M_theta", "D_theta", "K_theta"))
    x_ss = (k * x0 + k_e * rest) / (k + k_e)
    wn = np.sqrt((k + k_e) / m)
    zeta = d / (2 * np.sqrt((k + k_e) * m))
    assert zeta < 1
    wd = wn * np.sqrt(1 - zeta**2)
    t = r.t
    e0 = 0.0 - x_ss
    exact = x_ss + e0 * np.exp(-zeta * wn * t) * (np.cos(wd * t)
                                                  + zeta * wn / wd * np.sin(wd * t))
    assert np.max(np.abs(r.states["x"] - exact)) < 1e-9


@pytest.mark.slow
def test_sampled_exact_and_runge_kutta_plants_agree():
    # K_p = 1e4 (3.26): the 1e6 position loop of 2.34 does not survive any sensor delay
    kw = dict(controller="hybrid", n=0.5, delta=0.05, k_e=100.0, duration=0.5,
              preset="3.26", delay=0.002, m_hat=0.8)
    a = simulate("rigid-1dof", plant="exact", **kw)
    b = simulate("rigid-1dof", plant="rk", substeps=4, **kw)
    assert np.max(np.abs(a.states["x"] - b.states["x"])) < 1e-8


def test_reset_makes_the_command_continuous_at_impedance_to_admittance():
    r = simulate("rigid-1dof-pd", controller="hybrid", n=0.5, delta=0.05, k_e=100.0,
                 duration=0.3, preset="2.34", sample_time=0, dt=1e-4)
    assert r.metrics["switch_jump_impedance_to_admittance"] < 1e-8
    assert r.metrics["switch_jump_admittance_to_impedance"] > 0


def test_seeded_noise_is_reproducible():
    kw = dict(controller="hybrid", n=0.5, delta=0.05, k_e=100.0, duration=0.2,
              preset="3.26", noise=0.5, noise_states=1e-4, delay=0.002)
    a = simulate("rigid-1dof", seed=3, **kw)
    b = simulate("rigid-1dof", seed=3, **kw)
    c = simulate("rigid-1dof", seed=4, **kw)
    assert np.array_equal(a.states["x"], b.states["x"])
    assert not np.array_equal(a.states["x"], c.states["x"])


def test_lwr_qbar_newton_inverts_h_l_and_run_is_finite():
    laws = model_laws("lwr-joint")
    assert laws.coord_names == ("q", "theta", "qdot", "thetadot")
    r = simulate("lwr-joint", controller="hybrid", n=0.5, delta=0.05, duration=0.3,
                 preset="6.5", k_e=100.0)
    assert set(r.states) == {"q", "theta", "qdot", "thetadot", "q_d", "qdot_d"}
    assert all(np.all(np.isfinite(v)) for v in r.states.values())


@pytest.mark.parametrize("kw, words", [
    (dict(duration=0.0), "duration must be > 0"),
    (dict(dt=-1e-3), "dt must be > 0"),
    (dict(dt=0.003), "not a whole number of dt"),
    (dict(delta=0.0505), "delta = 0.0505 s is not a whole number of sample_time"),
    (dict(n=0.33), "n*delta"),
    (dict(delay=0.0015), "delay = 0.0015 s is not a whole number of sample_time"),
    (dict(noise=-1.0), "noise must be >= 0"),
    (dict(controller="pid"), "unknown controller"),
    (dict(n=1.5), "n must lie in [0, 1]"),
    (dict(bogus=1), "unknown simulate option"),
])
def test_bad_input_is_one_line_error(kw, words):
    args = dict(controller="hybrid", n=0.5, delta=0.05, k_e=100.0, duration=0.1,
                preset="2.34") | kw
    with pytest.raises(SimulationInputError) as info:
        simulate("rigid-1dof", **args)
    assert words in str(info.value)
    assert "\n" not in str(info.value)


def test_divergence_reports_the_time():
    # the derived admittance mode of flexible-1dof at 5.58 is unstable (eigenvalues 8.5 +- 46j)
    with pytest.raises(SimulationDivergedError, match=r"diverged at t = [0-9.]+ s"):
        simulate("flexible-1dof", controller="admittance", k_e=100.0, duration=3.0,
                 preset="5.58")
    r = simulate("flexible-1dof", controller="admittance", k_e=100.0, duration=3.0,
                 preset="5.58", on_diverge="truncate")
    assert r.diverged_at is not None and np.all(np.isfinite(r.states["x"]))


def test_errors_are_project_errors():
    assert issubclass(SimulationInputError, HybridOptError)
    with pytest.raises(HybridOptError):
        simulate("rigid-1dof-convex", controller="ideal", duration=0.1)


def test_cli_simulate_json_and_all(capsys, tmp_path):
    out = tmp_path / "r.json"
    csv = tmp_path / "r.csv"
    code = main(["simulate", "rigid-1dof", "--controller", "all", "--n", "0.5", "--delta",
                 "0.05", "--ke", "100", "--duration", "0.2", "--preset", "2.34",
                 "--json", str(out), "--csv", str(csv)])
    assert code == 0, capsys.readouterr().err
    docs = json.loads(out.read_text())
    assert [d["controller"] for d in docs] == ["hybrid", "impedance", "admittance", "ideal"]
    for d in docs:
        assert set(d) >= {"model", "params", "controller", "t", "states", "force", "metrics"}
        assert len(d["t"]) == len(d["force"]) == 201
    assert csv.read_text().splitlines()[0].startswith("t,")


def test_cli_simulate_errors_exit_2_and_write_nothing(capsys, tmp_path):
    out = tmp_path / "r.json"
    code = main(["simulate", "rigid-1dof", "--controller", "hybrid", "--n", "0.5", "--delta",
                 "0.05", "--ke", "100", "--duration", "0.2", "--delay", "0.0015",
                 "--json", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "delay" in err
    assert not out.exists()


def test_too_stiff_for_dt_is_one_line_exit_2_before_any_build(capsys):
    rc = main(["simulate", "rigid-1dof", "--controller", "admittance", "--ke", "1e9",
               "--duration", "0.1", "--sample-time", "0.005"])
    err = capsys.readouterr().err.strip().splitlines()
    # refused (633 substeps needed), not a kernel of 633 unrolled substeps built for minutes
    assert rc == 2 and len(err) == 1 and "too stiff for dt" in err[0] and "633" in err[0]
