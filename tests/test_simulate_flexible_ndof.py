"""The flexible-arm simulator (:mod:`hybrid_opt.simulate.flexible_ndof`).

* linear model, N = 2, with a Moore-Penrose switch gain: the simulated impedance state
  at ``t = k delta`` is ``A_closed^k X_i(0)`` of the design (the laws integrated by RK4
  against the matrix route's maps), and ``tau_m`` is continuous at every reset;
* two-link arm with gravity: the run approaches the linearisation as the offset shrinks
  (the deviation is of second order: ten times smaller offset, ten times smaller relative
  deviation), and the arm's own M, g derivatives are those of the closed form;
* a pinocchio arm read from a URDF the test writes (the planar two-link arm as point-like
  masses) has the closed form's M(q), C(q, qdot), g(q), dg/dq;
* bad options are one line.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("hybrid_opt.models.ndof.resolve")

from hybrid_opt.design.arms.flexible import flexible_ndof_gain  # noqa: E402
from hybrid_opt.simulate.arms import TwoLinkArm, pinocchio_arm  # noqa: E402
from hybrid_opt.simulate.flexible_ndof import (  # noqa: E402
    FlexibleSimulationError,
    arm_overrides,
    simulate_flexible_ndof,
)

DELTA, N = 0.01, 0.5
PER = 100  # steps per period at dt = 1e-4


def test_linear_run_follows_the_closed_period_map():
    g = flexible_ndof_gain(delta=DELTA, n=N, k_e=[800.0, 1500.0], dof=2)
    run = simulate_flexible_ndof("flexible-ndof-linear", n=N, delta=DELTA, duration=0.06,
                                 k_e=[800.0, 1500.0], k_h=g.K_switch, dof=2,
                                 offset=[0.05, -0.02])
    assert run.resets == 6 and run.mode[0] == 0 and run.mode[PER // 2] == 1
    X0 = run.X_i[0]
    for k in range(1, 7):
        pred = np.linalg.matrix_power(g.A_closed, k) @ X0
        assert np.abs(run.X_i[k * PER] - pred).max() <= 1e-8 * np.abs(X0).max()
    # a wrong gain is seen
    bad = simulate_flexible_ndof("flexible-ndof-linear", n=N, delta=DELTA, duration=0.02,
                                 k_e=[800.0, 1500.0], k_h=1.01 * g.K_switch, dof=2,
                                 offset=[0.05, -0.02])
    pred = np.linalg.matrix_power(g.A_closed, 2) @ X0
    assert np.abs(bad.X_i[2 * PER] - pred).max() > 1e-6 * np.abs(X0).max()
    # tau_m continuous across each switch (one step apart: the jump is O(dt))
    for k in np.flatnonzero(np.diff(run.mode) == 1):
        step = np.abs(run.tau_m[k + 2] - run.tau_m[k + 1]).max()
        assert np.abs(run.tau_m[k + 1] - run.tau_m[k]).max() <= 3 * step + 1e-9


def test_gravity_run_tends_to_the_linearisation():
    arm, qs = TwoLinkArm(), np.array([0.3, 0.5])
    over = {**arm_overrides(arm, qs), "K_m": 24000.0}
    g = flexible_ndof_gain("flexible-ndof-nonlinear", delta=DELTA, n=N, k_e=1000.0, dof=2,
                           overrides=over)
    errs = []
    for off in (1e-4, 1e-5):
        run = simulate_flexible_ndof(n=N, delta=DELTA, duration=0.02, arm=arm, q_star=qs,
                                     k_e=1000.0, k_h=g.K_switch, offset=off)
        X0 = run.X_i[0]
        pred = np.linalg.matrix_power(g.A_closed, 2) @ X0
        errs.append(np.abs(run.X_i[2 * PER] - pred).max() / np.abs(X0).max())
    assert errs[1] < 1e-3
    assert 7 < errs[0] / errs[1] < 13  # second order in the offset
    # the static start holds gravity: theta(0) - q(0) = K_m^-1 g(q(0))
    q_init = run.q[0]
    np.testing.assert_allclose(24000.0 * (run.theta[0] - q_init), arm.gravity(q_init),
                               rtol=1e-12)
    # the closed form's dg/dq
    h = 1e-6
    fd = np.column_stack([(arm.gravity(qs + h * e) - arm.gravity(qs - h * e)) / (2 * h)
                          for e in np.eye(2)])
    np.testing.assert_allclose(arm.gravity_jacobian(qs), fd, rtol=1e-7)


URDF = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <link name="link1"><inertial><origin xyz="{l1} 0 0"/><mass value="{m1}"/>
    <inertia ixx="1e-9" iyy="1e-9" izz="1e-9" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="link2"><inertial><origin xyz="{l2} 0 0"/><mass value="{m2}"/>
    <inertia ixx="1e-9" iyy="1e-9" izz="1e-9" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="{l1} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="10"/></joint>
</robot>
"""


def test_pinocchio_arm_from_a_urdf_is_the_two_link_arm(tmp_path):
    pytest.importorskip("pinocchio")
    ref = TwoLinkArm()
    path = tmp_path / "two_link.urdf"
    path.write_text(URDF.format(l1=ref.l_1, l2=ref.l_2, m1=ref.m_1, m2=ref.m_2))
    arm = pinocchio_arm(str(path))
    assert arm.dof == 2
    rng = np.random.default_rng(7)
    for _ in range(3):
        q, qd = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
        np.testing.assert_allclose(arm.mass(q), ref.mass(q), rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(arm.gravity(q), ref.gravity(q), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(arm.coriolis(q, qd) @ qd, ref.coriolis(q, qd) @ qd,
                                   rtol=1e-6, atol=1e-7)
        np.testing.assert_allclose(arm.gravity_jacobian(q), ref.gravity_jacobian(q),
                                   rtol=1e-9, atol=1e-9)


def test_bad_urdf_is_one_line(tmp_path):
    pytest.importorskip("pinocchio")
    from hybrid_opt.simulate.arms import ArmError

    path = tmp_path / "bad.urdf"
    path.write_text("<robot name='x'><link")
    with pytest.raises(ArmError, match="does not parse") as exc:
        pinocchio_arm(str(path))
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"controller": "pid"}, "controller must be one of"),
    ({"model": "rigid-ndof-linear"}, "model must be one of"),
    ({"model": "flexible-ndof-linear", "arm": TwoLinkArm()}, "has no arm"),
    ({"k_h": np.zeros((2, 7))}, r"k_h must be 2 x 8"),
    ({"q_star": [0.1, 0.2, 0.3]}, "q_star must be one number or 2"),
    ({"dof": 3}, "does not match the arm"),
])
def test_bad_options(kwargs, match):
    args = dict(n=N, delta=DELTA, duration=0.001) | kwargs
    with pytest.raises(FlexibleSimulationError, match=match):
        simulate_flexible_ndof(**args)


def test_cli_route_and_digital_loop():
    """simulate() dispatches the flexible models; a sampled loop at a fine sample time
    follows the continuous run, the ideal run is the desired impedance."""
    from hybrid_opt.simulate import simulate

    kw = dict(n=N, delta=0.002, k_e=1000.0, duration=0.02, dt=1e-4, preset="6.5",
              overrides=None)
    cont = simulate("flexible-ndof-nonlinear", controller="hybrid", sample_time=0.0, **kw)
    samp = simulate("flexible-ndof-nonlinear", controller="hybrid", sample_time=1e-4, **kw)
    ideal = simulate("flexible-ndof-nonlinear", controller="ideal", sample_time=0.0, **kw)
    assert set(cont.states) >= {"q_1", "q_2", "theta_1", "q_d_2", "qdot_d_2"}
    assert cont.force.shape == (2, cont.t.size) and cont.control.shape == (2, cont.t.size)
    q_c, q_s = cont.states["q_1"], samp.states["q_1"]
    assert 1e-9 < np.abs(q_s - q_c).max() < 1e-2 * np.abs(q_c - q_c[0]).max()
    assert ideal.metrics["rms_vs_ideal"] == 0.0 and cont.metrics["rms_vs_ideal"] > 0
    with pytest.raises(FlexibleSimulationError, match="option noise is not available"):
        simulate("flexible-ndof-nonlinear", controller="hybrid", noise=0.1, **kw)
