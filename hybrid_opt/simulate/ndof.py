"""Time simulation of the N-DOF rigid models of chapter 4 (``rigid-ndof-linear``, 4.1, and
``rigid-ndof-nonlinear``, 4.2) with the actual control laws on the plant.

The laws come from the models' :class:`~symbolic.model.ModelSpec` (``dof`` joints),
translated by :func:`hybrid_opt.models.bridge.sympy_to_casadi` into CasADi ``SX`` functions of the
plant state ``z = (q, qdot)``, the reference state ``w = (q_d, qdot_d)``, the measured
generalised external force ``f = J^T F_ext`` and a parameter vector ``p``:

* ``plant``: the equations of motion (4.1) / (4.35) solved for ``qddot`` (the mass matrix
  is ``d eom / d qddot``, inverted by an unrolled elimination); true parameters;
* ``law_i``, ``law_a``: the impedance law (4.3) / (4.37) and the admittance law (4.5) /
  (4.39) as the controller computes them, with ``M_hat = m_hat M`` (a scalar factor on the
  mass matrix, default 1) where the law uses the mass matrix;
* ``reference``: the admittance ODE (4.6) / (4.41), with ``q_0`` constant, (4.11);
* ``reset``: the reference state after an impedance -> admittance switch by the model's
  continuity conditions (4.21)-(4.22) / (4.61)-(4.64) on the actual laws: ``tau_a = tau_i``
  and ``d tau_a/dt = d tau_i/dt`` with the controller's plant model (``M_hat``) and its
  spring model ``d tau_ext/dt = -K_e qdot``; the conditions are affine in ``(q_d, qdot_d)``,
  so Newton's step from ``(q, qdot)`` solves them (two steps are taken).

For ``rigid-ndof-nonlinear`` the spec's undefined M(q), C(q, qdot), G(q) are replaced by a
planar two-link arm with point masses at the link ends (:func:`two_link_arm`, ``dof = 2``
only; parameters ``m_1, m_2, l_1, l_2, g`` in :data:`ARM_DEFAULTS`, overridable like model
parameters), or by an arm from a URDF (option ``arm``, a
:class:`hybrid_opt.models.robots.ArmPlant`: its own M(q), C(q, qdot), g(q) at ``q* + q``, any
dof; parameter ``g`` only); with ``gravity_compensation=False`` the controller's G(q) uses
``g = 0`` while the plant keeps gravity. Option ``ke_shape`` makes the environment
``k_e ke_shape`` (``J^T K J`` of a Cartesian stiffness) instead of ``k_e I``. In both
models the reference ODE also runs in the impedance mode (the spec's
``carries_reference``, (4.19) and (4.49) rows 3-4), unlike the 1-DOF simulator, which
holds it: this is what makes the state at ``t = k delta`` equal ``A_dis^k X_0``.

The environment is the joint-space spring ``tau_ext = -k_e I (q - env_rest)`` ((4.10),
(4.44) with ``q_ext = env_rest``) or none (``environment="free"``). ``x0`` (the constant
virtual trajectory ``q_0``, default 1 per joint), ``x_init`` (initial position at rest,
default 0) and ``env_rest`` (default 0) are numbers (the same for every joint) or one
number per joint. Friction ``-b qdot_j - c sign(qdot_j)`` and the saturation
``|tau_j| <= u_max`` act per joint; delay and noise are on the sampled ``q, qdot, tau_ext``.

Sampled (ZOH) runs advance the plant under the held command exactly where it is linear,
``rigid-ndof-linear`` without Coulomb friction: ``z(t_k + dt) = Phi z + Gamma [tau; 1]``
by the augmented matrix exponential of its ``(A, B, c)`` (:func:`plant_linearisation`,
:func:`hybrid_opt.simulate.run.zoh_discretisation`); otherwise, or with ``plant="rk"``, by
Runge-Kutta substeps (option ``plant``). In sampled runs the admittance filter moves
exactly under the held force reading (its ZOH, as a digital filter runs it), so that a
linear run lands on the lifted map of :mod:`hybrid_opt.digital.arms`; continuous runs
integrate it with the plant.

Results name the states after the spec's symbols, ``q_1 .. q_N, qdot_1 .. qdot_N`` and
``q_d_1 .. q_d_N, qdot_d_1 .. qdot_d_N`` (as the 1-DOF results use ``x, xdot, x_d,
xdot_d``); ``force`` and ``control`` are ``(N, steps + 1)`` arrays. Metrics
(:func:`ndof_metrics`): the 1-DOF metrics of every joint (keys suffixed ``_q_<j>``), and the
1-DOF keys themselves as joint-space aggregates (Euclidean norms over the joints, worst
joint for overshoot and settling time).
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np

from hybrid_opt.simulate.metrics import (
    NO_STEP_NOTE,
    NOT_SETTLED_NOTE,
    run_metrics,
    switch_jumps,
)
from hybrid_opt.simulate.ndof_laws import (
    ARM_DEFAULTS,
    CONTROLLER_GRAVITY,
    NdofInputError,
    NdofLaws,
    ndof_laws,
    two_link_arm,
)
from hybrid_opt.simulate.ndof_steps import (
    jacobians,
    kernel,
    plant_linearisation,
    reference_linearisation,
)
from hybrid_opt.simulate.options import Options
from hybrid_opt.simulate.options import coerce_options as _options
from hybrid_opt.simulate.result import SimulationResult
from hybrid_opt.simulate.run import substeps_for, zoh_discretisation
from hybrid_opt.simulate.schedule import check_divergence as _check_divergence
from hybrid_opt.simulate.schedule import divergence_time, switch_schedule
from hybrid_opt.simulate.schedule import step_grid as _grid
from symbolic.numeric import resolve

#: options of the 1-DOF simulator that have no meaning here
_UNSUPPORTED = {"k_h": (), "k_pa": 0.0, "surface": 0.5}


# --------------------------------------------------------------------------------------
# inputs
# --------------------------------------------------------------------------------------


def per_joint(name: str, value, dof: int, default: float) -> np.ndarray:
    """A number (the same for every joint) or ``dof`` numbers, as a float vector.

    Parameters
    ----------
    name : str
        The option's name, for the error message.
    value : float, sequence of float or None
        The option's value; None takes ``default``.
    dof : int
        Number of joints.
    default : float
        The value of every joint when ``value`` is None.

    Raises
    ------
    NdofInputError
        Not numbers, not one or ``dof`` of them, or not finite.
    """
    if value is None:
        value = default
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise NdofInputError(f"{name} must be a number or {dof} numbers, got {value!r}") from None
    if a.ndim == 0:
        a = np.full(dof, float(a))
    if a.shape != (dof,):
        raise NdofInputError(f"{name} must be a number or {dof} numbers (one per joint), got "
                             f"{a.size} values")
    if not np.all(np.isfinite(a)):
        raise NdofInputError(f"{name} must be finite")
    return a


def _dof(value) -> int:
    if value is None:
        return 2
    if isinstance(value, bool) or not float(value).is_integer():
        raise NdofInputError(f"dof must be an integer, got {value!r}")
    return int(value)


def _parameters(laws: NdofLaws, k_e: float, preset: str | None, overrides: dict,
                q0: np.ndarray, m_hat: float, gravity_compensation: bool,
                ke_shape: np.ndarray | None = None) -> tuple[dict, np.ndarray]:
    """Resolved model parameters (``K_e = k_e I`` or ``k_e ke_shape``) with the arm's, and
    the vector ``p``."""
    over = dict(overrides)
    arm = dict(ARM_DEFAULTS)
    for name in list(over):
        if name in ARM_DEFAULTS:
            if name not in laws.arm_names:
                raise NdofInputError(f"{name} is a parameter of the two-link arm of "
                                     "rigid-ndof-nonlinear only (not of an arm from a URDF)"
                                     if laws.arm_names else f"{name} is a parameter of the "
                                     "two-link arm of rigid-ndof-nonlinear only")
            arm[name] = over.pop(name)
    for name, v in arm.items():
        try:
            arm[name] = float(v)
        except (TypeError, ValueError):
            raise NdofInputError(f"{name} must be a number, got {v!r}") from None
        if not (math.isfinite(arm[name]) and (arm[name] > 0 or name == "g")):
            raise NdofInputError(f"arm parameter {name} must be > 0, got {v!r}")
    over["k_e"] = k_e if ke_shape is None else k_e * ke_shape  # K_e = k_e I, (4.10)
    values = resolve(laws.spec, preset, over)
    p = [np.asarray(values[nm], dtype=float).ravel() for nm in laws.param_names]
    arm[CONTROLLER_GRAVITY] = arm["g"] if gravity_compensation else 0.0
    p += [q0, [m_hat], [arm[k] for k in laws.arm_names]]
    if laws.arm_names:
        values |= {k: arm[k] for k in ARM_DEFAULTS if k in laws.arm_names}
    elif not gravity_compensation:
        raise NdofInputError("gravity_compensation=False needs a model with gravity "
                             f"(rigid-ndof-nonlinear); {laws.model_id} has none")
    return values, np.concatenate([np.asarray(a, dtype=float).ravel() for a in p])


def _rho(mats) -> float:
    return max(float(np.max(np.abs(np.linalg.eigvals(np.array(m))))) for m in mats)


# --------------------------------------------------------------------------------------
# metrics
# --------------------------------------------------------------------------------------


def ndof_metrics(t: np.ndarray, q: np.ndarray, q_ideal: np.ndarray, force: np.ndarray, *,
                 q0: np.ndarray, q_init: np.ndarray, jumps_ai: np.ndarray,
                 jumps_ia: np.ndarray) -> dict[str, float]:
    """Metrics of a joint-space response ``q`` (``(N, steps + 1)``) against the ideal.

    For every joint ``j`` the 1-DOF metrics (:func:`hybrid_opt.simulate.metrics.run_metrics`)
    with the key suffix ``_q_<j>``; and the 1-DOF keys as joint-space aggregates:
    ``steady_state_error = |q(T) - q_ideal(T)|``, ``final_error_vs_x0 = |q(T) - q_0|``,
    ``final_position = |q(T)|``, ``rms_vs_ideal = sqrt(mean_t |q - q_ideal|^2)``,
    ``peak_force = max_t |tau_ext|`` (Euclidean norms over the joints), overshoot and
    settling time of the worst joint, switch jumps as the largest ``|Delta tau|``
    (``jumps_*`` are ``(N, switches)``).

    Parameters
    ----------
    t : numpy.ndarray
        Output times (s), ``steps + 1``.
    q, q_ideal : numpy.ndarray
        Joint positions (rad or m) of the run and of the ideal impedance, ``(N, steps + 1)``.
    force : numpy.ndarray
        Joint-space contact force ``tau_ext`` (N m or N), ``(N, steps + 1)``.
    q0, q_init : numpy.ndarray
        The commanded position ``q_0`` and the initial position, ``N`` each.
    jumps_ai, jumps_ia : numpy.ndarray
        Command jumps at the impedance->admittance and admittance->impedance switches.
    """
    out: dict = {}
    per = []
    notes: dict[str, str] = {}
    for j in range(q.shape[0]):
        m = run_metrics(t, q[j], q_ideal[j], force[j], x0=float(q0[j]),
                        x_init=float(q_init[j]), jumps_ai=jumps_ai[j], jumps_ia=jumps_ia[j])
        notes |= {f"{k}_q_{j + 1}": v for k, v in m.pop("metric_notes", {}).items()}
        per.append(m)
        out |= {f"{k}_q_{j + 1}": v for k, v in m.items()}
    norm = np.linalg.norm
    worst = {}
    for key in ("overshoot_percent", "settling_time"):  # the worst joint that has one
        vals = [m[key] for m in per if m[key] is not None]
        unsettled = key == "settling_time" and any(
            notes.get(f"{key}_q_{j + 1}") == NOT_SETTLED_NOTE for j in range(len(per)))
        worst[key] = None if unsettled or not vals else max(vals)
        if worst[key] is None:
            notes[key] = NOT_SETTLED_NOTE if unsettled else NO_STEP_NOTE
    out |= {
        "steady_state_error": float(norm(q[:, -1] - q_ideal[:, -1])),
        "final_error_vs_x0": float(norm(q[:, -1] - q0)),
        "final_position": float(norm(q[:, -1])),
        **worst,
        "rms_vs_ideal": float(np.sqrt(np.mean(np.sum((q - q_ideal) ** 2, axis=0)))),
        "peak_force": float(norm(force, axis=0).max()),
    }
    out |= switch_jumps(norm(jumps_ai, axis=0), norm(jumps_ia, axis=0))
    if notes:
        out["metric_notes"] = notes
    return out


# --------------------------------------------------------------------------------------
# the run
# --------------------------------------------------------------------------------------


def simulate_ndof(model: str, *, controller: str, n: float, delta: float, k_e: float,
                  duration: float, dt: float, preset: str | None, overrides: dict | None,
                  metrics: bool = True, **options):
    """:func:`hybrid_opt.simulate.simulate` for ``rigid-ndof-linear`` / ``-nonlinear``.

    The laws (4.3), (4.5)-(4.6) / (4.37), (4.39), (4.41) act on the plant (4.1) / (4.35),
    switched by (4.9) with the reset (4.21)-(4.22) / (4.61)-(4.64) (module doc). Extra
    options: ``dof`` (default 2), ``m_hat`` (scalar factor of the controller's mass
    matrix, default 1), and ``x0``, ``x_init``, ``env_rest`` per joint; the arm parameters
    ``m_1, m_2, l_1, l_2, g`` of the nonlinear model go in ``overrides``. ``plant``:
    "auto" integrates a sampled run's plant exactly where it is linear (module doc),
    "exact" insists on it (:class:`NdofInputError` otherwise), "rk" uses Runge-Kutta.

    Parameters
    ----------
    model : str
        ``rigid-ndof-linear`` or ``rigid-ndof-nonlinear``.
    controller : {"hybrid", "impedance", "admittance", "ideal"}
        As :func:`hybrid_opt.simulate.simulate`.
    n, delta : float
        Admittance fraction and switching period (s).
    k_e : float
        Environment stiffness (N m / rad), times ``ke_shape`` if given.
    duration, dt : float
        Length of the run and the output / integration step (s).
    preset : str or None
        Parameter preset of the model.
    overrides : dict or None
        Parameter values (``--set``).
    metrics : bool
        Compute the metrics (:func:`ndof_metrics`, needs the ideal run).
    **options
        ``dof``, ``m_hat``, ``x0``, ``x_init``, ``env_rest``, ``plant``, ``arm`` (a URDF
        :class:`~hybrid_opt.models.robots.ArmPlant`), ``ke_shape`` (a ``dof x dof``
        stiffness shape) and the :class:`hybrid_opt.simulate.options.Options`.
    """
    dof = _dof(options.pop("dof", None))
    arm = options.pop("arm", None)
    ke_shape = options.pop("ke_shape", None)
    if ke_shape is not None:
        ke_shape = np.asarray(ke_shape, dtype=float)
        if ke_shape.shape != (dof, dof):
            raise NdofInputError(f"ke_shape must be a {dof}x{dof} matrix, got shape "
                                 f"{ke_shape.shape}")
    laws = ndof_laws(model, dof, arm)
    m_hat = options.pop("m_hat", None)
    m_hat = 1.0 if m_hat is None else float(m_hat)
    if not (math.isfinite(m_hat) and m_hat > 0):
        raise NdofInputError(f"m_hat (factor of the mass matrix estimate) must be > 0, "
                             f"got {m_hat:g}")
    q0 = per_joint("x0", options.pop("x0", None), dof, 1.0)
    q_init = per_joint("x_init", options.pop("x_init", None), dof, 0.0)
    rest = per_joint("env_rest", options.pop("env_rest", None), dof, 0.0)
    for name, neutral in _UNSUPPORTED.items():
        if name in options and options[name] not in (None, neutral):
            raise NdofInputError(f"option {name} does not apply to {model} (no free reset "
                                 "input, no unilateral surface)")
    if options.get("environment") == "surface":
        raise NdofInputError(f"environment 'surface' is not available for {model}; "
                             "use spring or free")
    o = _options(controller, n, delta, k_e, duration, dt, options)
    linear = model == "rigid-ndof-linear" and o.friction[1] == 0
    if o.plant == "exact" and not linear:
        why = ("has Coulomb friction" if model == "rigid-ndof-linear" else
               "is the nonlinear two-link arm")
        raise NdofInputError(f"plant = exact needs a linear plant, and {model} {why}; use "
                             "plant = auto or rk")
    exact = linear and o.plant != "rk"
    values, p = _parameters(laws, o.k_e, preset, dict(overrides or {}), q0, m_hat,
                            getattr(o, "gravity_compensation", True), ke_shape)
    kmat = np.zeros((dof, dof)) if o.environment == "free" else np.asarray(values["k_e"])
    s = np.concatenate([kmat.ravel(), rest, list(o.friction), [o.saturation]])
    grid = _grid(o, None)  # the 1-DOF schedule: it needs no model
    steps = grid["steps"]
    t = np.arange(steps + 1) * o.dt
    z0 = np.concatenate([q_init, np.zeros(dof)])
    w0 = z0.copy()
    jac = [np.array(a) for a in jacobians(model, dof, arm)(np.concatenate([z0, w0]), p, s)]
    need_ideal = metrics or o.controller == "ideal"
    ideal = None
    if need_ideal:
        sub = substeps_for(o, _rho([jac[3]]))
        Xs, _ = kernel("ideal", model, dof, o.dt, sub, o.method, arm).run(z0, (p, s), n=steps)
        ideal = np.column_stack([z0, Xs.T])
    scale = max(1.0, *np.abs(q0), *np.abs(q_init), *np.abs(rest))
    params = dict(values) | {f.name: getattr(o, f.name) for f in fields(Options)
                             if f.name not in ("controller", "surface", "k_h", "k_pa")}
    params |= {"dof": dof, "m_hat": m_hat, "x0": q0, "q_0": q0, "x_init": q_init,
               "env_rest": rest}
    if ke_shape is not None:  # K_e = k_e ke_shape (J^T K J of a Cartesian stiffness)
        params |= {"ke_shape": ke_shape, "K_e": kmat}
    if arm is not None:  # coordinates are offsets from q* (hybrid_opt.models.robots.ArmPlant)
        params |= {"arm": arm.arm.name, "q_star": np.array(arm.q_star)}
    jumps_ai = jumps_ia = np.zeros((dof, 0))
    if o.controller == "ideal":
        X = ideal
        states = {name: X[i].copy() for i, name in enumerate(laws.coord_names)}
        u = np.zeros((dof, steps + 1))
        res_mode = np.zeros(steps + 1)
    else:
        if o.continuous:
            X0 = np.concatenate([z0, w0])
            kern = kernel("continuous", model, dof, o.dt, substeps_for(o, _rho(jac[:2])),
                          o.method, arm)
            Xs, Ys = kern.run(X0, (p, s), np.column_stack([grid["mode"], grid["reset"]]))
        else:
            f_init = -kmat @ (q_init - rest)
            meas0 = np.concatenate([z0, f_init])
            X0 = np.concatenate([z0, w0, np.zeros(dof), f_init,
                                 np.tile(meas0, grid["delay"])])
            if exact:  # the plant's Phi, Gamma: no substeps
                a, b, c0 = (np.array(m) for m in plant_linearisation(model, dof)(z0, p, s))
                e = zoh_discretisation(a, b, c0, o.dt)
                sub = 1
            else:
                e = np.zeros(2 * dof * (3 * dof + 1))
                sub = substeps_for(o, _rho(jac[2:3]))
            ar, br, cr = (np.array(m) for m in reference_linearisation(model, dof, arm)(p))
            e = np.concatenate([e, zoh_discretisation(ar, br, cr, o.dt)])
            c = np.zeros((steps, 3 + 3 * dof))
            c[:, 0], c[:, 1], c[:, 2] = grid["mode"], grid["reset"], grid["update"]
            if o.noise or o.noise_states:
                rng = np.random.default_rng(o.seed)
                noise = rng.standard_normal((3 * dof, steps))
                noise[:2 * dof] *= o.noise_states
                noise[2 * dof:] *= o.noise
                noise[:, grid["update"] == 0] = 0.0
                c[:, 3:] = noise.T
            kern = kernel("sampled", model, dof, o.dt, sub, o.method, grid["delay"], exact,
                          arm)
            Xs, Ys = kern.run(X0, (p, s, e), c)
        X = np.column_stack([X0[:4 * dof], Xs[:, :4 * dof].T])
        Y = np.ascontiguousarray(Ys.T)
        states = {name: X[i] for i, name in enumerate(laws.coord_names)}
        if o.controller != "impedance":
            states |= {name: X[2 * dof + i] for i, name in enumerate(laws.ref_names)}
        u = np.column_stack([Y[:dof], Y[:dof, -1]])
        mode, prev, switch, res_mode = switch_schedule(grid, steps)
        with np.errstate(invalid="ignore", over="ignore"):
            if o.continuous:
                before = np.where(prev > 0.5, Y[3 * dof:4 * dof], Y[dof:2 * dof])
                jump = Y[:dof] - before
            else:
                jump = Y[:dof] - np.column_stack([Y[:dof, :1], Y[:dof, :-1]])
        to_adm = switch & (mode > 0.5)
        jumps_ai, jumps_ia = jump[:, to_adm], jump[:, switch & ~to_adm]
    q = X[:dof]
    force = -kmat @ (q - rest[:, None])
    div = _check_divergence(t, X, scale)
    diverged_at = divergence_time(o, f"{model} (dof {dof})", t, div, scale)
    if diverged_at is not None:
        keep = slice(0, max(div, 1))
        t, q, force, u, res_mode = t[keep], q[:, keep], force[:, keep], u[:, keep], \
            res_mode[keep]
        states = {k: v[keep] for k, v in states.items()}
        ideal = None if ideal is None else ideal[:, keep]
        jumps_ai = jumps_ia = np.zeros((dof, 0))
    found = {}
    if metrics:
        ideal_ok = np.where(np.isfinite(ideal[:dof]), ideal[:dof], 0.0)
        found = ndof_metrics(t, q, ideal_ok, force, q0=q0, q_init=q_init, jumps_ai=jumps_ai,
                             jumps_ia=jumps_ia)
    return SimulationResult(model=model, controller=o.controller, params=params, t=t,
                            states=states, force=force, control=u, mode=res_mode,
                            metrics=found, diverged_at=diverged_at)


__all__ = ["ARM_DEFAULTS", "NdofInputError", "NdofLaws", "ndof_laws", "ndof_metrics",
           "per_joint", "simulate_ndof", "two_link_arm"]
