"""The N-DOF time simulator (chapter 4): the actual laws on the plant against the derived
one-period map A_dis (4.33), the cancellation of M(q), C, G in the computed-torque error
dynamics (4.45)-(4.68), integrator order, the ideal response (4.2) by expm, bad input, and
the CLI. Every test runs on the CasADi VM (``vm_env``): no C compilation."""

import json

import numpy as np
import pytest
import scipy.linalg

from hybrid_opt.cli import main
from hybrid_opt.simulate import SimulationDivergedError, simulate
from hybrid_opt.simulate.ndof import NdofInputError
from symbolic.errors import HybridOptError
from symbolic.numeric import numeric_model

# non-diagonal, non-commuting matrices: a check that would pass on decoupled joints only fails
LINEAR = {"M": [[2.0, 0.3], [0.3, 1.0]], "C": [[0.5, 0.1], [0.1, 0.2]],
          "G": [[3.0, -1.0], [0.5, 2.0]], "M_theta": [[1.0, 0.1], [0.1, 0.8]],
          "K_theta": [[100.0, 10.0], [10.0, 80.0]], "K_p": 1e4}
NONLINEAR = {"M_theta": [[1.0, 0.1], [0.1, 0.8]], "K_theta": [[100.0, 10.0], [10.0, 80.0]],
             "M_d": [[1.0, 0.2], [0.2, 0.5]], "K_p": 1e4}
NAMES = ["q_1", "q_2", "qdot_1", "qdot_2", "q_d_1", "q_d_2", "qdot_d_1", "qdot_d_2"]
Q0 = np.array([1.0, 0.5])


def _a_dis(model, over, n, delta, k_e):
    values, _, m = numeric_model(model, overrides=over | {"k_e": k_e}, dof=2)
    a = (m["S_ia"] @ scipy.linalg.expm(m["A_a"] * n * delta) @ m["S_ai"]
         @ scipy.linalg.expm(m["A_i"] * (1 - n) * delta))
    return values, a


def _states(r) -> np.ndarray:
    return np.array([r.states[k] for k in NAMES])


def _lands_on_powers(X: np.ndarray, a_dis: np.ndarray, period: int, k_max: int) -> float:
    worst = 0.0
    for k in range(1, k_max + 1):
        ref = np.linalg.matrix_power(a_dis, k) @ X[:, 0]
        worst = max(worst, np.linalg.norm(X[:, k * period] - ref) / np.linalg.norm(ref))
    return worst


@pytest.mark.parametrize("n", [0.5, 1.0])
def test_linear_continuous_lands_on_a_dis_powers(vm_env, n):
    delta, k_e, dt = 0.05, 100.0, 2.5e-4
    _, a_dis = _a_dis("rigid-ndof-linear", LINEAR, n, delta, k_e)
    # the derived matrices use tau_ext = -k_e (q - q_0) (4.10): the spring rests at q_0
    r = simulate("rigid-ndof-linear", dof=2, controller="hybrid", n=n, delta=delta, k_e=k_e,
                 duration=4 * delta, dt=dt, overrides=LINEAR, sample_time=0, x0=Q0,
                 env_rest=Q0, x_init=[0.0, -0.2], substeps=1)
    X = _states(r)
    X[[0, 1, 4, 5]] -= np.concatenate([Q0, Q0])[:, None]  # e = q - q_0, e_d = q_d - q_0
    assert _lands_on_powers(X, a_dis, round(delta / dt), 4) < 1e-8
    if n < 1:  # the reset keeps tau continuous at impedance -> admittance (4.21)
        assert r.metrics["switch_jump_impedance_to_admittance"] < 1e-8
        assert r.metrics["switch_jump_admittance_to_impedance"] > 1.0


def _r(values, k_e, rest, r0, t):
    """The solution r of (4.45) from (r, rdot)(0) = r0, by expm."""
    mt, dt_, kt = (np.asarray(values[k]) for k in ("M_theta", "D_theta", "K_theta"))
    ke = k_e * np.eye(2)
    a = np.block([[np.zeros((2, 2)), np.eye(2)],
                  [-np.linalg.solve(mt, kt + ke), -np.linalg.solve(mt, dt_)]])
    ss = np.concatenate([np.linalg.solve(kt + ke, kt @ Q0 + ke @ rest), np.zeros(2)])
    return np.array([scipy.linalg.expm(a * tk) @ (r0 - ss) for tk in t]).T + ss[:, None]


@pytest.mark.slow
def test_nonlinear_arm_error_dynamics_are_the_linear_map(vm_env):
    """(4.45)-(4.68): with e = q - r, e_d = q_d - r the two-link arm's M(q), C, G cancel;
    the error follows A_dis of the derived (linear) error dynamics, whatever the arm."""
    delta, n, k_e, dt = 0.05, 0.5, 100.0, 2.5e-4
    values, a_dis = _a_dis("rigid-ndof-nonlinear", NONLINEAR, n, delta, k_e)
    rest = np.array([0.3, -0.4])
    kw = dict(dof=2, controller="hybrid", n=n, delta=delta, k_e=k_e, duration=4 * delta,
              dt=dt, sample_time=0, x0=Q0, env_rest=rest, x_init=[0.0, -0.2], substeps=1)
    r = simulate("rigid-ndof-nonlinear", overrides=NONLINEAR, **kw)
    R = _r(values, k_e, rest, np.array([0.3, 0.1, 0.5, -1.0]), r.t)  # any r(0), rdot(0)
    X = _states(r) - np.vstack([R, R])
    assert np.linalg.norm(X[:, 0]) > 0.5
    assert _lands_on_powers(X, a_dis, round(delta / dt), 4) < 1e-8
    other = simulate("rigid-ndof-nonlinear", overrides=NONLINEAR | {
        "m_1": 3.0, "m_2": 0.4, "l_1": 1.0, "l_2": 0.3, "g": -5.0}, **kw)
    assert np.max(np.abs(_states(other) - _states(r))) < 1e-10
    # a wrong mass estimate breaks the cancellation: the check can fail
    wrong = simulate("rigid-ndof-nonlinear", overrides=NONLINEAR, m_hat=0.8, **kw)
    assert np.max(np.abs(_states(wrong) - _states(r))) > 1e-4


@pytest.mark.parametrize("method, order, dt0", [("dp5", 5, 2.5e-3), ("rk4", 4, 1.25e-3)])
def test_step_halving_converges_at_the_integrator_order(vm_env, method, order, dt0):
    # m_hat = 0.8: the arm's nonlinearity stays in the closed loop
    finals = []
    for dt in (dt0, dt0 / 2, dt0 / 4):
        r = simulate("rigid-ndof-nonlinear", dof=2, controller="hybrid", n=0.5, delta=0.05,
                     k_e=100.0, duration=0.2, dt=dt, overrides=NONLINEAR, m_hat=0.8,
                     sample_time=0, substeps=1, method=method)
        finals.append(_states(r)[:, -1])
    e1 = np.linalg.norm(finals[0] - finals[1])
    e2 = np.linalg.norm(finals[1] - finals[2])
    assert abs(np.log2(e1 / e2) - order) < 0.4


@pytest.mark.parametrize("model, over", [("rigid-ndof-linear", LINEAR),
                                         ("rigid-ndof-nonlinear", NONLINEAR)])
@pytest.mark.slow
def test_ideal_is_the_expm_solution_of_4_2(vm_env, model, over):
    k_e, rest, q_init = 100.0, np.array([0.2, -0.3]), np.array([0.0, 0.4])
    r = simulate(model, dof=2, controller="ideal", k_e=k_e, duration=1.0, overrides=over,
                 x0=Q0, env_rest=rest, x_init=q_init)
    q_ss_and_v = _r(r.params, k_e, rest, np.concatenate([q_init, np.zeros(2)]), r.t)
    X = np.array([r.states[k] for k in NAMES[:4]])
    assert set(r.states) == set(NAMES[:4])
    assert np.max(np.abs(X - q_ss_and_v)) < 1e-9
    assert r.force.shape == (2, len(r.t))
    assert np.allclose(r.force, -k_e * (X[:2] - rest[:, None]), rtol=0, atol=1e-12)


def test_sampled_options_run_and_noise_is_seeded(vm_env):
    kw = dict(dof=2, controller="hybrid", n=0.5, delta=0.05, k_e=100.0, duration=0.3,
              overrides=NONLINEAR, m_hat=0.9, delay=0.002, noise=0.1, noise_states=1e-4,
              friction=(0.5, 0.2), saturation=300.0)
    a = simulate("rigid-ndof-nonlinear", seed=1, **kw)
    b = simulate("rigid-ndof-nonlinear", seed=1, **kw)
    c = simulate("rigid-ndof-nonlinear", seed=2, **kw)
    assert np.array_equal(a.states["q_1"], b.states["q_1"])
    assert not np.array_equal(a.states["q_1"], c.states["q_1"])
    assert np.max(np.abs(a.control)) <= 300.0
    assert {"rms_vs_ideal", "rms_vs_ideal_q_1", "rms_vs_ideal_q_2"} <= set(a.metrics)
    json.dumps(a.as_dict())


@pytest.mark.parametrize("controller", ["hybrid", "admittance"])
def test_sampled_exact_plant_matches_many_rk_substeps(vm_env, controller):
    # M / 4 and k_e = 3e3: a plant stiff enough that one DP5 substep per 1 ms sample
    # misses by ~1e-8, with both loops still stable sampled
    over = LINEAR | {"M": [[0.5, 0.075], [0.075, 0.25]]}
    kw = dict(dof=2, controller=controller, n=0.5, delta=0.05, k_e=3e3, duration=0.2,
              overrides=over, x0=Q0, env_rest=[0.2, -0.3], x_init=[0.0, -0.2],
              friction=(0.5, 0.0))
    exact = _states(simulate("rigid-ndof-linear", plant="exact", substeps=1, **kw))
    scale = np.max(np.abs(exact))
    auto = _states(simulate("rigid-ndof-linear", substeps=1, **kw))
    assert np.array_equal(auto, exact)  # auto: exact for the linear plant
    rk = _states(simulate("rigid-ndof-linear", plant="rk", substeps=32, **kw))
    assert np.max(np.abs(rk - exact)) / scale < 1e-9
    coarse = _states(simulate("rigid-ndof-linear", plant="rk", substeps=1, **kw))
    assert np.max(np.abs(coarse - exact)) / scale > 1e-9  # the check can fail
    # the substeps serve the reference ODE only: the exact run does not depend on them
    more = _states(simulate("rigid-ndof-linear", plant="exact", substeps=4, **kw))
    assert np.max(np.abs(more - exact)) / scale < 1e-12


def test_divergence_reports_the_time_and_truncates(vm_env):
    # K_p = 1e6 does not survive a 3-sample sensor delay
    kw = dict(dof=2, controller="admittance", duration=1.0, delay=0.003)
    with pytest.raises(SimulationDivergedError, match=r"diverged at t = [0-9.]+ s"):
        simulate("rigid-ndof-linear", **kw)
    r = simulate("rigid-ndof-linear", on_diverge="truncate", **kw)
    assert r.diverged_at is not None and r.force.shape == (2, len(r.t))
    assert all(np.all(np.isfinite(v)) for v in r.states.values())


def test_controller_without_gravity_compensation_misses_the_ideal(vm_env):
    kw = dict(dof=2, controller="hybrid", duration=1.0)
    good = simulate("rigid-ndof-nonlinear", **kw)
    bad = simulate("rigid-ndof-nonlinear", gravity_compensation=False, **kw)
    assert good.metrics["steady_state_error"] < 1e-3 < bad.metrics["steady_state_error"]


@pytest.mark.parametrize("model, kw, error, words", [
    ("rigid-ndof-linear", dict(dof=13), HybridOptError, "dof must be an integer in 1..12"),
    ("rigid-ndof-linear", dict(dof=1.5), NdofInputError, "dof must be an integer"),
    ("rigid-ndof-nonlinear", dict(dof=3), NdofInputError, "needs dof = 2"),
    ("rigid-ndof-linear", dict(x0=[1.0, 2.0, 3.0]), NdofInputError, "x0 must be a number or 2"),
    ("rigid-ndof-linear", dict(dof=3, env_rest=[0.0, 1.0]), NdofInputError, "one per joint"),
    ("rigid-ndof-linear", dict(x_init=[0.0, np.nan]), NdofInputError, "x_init must be finite"),
    ("rigid-ndof-linear", dict(overrides={"K_p": np.eye(3)}), HybridOptError, "2x2 matrix"),
    ("rigid-ndof-linear", dict(overrides={"m_1": 2.0}), NdofInputError, "two-link arm"),
    ("rigid-ndof-linear", dict(environment="surface"), NdofInputError, "surface"),
    ("rigid-ndof-linear", dict(k_h=(1.0, 2.0)), NdofInputError, "k_h does not apply"),
    ("rigid-ndof-linear", dict(m_hat=-1.0), NdofInputError, "m_hat"),
    ("rigid-ndof-nonlinear", dict(overrides={"l_1": 0.0}), NdofInputError, "must be > 0"),
    ("rigid-ndof-linear", dict(n=0.33), HybridOptError, "n*delta"),
    ("rigid-ndof-linear", dict(gravity_compensation=False), NdofInputError, "with gravity"),
    ("rigid-ndof-nonlinear", dict(plant="exact"), NdofInputError, "needs a linear plant"),
    ("rigid-ndof-linear", dict(plant="exact", friction=(0.5, 0.2)), NdofInputError,
     "Coulomb friction"),
])
def test_bad_input_is_one_line_error(vm_env, model, kw, error, words):
    args = dict(controller="hybrid", n=0.5, delta=0.05, k_e=100.0, duration=0.1) | kw
    with pytest.raises(error) as info:
        simulate(model, **args)
    assert words in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("extra, words", [
    (["--dof", "13"], "dof"), (["--x0", "1,2,3"], "x0"), (["--x0", "a,b"], "--x0"),
    (["--plant", "exact", "--friction", "0.5,0.2"], "needs a linear plant"),
    (["--plant", "ode"], "--plant"),
])
def test_cli_bad_input_exits_2_with_one_line(vm_env, capsys, tmp_path, extra, words):
    out = tmp_path / "r.json"
    code = main(["simulate", "rigid-ndof-linear", "--duration", "0.1", "--json", str(out),
                 *extra])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and words in err
    assert not out.exists()


def test_cli_plant_option_reaches_the_simulator(vm_env, capsys, tmp_path):
    out = tmp_path / "r.json"
    assert main(["simulate", "rigid-ndof-linear", "--duration", "0.1", "--ke", "1e4",
                 "--plant", "rk", "--json", str(out)]) == 0, capsys.readouterr().err
    doc = json.loads(out.read_text())
    assert doc["params"]["plant"] == "rk"
    direct = simulate("rigid-ndof-linear", duration=0.1, k_e=1e4, plant="rk")
    assert np.array_equal(np.array(doc["states"]["q_1"]), direct.states["q_1"])


def test_cli_dof_on_a_1dof_model_is_an_error(vm_env, capsys):
    assert main(["simulate", "rigid-1dof", "--dof", "2", "--duration", "0.1"]) == 2
    assert "N-DOF" in capsys.readouterr().err


def test_cli_json_round_trip_dof_2(vm_env, capsys, tmp_path):
    out, csv, png = tmp_path / "r.json", tmp_path / "r.csv", tmp_path / "r.png"
    code = main(["simulate", "rigid-ndof-linear", "--dof", "2", "--controller", "all",
                 "--n", "0.5", "--delta", "0.05", "--ke", "100", "--duration", "0.2",
                 "--x0", "1,0.5", "--set", "K_theta=[[100,10],[10,80]]",
                 "--json", str(out), "--csv", str(csv), "--plot", str(png)])
    assert code == 0, capsys.readouterr().err
    docs = json.loads(out.read_text())
    assert [d["controller"] for d in docs] == ["hybrid", "impedance", "admittance", "ideal"]
    direct = simulate("rigid-ndof-linear", dof=2, controller="hybrid", n=0.5, delta=0.05,
                      k_e=100.0, duration=0.2, x0=[1.0, 0.5],
                      overrides={"K_theta": [[100, 10], [10, 80]]})
    hyb = docs[0]
    assert set(hyb["states"]) == set(NAMES)
    assert np.array(hyb["force"]).shape == (2, 201)
    assert np.array(hyb["control"]).shape == (2, 201)
    assert hyb["params"]["K_theta"] == [[100.0, 10.0], [10.0, 80.0]]
    assert hyb["params"]["x0"] == [1.0, 0.5] and hyb["params"]["dof"] == 2.0
    for k in NAMES:  # JSON floats round-trip exactly
        assert np.array_equal(np.array(hyb["states"][k]), direct.states[k])
    assert hyb["metrics"] == pytest.approx(direct.metrics, rel=0, abs=0)
    header = csv.read_text().splitlines()[0].split(",")
    assert {"hybrid_q_1", "hybrid_force_2", "ideal_qdot_2", "admittance_q_d_1"} <= set(header)
    assert png.stat().st_size > 1000
