"""One validation point of an arm: the joint-space hybrid law of ``rigid-ndof-nonlinear``
(4.37), (4.39), (4.41) with the arm's own ``M(q)``, ``C(q, qdot)``, ``g(q)`` on MuJoCo's arm.

The controller is :func:`hybrid_opt.simulate.ndof_steps.sampled_step` on the arm's
:class:`~hybrid_opt.models.robots.ArmPlant` about ``q*`` (the simulator's step; its
coordinates are offsets ``e = q - q*``), with the environment the controller knows,
``K_e = k_e J_z^T J_z`` at ``q*`` (``--ke-cartesian 0,0,1``: a table of ``k_e`` N/m along
z). It measures ``q``, ``qdot`` from MuJoCo and the contact force from the tool's touch
sensor, mapped to the joints as ``tau_ext = J_z(q)^T F`` with the arm's own Jacobian
(pinocchio), i.e. what a wrist force sensor and the kinematics give.

The table top is ``F / k_e`` above the tool's lowest point at ``q*``, so that the tool
rests in it at ``q*`` itself, the linearisation point of the predictions: the spring the
controller knows is ``tau_ext = -K_e (e - e_t)`` with ``e_t`` the least-norm joint offset
that lifts the tool to the table top, and the virtual equilibrium ``q_0 = -K_theta^-1 K_e
e_t`` makes ``e = 0`` the rest of the desired impedance (4.36). The run starts at rest at
``e = ARM_EPSILON (e_t + |e_t| xi)``, ``xi`` a seeded standard normal vector (every joint
perturbed: the fit sees every mode). ``ARM_EPSILON = 1e-4``, smaller than the 1-DOF
models' 1 %: the arm's loop is linear only to second order, and at 1 % of the contact depth
its quadratic residue (about 1e-4 of the signal) puts spurious modes into the fit. The
reference filter (4.41) of the step is integrated by one RK4 step per sample.
"""

from __future__ import annotations

import numpy as np

from hybrid_opt.digital.lifted import schedule
from hybrid_opt.models.robots import ArmPlant
from hybrid_opt.simulate.ndof_laws import ndof_laws
from hybrid_opt.simulate.ndof_steps import reference_linearisation, sampled_step
from hybrid_opt.simulate.run import zoh_discretisation
from hybrid_opt.validate.arm_scene import ARM_RADIUS, arm_scene
from hybrid_opt.validate.controller import DigitalController
from hybrid_opt.validate.engine import ValidateInputError, require_mujoco
from hybrid_opt.validate.fit import growth_rate
from symbolic.numeric import resolve

__all__ = ["ARM_MODEL", "arm_vectors", "run_arm"]

ARM_MODEL = "rigid-ndof-nonlinear"
#: the initial state's relative distance from the rest of the arm (module doc)
ARM_EPSILON = 1e-4


class _Seeded:
    """The initial perturbation's generator, fresh (seed 0) at every draw: reproducible."""

    def standard_normal(self, size: int) -> np.ndarray:
        return np.random.default_rng(0).standard_normal(size)


PERTURB = _Seeded()


def arm_vectors(laws, k_e: float, shape: np.ndarray, preset: str | None, overrides: dict,
                q0: np.ndarray, m_hat: float = 1.0, g: float = 9.81) -> tuple[dict, np.ndarray,
                                                                              np.ndarray]:
    """The step's ``p`` and ``s`` (:mod:`hybrid_opt.simulate.ndof_steps`) for the arm:
    the model's matrices (``K_e = k_e shape``), ``q_0``, ``m_hat``, gravity ``g`` for the
    plant and the controller (compensated); no friction, no saturation, rest at 0.

    Parameters
    ----------
    laws : NdofLaws
        The arm model's laws (``dof``, ``spec``, ``param_names``, ``arm_names``).
    k_e : float
        Table stiffness along z (N/m).
    shape : numpy.ndarray
        The ``(N, N)`` joint-space shape of the spring: ``K_e = k_e shape`` (``J_z^T J_z`` at
        ``q*`` for a table, the spring (4.44)).
    preset : str or None
        Parameter preset of the model (None: its default).
    overrides : dict
        Parameter overrides (``k_e`` is replaced).
    q0 : numpy.ndarray
        The ``N`` joint offsets ``q_0`` of the desired impedance.
    m_hat : float
        Relative mass estimate of the controller (1: exact).
    g : float
        Gravity (m/s^2) of the plant and of the controller's compensation.
    """
    n = laws.dof
    over = dict(overrides)
    over["k_e"] = k_e * shape
    values = resolve(laws.spec, preset, over)
    arm = {"g": g, "g_controller": g}
    p = [np.asarray(values[nm], dtype=float).ravel() for nm in laws.param_names]
    p += [q0, [m_hat], [arm[k] for k in laws.arm_names]]
    s = np.concatenate([np.asarray(values["k_e"], dtype=float).ravel(), np.zeros(n),
                        [0.0, 0.0, np.inf]])
    return values, np.concatenate([np.asarray(a, dtype=float).ravel() for a in p]), s


def run_arm(arm, q_star, *, n: float, delta: float, k_e: float, sample_time: float,
            delay: float, preset: str | None, physics_dt: float, periods: int,
            integrator: str, force: float | None, radius: float = ARM_RADIUS,
            m_hat: float = 1.0, urdf=None, **params) -> dict:
    """One point of the arm (module doc): traces, fit and the scene.

    Parameters
    ----------
    arm : Arm
        The arm (:class:`hybrid_opt.models.robots.Arm`), linearised at ``q_star``.
    q_star : array_like
        The ``N`` joint angles (rad) of the contact configuration ``q*``.

    n : float
        Admittance fraction of the period (2.13).
    delta : float
        Switching period (s).
    k_e : float
        Table stiffness (N/m, along z), > 0.
    sample_time : float
        Controller period (s).
    delay : float
        Sensor delay (s, whole samples).
    preset : str or None
        Parameter preset of the model (None: its default).
    physics_dt : float
        MuJoCo's step (s); it must divide ``sample_time``.
    periods : int
        Switching periods to run (the run stops earlier where contact is lost).
    integrator : str
        MuJoCo's integrator (``"RK4"``, ``"Euler"``, ...).
    force : float or None
        Steady contact force (N); None: the one a quarter of the tool radius deep.
    radius : float
        Tool sphere radius (m); the penetration ``force / k_e`` must stay below it.
    m_hat : float
        Relative mass estimate of the controller (1: exact).
    urdf : str or pathlib.Path or None
        The arm's URDF for the MuJoCo scene (None: the Panda's).
    **params
        Parameter overrides of the model (``K_p``, ``k_h``, ...).
    """
    mj = require_mujoco()
    sch = schedule(delta, n, sample_time, delay)
    if not k_e > 0:
        raise ValidateInputError("k_e must be > 0: the tool presses on a table of k_e N/m")
    substeps = int(round(sample_time / physics_dt))
    if substeps < 1 or abs(substeps * physics_dt - sample_time) > 1e-9 * sample_time:
        raise ValidateInputError(f"physics_dt = {physics_dt:g} s must divide sample_time = "
                                 f"{sample_time:g} s into whole steps")
    F = k_e * radius / 4 if force is None else float(force)
    pen = F / k_e
    if not (F > 0 and pen < radius):
        raise ValidateInputError(
            f"a contact force of {F:g} N on k_e = {k_e:g} N/m is {pen:g} m deep, beyond the "
            f"tool radius {radius:g} m: the tool sphere cannot hold it; give a smaller force")
    q_star = np.asarray(q_star, dtype=float)
    plant = ArmPlant(arm, tuple(float(v) for v in q_star))
    laws = ndof_laws(ARM_MODEL, arm.dof, plant)
    dof = arm.dof
    Jz = arm.jacobian(q_star)[2]
    shape = np.outer(Jz, Jz)
    e_t = pen * Jz / (Jz @ Jz)  # least-norm offset lifting the tool to the table top
    values0, _, _ = arm_vectors(laws, k_e, shape, preset, params, np.zeros(dof), m_hat)
    Kt = np.asarray(values0["K_theta"], dtype=float)
    K = k_e * shape
    q0 = -np.linalg.solve(Kt, K @ e_t)
    values, p, s = arm_vectors(laws, k_e, shape, preset, params, q0, m_hat)
    s[dof * dof:dof * dof + dof] = e_t  # the spring's rest
    scene = arm_scene(arm, q_star, k_e, physics_dt=physics_dt, integrator=integrator,
                      radius=radius, urdf=urdf, depth=pen)
    step = sampled_step(ARM_MODEL, dof, sample_time, 1, "rk4", sch.delay, True, plant)
    # the step's plant part of e is not used (MuJoCo is the plant); its second half is the
    # admittance filter's exact ZOH under the held force, as the simulator and Phi run it
    ar, br, cr = (np.array(m) for m in reference_linearisation(ARM_MODEL, dof, plant)(p))
    e = np.concatenate([np.zeros(2 * dof * (3 * dof + 1)),
                        zoh_discretisation(ar, br, cr, sample_time)])
    # every joint perturbed (seeded), so that the fit sees every mode, not only those the
    # direction e_t excites
    e0 = ARM_EPSILON * (e_t + np.linalg.norm(e_t) * PERTURB.standard_normal(dof))
    z0 = np.concatenate([e0, np.zeros(dof)])
    f0 = -K @ (e0 - e_t)
    X0 = np.concatenate([z0, z0, np.zeros(dof), f0, np.tile(np.concatenate([z0, f0]),
                                                           sch.delay)])
    ctrl = DigitalController(step, X0, p, s, e, 2 * dof, 2 * dof, dof,
                             lambda z: -K @ (z[:dof] - e_t))
    data = mj.MjData(scene.model)
    data.qpos[scene.qadr] = q_star + e0
    total = sch.samples * int(periods)
    t, zs, fs, us, boundary = [], [], [], [], []
    stop, stop_at = None, None
    for k in range(total):
        mj.mj_forward(scene.model, data)
        q = data.qpos[scene.qadr]
        z = np.concatenate([q - q_star, data.qvel[scene.vadr]])
        touch = scene.normal_force(data)
        if k % sch.samples == 0:
            boundary.append(np.concatenate([z, ctrl.buffer]))
        if touch == 0.0 and k > 0:
            stop, stop_at = "contact lost", k * sample_time
            break
        depth = scene.info["table_top"] - (data.xpos[scene.tool][2] - radius)
        if depth > radius:
            stop, stop_at = "deeper than the tool radius", k * sample_time
            break
        tau_ext = arm.jacobian(q)[2] * touch
        phase = k % sch.samples
        mode = int(phase >= sch.impedance)
        u = ctrl.update(z, tau_ext, mode, bool(sch.admittance and phase == sch.impedance))
        t.append(k * sample_time)
        zs.append(z)
        fs.append(-touch)
        us.append(u.copy())
        scene.set_command(data, u)
        mj.mj_step(scene.model, data, substeps)
    S = np.array(boundary)
    if stop is not None and len(S) and round(stop_at / sample_time) % sch.samples == 0:
        S = S[:-1]
    return {"scene": scene, "schedule": sch, "substeps": substeps, "t": np.array(t),
            "z": np.array(zs), "force": np.array(fs), "command": np.array(us),
            "boundary_states": S, "fit": growth_rate(S), "stop": stop, "stop_at": stop_at,
            "penetration": pen, "force_steady": F, "values": values, "k_e": k_e,
            "q0": q0, "shape": shape, "Jz": Jz, "e_t": e_t,
            "coords": laws.coord_names}
