"""``simulate``: one run of a controller on a model's plant, and its result.

The hybrid controller (2.13) runs impedance for ``(1 - n) delta`` then admittance for
``n delta`` each period; at every impedance -> admittance switch (also at ``n = 1``) the
reference is reset by the model's continuity conditions on the actual laws
(:mod:`hybrid_opt.digital.laws`); at admittance -> impedance nothing jumps (``S_ia``
keeps the plant states). In impedance phases the reference states are held.

Cost of a call: the step functions are built, accumulated and compiled once per model and
parameter-independent configuration (:mod:`hybrid_opt.simulate.kernels`); what depends on
the parameter values (the rest state, the eigenvalue-based substep count, the exact
discretisation, the ideal run used by the metrics) is memoised on those values
(:data:`MEMO_SIZE` entries each), so a repeated call only runs the compiled kernel.
"""

from __future__ import annotations

import math
from dataclasses import fields, replace
from functools import lru_cache
from types import SimpleNamespace

import numpy as np

from hybrid_opt.digital.discretise import (
    plant_matrices,
    sample_vector,
    zoh_discretisation,  # noqa: F401  (re-exported: ndof imports it here)
)
from hybrid_opt.digital.laws import ModelLaws, model_laws
from hybrid_opt.digital.steps import (
    N_ENV,
    closed_loop_jacobians,
    ideal_jacobian,
    n_sim,
    rest_newton,
)
from hybrid_opt.simulate.kernels import accumulator
from hybrid_opt.simulate.metrics import run_metrics
from hybrid_opt.simulate.options import Options, SimulationInputError
from hybrid_opt.simulate.options import coerce_options as _options
from hybrid_opt.simulate.result import SimulationResult
from hybrid_opt.simulate.schedule import check_divergence as _check_divergence
from hybrid_opt.simulate.schedule import divergence_time, switch_schedule
from hybrid_opt.simulate.schedule import step_grid as _grid
from symbolic.numeric import resolve

#: target ``|lambda_max| h`` of the automatic substep choice
STEP_TARGET = 0.05
#: most integrator substeps per output step (they are unrolled in the compiled kernel)
MAX_SUBSTEPS = 256
#: entries of each per-process memo of parameter-dependent quantities (module doc)
MEMO_SIZE = 64


def _values(laws: ModelLaws, model: str, o: Options, preset: str | None,
            overrides: dict | None) -> tuple[dict, np.ndarray, float]:
    spec = laws.spec
    over = dict(overrides or {})
    names = [p.name for p in spec.params]
    if "k_e" in names:
        over["k_e"] = o.k_e
    if laws.x0_name in names and (o.x0 is not None or laws.x0_name not in over):
        # docs/architecture.rst: x_0 = 1 by default
        over[laws.x0_name] = 1.0 if o.x0 is None else o.x0
    values = resolve(spec, preset, over)
    x0 = values[laws.x0_name] if laws.x0_name in values else (1.0 if o.x0 is None else o.x0)
    extra = {laws.x0_name: x0}
    if laws.gravity is not None:  # the controller's gravity amplitude: g_0, or 0 (laws doc)
        plant_g, ctrl_g = laws.gravity
        extra[ctrl_g] = values[plant_g] if o.gravity_compensation else 0.0
    elif not o.gravity_compensation:
        raise SimulationInputError(f"gravity_compensation=False needs a model with gravity "
                                   f"(lwr-joint); {model} has none")
    p = np.array([values[nm] if nm in values else extra[nm] for nm in laws.param_names],
                 dtype=float)
    return values, p, float(x0)


def _sim_vector(laws: ModelLaws, o: Options) -> np.ndarray:
    s = np.zeros(n_sim(laws))
    s[0] = 0.0 if o.environment == "free" else o.k_e
    s[1] = o.surface if o.environment == "surface" else o.env_rest
    s[2] = 1.0 if o.environment == "surface" else 0.0
    s[3] = 1.0 if o.surface >= o.x_init else -1.0
    s[4], s[5] = o.friction
    s[6] = o.saturation
    s[7] = o.k_pa
    if o.k_h:
        if len(o.k_h) != laws.ni:
            raise SimulationInputError(
                f"k_h must have {laws.ni} entries (one per impedance state), got {len(o.k_h)}")
        if laws.n_free == 0:
            raise SimulationInputError(f"{laws.model_id} has no free reset input; k_h applies "
                                       "to the PD models and lwr-joint")
        s[N_ENV:] = o.k_h
    return s


def _bytes(a) -> bytes:
    return np.ascontiguousarray(a, dtype=float).tobytes()


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _initial_plant(laws: ModelLaws, p: np.ndarray, x_init: float) -> np.ndarray:
    """Rest at x_init: the other positions solve the link's static balance (F_ext = 0)."""
    return _rest(laws.model_id, _bytes(p), float(x_init)).copy()


@lru_cache(maxsize=MEMO_SIZE)
def _rest(model: str, pk: bytes, x_init: float) -> np.ndarray:
    laws = model_laws(model)
    half = laws.nz // 2
    z = np.zeros(laws.nz)
    z[:half] = x_init
    if half == 1:
        return _frozen(z)
    z[1:half] = np.array(rest_newton(model)(x_init, np.frombuffer(pk))).ravel()
    return _frozen(z)


def substeps_for(o: Options, rho: float) -> int:
    """Integrator steps per ``dt``: ``o.substeps``, else from the fastest eigenvalue ``rho``.

    The substeps are unrolled into the compiled step, so a loop too stiff for ``dt`` (more
    than :data:`MAX_SUBSTEPS`) is a one-line error instead of a kernel that takes minutes
    to build.

    Parameters
    ----------
    o : Options
        The run's options.
    rho : float
        Largest eigenvalue modulus of the run's modes (1/s).
    """
    if o.substeps is not None:
        return int(o.substeps)
    sub = max(1, math.ceil(rho * o.dt / STEP_TARGET))
    if sub > MAX_SUBSTEPS:
        raise SimulationInputError(
            f"the loop is too stiff for dt = {o.dt:g} s: its fastest eigenvalue "
            f"{rho:.3g} 1/s needs {sub} integrator substeps per step (at most "
            f"{MAX_SUBSTEPS}); use dt <= {MAX_SUBSTEPS * STEP_TARGET / rho:.2g} s or a "
            "smaller k_e")
    return sub


def _rho(mats) -> float:
    return max(float(np.max(np.abs(np.linalg.eigvals(np.array(m))))) for m in mats)


def _run_ideal(model: str, laws: ModelLaws, o: Options, p, s, steps: int) -> np.ndarray:
    """The ideal response on the link states, ``(2, steps + 1)`` (read-only, memoised)."""
    return _ideal(model, _bytes(p), _bytes(s), float(o.x_init), o.dt, steps, o.substeps,
                  o.method)


@lru_cache(maxsize=MEMO_SIZE)
def _ideal(model: str, pk: bytes, sk: bytes, x_init: float, dt: float, steps: int,
           substeps: int | None, method: str) -> np.ndarray:
    p, s = np.frombuffer(pk), np.frombuffer(sk)
    X0 = np.array([x_init, 0.0])
    sub = substeps_for(SimpleNamespace(substeps=substeps, dt=dt),
                       _rho([ideal_jacobian(model)(X0, p, s)]) if substeps is None else 0.0)
    Xs, _ = accumulator("ideal", model, dt, sub, method).run(X0, (p, s), n=steps)
    out = np.empty((2, steps + 1))
    out[:, 0] = X0
    out[:, 1:] = Xs.T
    return _frozen(out)


@lru_cache(maxsize=MEMO_SIZE)
def _continuous_rho(model: str, xk: bytes, pk: bytes, sk: bytes) -> float:
    return _rho(closed_loop_jacobians(model)(np.frombuffer(xk), np.frombuffer(pk),
                                             np.frombuffer(sk)))


@lru_cache(maxsize=MEMO_SIZE)
def _sampled_plant(model: str, zk: bytes, pk: bytes, sk: bytes, dt: float,
                   exact: bool) -> tuple[float, np.ndarray]:
    """(spectral radius of the linearised plant at z0, ``e`` of the sampled step:
    the plant's ``[Phi, Gamma]`` or zeros, then the reference's exact ``[Phi_r, Gamma_r]``,
    :func:`hybrid_opt.digital.discretise.sample_vector`)."""
    z, p, s = np.frombuffer(zk), np.frombuffer(pk), np.frombuffer(sk)
    a, _, _ = plant_matrices(model, z, p, s)
    return _rho([a]), _frozen(sample_vector(model, z, p, s, dt, exact))


def clear_memos() -> None:
    """Forget the memoised parameter-dependent values (not the built or compiled kernels)."""
    for memo in (_rest, _ideal, _continuous_rho, _sampled_plant):
        memo.cache_clear()


def simulate_1dof(model: str, *, controller: str = "hybrid", n: float = 0.5,
                  delta: float = 0.05, k_e: float = 100.0, duration: float = 1.0,
                  dt: float = 0.001, preset: str | None = None, overrides: dict | None = None,
                  metrics: bool = True, **options) -> SimulationResult:
    """:func:`hybrid_opt.simulate.simulate` for the 1-DOF models (its docstring).

    Parameters
    ----------
    model : str
        A 1-DOF model id (rigid-1dof, flexible-1dof, lwr-joint and their variants).
    controller : {"hybrid", "impedance", "admittance", "ideal"}
        The switched controller (2.13), either law alone, or the desired impedance (2.2).
    n, delta : float
        Admittance fraction and switching period (s).
    k_e : float
        Environment stiffness (2.35).
    duration, dt : float
        Length of the run and the output / integration step (s).
    preset : str, optional
        Parameter preset.
    overrides : dict, optional
        Parameter values (``--set``).
    metrics : bool
        Compute the metrics (needs the ideal run).
    **options
        :class:`hybrid_opt.simulate.options.Options` fields, and ``m_hat`` (moved into the
        parameters).
    """
    overrides = dict(overrides or {})
    if "m_hat" in options:
        m_hat = options.pop("m_hat")
        if m_hat is not None:
            overrides["m_hat"] = m_hat
    o = _options(controller, n, delta, k_e, duration, dt, options)
    laws = model_laws(model)
    values, p, x0 = _values(laws, model, o, preset, overrides)
    s = _sim_vector(laws, o)
    grid = _grid(o, laws)
    steps = grid["steps"]
    t = np.arange(steps + 1) * o.dt
    need_ideal = metrics or o.controller == "ideal"
    ideal = _run_ideal(model, laws, o, p, s, steps) if need_ideal else None
    scale = max(1.0, abs(x0), abs(o.x_init), abs(o.env_rest), abs(o.surface))
    link, link_v = laws.coord_names[0], laws.coord_names[laws.nz // 2]
    params = dict(values) | {laws.x0_name: x0} | {
        f.name: getattr(o, f.name) for f in fields(Options) if f.name not in ("controller",)}
    params["x0"] = x0

    def env_np(x: np.ndarray) -> np.ndarray:
        if o.environment == "free":
            return np.zeros_like(x)
        if o.environment == "surface":
            side = s[3]
            return -o.k_e * side * np.maximum(side * (x - o.surface), 0.0)
        return -o.k_e * (x - o.env_rest)

    if o.controller == "ideal":
        div = _check_divergence(t, ideal, scale)
        x_arr, states = ideal[0].copy(), {link: ideal[0].copy(), link_v: ideal[1].copy()}
        u = np.zeros(steps + 1)
        res_mode = np.zeros(steps + 1)
        jumps_ai = jumps_ia = np.zeros(0)
    else:
        z0 = _initial_plant(laws, p, o.x_init)
        w0 = np.array([o.x_init, 0.0])
        pk, sk = _bytes(p), _bytes(s)
        if o.continuous:
            X0 = np.concatenate([z0, w0])
            rho = _continuous_rho(model, _bytes(X0), pk, sk)
            kernel = accumulator("continuous", model, o.dt, substeps_for(o, rho), o.method)
            c = np.column_stack([grid["mode"], grid["reset"]])
            Xs, Ys = kernel.run(X0, (p, s), c)
        else:
            nm = laws.nz + 1
            f_init = float(env_np(np.array([z0[0]]))[0])
            meas0 = np.concatenate([z0, [f_init]])
            X0 = np.concatenate([z0, w0, [0.0, f_init], np.tile(meas0, grid["delay"])])
            exact = o.plant == "exact" or (
                o.plant == "auto" and laws.linear and o.environment != "surface"
                and o.friction[1] == 0)
            rho, e = _sampled_plant(model, _bytes(z0), pk, sk, o.dt, exact)
            sub = substeps_for(o, rho)
            c = np.zeros((steps, 3 + nm))
            c[:, 0], c[:, 1], c[:, 2] = grid["mode"], grid["reset"], grid["update"]
            if o.noise or o.noise_states:
                rng = np.random.default_rng(o.seed)
                noise = rng.standard_normal((nm, steps))
                noise[:laws.nz] *= o.noise_states
                noise[laws.nz] *= o.noise
                noise[:, grid["update"] == 0] = 0.0
                c[:, 3:] = noise.T
            kernel = accumulator("sampled", model, o.dt, sub, o.method, grid["delay"], exact)
            Xs, Ys = kernel.run(X0, (p, s, e), c)
        X = np.empty((laws.nz + laws.nw, steps + 1))
        X[:, 0] = X0[:laws.nz + laws.nw]
        X[:, 1:] = Xs[:, :laws.nz + laws.nw].T
        Y = np.ascontiguousarray(Ys.T)
        nz = laws.nz
        div = _check_divergence(t, X, scale)
        states = {name: X[i] for i, name in enumerate(laws.coord_names)}
        if o.controller != "impedance":
            states |= {name: X[nz + i] for i, name in enumerate(laws.ref_names)}
        x_arr = X[0]
        u = np.append(Y[0], Y[0, -1])
        mode, prev, switch, res_mode = switch_schedule(grid, steps)
        with np.errstate(invalid="ignore", over="ignore"):
            if o.continuous:
                before = np.where(prev > 0.5, Y[3], Y[1])  # law of the ending mode at t_k
                jump = Y[0] - before
            else:
                jump = Y[0] - np.concatenate([[Y[0, 0]], Y[0, :-1]])
        to_adm = switch & (mode > 0.5)
        jumps_ai, jumps_ia = jump[to_adm], jump[switch & ~to_adm]
    force = env_np(x_arr)
    diverged_at = divergence_time(o, model, t, div, scale)
    if diverged_at is not None:
        keep = slice(0, max(div, 1))
        t, x_arr, force, u, res_mode = t[keep], x_arr[keep], force[keep], u[keep], res_mode[keep]
        states = {k: v[keep] for k, v in states.items()}
        ideal = None if ideal is None else ideal[:, keep]
        jumps_ai, jumps_ia = np.zeros(0), np.zeros(0)
    found = {}
    if metrics:
        ideal_ok = np.where(np.isfinite(ideal[0]), ideal[0], 0.0)
        found = run_metrics(t, x_arr, ideal_ok, force, x0=x0, x_init=o.x_init,
                            jumps_ai=jumps_ai, jumps_ia=jumps_ia)
    return SimulationResult(model=model, controller=o.controller, params=params, t=t,
                            states=states, force=force, control=u, mode=res_mode,
                            metrics=found, diverged_at=diverged_at)


def replace_options(result: SimulationResult, **kw) -> SimulationResult:
    """A copy of ``result`` with fields replaced (convenience for callers).

    Parameters
    ----------
    result : SimulationResult
        The result to copy.
    **kw
        Fields and their new values.
    """
    return replace(result, **kw)
