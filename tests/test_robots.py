"""The URDF front end (:mod:`hybrid_opt.models.robots`, issue 12 item 2): the arm's own SX
dynamics against pinocchio's algorithms, ``k_e = J^T K J`` against finite differences of
the forward kinematics, the CLI's model parameters against pinocchio called directly, the
cancellation of the URDF arm's M(q), C, g from the error dynamics (4.45), and bad input.
The URDFs are written by the tests; the Panda tests skip without example-robot-data."""

import importlib.metadata
import json

import numpy as np
import pytest
import scipy.linalg
from robot_data import needs_panda

pin = pytest.importorskip("pinocchio")

from urdf_chain import write_urdf  # noqa: E402

from hybrid_opt.cli import main  # noqa: E402
from hybrid_opt.models.robots import (  # noqa: E402
    PANDA_Q,
    RobotInputError,
    arm_parameters,
    load_urdf,
    panda,
)
from hybrid_opt.simulate import simulate  # noqa: E402
from symbolic.numeric import numeric_model  # noqa: E402


@pytest.fixture(scope="module")
def urdf3(tmp_path_factory):
    return write_urdf(tmp_path_factory.mktemp("urdf") / "chain3.urdf", 3)


@pytest.fixture(scope="module")
def urdf2(tmp_path_factory):
    return write_urdf(tmp_path_factory.mktemp("urdf") / "chain2.urdf", 2)


def _pin_model(path):
    model = pin.buildModelFromUrdf(path)
    return model, model.createData()


def test_sx_dynamics_are_pinocchios(urdf3, tmp_path):
    """M(q), C(q, qdot), g(q) built from the joint placements and inertias (own code)
    against crba, computeCoriolisMatrix, computeGeneralizedGravity and rnea."""
    arm = load_urdf(urdf3, "tool")
    model, data = _pin_model(urdf3)
    rng = np.random.default_rng(3)
    for _ in range(4):
        q, qd = rng.uniform(-1, 1, 3), rng.uniform(-2, 2, 3)
        M, C, G = (np.array(x) for x in arm.dynamics(q, qd, 9.81))
        ref_m = pin.crba(model, data, q)
        ref_m = np.triu(ref_m) + np.triu(ref_m, 1).T
        assert np.allclose(M, ref_m, rtol=0, atol=1e-13)
        assert np.allclose(C, pin.computeCoriolisMatrix(model, data, q, qd), atol=1e-13)
        assert np.allclose(G.ravel(), pin.computeGeneralizedGravity(model, data, q), atol=1e-12)
        h = pin.rnea(model, data, q, qd, np.zeros(3))  # C qdot + g
        assert np.allclose(C @ qd + G.ravel(), h, atol=1e-12)
    # the check can fail: another mass in the third link changes M
    other = load_urdf(write_urdf(tmp_path / "heavier.urdf", 3, masses=(2.0, 1.5, 1.0)), "tool")
    q = np.array([0.3, -0.2, 0.1])
    assert np.abs(np.array(other.dynamics(q, q, 9.81)[0]) - arm.mass(q)).max() > 1e-3


def test_cartesian_stiffness_is_jt_k_j_of_the_forward_kinematics(urdf3):
    """``J^T K J`` against the Hessian of the spring energy of the tool position, by
    central differences of pinocchio's forward kinematics (no Jacobian involved)."""
    arm = load_urdf(urdf3, "tool")
    model, data = _pin_model(urdf3)
    fid = model.getFrameId("tool")
    q0 = np.array([0.2, 0.5, 0.1])
    k = np.array([300.0, 0.0, 1000.0])

    def pos(q):
        pin.framesForwardKinematics(model, data, q)
        return np.array(data.oMf[fid].translation)

    h = 1e-6
    J = np.column_stack([(pos(q0 + h * e) - pos(q0 - h * e)) / (2 * h) for e in np.eye(3)])
    ke = arm_parameters("rigid-ndof-linear", arm, q0, k).ke_shape
    assert np.allclose(ke, J.T @ np.diag(k) @ J, rtol=1e-7, atol=1e-7)
    assert np.allclose(ke, ke.T) and np.linalg.eigvalsh(ke).min() > -1e-9
    along_z = arm_parameters("rigid-ndof-linear", arm, q0, (0, 0, 1)).ke_shape
    assert np.linalg.matrix_rank(along_z, tol=1e-9) == 1  # one contact direction


def test_derive_prints_the_arm_linearised_at_q_star(urdf2, capsys):
    """``derive --urdf`` parameters and A_a against pinocchio called directly."""
    q = [0.3, -0.5]
    code = main(["derive", "rigid-ndof-linear", "--urdf", urdf2, "--q", "0.3,-0.5", "--ee",
                 "tool", "--ke-cartesian", "0,200,1000", "--format", "json"])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    model, data = _pin_model(urdf2)
    qq = np.array(q)
    m = pin.crba(model, data, qq)
    m = np.triu(m) + np.triu(m, 1).T
    J = pin.computeFrameJacobian(model, data, qq, model.getFrameId("tool"),
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    ke = J[:3].T @ np.diag([0.0, 200.0, 1000.0]) @ J[:3]
    dg = pin.computeGeneralizedGravityDerivatives(model, data, qq)
    P = {k: np.array(v) for k, v in doc["params"].items()}
    assert np.allclose(P["M"], m, atol=1e-14)
    assert np.allclose(P["k_e"], ke, atol=1e-12)
    assert np.allclose(P["G"], dg, atol=1e-12) and np.all(P["C"] == 0)
    # the admittance plant block (4.5): qddot = M^-1 (-K_p (e - e_d) - K_d edot - k_e e)
    a_a = np.array(doc["matrices"]["A_a"])
    assert np.allclose(a_a[2:4, 0:2], -np.linalg.solve(m, P["K_p"] + ke), rtol=1e-10)
    assert not np.allclose(a_a[2:4, 0:2], -np.linalg.solve(np.eye(2), P["K_p"] + ke))


def test_cli_stability_of_a_cartesian_contact_is_scipys(urdf2, capsys):
    """``stability --urdf --ke-cartesian 0,0,1 --ke K``: rho against two scipy expm and
    eigvals on the matrices of ``derive`` at ``k_e = K J_z^T J_z`` (pinocchio directly)."""
    common = ["--urdf", urdf2, "--q", "0.3,-0.5", "--ee", "tool", "--set", "K_p=1e4"]
    n, delta, k = 0.6, 0.05, 3e4
    assert main(["stability", "rigid-ndof-linear", *common, "--ke-cartesian", "0,0,1",
                 "--delta", str(delta), "--n", str(n), "--ke", str(k), "--json"]) == 0
    rho = json.loads(capsys.readouterr().out)["points"][0]["spectral_radius"]
    model, data = _pin_model(urdf2)
    J = pin.computeFrameJacobian(model, data, np.array([0.3, -0.5]), model.getFrameId("tool"),
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    ke = k * np.outer(J[2], J[2])
    assert main(["derive", "rigid-ndof-linear", *common, "--format", "json", "--set",
                 f"k_e={json.dumps(ke.tolist())}"]) == 0
    m = {k_: np.array(v) for k_, v in json.loads(capsys.readouterr().out)["matrices"].items()}
    a_dis = (m["S_ia"] @ scipy.linalg.expm(m["A_a"] * n * delta) @ m["S_ai"]
             @ scipy.linalg.expm(m["A_i"] * (1 - n) * delta))
    assert abs(rho - np.abs(np.linalg.eigvals(a_dis)).max()) < 1e-9
    # the shape matters: k_e I at the same scale gives another rho
    assert main(["stability", "rigid-ndof-linear", *common, "--delta", str(delta), "--n",
                 str(n), "--ke", str(k), "--json"]) == 0
    other = json.loads(capsys.readouterr().out)["points"][0]["spectral_radius"]
    assert abs(other - rho) > 1e-3


@pytest.mark.slow
def test_urdf_arm_cancels_from_the_error_dynamics(urdf2, vm_env):
    """(4.45): e = q - r, e_d = q_d - r of the URDF arm under the computed-torque laws
    (4.37), (4.39) follow the derived A_dis, with k_e = J^T K J; m_hat != 1 breaks it."""
    arm = load_urdf(urdf2, "tool")
    ap = arm_parameters("rigid-ndof-nonlinear", arm, [0.2, 0.5], [200.0, 0.0, 1.0])
    delta, n, k_e, dt = 0.05, 0.5, 800.0, 2.5e-4
    over = {"M_theta": [[1.0, 0.1], [0.1, 0.8]], "K_theta": [[100.0, 10.0], [10.0, 80.0]],
            "M_d": [[1.0, 0.2], [0.2, 0.5]], "K_p": 1e4}
    values, _, m = numeric_model("rigid-ndof-nonlinear", overrides=over | {
        "k_e": k_e * ap.ke_shape}, dof=2)
    a_dis = (m["S_ia"] @ scipy.linalg.expm(m["A_a"] * n * delta) @ m["S_ai"]
             @ scipy.linalg.expm(m["A_i"] * (1 - n) * delta))
    q0, rest = np.array([0.3, -0.2]), np.array([0.1, 0.0])
    kw = dict(dof=2, controller="hybrid", n=n, delta=delta, k_e=k_e, duration=3 * delta,
              dt=dt, sample_time=0, x0=q0, env_rest=rest, x_init=[0.0, -0.1],
              substeps=1, arm=ap.plant, ke_shape=ap.ke_shape, preset=None)
    r = simulate("rigid-ndof-nonlinear", overrides=over, **kw)
    # r of (4.45) from r(0) = rdot(0) = 0 (any start will do), by expm
    mt, dth, kt = (np.asarray(values[k]) for k in ("M_theta", "D_theta", "K_theta"))
    ke = np.asarray(values["k_e"])
    A = np.block([[np.zeros((2, 2)), np.eye(2)],
                  [-np.linalg.solve(mt, kt + ke), -np.linalg.solve(mt, dth)]])
    ss = np.concatenate([np.linalg.solve(kt + ke, kt @ q0 + ke @ rest), np.zeros(2)])
    R = np.array([scipy.linalg.expm(A * t) @ (-ss) for t in r.t]).T + ss[:, None]
    names = [f"{s}_{i}" for s in ("q", "qdot", "q_d", "qdot_d") for i in (1, 2)]

    def worst(run):
        X = np.array([run.states[k] for k in names]) - np.vstack([R, R])
        period = round(delta / dt)
        return max(np.linalg.norm(X[:, k * period] - np.linalg.matrix_power(a_dis, k) @ X[:, 0])
                   / np.linalg.norm(X[:, 0]) for k in (1, 2, 3))

    assert worst(r) < 1e-7
    assert worst(simulate("rigid-ndof-nonlinear", overrides=over, m_hat=0.8, **kw)) > 1e-4


def test_cli_simulate_runs_the_urdf_arm_against_a_cartesian_spring(urdf2, vm_env, tmp_path,
                                                                  capsys):
    out = tmp_path / "run.json"
    code = main(["simulate", "rigid-ndof-nonlinear", "--urdf", urdf2, "--q", "0.2,0.5",
                 "--ee", "tool", "--ke-cartesian", "0,0,1", "--ke", "1000", "--duration",
                 "0.1", "--x0", "0.05", "--json", str(out)])
    assert code == 0, capsys.readouterr().err
    doc = json.loads(out.read_text())
    model, data = _pin_model(urdf2)
    J = pin.computeFrameJacobian(model, data, np.array([0.2, 0.5]), model.getFrameId("tool"),
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    assert np.allclose(doc["params"]["K_e"], 1000.0 * np.outer(J[2], J[2]), atol=1e-10)
    assert doc["params"]["q_star"] == [0.2, 0.5] and doc["params"]["arm"] == urdf2
    assert doc["metrics"]["steady_state_error"] < 1e-3  # the hybrid run follows (4.45)


@pytest.mark.parametrize("extra, words", [
    (["--urdf", "{tmp}/missing.urdf"], "no such file"),
    (["--urdf", "{tmp}/garbage.urdf"], "does not parse as a URDF"),
    (["--urdf", "{urdf}", "--q", "0.1,0.2"], "has 3 joints"),
    (["--urdf", "{urdf}", "--q", "0.1,x,0.2"], "comma-separated numbers"),
    (["--urdf", "{urdf}", "--ee", "gripper", "--ke-cartesian", "0,0,1"], "no link or frame"),
    (["--urdf", "{tmp}/massless.urdf"], "not symmetric positive definite at q*"),
    (["--urdf", "{urdf}", "--ke-cartesian", "0,1"], "3 values"),
    (["--urdf", "{urdf}", "--ke-cartesian", "0,0,-1"], ">= 0"),
    (["--urdf", "{urdf}", "--set", "M=2"], "given by the arm"),
    (["--urdf", "{urdf}", "--dof", "2"], "contradicts"),
    (["--q", "0,0,0"], "needs --urdf"),
    (["--robot", "kuka"], "invalid choice"),
])
def test_bad_input_is_one_line_exit_2(urdf3, tmp_path, capsys, extra, words):
    (tmp_path / "garbage.urdf").write_text("<robot name='x'><link name='a'></robot")
    write_urdf(tmp_path / "massless.urdf", 2, masses=(2.0, 0.0))
    argv = [a.format(tmp=tmp_path, urdf=urdf3) for a in extra]
    code = main(["derive", "rigid-ndof-linear", *argv])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and words in err, err


def test_panda_without_example_robot_data_says_how_to_install(monkeypatch, capsys):
    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    panda.cache_clear()
    monkeypatch.setattr(importlib.metadata, "files", missing)
    code = main(["derive", "rigid-ndof-linear", "--robot", "panda"])
    panda.cache_clear()
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "pip install -e '.[robots]'" in err


def test_nonlinear_model_takes_no_mass_matrix(urdf3):
    ap = arm_parameters("rigid-ndof-nonlinear", load_urdf(urdf3, "tool"), None, (0, 0, 1))
    assert ap.overrides == {} and ap.ke_shape.shape == (3, 3)
    with pytest.raises(RobotInputError, match="apply to rigid-ndof-linear, rigid-ndof-nonlinear"):
        arm_parameters("rigid-1dof", load_urdf(urdf3, "tool"))


# -------------------------------------------------------------------------------- Panda

def _full_panda(q):
    """The full 9-joint Panda of example-robot-data read by pinocchio directly, its data and
    the configuration ``q`` with the fingers at 0."""
    path = next(str(f.locate()) for f in importlib.metadata.files("example-robot-data")
                if str(f).endswith("panda_description/urdf/panda.urdf"))
    full = pin.buildModelFromUrdf(path)
    return full, full.createData(), np.concatenate([np.asarray(q, dtype=float), [0.0, 0.0]])


@needs_panda
def test_panda_is_the_full_model_with_fingers_locked():
    """The reduced 7-DOF Panda against pinocchio on the full 9-joint URDF, fingers at 0."""
    arm = panda()
    assert arm.dof == 7 and arm.ee == "panda_hand_tcp"
    full, data, qf = _full_panda(PANDA_Q)
    m = pin.crba(full, data, qf)
    m = np.triu(m) + np.triu(m, 1).T
    assert np.allclose(arm.mass(PANDA_Q), m[:7, :7], atol=1e-12)
    J = pin.computeFrameJacobian(full, data, qf, full.getFrameId("panda_hand_tcp"),
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:, :7]
    ap = arm_parameters("rigid-ndof-linear", arm, None, (0, 0, 5000.0))
    assert np.allclose(ap.ke_shape, 5000.0 * np.outer(J[2], J[2]), atol=1e-9)
    assert np.allclose(ap.overrides["M"], m[:7, :7], atol=1e-12)
    M, C, G = (np.array(x) for x in arm.dynamics(PANDA_Q, np.ones(7), 9.81))
    assert np.allclose(M, m[:7, :7], atol=1e-12)
    assert np.allclose(G.ravel(), pin.computeGeneralizedGravity(full, data, qf)[:7], atol=1e-10)


@needs_panda
def test_cli_derive_panda_is_pinocchio_called_directly(capsys):
    """``derive --robot panda``: M(q*), dg/dq, k_e = J^T K J and the admittance plant block
    against pinocchio on the full URDF (fingers at 0), at a configuration given by --q."""
    q = np.array([0.1, -0.6, 0.2, -2.0, 0.1, 1.4, 0.7])
    code = main(["derive", "rigid-ndof-linear", "--robot", "panda", "--q",
                 ",".join(repr(float(v)) for v in q), "--ke-cartesian", "1000,0,5000,0,0,20",
                 "--set", "K_p=1e4", "--format", "json"])
    assert code == 0, capsys.readouterr().err
    doc = json.loads(capsys.readouterr().out)
    full, data, qf = _full_panda(q)
    m = pin.crba(full, data, qf)
    m = (np.triu(m) + np.triu(m, 1).T)[:7, :7]
    J = pin.computeFrameJacobian(full, data, qf, full.getFrameId("panda_hand_tcp"),
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:, :7]
    ke = J.T @ np.diag([1000.0, 0.0, 5000.0, 0.0, 0.0, 20.0]) @ J
    dg = pin.computeGeneralizedGravityDerivatives(full, data, qf)[:7, :7]
    P = {k: np.array(v) for k, v in doc["params"].items()}
    assert np.allclose(P["M"], m, atol=1e-12)
    assert np.allclose(P["k_e"], ke, atol=1e-9)
    assert np.allclose(P["G"], dg, atol=1e-9)
    a_a = np.array(doc["matrices"]["A_a"])
    assert np.allclose(a_a[7:14, 0:7], -np.linalg.solve(m, P["K_p"] + ke), rtol=1e-9,
                       atol=1e-6)
