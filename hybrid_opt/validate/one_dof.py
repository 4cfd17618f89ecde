"""One validation point: the project's digital controller on a MuJoCo plant (1-DOF models).

:func:`run_1dof` builds the scene (:mod:`hybrid_opt.validate.scenes`) with the contact
calibrated to ``k_e`` N/m (:mod:`hybrid_opt.validate.calibration`), starts the tool at rest
in contact near the loop's equilibrium (every plant position ``(1 - EPSILON)`` times its
value at the static equilibrium of the desired impedance, which is the loop's fixed point),
and runs the controller (:class:`hybrid_opt.validate.controller.DigitalController`) at the
sample time ``T_s`` for ``periods`` switching periods, MuJoCo stepping ``T_s / physics_dt``
times per sample under the held command. Samples follow the convention of
:mod:`hybrid_opt.digital.lifted`: a period starts at a sample, ``P_i`` impedance samples,
then ``P_a`` admittance samples, the reset at the first of them.

The run stops where the tool leaves the table (the touch sensor reads 0 after contact) or
sinks deeper than the tool radius; the growth rate is fitted
(:func:`hybrid_opt.validate.fit.growth_rate`) on the period boundaries before that.
"""

from __future__ import annotations

import numpy as np

from hybrid_opt.digital.discretise import sample_vector
from hybrid_opt.digital.lifted import (
    SampledLoop,
    active_states,
    lifted_map,
    sampled_loop,
    schedule,
    state_size,
    stiffness_arg,
)
from hybrid_opt.digital.steps import sampled_step
from hybrid_opt.validate.controller import DigitalController
from hybrid_opt.validate.engine import ValidateInputError, require_mujoco
from hybrid_opt.validate.fit import growth_rate
from hybrid_opt.validate.scenes import DEFAULT_RADIUS, flexible_scene, lwr_scene, rigid_scene

__all__ = ["MODELS_1DOF", "EPSILON", "run_1dof", "steady_penetration"]

#: 1-DOF models with a MuJoCo scene: the rigid body and the flexible joint in contact
MODELS_1DOF = {"rigid-1dof": "rigid", "rigid-1dof-pd": "rigid", "rigid-1dof-measured": "rigid",
               "flexible-1dof": "flexible", "flexible-1dof-pd": "flexible",
               "flexible-1dof-measured": "flexible", "lwr-joint": "lwr"}
#: the initial state's relative distance from the equilibrium (module doc)
EPSILON = 0.01
#: lwr-joint (free space): the initial link and motor angles off the equilibrium (rad)
LWR_OFFSET = 1e-3
#: lwr-joint: the run (and the fit) stops this far off the equilibrium (rad), where the
#: gravity's sin q is 0.04 % off its linearisation
LWR_LINEAR = 0.05


def steady_penetration(values: dict, x0: float, k_e: float) -> float:
    """The static equilibrium of the desired impedance (2.2) on the spring (2.35):
    ``K_theta (x_0 - x) = k_e x``, ``x = K_theta x_0 / (K_theta + k_e)``.

    Parameters
    ----------
    values : dict
        The model's resolved parameters (``K_theta``, N/m).
    x0 : float
        The desired impedance's rest ``x_0`` (m).
    k_e : float
        Environment stiffness (N/m).
    """
    return values["K_theta"] * x0 / (values["K_theta"] + k_e)


def _equilibrium(kind: str, values: dict, pen: float, k_e: float) -> np.ndarray:
    if kind == "rigid":
        return np.array([pen])
    return np.array([pen, pen + k_e * pen / values["K_m"]])  # K_m (y - x) = k_e x


def _substeps(sample_time: float, physics_dt: float) -> int:
    substeps = sample_time / physics_dt
    if abs(substeps - round(substeps)) > 1e-9 * substeps or round(substeps) < 1:
        raise ValidateInputError(f"physics_dt = {physics_dt:g} s must divide sample_time = "
                                 f"{sample_time:g} s into whole steps")
    return int(round(substeps))


def _run_lwr(model: str, lp: SampledLoop, sch, a: dict) -> dict:
    """``lwr-joint`` in free space about its equilibrium (``lp.z_lin``, gravity
    compensated): both angles start :data:`LWR_OFFSET` off it; no contact, no force."""
    mj = require_mujoco()
    sample_time, substeps = a["sample_time"], _substeps(a["sample_time"], a["physics_dt"])
    values = dict(lp.values)
    laws = lp.laws
    p, s = lp.at(None)
    scene = lwr_scene(values["m"], values["B"], values["K_m"], values["D_m"],
                      values["g_0"], physics_dt=a["physics_dt"], integrator=a["integrator"])
    step = sampled_step(model, sample_time, 1, "rk4", sch.delay, True)
    e = sample_vector(model, lp.z_lin, p, s, sample_time, False)
    half = laws.nz // 2
    z0 = lp.z_lin.copy()
    z0[:half] += LWR_OFFSET
    X0 = np.concatenate([z0, [z0[0], 0.0], [lp.u_lin, 0.0],
                         np.tile(np.concatenate([z0, [0.0]]), sch.delay)])
    ctrl = DigitalController(step, X0, p, s, e, laws.nz, laws.nw, 1, lambda z: 0.0)
    data = mj.MjData(scene.model)
    data.qpos[scene.qadr] = z0[:half]
    t, zs, us, boundary = [], [], [], []
    stop, stop_at = None, None
    for k in range(sch.samples * int(a["periods"])):
        mj.mj_forward(scene.model, data)
        z = scene.state(data)
        if k % sch.samples == 0:
            boundary.append(np.concatenate([z, ctrl.buffer]))
        if np.abs(z[:half] - lp.z_lin[:half]).max() > LWR_LINEAR:
            stop, stop_at = f"{LWR_LINEAR:g} rad off the equilibrium", k * sample_time
            break
        phase = k % sch.samples
        u = ctrl.update(z, 0.0, int(phase >= sch.impedance),
                        bool(sch.admittance and phase == sch.impedance))
        t.append(k * sample_time)
        zs.append(z)
        us.append(float(u[0]))
        scene.set_command(data, u)
        mj.mj_step(scene.model, data, substeps)
    S = np.array(boundary)
    if stop is not None and len(S) and round(stop_at / sample_time) % sch.samples == 0:
        S = S[:-1]
    lm = lifted_map(model, delta=a["delta"], n=a["n"], k_e=None, sample_time=sample_time,
                    delay=sch.delay * sample_time, preset=a["preset"], k_h=a["k_h"],
                    k_pa=a["k_pa"], **a["params"])
    return {"scene": scene, "schedule": sch, "substeps": substeps, "t": np.array(t),
            "z": np.array(zs), "force": np.zeros(len(t)), "command": np.array(us),
            "boundary_states": S, "fit": growth_rate(S), "rho_phi": float(lm.spectral_radius),
            "rho_phi_note": None, "stop": stop, "stop_at": stop_at, "x0": float(z0[0]),
            "penetration": 0.0, "force_steady": 0.0, "coords": laws.coord_names,
            "values": values, "k_e": None}


def run_1dof(model: str, *, n: float, delta: float, k_e: float, sample_time: float,
             delay: float, preset: str | None, physics_dt: float, periods: int,
             integrator: str, force: float | None, radius: float = DEFAULT_RADIUS,
             k_h=None, k_pa: float = 0.0, **params) -> dict:
    """One point of a 1-DOF model (module doc): the traces, the fit and the predictions.

    Parameters
    ----------
    model : str
        A 1-DOF model (:data:`MODELS_1DOF`: rigid, flexible or ``lwr-joint``).

    n : float
        Admittance fraction of the period (2.13).
    delta : float
        Switching period (s).
    k_e : float
        Table stiffness (N/m), > 0.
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
    k_h : array_like or None
        Reset gain ``K_h`` on the measured ``X_i`` (:func:`hybrid_opt.digital.lifted.sampled_loop`).
    k_pa : float
        Measured-force reset gain ``K_pa`` (6.20).
    **params
        Parameter overrides of the model.
    """
    mj = require_mujoco()
    kind = MODELS_1DOF[model]
    sch = schedule(delta, n, sample_time, delay)
    lp: SampledLoop = sampled_loop(model, preset, k_h=k_h, k_pa=k_pa, **params)
    ke = stiffness_arg(lp, k_e)
    if kind == "lwr":
        return _run_lwr(model, lp, sch, locals())
    if not ke > 0:
        raise ValidateInputError("k_e must be > 0: the tool presses on a table of k_e N/m")
    substeps = _substeps(sample_time, physics_dt)
    values = dict(lp.values)
    F = ke * radius / 4 if force is None else float(force)
    pen = F / ke
    if not (F > 0 and pen < radius):
        raise ValidateInputError(
            f"a contact force of {F:g} N on k_e = {ke:g} N/m is {pen:g} m deep, beyond the "
            f"tool radius {radius:g} m: the tool sphere cannot hold it; give a smaller force "
            "or a larger radius")
    laws = lp.laws
    p, s = lp.at(ke)
    xi = laws.param_names.index(laws.x0_name)
    p[xi] = pen * (values["K_theta"] + ke) / values["K_theta"]  # x_0 of that equilibrium
    s[1], s[2], s[3] = 0.0, 0.0, 1.0  # the controller's spring model, rest at the surface
    if kind == "rigid":
        scene = rigid_scene(values["m"], ke, physics_dt=physics_dt, integrator=integrator,
                            radius=radius)
    else:
        scene = flexible_scene(values["m"], values["B"], values["K_m"], ke,
                               physics_dt=physics_dt, integrator=integrator, radius=radius)
    step = sampled_step(model, sample_time, 1, "rk4", sch.delay, True)  # plant output unused
    e = sample_vector(model, np.zeros(laws.nz), p, s, sample_time, False)
    half = laws.nz // 2
    zeq = np.concatenate([_equilibrium(kind, values, pen, ke), np.zeros(half)])
    z0 = zeq * (1.0 - EPSILON)
    f0 = -ke * z0[0]
    X0 = np.concatenate([z0, [z0[0], 0.0], [0.0, f0], np.tile(np.concatenate([z0, [f0]]),
                                                             sch.delay)])
    assert X0.size == state_size(laws, sch.delay)
    ctrl = DigitalController(step, X0, p, s, e, laws.nz, laws.nw, 1,
                             lambda z: -ke * z[0])
    data = mj.MjData(scene.model)
    data.qpos[scene.qadr] = z0[:half]
    data.qvel[scene.vadr] = z0[half:]
    total = sch.samples * int(periods)
    idx = active_states(laws, sch.delay, sch)
    t, zs, fs, us, boundary = [], [], [], [], []
    stop, stop_at = None, None
    for k in range(total):
        mj.mj_forward(scene.model, data)
        z = scene.state(data)
        f = -scene.normal_force(data)
        if k % sch.samples == 0:
            boundary.append(np.concatenate([z, ctrl.buffer]))
        if f == 0.0 and k > 0:
            stop, stop_at = "contact lost", k * sample_time
            break
        if z[0] > radius:
            stop, stop_at = "deeper than the tool radius", k * sample_time
            break
        phase = k % sch.samples
        mode = int(phase >= sch.impedance)
        u = ctrl.update(z, f, mode, bool(sch.admittance and phase == sch.impedance))
        t.append(k * sample_time)
        zs.append(z)
        fs.append(f)
        us.append(float(u[0]))
        scene.set_command(data, u)
        mj.mj_step(scene.model, data, substeps)
    S = np.array(boundary)
    if stop is not None and len(S):
        S = S[:-1] if (stop_at / sample_time) % sch.samples != 0 else S
    fit = growth_rate(S)
    lm = lifted_map(model, delta=delta, n=n, k_e=ke, sample_time=sample_time,
                    delay=sch.delay * sample_time, preset=preset, k_h=k_h, k_pa=k_pa, **params)
    if len(S) and len(idx) != S.shape[1]:
        raise AssertionError("the boundary states are not Phi's active states")
    return {"scene": scene, "schedule": sch, "substeps": substeps, "t": np.array(t),
            "z": np.array(zs), "force": np.array(fs), "command": np.array(us),
            "boundary_states": S, "fit": fit, "rho_phi": float(lm.spectral_radius),
            "rho_phi_note": None, "stop": stop, "stop_at": stop_at, "x0": float(p[xi]),
            "penetration": pen, "force_steady": F, "coords": laws.coord_names,
            "values": values, "k_e": ke}

