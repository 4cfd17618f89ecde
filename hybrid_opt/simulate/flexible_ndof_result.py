""":func:`hybrid_opt.simulate.simulate` for the N-DOF flexible arm: options in, a
:class:`~hybrid_opt.simulate.result.SimulationResult` out (the CLI's ``simulate``).

The run itself is :func:`hybrid_opt.simulate.flexible_ndof.simulate_flexible_ndof`
(continuous laws, RK4). Options: ``dof``; ``x0`` (the configuration / virtual
equilibrium ``q*``, default 0.3 rad per joint), ``x_init`` (initial link position,
default ``q* + 0.05``), ``env_rest`` (default ``q*``), ``environment`` ``"spring"`` or
``"free"``, ``k_h`` (``N x 4N`` switch gain, row-major numbers), ``arm`` (link dynamics,
default the two-link arm for ``flexible-ndof-nonlinear``), ``sample_time`` (the digital
loop's zero-order hold, 0: continuous), ``substeps``. Noise, delay, friction, saturation
and the unilateral surface are not modelled for this arm: asking for them is an error.
``controller="ideal"`` is the desired impedance ``M_theta qddot + D_theta qdot +
K_theta (q - q*) = tau_ext`` with the spring (5.4), integrated exactly (matrix
exponential); it is also the reference of the metrics
(:func:`hybrid_opt.simulate.ndof.ndof_metrics`). The thesis's 5.58 gains (the model's
defaults) are tuned for a 3.6 kg m^2 link; for arms use the LWR's, ``preset="6.5"``.
"""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import scipy.linalg

from hybrid_opt.simulate.flexible_ndof import FlexibleSimulationError, simulate_flexible_ndof
from hybrid_opt.simulate.ndof import ndof_metrics
from hybrid_opt.simulate.options import SimulationDivergedError
from hybrid_opt.simulate.result import SimulationResult
from hybrid_opt.simulate.schedule import GROWTH_FACTOR, growth_divergence

__all__ = ["simulate_flexible_result", "NEUTRAL"]

#: options of the 1-DOF / rigid simulator this one accepts only at their neutral values
NEUTRAL = {"delay": 0.0, "noise": 0.0, "noise_states": 0.0,
           "friction": (0.0, 0.0), "saturation": None, "surface": None, "k_pa": 0.0,
           "m_hat": None, "gravity_compensation": True, "plant": "auto", "method": None}


def _per_joint(name, value, n):
    if value is None:
        return None
    a = np.asarray(value, dtype=float).ravel()
    if a.size == 1:
        a = np.full(n, float(a[0]))
    if a.shape != (n,):
        raise FlexibleSimulationError(f"{name} must be one number or {n} numbers")
    return a


def _ideal(values, t, q_star, q_init, k_e):
    """The desired impedance with the spring from rest at q_init (exact, on the grid)."""
    Mt_inv = np.linalg.inv(values["M_theta"])
    n = q_star.size
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-Mt_inv @ (values["K_theta"] + k_e), -Mt_inv @ values["D_theta"]]])
    step = scipy.linalg.expm(A * (t[1] - t[0])) if t.size > 1 else np.eye(2 * n)
    x = np.concatenate([q_init - q_star, np.zeros(n)])
    out = np.empty((2 * n, t.size))
    for k in range(t.size):
        out[:, k] = x
        x = step @ x
    return out[:n] + q_star[:, None]


def simulate_flexible_result(model: str, *, controller: str, n: float, delta: float,
                             k_e, duration: float, dt: float, preset: str | None,
                             overrides: dict | None, metrics: bool = True,
                             **options) -> SimulationResult:
    """One run of the flexible arm as a :class:`SimulationResult` (module docstring).

    Parameters
    ----------
    model : str
        ``flexible-ndof-linear`` or ``flexible-ndof-nonlinear``.
    controller : {"hybrid", "impedance", "admittance", "ideal"}
        The switched controller, either law, or the desired impedance.
    n, delta : float
        Admittance fraction and switching period (s).
    k_e : float or array_like
        Environment stiffness (N m / rad; ignored with ``environment="free"``).
    duration, dt : float
        Length of the run and the output / integration step (s).
    preset : str or None
        Parameter preset.
    overrides : dict or None
        Parameter values (``--set``).
    metrics : bool
        Compute the metrics.
    **options
        The options of the module docstring (``dof``, ``x0``, ``x_init``, ``env_rest``,
        ``environment``, ``k_h``, ``arm``, ``sample_time``, ``substeps``, ``on_diverge``,
        ``seed``); the unmodelled ones only at their neutral values.
    """
    for name, neutral in NEUTRAL.items():
        value = options.pop(name, neutral)
        if value is not None and value != neutral and not (
                name == "friction" and tuple(value) == neutral):
            raise FlexibleSimulationError(f"option {name} is not available for {model} "
                                          "(continuous laws on the flexible arm)")
    options.pop("seed", None)  # no noise: the seed changes nothing
    on_diverge = options.pop("on_diverge", "raise")
    arm = options.pop("arm", None)
    dof = options.pop("dof", None)
    env = options.pop("environment", "spring")
    if env not in ("spring", "free"):
        raise FlexibleSimulationError(f"environment {env!r} is not available for {model}; "
                                      "use spring or free")
    x0, x_init, rest = options.pop("x0", None), options.pop("x_init", None), \
        options.pop("env_rest", None)
    k_h = options.pop("k_h", None)
    sample_time, substeps = options.pop("sample_time", None), options.pop("substeps", None)
    if options:
        raise FlexibleSimulationError(f"unknown simulate option(s) {', '.join(sorted(options))}")
    nj = arm.dof if arm is not None else (2 if dof is None else int(dof))
    q_star = _per_joint("x0", 0.3 if x0 is None else x0, nj)
    q_init = _per_joint("x_init", x_init, nj)
    offset = 0.05 if q_init is None else q_init - q_star
    ke = 0.0 if env == "free" else k_e
    K = None
    if k_h is not None and len(np.ravel(k_h)):
        K = np.asarray(k_h, dtype=float).reshape(nj, -1)
    ctrl = "hybrid" if controller == "ideal" else controller
    run = simulate_flexible_ndof(model, n=n, delta=delta, duration=duration, dt=dt, arm=arm,
                                 q_star=q_star, offset=offset, k_e=ke,
                                 q_env=_per_joint("env_rest", rest, nj), k_h=K,
                                 controller=ctrl, dof=dof, preset=preset, overrides=overrides,
                                 sample_time=sample_time, substeps=substeps)
    values = run.values
    period = int(round(delta / (run.t[1] - run.t[0]))) if run.t.size > 1 else 0
    div = growth_divergence(np.column_stack([run.q, run.theta]).T, period)
    diverged_at = None
    if div is not None and controller != "ideal":
        diverged_at = float(run.t[div])
        if on_diverge == "raise":
            raise SimulationDivergedError(
                f"{controller} run of {model} (dof {run.q.shape[1]}) diverged at t = "
                f"{diverged_at:.6g} s (its motion grows every period, "
                f"{GROWTH_FACTOR:g} x that of the first)")
        run = _truncate(run, div)
    q_ideal = _ideal(values, run.t, run.q_star, run.q[0], np.asarray(values["k_e"]))
    names = [f"{s}_{j + 1}" for s in ("q", "qdot", "theta", "thetadot") for j in range(nj)]
    cols = np.column_stack([run.q, run.qdot, run.theta, run.thetadot]).T
    states = {name: cols[i] for i, name in enumerate(names)}
    if controller != "impedance":
        ref = np.column_stack([run.q_d, run.qdot_d]).T
        states |= {f"{s}_{j + 1}": ref[i * nj + j] for i, s in enumerate(("q_d", "qdot_d"))
                   for j in range(nj)}
    force, control, mode = run.tau_ext.T, run.tau_m.T, run.mode.astype(float)
    if controller == "ideal":
        states = {f"q_{j + 1}": q_ideal[j] for j in range(nj)}
        force = -np.asarray(values["k_e"]) @ (q_ideal - run.q_star[:, None])
        control, mode = np.zeros_like(control), np.zeros_like(mode)
    switch = np.flatnonzero(np.diff(mode) != 0) + 1
    jump = run.tau_m[switch] - run.tau_m[switch - 1]
    up = mode[switch] == 1
    found = {}
    if metrics:
        q = q_ideal if controller == "ideal" else run.q.T
        found = ndof_metrics(run.t, q, q_ideal, force, q0=run.q_star, q_init=run.q[0],
                             jumps_ai=jump[up].T, jumps_ia=jump[~up].T)
    params = {k: np.asarray(v).tolist() for k, v in values.items()}
    params |= {"dof": nj, "x0": run.q_star.tolist(), "x_init": run.q[0].tolist(),
               "n": n, "delta": delta, "duration": duration, "dt": float(run.t[1] - run.t[0])
               if run.t.size > 1 else dt, "resets": run.resets}
    return SimulationResult(model=model, controller=controller, params=params, t=run.t,
                            states=states, force=force, control=control, mode=mode,
                            metrics=found, diverged_at=diverged_at)


def _truncate(run, stop: int):
    """The run up to (not including) output sample ``stop``."""
    cut = {f.name: getattr(run, f.name)[:max(stop, 1)] for f in fields(run)
           if f.name not in ("q_star", "theta_star")
           and isinstance(getattr(run, f.name), np.ndarray)}
    return replace(run, **cut)
