"""``mujoco_run`` (one point) and ``mujoco_grid`` (an ``n x k_e`` grid): the public calls of
:mod:`hybrid_opt.validate`."""

from __future__ import annotations

import math
import time

import numpy as np

from hybrid_opt.analysis.stability import spectral_radius
from hybrid_opt.digital.lifted import lifted_map
from hybrid_opt.runtime.executor import run_map
from hybrid_opt.validate.calibration import press
from hybrid_opt.validate.engine import ValidateInputError, require_mujoco
from hybrid_opt.validate.one_dof import MODELS_1DOF, run_1dof
from hybrid_opt.validate.outcome import ValidationGrid, ValidationRun
from symbolic.errors import HybridOptError

__all__ = ["ENGINES", "INTEGRATORS", "MODELS", "mujoco_run", "mujoco_grid"]

ENGINES = ("mujoco",)
INTEGRATORS = ("RK4", "Euler", "implicitfast", "implicit")
#: the models the engine covers (the arm: rigid-ndof-nonlinear with robot= or urdf=)
MODELS = (*MODELS_1DOF, "rigid-ndof-nonlinear")
#: physics steps per controller sample by default (0.1 ms under a 1 ms controller)
SUBSTEPS = 10


def _arm(robot, urdf, ee):
    from hybrid_opt.models.robots import load_urdf, panda

    if urdf is not None:
        return load_urdf(str(urdf), ee)
    if robot not in (None, "panda"):
        raise ValidateInputError(f"robot must be 'panda' (or give urdf=FILE), got {robot!r}")
    return panda(ee)


def _check(model: str, n, delta, k_e, sample_time, delay, physics_dt, periods, integrator,
           robot, urdf) -> float:
    if model not in MODELS:
        raise ValidateInputError(
            f"validate --engine mujoco covers {', '.join(MODELS)} (the last with "
            f"--robot panda or --urdf); not {model}")
    if model == "rigid-ndof-nonlinear" and robot is None and urdf is None:
        raise ValidateInputError("rigid-ndof-nonlinear on MuJoCo is an arm: give --robot "
                                 "panda or --urdf FILE")
    if model != "rigid-ndof-nonlinear" and (robot is not None or urdf is not None):
        raise ValidateInputError(f"--robot/--urdf apply to rigid-ndof-nonlinear, not {model}")
    if integrator not in INTEGRATORS:
        raise ValidateInputError(f"integrator must be one of {', '.join(INTEGRATORS)}, got "
                                 f"{integrator!r}")
    if model == "lwr-joint":
        if k_e is not None:
            raise ValidateInputError("lwr-joint is the free-space joint: omit k_e (--ke)")
        k_e = 1.0  # no contact: nothing to check
    elif k_e is None:
        raise ValidateInputError(f"{model} needs k_e (the table's stiffness, N/m; --ke)")
    for name, v in (("n", n), ("delta", delta), ("k_e", k_e), ("sample_time", sample_time),
                    ("delay", delay)):
        if not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
            raise ValidateInputError(f"{name} must be a finite number, got {v!r}")
    if not sample_time > 0:
        raise ValidateInputError(f"sample_time must be > 0 (s), got {sample_time:g}")
    h = sample_time / SUBSTEPS if physics_dt is None else float(physics_dt)
    if not (math.isfinite(h) and 0 < h <= sample_time):
        raise ValidateInputError(f"physics_dt must be in (0, sample_time], got {h:g}")
    if isinstance(periods, bool) or int(periods) != periods or not 3 <= periods <= 10000:
        raise ValidateInputError(f"periods must be an integer in 3..10000, got {periods!r}")
    return h


def mujoco_run(model: str, *, n: float, delta: float, k_e: float | None = None,
               sample_time: float = 1e-3,
               delay: float = 0.0, preset: str | None = None, physics_dt: float | None = None,
               periods: int = 30, integrator: str = "RK4", force: float | None = None,
               robot: str | None = None, urdf=None, q=None, ee: str | None = None,
               calibrate: bool = True, **params) -> ValidationRun:
    """The project's digital controller on a MuJoCo plant at one point, beside ``rho(Phi)``
    and ``rho(A_dis)``.

    Parameters
    ----------
    model : str
        A 1-DOF model of :data:`MODELS` (``lwr-joint``: the joint in free space, no
        ``k_e``) or ``rigid-ndof-nonlinear`` (with ``robot`` or ``urdf``: the arm on a
        table).
    n, delta, k_e, sample_time, delay
        Admittance fraction (2.13), switching period (s), table stiffness (N/m, along z for
        an arm), controller period (s) and sensor delay (s, whole samples).
    preset : str, optional
        Parameter preset; ``**params`` override parameters (``K_p=1e4``, ``k_h=``...).
    physics_dt : float, optional
        MuJoCo's step (default ``sample_time / 10``); it must divide ``sample_time``.
    periods : int
        Switching periods to run (the run stops earlier where contact is lost).
    integrator : str
        MuJoCo's integrator (:data:`INTEGRATORS`; RK4 by default: see the README's table).
    force : float, optional
        Steady contact force (N); default the one a quarter of the tool radius deep.
    robot, urdf, q, ee
        The arm (``"panda"`` or a URDF file), its configuration ``q*`` (default the Panda's
        ready pose) and end-effector frame.
    calibrate : bool
        Press the tool into the table first and report the measured stiffness.

    Returns
    -------
    ValidationRun

    Raises
    ------
    ValidateInputError
        A model the engine does not cover, the extra missing, a contact the tool cannot
        hold, bad numbers.
    """
    require_mujoco()
    h = _check(model, n, delta, k_e, sample_time, delay, physics_dt, periods, integrator,
               robot, urdf)
    common = {"n": float(n), "delta": float(delta),
              "k_e": None if k_e is None else float(k_e),
              "sample_time": float(sample_time), "delay": float(delay), "preset": preset,
              "physics_dt": h, "periods": int(periods), "integrator": integrator,
              "force": force}
    if model in MODELS_1DOF:
        r = run_1dof(model, **common, **params)
        rho_phi, note = r["rho_phi"], None
        position = r["z"][:, 0] if len(r["z"]) else np.zeros(0)
        setup = {"scene": r["scene"].kind, "x_0": r["x0"], "penetration": r["penetration"],
                 "contact_force": r["force_steady"], "radius": r["scene"].radius}
        adis_params = dict(params)
    else:
        from hybrid_opt.models.robots import PANDA_Q
        from hybrid_opt.validate.arm_run import run_arm

        arm = _arm(robot, urdf, ee)
        q_star = np.asarray(PANDA_Q if q is None and arm.name == "panda" else
                            (np.zeros(arm.dof) if q is None else q), dtype=float)
        if q_star.shape != (arm.dof,):
            raise ValidateInputError(f"q must have {arm.dof} values (one per joint of "
                                     f"{arm.name}), got {q_star.size}")
        r = run_arm(arm, q_star, **common, urdf=urdf, **params)
        kw = {"urdf": str(urdf)} if urdf is not None else {"robot": "panda"}
        try:  # issue 18 teaches lifted_map the arms; until then it refuses them
            lm = lifted_map(model, delta=delta, n=n, k_e=k_e, sample_time=sample_time,
                            delay=delay, preset=preset, q=tuple(q_star), ee=arm.ee,
                            ke_cartesian=(0.0, 0.0, 1.0), **kw, **params)
            rho_phi, note = float(lm.spectral_radius), None
        except (HybridOptError, TypeError) as exc:
            rho_phi, note = None, f"rho(Phi) unavailable: {exc}"
        scene = r["scene"]
        position = (r["penetration"] - r["z"][:, :arm.dof] @ r["Jz"]) if len(r["z"]) \
            else np.zeros(0)
        from hybrid_opt.validate.arm_scene import inertia_check, load_stiffness

        net = (np.asarray(r["values"]["K_theta"], dtype=float) + k_e * r["shape"]
               - load_stiffness(arm, q_star, r["force_steady"]))
        setup = {"scene": "arm", "arm": arm.name, "q_star": q_star, "ee": arm.ee,
                 "penetration": r["penetration"], "contact_force": r["force_steady"],
                 "radius": scene.radius, "z_mass": inertia_check(scene, q_star),
                 "net_stiffness_min_eig": float(np.linalg.eigvalsh((net + net.T) / 2).min())}
        adis_params = dict(params) | {"dof": arm.dof, "ke_shape": r["shape"]}
    try:
        rho_adis = float(spectral_radius(model, delta=delta, n=n, k_e=common["k_e"],
                                         preset=preset, **adis_params))
    except HybridOptError:
        rho_adis = None
    scene = r["scene"]
    cal = {"requested": scene.contact.k_e, "solref": list(scene.contact.solref),
           "solimp": list(scene.contact.solimp), "invweight0": scene.contact.invweight,
           "contact_mass": scene.contact.mass}
    if calibrate and scene.touch >= 0:
        pr = press(scene)
        cal |= {"press_force": pr.force, "penetration": pr.penetration,
                "measured": pr.measured, "relative_error": pr.error, "within_1_percent": pr.ok,
                "touch_sensor": pr.sensor}
    sch = r["schedule"]
    fit = r["fit"]
    rate = fit["rate"] if math.isfinite(fit["rate"]) else None
    return ValidationRun(
        model=model, engine="mujoco", n=float(n), n_used=sch.n, delta=float(delta),
        k_e=common["k_e"], sample_time=float(sample_time), delay=sch.delay * sch.sample_time,
        delay_samples=sch.delay, physics_dt=h, integrator=integrator, growth_rate=rate,
        growth_rate_norm=fit["norm_rate"], fit_periods=fit["periods"],
        fit_eigenvalues=fit["eigenvalues"][:4], rho_phi=rho_phi, rho_phi_note=note,
        rho_adis=rho_adis, stop=r["stop"], stop_at=r["stop_at"], calibration=cal,
        setup=setup, t=r["t"], position=position, force=r["force"], command=r["command"],
        states=r["z"])


def _grid_point(model: str, n: float, k_e: float, kw: dict) -> ValidationRun:
    run = mujoco_run(model, n=n, k_e=k_e, calibrate=False, **kw)
    run.t = run.t[:0]  # the grid keeps the verdicts, not the traces
    run.position, run.force, run.command = run.position[:0], run.force[:0], run.command[:0]
    run.states = run.states[:0]
    return run


def mujoco_grid(model: str, *, n, k_e, workers: int | None = None, progress: bool | None = None,
                **kw) -> ValidationGrid:
    """:func:`mujoco_run` on every point of ``n x k_e`` (``workers`` processes; default 1),
    with the confusion table of the verdicts (:func:`hybrid_opt.validate.outcome.confusion`).

    Parameters
    ----------
    model : str
        The model (:func:`mujoco_run`); for ``lwr-joint`` ``k_e`` is ignored.
    n : array_like
        The grid's admittance fractions (2.13).
    k_e : array_like
        The grid's table stiffnesses (N/m); at most 10000 points in all.
    workers : int or None
        Worker processes (None: 1, serial).
    progress : bool or None
        Show a progress bar (None: when interactive).
    **kw
        The other keywords of :func:`mujoco_run` (``delta``, ``sample_time``, ``delay``, ...).
    """
    require_mujoco()
    ns = np.atleast_1d(np.asarray(n, dtype=float)).ravel()
    kes = (np.array([np.nan]) if model == "lwr-joint" else
           np.atleast_1d(np.asarray(k_e, dtype=float)).ravel())
    if ns.size * kes.size > 10000:
        raise ValidateInputError(f"grid of {ns.size} x {kes.size} points; at most 10000")
    ke0 = None if model == "lwr-joint" else float(kes[0])
    _check(model, float(ns[0]), kw.get("delta", 0.05), ke0,
           kw.get("sample_time", 1e-3), kw.get("delay", 0.0), kw.get("physics_dt"),
           kw.get("periods", 30), kw.get("integrator", "RK4"), kw.get("robot"),
           kw.get("urdf"))
    t0 = time.monotonic()
    tasks = [(model, float(a), None if np.isnan(b) else float(b), kw) for a in ns for b in kes]
    w = 1 if workers is None else workers
    runs = run_map(_grid_point, tasks, executor="serial" if w == 1 else "pool", workers=w,
                   desc="validate", progress=progress)
    return ValidationGrid(model, ns, kes, runs, time.monotonic() - t0)
