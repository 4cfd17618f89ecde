"""Arms from a URDF for the flexible-joint N-DOF models, and the design methods on N-DOF
models (issue 12 items 2, 3).

* ``--urdf`` on ``flexible-ndof-linear`` / ``-nonlinear``: ``M(q*)`` and ``G = dg/dq (q*)``
  against pinocchio called directly, the joint stiffness default (the LWR's 24000 Nm/rad,
  replaced by ``--set K_m=``), rho of ``stability --ke-cartesian`` against scipy on the
  model's matrices, ``design`` and ``simulate`` on the arm, bad input one line (exit 2);
* ``--urdf`` on ``design --method lyapunov`` (certified, dof of the arm); montecarlo and
  robust refuse N-DOF models in one line;
* the rigid N-DOF models have no free reset input in the thesis: eigen-match, gamma,
  bounded (and moore-penrose for the nonlinear model) refuse in one line that says why and
  what applies; the flexible N-DOF Moore-Penrose works with ``--dof``.

The URDF is the test suite's own two-joint chain (``tests/urdf_chain.py``).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.linalg

pin = pytest.importorskip("pinocchio")

from urdf_chain import write_urdf  # noqa: E402

from hybrid_opt.cli import main  # noqa: E402
from hybrid_opt.models.ndof.resolve import matrix_model  # noqa: E402
from hybrid_opt.models.robots import FLEXIBLE_JOINT_STIFFNESS, arm_parameters, load_urdf  # noqa: E402

Q = [0.3, -0.5]
QS = "0.3,-0.5"


@pytest.fixture(scope="module")
def urdf2(tmp_path_factory):
    return write_urdf(tmp_path_factory.mktemp("urdf") / "chain2.urdf", 2)


@pytest.fixture(scope="module")
def pin_ref(urdf2):
    """M(q*), dg/dq (q*) and the tool's Jacobian, by pinocchio called directly."""
    model = pin.buildModelFromUrdf(urdf2)
    data = model.createData()
    q = np.array(Q)
    m = pin.crba(model, data, q)
    m = np.triu(m) + np.triu(m, 1).T
    dg = pin.computeGeneralizedGravityDerivatives(model, data, q)
    J = pin.computeFrameJacobian(model, data, q, model.getFrameId("tool"),
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return {"M": m, "G": np.array(dg), "J": np.array(J)}


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_arm_parameters_of_the_flexible_models(urdf2, pin_ref):
    arm = load_urdf(urdf2, "tool")
    lin = arm_parameters("flexible-ndof-linear", arm, Q)
    assert set(lin.overrides) == {"M"}
    np.testing.assert_allclose(lin.overrides["M"], pin_ref["M"], atol=1e-14)
    non = arm_parameters("flexible-ndof-nonlinear", arm, Q, (0, 0, 1))
    np.testing.assert_allclose(non.overrides["G"], (pin_ref["G"] + pin_ref["G"].T) / 2,
                               atol=1e-12)
    assert np.abs(pin_ref["G"]).max() > 1.0  # gravity matters at this configuration
    np.testing.assert_allclose(non.defaults["K_m"], FLEXIBLE_JOINT_STIFFNESS * np.eye(2))
    assert FLEXIBLE_JOINT_STIFFNESS == 24000.0  # the LWR's (6.5)
    np.testing.assert_allclose(non.ke_shape, np.outer(pin_ref["J"][2], pin_ref["J"][2]),
                               atol=1e-12)


def test_cli_derive_flexible_urdf_is_pinocchio(urdf2, pin_ref, capsys):
    code, out, err = _run(capsys, "derive", "flexible-ndof-nonlinear", "--urdf", urdf2,
                          "--q", QS, "--ee", "tool", "--format", "json")
    assert code == 0, err
    P = {k: np.array(v) for k, v in json.loads(out)["params"].items()}
    np.testing.assert_allclose(P["M"], pin_ref["M"], atol=1e-14)
    np.testing.assert_allclose(P["M_hat"], pin_ref["M"], atol=1e-14)
    np.testing.assert_allclose(P["G"], (pin_ref["G"] + pin_ref["G"].T) / 2, atol=1e-12)
    np.testing.assert_allclose(P["K_m"], 24000.0 * np.eye(2))
    # the joint stiffness is a parameter: --set replaces the default
    code, out, err = _run(capsys, "derive", "flexible-ndof-linear", "--urdf", urdf2, "--q", QS,
                          "--set", "K_m=30000", "--format", "json")
    assert code == 0, err
    P = {k: np.array(v) for k, v in json.loads(out)["params"].items()}
    np.testing.assert_allclose(P["K_m"], 30000.0 * np.eye(2))
    assert "G" not in P or np.all(P["G"] == 0)


def test_cli_stability_flexible_cartesian_is_scipys(urdf2, pin_ref, capsys):
    """rho of ``stability --urdf --ke-cartesian 0,0,1 --ke K`` against two scipy expm on the
    matrices at M = M(q*) (pinocchio), G = dg/dq, k_e = K J_z^T J_z."""
    n, delta, k = 0.5, 0.05, 2000.0
    code, out, err = _run(capsys, "stability", "flexible-ndof-nonlinear", "--urdf", urdf2,
                          "--q", QS, "--ee", "tool", "--preset", "6.5", "--ke-cartesian",
                          "0,0,1", "--delta", str(delta), "--n", str(n), "--ke", str(k),
                          "--json")
    assert code == 0, err
    rho = json.loads(out)["points"][0]["spectral_radius"]
    G = (pin_ref["G"] + pin_ref["G"].T) / 2
    ke = k * np.outer(pin_ref["J"][2], pin_ref["J"][2])
    m = matrix_model("flexible-ndof-nonlinear", dof=2, preset="6.5", k_e=ke,
                     overrides={"M": pin_ref["M"], "G": G, "K_m": 24000.0}).matrices
    a_dis = (m["S_ia"] @ scipy.linalg.expm(m["A_a"] * n * delta) @ m["S_ai"]
             @ scipy.linalg.expm(m["A_i"] * (1 - n) * delta))
    assert abs(rho - np.abs(np.linalg.eigvals(a_dis)).max()) < 1e-9
    # the arm matters: the model's default M = 3.6 I gives another rho
    code, out, _ = _run(capsys, "stability", "flexible-ndof-nonlinear", "--dof", "2",
                        "--preset", "6.5", "--delta", str(delta), "--n", str(n), "--ke",
                        str(k), "--json")
    assert code == 0
    assert abs(json.loads(out)["points"][0]["spectral_radius"] - rho) > 1e-3


def test_cli_design_flexible_urdf(urdf2, pin_ref, capsys):
    code, out, err = _run(capsys, "design", "flexible-ndof-linear", "--method", "moore-penrose",
                          "--urdf", urdf2, "--q", QS, "--preset", "6.5", "--n", "0.5",
                          "--ke-cartesian", "0,0,1", "--ke", "1000", "--desired", "combined",
                          "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["dof"] == 2 and np.array(doc["K_h"]).shape == (2, 8)
    np.testing.assert_allclose(np.array(doc["params"]["M"]), pin_ref["M"], atol=1e-14)
    from hybrid_opt.design.arms.flexible import flexible_ndof_gain

    ref = flexible_ndof_gain("flexible-ndof-linear", delta=0.05, n=0.5, desired="combined",
                             k_e=1000.0 * np.outer(pin_ref["J"][2], pin_ref["J"][2]),
                             dof=2, preset="6.5",
                             overrides={"M": pin_ref["M"], "K_m": 24000.0})
    np.testing.assert_allclose(np.array(doc["K_h"]), ref.K_h, rtol=1e-9, atol=1e-9)


def test_cli_flexible_moore_penrose_with_dof(capsys):
    code, out, err = _run(capsys, "design", "flexible-ndof-linear", "--method", "moore-penrose",
                          "--dof", "3", "--n", "0.5", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert np.array(doc["K_h"]).shape == (3, 12) and doc["spectral_radius_closed"] < 1


def test_cli_simulate_flexible_urdf(urdf2, capsys):
    code, out, err = _run(capsys, "simulate", "flexible-ndof-nonlinear", "--urdf", urdf2,
                          "--q", QS, "--preset", "6.5", "--x-init", "0.01", "--duration",
                          "0.02", "--n", "0.5", "--delta", "0.01", "--json")
    assert code == 0, err
    doc = json.loads(out)
    # positions as offsets from q* (as --x-init is given), stated in the JSON; the virtual
    # equilibrium is q* itself
    assert doc["joint_positions"] == {"convention": "offsets from q_star", "q_star": Q}
    assert doc["params"]["x0"] == [0.0, 0.0]
    np.testing.assert_allclose(doc["params"]["x_init"], [0.01, 0.01])
    np.testing.assert_allclose([doc["states"]["q_1"][0], doc["states"]["q_2"][0]], 0.01)
    np.testing.assert_allclose(np.array(doc["params"]["K_m"]), 24000.0 * np.eye(2))


def test_cli_lyapunov_urdf_certifies(urdf2, capsys):
    code, out, err = _run(capsys, "design", "rigid-ndof-linear", "--method", "lyapunov",
                          "--urdf", urdf2, "--q", QS, "--n", "0.5", "--ke-cartesian", "0,0,1",
                          "--ke", "1000", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["certified"] is True and np.array(doc["P"]).shape == (8, 8)


@pytest.mark.parametrize("argv, words", [
    (["design", "rigid-ndof-linear", "--method", "eigen-match", "--dof", "3"],
     "no free reset input: its reset (4.21)-(4.22)"),
    (["design", "rigid-ndof-nonlinear", "--method", "moore-penrose"], "reset (4.64)"),
    (["design", "rigid-ndof-linear", "--method", "gamma"],
     "use --method moore-penrose (frees edot_d, keeping (4.21)"),
    (["design", "rigid-ndof-linear", "--method", "moore-penrose", "--desired", "passive"],
     "the desired behaviour is the impedance (4.2)"),
    (["design", "rigid-ndof-linear", "--method", "moore-penrose", "--plot", "{tmp}/k.png"],
     "--plot is not available for the N-DOF Moore-Penrose design"),
    (["design", "rigid-ndof-linear", "--method", "bounded", "--u-max", "1"],
     "no free reset input"),
    (["design", "rigid-ndof-linear", "--method", "lyapunov", "--gain", "moore-penrose"],
     "no free reset input"),
    (["design", "rigid-ndof-linear", "--method", "montecarlo", "--urdf", "{urdf}"],
     "supports the 1-DOF models"),
    (["design", "rigid-ndof-linear", "--method", "robust", "--urdf", "{urdf}"],
     "robust design is for the 1-DOF models"),
    (["design", "rigid-1dof-pd", "--method", "moore-penrose", "--urdf", "{urdf}"],
     "apply to rigid-ndof-linear"),
    (["derive", "flexible-ndof-linear", "--urdf", "{urdf}", "--q", "0.1"], "has 2 joints"),
    (["stability", "flexible-ndof-nonlinear", "--urdf", "{urdf}", "--ee", "hand",
      "--ke-cartesian", "0,0,1", "--delta", "0.05", "--n", "0.5", "--ke", "1"],
     "no link or frame"),
    (["design", "flexible-ndof-linear", "--method", "moore-penrose", "--urdf",
      "{tmp}/massless.urdf"], "not symmetric positive definite"),
    (["simulate", "flexible-ndof-nonlinear", "--urdf", "{tmp}/garbage.urdf"],
     "does not parse as a URDF"),
    (["design", "flexible-ndof-linear", "--method", "moore-penrose", "--urdf", "{urdf}",
      "--dof", "3"], "contradicts"),
])
def test_bad_input_one_line_exit_2(urdf2, tmp_path, capsys, argv, words):
    (tmp_path / "garbage.urdf").write_text("<robot name='x'><link name='a'></robot")
    write_urdf(tmp_path / "massless.urdf", 2, masses=(2.0, 0.0))
    code, out, err = _run(capsys, *[a.format(tmp=tmp_path, urdf=urdf2) for a in argv])
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and words in err, err
