"""The MuJoCo validation (hybrid_opt.validate): scenes, the contact calibration, the fit,
short runs against rho(Phi), and bad input. Skipped without the extra ``[mujoco]``."""

from __future__ import annotations

import copy
import importlib.util
import json
import sys

import numpy as np
import pytest
from robot_data import has_example_robot_data

mujoco = pytest.importorskip("mujoco", reason="the optional extra [mujoco] is not installed "
                                              "(pip install -e '.[mujoco]')")

from hybrid_opt.cli import main  # noqa: E402
from hybrid_opt.digital.lifted import lifted_map  # noqa: E402
from hybrid_opt.validate import MuJoCoMissingError, ValidateInputError, mujoco_run  # noqa: E402
from hybrid_opt.validate.calibration import press  # noqa: E402
from hybrid_opt.validate.fit import growth_rate  # noqa: E402
from hybrid_opt.validate.scenes import flexible_scene, rigid_scene  # noqa: E402


def _has_panda() -> bool:
    return has_example_robot_data() and importlib.util.find_spec("pinocchio") is not None


needs_panda = pytest.mark.skipif(not _has_panda(), reason="example-robot-data / pinocchio "
                                                          "not installed (extra [robots])")


@pytest.mark.parametrize("k_e", [1e3, 1e5])
def test_press_gives_the_requested_stiffness(k_e):
    sc = rigid_scene(4.0, k_e, physics_dt=1e-4)  # 4 kg: body_invweight0 = 1/4
    pr = press(sc)
    assert pr.ok and abs(pr.error) < 1e-6
    assert pr.sensor == pytest.approx(pr.force, rel=1e-6)  # the touch sensor reads the push
    # the naive solref (stiffness, 0) is not k_e N/m (here 4 k_e): the calibration makes it
    naive = copy.copy(sc)
    naive.model = copy.copy(sc.model)
    naive.model.pair_solref[0] = (-k_e, 0.0)
    assert press(naive).measured / k_e == pytest.approx(4.0, rel=1e-3)


def test_flexible_scene_couples_link_and_motor():
    sc = flexible_scene(3.6, 1.53, 2.2e4, 1e4, physics_dt=1e-5)
    assert press(sc).ok
    d = mujoco.MjData(sc.model)
    d.qpos[sc.qadr] = [0.0, 1e-3]  # motor 1 mm ahead of the link: spring force on both
    mujoco.mj_forward(sc.model, d)
    assert d.qfrc_passive[sc.vadr] == pytest.approx([2.2e4 * 1e-3, -2.2e4 * 1e-3])


def test_fit_recovers_a_known_map():
    rng = np.random.default_rng(1)
    V = rng.standard_normal((4, 4))
    A = V @ np.diag([0.9, -0.5, 0.3, 0.1]) @ np.linalg.inv(V)
    S = [rng.standard_normal(4)]
    for _ in range(30):
        S.append(A @ (S[-1] - 2.0) + 2.0)  # a fixed point at 2: removed by the differences
    assert growth_rate(np.array(S))["rate"] == pytest.approx(0.9, rel=1e-8)


@pytest.mark.parametrize("delay, stable", [(0.001, True), (0.002, False)])
def test_rigid_growth_rate_matches_rho_phi(delay, stable):
    r = mujoco_run("rigid-1dof", preset="2.33", n=0.2, delta=0.05, k_e=1e4, delay=delay,
                   periods=15, calibrate=False)
    ref = lifted_map("rigid-1dof", preset="2.33", n=0.2, delta=0.05, k_e=1e4,
                     sample_time=1e-3, delay=delay).spectral_radius
    assert r.rho_phi == pytest.approx(ref, rel=1e-12)
    assert r.growth_rate == pytest.approx(ref, rel=5e-3)
    assert r.observed_stable is stable and r.predicted_stable is stable
    s = json.loads(r.to_json())
    assert s["agree"] is True and len(s["traces"]["t"]) == len(r.t) > 0


@pytest.mark.parametrize("n, delay", [(0.8, 0.001), (0.2, 0.001)])
def test_lwr_joint_free_space_matches_rho_phi(n, delay):
    r = mujoco_run("lwr-joint", n=n, delta=0.05, delay=delay, periods=12)
    ref = lifted_map("lwr-joint", n=n, delta=0.05, sample_time=1e-3,
                     delay=delay).spectral_radius
    assert r.growth_rate == pytest.approx(ref, rel=1e-3)  # 0.918 stable, 1.697 unstable
    assert r.observed_stable is (ref < 1) and "measured" not in r.calibration


def test_unstable_run_stops_where_contact_is_lost():
    r = mujoco_run("rigid-1dof", preset="2.33", n=0.5, delta=0.05, k_e=1e4, delay=0.001,
                   periods=10, calibrate=False)
    assert r.rho_phi > 10 and r.stop == "contact lost" and not r.observed_stable
    assert r.t[-1] < r.stop_at


@pytest.mark.slow
def test_flexible_growth_rate_matches_rho_phi():
    r = mujoco_run("flexible-1dof-pd", n=0.4, delta=0.025, k_e=1e4, sample_time=1e-4,
                   periods=8, calibrate=False)
    assert r.physics_dt == pytest.approx(1e-5)
    assert r.growth_rate == pytest.approx(r.rho_phi, rel=5e-3)


@needs_panda
@pytest.mark.slow
def test_panda_scene_inertia_and_calibration():
    from hybrid_opt.models.robots import PANDA_Q, panda
    from hybrid_opt.validate.arm_scene import arm_scene, inertia_check

    arm = panda()
    sc = arm_scene(arm, PANDA_Q, 1e4, physics_dt=1e-4)
    assert sc.model.nv == 7 and sc.model.nu == 7
    chk = inertia_check(sc, np.array(PANDA_Q))  # MuJoCo's M(q) against pinocchio's crba
    assert chk["max_rel_difference"] < 1e-10
    assert chk["z_mass_contact"] == pytest.approx(chk["z_mass_pinocchio_in_contact"],
                                                  rel=1e-9)
    assert press(sc).ok


@needs_panda
@pytest.mark.slow
def test_load_stiffness_is_the_derivative_of_the_contact_torque():
    from hybrid_opt.models.robots import PANDA_Q, panda
    from hybrid_opt.validate.arm_scene import load_stiffness

    arm, q, F, h = panda(), np.array(PANDA_Q), 500.0, 1e-6
    K = load_stiffness(arm, q, F)  # from the tool height's second differences
    # independent path: differences of pinocchio's frame Jacobian, d(J_z^T F)/dq
    D = np.column_stack([(arm.jacobian(q + h * e)[2] - arm.jacobian(q - h * e)[2]) * F / (2 * h)
                         for e in np.eye(7)])
    assert np.abs(K - D).max() < 1e-4 * np.abs(D).max()


@needs_panda
@pytest.mark.slow
def test_panda_short_run_reports_rho():
    r = mujoco_run("rigid-ndof-nonlinear", robot="panda", n=0.5, delta=0.05, k_e=1e4,
                   periods=3, calibrate=False)
    assert r.stop is None and r.rho_adis is not None and r.t.size == 150
    assert r.rho_phi_note is None and r.rho_phi == pytest.approx(0.722062, rel=1e-5)
    assert np.all(-r.force > 0)  # in contact all along


def test_cli_bad_input_is_one_line(capsys):
    for argv, word in ((["validate", "flexible-ndof-linear"], "covers"),
                       (["validate", "lwr-joint", "--ke", "1"], "free-space"),
                       (["validate", "rigid-1dof", "--ke", "1", "--force", "10"], "radius"),
                       (["validate", "rigid-1dof", "--physics-dt", "3e-4"], "divide"),
                       (["validate", "rigid-ndof-nonlinear"], "--robot")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and word in err, err


def test_missing_extra_names_the_install(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(MuJoCoMissingError, match=r"\.\[mujoco\]"):
        mujoco_run("rigid-1dof", n=0.5, delta=0.05, k_e=1e3)
    assert main(["validate", "rigid-1dof"]) == 2
    assert "pip install" in capsys.readouterr().err
    assert issubclass(MuJoCoMissingError, ValidateInputError)


def test_cli_point_writes_json_csv_plot(tmp_path, capsys):
    out = tmp_path / "run.json"
    assert main(["validate", "rigid-1dof-pd", "--preset", "3.26", "--n", "1", "--ke", "1e5",
                 "--periods", "6", "--json", str(out), "--csv", str(tmp_path / "run.csv"),
                 "--plot", str(tmp_path / "run.png")]) == 0
    d = json.loads(out.read_text())
    assert d["calibration"]["within_1_percent"] and d["predicted_stable"] is False
    assert (tmp_path / "run.png").stat().st_size > 1000
    assert (tmp_path / "run.csv").read_text().startswith("t,position,force,command_1")
