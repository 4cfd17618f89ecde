"""The whole digital controller as one self-contained C99 library (``hybrid_controller.h/.c``).

One call of ``hc_step`` is one controller sample of the sampled, delayed loop that the
lifted map Phi and the simulator share (:func:`hybrid_opt.digital.steps.sampled_step`,
:mod:`hybrid_opt.digital.lifted`, module doc "Convention"): it reads the measured positions,
velocities and contact force, runs the switching clock (``P_i`` impedance samples, then
``P_a`` admittance samples per period ``delta = P T_s``, :func:`hybrid_opt.digital.lifted.
schedule`), resets the reference at the first admittance sample (the model's continuity
conditions on its actual laws, with the free input ``K_h X_i + K_pa F`` (3.94), (6.15),
(6.20) where the model has one), evaluates the impedance law (2.7), (5.5), (6.7) or the
admittance law (2.9), (5.24), (6.11), saturates it, and advances the admittance reference
filter (2.10), (5.28), (6.12) by its exact zero-order-hold discretisation at ``T_s``
(:func:`hybrid_opt.digital.discretise.reference_discretisation`).

How the C is derived (never transcribed)
----------------------------------------
The three kinds of sample of :mod:`hybrid_opt.digital.lifted` (impedance, reset then
admittance, admittance) are the sampled step itself evaluated with its flags fixed, the
parameters ``p``, the environment model ``s`` and the reference's ZOH matrices baked in as
constants, the measurement taken from a one-sample buffer (so it is an input of its own)
and the saturation bound left free; :mod:`hybrid_opt.export.c_emit` writes each as
straight-line C.  For ``rigid-ndof-linear`` the step is
:func:`hybrid_opt.simulate.ndof_steps.sampled_step` (its reference ODE runs in both modes and
is integrated by the simulator's Runge-Kutta substeps, so the C does the same).

The library keeps no globals and allocates nothing: a ``hc_state_t`` holds the
clock, the reference, the held command and force, and the parameters
(``hc_params_t``: saturation and force-sensor offset).  The header documents the
sample-by-sample contract and embeds what it was generated from (model, preset, gains,
schedule, ``rho(Phi)``, version).

:func:`controller_c` writes a library for a model and design; :func:`controller_from_vectors`
builds one from the vectors the simulator itself resolved (the software-in-the-loop run,
:mod:`hybrid_opt.export.sil`).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import casadi as ca
import numpy as np

from hybrid_opt.digital.discretise import reference_discretisation
from hybrid_opt.digital.laws import SUPPORTED, model_laws
from hybrid_opt.digital.lifted import Schedule, schedule
from hybrid_opt.digital.steps import n_sampled_e
from hybrid_opt.digital.steps import sampled_step as sampled_step_1dof
from hybrid_opt.export.c_emit import c_double, emit_function
from hybrid_opt.export.reset_c import ExportError

__all__ = ["EXPORT_MODELS", "NDOF_EXPORT", "ControllerExport", "controller_from_vectors",
           "controller_export", "controller_c", "write_library", "LIB_NAME", "KINDS"]

#: the N-DOF models the exporter writes (constant matrices baked in)
NDOF_EXPORT = ("rigid-ndof-linear",)
#: every model the exporter writes
EXPORT_MODELS = SUPPORTED + NDOF_EXPORT
#: largest number of joints of an exported N-DOF controller
MAX_DOF = 12
#: base name of the generated files
LIB_NAME = "hybrid_controller"
#: the three kinds of sample (:mod:`hybrid_opt.digital.lifted`): (mode, reset)
KINDS = {"impedance": (0.0, 0.0), "reset": (1.0, 1.0), "admittance": (1.0, 0.0)}


@dataclass(frozen=True)
class Layout:
    """Sizes of one model's sampled step: plant state ``nz`` (positions ``nq`` then
    velocities), reference ``nw``, command ``nu``, force ``nf``; ``umax`` is the entry of
    the environment vector ``s`` holding the saturation bound."""

    nq: int
    nw: int
    nu: int
    nf: int
    umax: int
    ndof: bool

    @property
    def nz(self) -> int:
        return 2 * self.nq

    @property
    def nm(self) -> int:
        return self.nz + self.nf


@dataclass(frozen=True, eq=False)
class ControllerExport:
    """A controller ready to be written: the C functions of the three sample kinds and
    everything the header records.

    Attributes
    ----------
    model : str
    dof : int or None
        Joints of an N-DOF model.
    layout : Layout
    schedule : Schedule
        Samples per period, impedance / admittance samples, delay (samples), ``T_s``.
    functions : dict
        Kind -> ``casadi.Function`` ``(y, w, u_max, p, s, e) -> (u, w_next)``.
    constants : dict
        ``p``, ``s`` (without the saturation entry) and ``e``: the values baked into the C
        as ``static const`` arrays (read-only; the C compiler folds them).
    coord_names, ref_names : tuple of str
        The measured positions and velocities, the reference states.
    meta : dict
        Model, preset, parameter values, gains, schedule, ``rho(Phi)``, version.
    """

    model: str
    dof: int | None
    layout: Layout
    schedule: Schedule
    functions: dict
    coord_names: tuple[str, ...]
    ref_names: tuple[str, ...]
    reference_in_impedance: bool
    constants: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)


def _layout_1dof(model: str) -> Layout:
    laws = model_laws(model)
    return Layout(nq=laws.nz // 2, nw=laws.nw, nu=1, nf=1, umax=6, ndof=False)


def _layout_ndof(dof: int) -> Layout:
    return Layout(nq=dof, nw=2 * dof, nu=dof, nf=dof, umax=dof * dof + dof + 2, ndof=True)


def _check_vector(v, size: int, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float).ravel()
    if a.size != size:
        raise ExportError(f"{what} must have {size} entries, got {a.size}")
    return a


def _kind_functions(step: ca.Function, lay: Layout) -> dict:
    """The three sample kinds of ``step`` (module doc) as ``(y, w, u_max, p, s_rest, e) ->
    (u, w1)``: the step's own graph with its flags fixed (``s_rest`` is ``s`` without the
    saturation entry, ``u_max``)."""
    y = ca.SX.sym("y", lay.nm)
    w = ca.SX.sym("w", lay.nw)
    umax = ca.SX.sym("u_max")
    p = ca.SX.sym("p", step.nnz_in(2))
    s_rest = ca.SX.sym("s", step.nnz_in(3) - 1)
    e = ca.SX.sym("e", step.nnz_in(4))
    s = ca.vertcat(s_rest[:lay.umax], umax, s_rest[lay.umax:])
    X = ca.vertcat(ca.DM.zeros(lay.nz), w, ca.DM.zeros(lay.nu + lay.nf), y)
    out = {}
    for kind, (mode, reset) in KINDS.items():
        c = ca.DM([mode, reset, 1.0] + [0.0] * lay.nm)
        X1, _ = step(X, c, p, s, e)
        w1 = X1[lay.nz:lay.nz + lay.nw]
        u1 = X1[lay.nz + lay.nw:lay.nz + lay.nw + lay.nu]
        out[kind] = ca.Function(f"hc_{kind}", [y, w, umax, p, s_rest, e], [u1, w1],
                                ["y", "w", "u_max", "p", "s", "e"], ["u", "w_next"])
    return out


def controller_from_vectors(model: str, p, s, e_ref, sched: Schedule, *, dof: int | None = None,
                            dt: float | None = None, substeps: int = 1, method: str = "dp5",
                            meta: dict | None = None) -> ControllerExport:
    """A controller from the sampled step's own vectors (module doc).

    Parameters
    ----------
    model : str
        One of :data:`EXPORT_MODELS`.
    p, s : array_like
        The step's parameter and environment vectors (:mod:`hybrid_opt.digital.steps`,
        :mod:`hybrid_opt.simulate.ndof_steps`); the saturation entry of ``s`` is ignored
        (a run-time parameter of the C).
    e_ref : array_like
        1-DOF: the reference's ZOH ``[Phi_r, Gamma_r]`` at ``T_s``
        (:func:`hybrid_opt.digital.discretise.reference_discretisation`); N-DOF: unused
        (give ``None``; the reference is integrated with ``dt``, ``substeps``, ``method``).
    sched : Schedule
        :func:`hybrid_opt.digital.lifted.schedule`.
    dof : int, optional
        Joints of an N-DOF model.
    dt, substeps, method
        N-DOF only: the Runge-Kutta integration of the reference over one sample
        (``dt = T_s``).
    meta : dict, optional
        What the header records.
    """
    if model not in EXPORT_MODELS:
        raise ExportError(f"the controller exporter writes {', '.join(EXPORT_MODELS)}; "
                          f"not {model}")
    if model in NDOF_EXPORT:
        from hybrid_opt.simulate.ndof_laws import ndof_laws
        from hybrid_opt.simulate.ndof_steps import n_sim
        from hybrid_opt.simulate.ndof_steps import sampled_step as sampled_step_ndof

        if dof is None or isinstance(dof, bool) or not 1 <= int(dof) <= MAX_DOF:
            raise ExportError(f"{model}: dof must be an integer in 1..{MAX_DOF}, got {dof}")
        dof = int(dof)
        lay = _layout_ndof(dof)
        laws = ndof_laws(model, dof)
        step = sampled_step_ndof(model, dof, float(dt if dt is not None else sched.sample_time),
                                 int(substeps), method, 1, True)
        p = _check_vector(p, laws.n_p, "p")
        s = _check_vector(s, n_sim(dof), "s")
        # the plant half of e is unused (the robot is the plant); the other half is the
        # admittance filter's exact ZOH under the held force, as the simulator runs it
        from hybrid_opt.simulate.ndof_steps import reference_linearisation
        from hybrid_opt.simulate.run import zoh_discretisation

        ts = float(dt if dt is not None else sched.sample_time)
        ar, br, cr = (np.array(m) for m in reference_linearisation(model, dof)(p))
        e = np.concatenate([np.zeros(2 * dof * (3 * dof + 1)),
                            zoh_discretisation(ar, br, cr, ts)])
        coords, refs, in_imp = laws.coord_names, laws.ref_names, laws.reference_in_impedance
    else:
        laws = model_laws(model)
        lay = _layout_1dof(model)
        step = sampled_step_1dof(model, 1.0, 1, "rk4", 1, True)
        p = _check_vector(p, len(laws.param_names), "p")
        s = _check_vector(s, step.nnz_in(3), "s")
        nplant = laws.nz * (laws.nz + 2)
        e = np.concatenate([np.zeros(nplant),
                            _check_vector(e_ref, n_sampled_e(laws) - nplant, "e_ref")])
        coords, refs, in_imp = laws.coord_names, laws.ref_names, False
        dof = None
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(e))):
        raise ExportError(f"{model}: the controller's parameters must be finite")
    constants = {"p": p, "s": np.delete(s, lay.umax), "e": e}
    return ControllerExport(model=model, dof=dof, layout=lay, schedule=sched,
                            functions=_kind_functions(step, lay), constants=constants,
                            coord_names=tuple(coords), ref_names=tuple(refs),
                            reference_in_impedance=in_imp, meta=dict(meta or {}))


# --------------------------------------------------------------------------------------
# the design: parameters, gains, schedule
# --------------------------------------------------------------------------------------


def _ndof_vectors(model: str, dof: int, k_e: float, preset: str | None, params: dict,
                  x0) -> tuple[np.ndarray, np.ndarray, dict]:
    """``(p, s, values)`` of ``rigid-ndof-linear`` (:class:`hybrid_opt.simulate.ndof_laws.
    NdofLaws` layout: matrix parameters row-major, ``q_0``, ``m_hat``)."""
    from hybrid_opt.simulate.ndof_laws import ndof_laws
    from symbolic.numeric import resolve

    laws = ndof_laws(model, dof)
    over = dict(params)
    m_hat = float(over.pop("m_hat", 1.0))
    over["k_e"] = float(k_e) * np.eye(dof)
    values = resolve(laws.spec, preset, over)
    q0 = np.full(dof, 1.0) if x0 is None else np.broadcast_to(np.asarray(x0, float), (dof,))
    p = np.concatenate([np.asarray(values[nm], float).ravel() for nm in laws.param_names]
                       + [q0, [m_hat]])
    kmat = np.asarray(values["k_e"], float)
    s = np.concatenate([kmat.ravel(), np.zeros(dof), [0.0, 0.0, math.inf]])
    return p, s, {k: np.asarray(v).tolist() for k, v in values.items()} | {
        "q_0": q0.tolist(), "m_hat": m_hat}


def _ndof_substeps(model: str, dof: int, p: np.ndarray, s: np.ndarray, ts: float) -> int:
    """The simulator's substep count of the reference ODE (exact linear plant):
    :func:`hybrid_opt.simulate.run.substeps_for` on the ideal dynamics' eigenvalues."""
    from hybrid_opt.simulate.ndof_steps import jacobians
    from hybrid_opt.simulate.run import substeps_for

    X0 = np.zeros(4 * dof)
    jac = jacobians(model, dof)(X0, p, s)
    rho = float(np.max(np.abs(np.linalg.eigvals(np.array(jac[3])))))
    return substeps_for(SimpleNamespace(substeps=None, dt=ts), rho)


def _design_gains(model: str, design: str | None, k_h, k_pa: float, *, delta: float,
                  n: float, k_e: float, preset: str | None, params: dict):
    """``(k_h at the switch, k_pa, note)``: explicit gains, or a design's ``K_switch``."""
    if design is None:
        return (None if k_h is None else tuple(float(v) for v in np.ravel(k_h))), \
            float(k_pa), "given"
    if design != "moore-penrose":
        raise ExportError(f"unknown design {design!r}; choose moore-penrose (or give --k-h "
                          "/ --k-pa)")
    if k_h is not None:
        raise ExportError("give either a design or --k-h, not both")
    from hybrid_opt.design.moore_penrose import moore_penrose_gain

    pd = model.replace("-measured", "-pd")
    if pd not in ("rigid-1dof-pd", "flexible-1dof-pd"):
        raise ExportError(f"the moore-penrose design exists for rigid-1dof-pd, "
                          f"flexible-1dof-pd (and their -measured forms); not {model}")
    g = moore_penrose_gain(pd, delta=delta, n=n, k_e=k_e, preset=preset, **params)
    return tuple(float(v) for v in np.ravel(g.K_switch)), float(k_pa), \
        f"moore-penrose K_switch (3.94) of {pd} at k_e = {k_e:g}"


def _rho_phi(model: str, *, delta, n, k_e, sample_time, delay, preset, k_h, k_pa,
             params) -> float | None:
    """``rho(Phi)`` of the exported loop (1-DOF models; None for N-DOF)."""
    if model not in SUPPORTED:
        return None
    from hybrid_opt.digital.lifted import lifted_map

    ke = None if model == "lwr-joint" else k_e
    return float(lifted_map(model, delta=delta, n=n, k_e=ke, sample_time=sample_time,
                            delay=delay, preset=preset, k_h=k_h, k_pa=k_pa,
                            **params).spectral_radius)


def controller_export(model: str, *, sample_time: float, delta: float, n: float,
                      delay: float = 0.0, k_e: float = 100.0, preset: str | None = None,
                      k_h=None, k_pa: float = 0.0, design: str | None = None,
                      dof: int | None = None, x0=None, saturation: float = math.inf,
                      force_offset=0.0, params: dict | None = None) -> ControllerExport:
    """The controller of ``model`` at one design point (module doc).

    Parameters
    ----------
    model : str
        One of :data:`EXPORT_MODELS`.
    sample_time : float
        Controller period ``T_s`` (s); ``delta`` must be a whole multiple of it.
    delta, n : float
        Period (s) and admittance fraction (the whole-sample ``round(n P) / P`` is used).
    delay : float
        The sensor delay the design assumes (s, whole samples): recorded, with the
        ``rho(Phi)`` it gives; the C adds no delay of its own.
    k_e : float
        Environment stiffness of the controller's spring model (reset of ``rigid-1dof``,
        ``flexible-1dof``, N-DOF) and of the design.
    preset, params
        Model parameters.
    k_h, k_pa : optional
        Free reset input ``K_h X_i + K_pa F`` at the switch (3.94), (6.20) (PD, measured,
        ``lwr-joint``); or ``design="moore-penrose"`` for ``K_h = K_switch``.
    dof : int, optional
        Joints of ``rigid-ndof-linear`` (1..12).
    x0 : float or sequence, optional
        Equilibrium / virtual trajectory ``x_0`` (default 1; ``lwr-joint``: its ``q_0``).
    saturation, force_offset
        Defaults of the run-time parameters written into the header.

    Raises
    ------
    ExportError, LiftedInputError
        A model or design the exporter cannot express, a sample time that does not divide
        ``delta``, bad numbers (one line).
    """
    params = dict(params or {})
    if model not in EXPORT_MODELS:
        raise ExportError(f"the controller exporter writes {', '.join(EXPORT_MODELS)}; "
                          f"not {model}")
    if not (isinstance(saturation, int | float) and saturation > 0):
        raise ExportError(f"saturation must be > 0, got {saturation!r}")
    sched = schedule(delta, n, sample_time, delay)
    k_e = float(k_e)
    if not (math.isfinite(k_e) and k_e >= 0):
        raise ExportError(f"k_e must be a finite number >= 0, got {k_e:g}")
    kh, kpa, gain_note = _design_gains(model, design, k_h, k_pa, delta=delta, n=n, k_e=k_e,
                                       preset=preset, params=params)
    from hybrid_opt import __version__

    meta = {"model": model, "preset": preset, "version": __version__, "k_e": k_e,
            "k_h": list(kh or ()), "k_pa": kpa, "gains": gain_note, "design": design,
            "delta": float(delta), "n_requested": float(n), "saturation": float(saturation),
            "force_offset": [float(v) for v in np.ravel(force_offset)]}
    if model in NDOF_EXPORT:
        if kh or kpa:
            raise ExportError(f"{model} has no free reset input (its reset solves (4.21)-"
                              "(4.22)); k_h / k_pa do not apply")
        if dof is None or isinstance(dof, bool) or not 1 <= int(dof) <= MAX_DOF:
            raise ExportError(f"{model}: dof must be an integer in 1..{MAX_DOF}, got {dof}")
        dof = int(dof)
        p, s, values = _ndof_vectors(model, dof, k_e, preset, params, x0)
        sub = _ndof_substeps(model, dof, p, s, sched.sample_time)
        meta |= {"params": values, "dof": dof, "reference_substeps": sub,
                 "reference_method": "dp5", "rho_phi": None}
        return controller_from_vectors(model, p, s, None, sched, dof=dof,
                                       dt=sched.sample_time, substeps=sub, method="dp5",
                                       meta=meta)
    if dof is not None:
        raise ExportError(f"--dof applies to {', '.join(NDOF_EXPORT)} only, not {model}")
    from hybrid_opt.digital.lifted import sampled_loop

    lp = sampled_loop(model, preset, k_h=kh, k_pa=kpa, **params)
    p, s = lp.at(None if lp.ke_index is None else k_e)
    s = s.copy()
    laws = lp.laws
    if "k_e" not in [q.name for q in laws.spec.params]:  # lwr-joint: free space model
        k_e = 0.0
    s[0] = k_e
    if x0 is not None:
        p[laws.param_names.index(laws.x0_name)] = float(x0)
    e_ref = reference_discretisation(model, p, sched.sample_time)
    rho = _rho_phi(model, delta=delta, n=n, k_e=k_e, sample_time=sample_time, delay=delay,
                   preset=preset, k_h=kh, k_pa=kpa, params=params)
    values = dict(zip(laws.param_names, (float(v) for v in p), strict=True))
    meta |= {"params": values, "rho_phi": rho, "k_e": k_e}
    return controller_from_vectors(model, p, s, e_ref, sched, meta=meta)


# --------------------------------------------------------------------------------------
# the C
# --------------------------------------------------------------------------------------


def _ident(name: str) -> str:
    out = "".join(ch if ch.isalnum() else "_" for ch in name).upper()
    return out if out and not out[0].isdigit() else "P_" + out


def _c_string(text) -> str:
    return json.dumps("" if text is None else str(text))


def _param_lines(meta: dict) -> list[str]:
    lines = []
    for name, v in (meta.get("params") or {}).items():
        if np.ndim(v) == 0:
            lines.append(f"#define HC_PARAM_{_ident(name)} {c_double(float(v))}")
    return lines


def _array_define(name: str, values) -> str:
    vals = list(np.ravel(np.asarray(values, dtype=float)))
    if not vals:
        return f"#define {name}_COUNT 0"
    body = ", ".join(c_double(v) for v in vals)
    return f"#define {name}_COUNT {len(vals)}\n#define {name} {{{body}}}"


_HEADER = """\
/* @LIB@.h: the hybrid impedance/admittance controller of @MODEL@, whole, as C99.
 * Generated by hybrid-opt @VERSION@ (hybrid-opt export); do not edit: regenerate.
 *
 * WHAT ONE CALL IS
 *   hc_step(state, measurement, out) is one controller sample, to be called exactly once
 *   every HC_SAMPLE_TIME seconds (a fixed-rate real-time loop).  Per call it
 *   1. takes the measurement (positions, velocities, contact force) AS THE ROBOT GIVES IT
 *      NOW; the design assumed it is HC_DELAY_SAMPLES samples old (sensor and bus
 *      latency): the library adds no delay of its own;
 *   2. subtracts params.force_offset from the force (sensor bias);
 *   3. runs the switching clock: samples 0 .. HC_IMPEDANCE_SAMPLES-1 of each period of
 *      HC_PERIOD_SAMPLES samples are impedance, the rest admittance (HC_N = admittance
 *      fraction actually used);
 *   4. at the first admittance sample of a period resets the reference (the model's
 *      continuity conditions: the command does not jump) with the free input
 *      HC_K_H . X_i + HC_K_PA F where the model has one;
 *   5. evaluates the impedance law or the admittance law on the reference;
 *   6. clamps each command to [-params.saturation, params.saturation];
 *   7. advances the admittance reference filter one sample under the force just read
 *      @REFNOTE@.
 *   The command in out->command is to be applied at once and held until the next call
 *   (zero-order hold), exactly the loop whose one-period map Phi has spectral radius
 *   HC_RHO_PHI (< 1: stable; the per-period error shrinks by about this factor).
 *
 * UNITS, FRAMES, SIGNS (SI: m, rad, N, N m, s)
 *   measurement->position[i], velocity[i]: @COORDS@
 *   measurement->force[i]: @FORCE@, the force the ENVIRONMENT exerts ON the robot, positive
 *     along the positive coordinate (F_ext = -k_e (x - x_rest) against a spring).
 *   out->command[i]: @COMMAND@, positive along the positive coordinate.
 *   out->reference[i]: @REFS@.
 *
 * MISSED SAMPLES
 *   If the loop ran late and m samples passed without a call (e.g. libfranka reports a
 *   period of (m + 1) * HC_SAMPLE_TIME), call hc_skip(state, m) before hc_step: the clock
 *   and the reference filter advance m samples under the held force reading, as the
 *   robot held the last command.  A reset that fell into the skipped samples is done at
 *   the next hc_step of the same admittance phase (on its measurement).  A non-finite
 *   measurement is refused (HC_ERR_MEASUREMENT): nothing changes, out holds the last
 *   command, the caller decides (hold, or stop the robot).
 *
 * LIFE CYCLE
 *   hc_params_t par; hc_state_t st; hc_output_t out;
 *   hc_default_params(&par); par.saturation = ...;  if (hc_init(&st, &par)) error;
 *   every sample: if (hc_step(&st, &meas, &out) == HC_OK) apply(out.command);
 *   hc_reset(&st): back to the start of a period (impedance), reference taken from the
 *   next measurement (link position, at rest), unless set by hc_set_reference.
 *   No globals, no allocation: one hc_state_t per controlled robot/axis.
@LIBM@ */
#ifndef @GUARD@
#define @GUARD@

#ifdef __cplusplus
extern "C" {
#endif

/* what this library was generated from */
#define HC_MODEL @MODEL_S@
#define HC_PRESET @PRESET_S@
#define HC_VERSION @VERSION_S@
#define HC_GAINS @GAINS_S@
#define HC_SAMPLE_TIME @TS@
#define HC_DELTA @DELTA@
#define HC_N @N@
#define HC_N_REQUESTED @NREQ@
#define HC_PERIOD_SAMPLES @P@
#define HC_IMPEDANCE_SAMPLES @PI@
#define HC_ADMITTANCE_SAMPLES @PA@
#define HC_DELAY_SAMPLES @D@
#define HC_K_E @KE@
#define HC_RHO_PHI @RHO@
#define HC_K_PA @KPA@
@KH@
#define HC_DEFAULT_SATURATION @SAT@
@PARAMS@

/* sizes */
#define HC_NQ @NQ@ /* positions (and as many velocities) */
#define HC_NF @NF@ /* contact force components */
#define HC_NU @NU@ /* commands */
#define HC_NW @NW@ /* reference states */

/* return codes */
#define HC_OK 0
#define HC_ERR_PARAMS (-1)
#define HC_ERR_MEASUREMENT (-2)

typedef struct {
  double position[HC_NQ];
  double velocity[HC_NQ];
  double force[HC_NF];
} hc_measurement_t;

typedef struct {
  double command[HC_NU];   /* apply now, hold until the next call */
  double reference[HC_NW]; /* the reference after this sample */
  int admittance;          /* 1: this sample ran the admittance law */
  int reset;               /* 1: the reference was reset at this sample */
  long phase;              /* sample index within the period, 0 .. HC_PERIOD_SAMPLES-1 */
} hc_output_t;

typedef struct {
  double saturation;          /* |command[i]| <= saturation (> 0; INFINITY: none) */
  double force_offset[HC_NF]; /* subtracted from measurement->force */
} hc_params_t;

typedef struct {
  hc_params_t params;
  double reference[HC_NW];
  double command[HC_NU];   /* held command */
  double force[HC_NF];     /* held force reading (offset removed) */
  double last[2 * HC_NQ + HC_NF]; /* last measurement used */
  long phase;
  int pending_reset;
  int has_reference;
} hc_state_t;

void hc_default_params(hc_params_t* params);
int hc_init(hc_state_t* state, const hc_params_t* params);
void hc_reset(hc_state_t* state);
void hc_set_reference(hc_state_t* state, const double reference[HC_NW]);
int hc_step(hc_state_t* state, const hc_measurement_t* measurement, hc_output_t* out);
void hc_skip(hc_state_t* state, long samples);

#ifdef __cplusplus
}
#endif

#endif
"""

_SOURCE = """\
/* @LIB@.c: generated by hybrid-opt @VERSION@ (hybrid-opt export) for @MODEL@; do not edit.
 * The three sample kinds below are the simulator's sampled step with its flags fixed and
 * the parameters baked in (hybrid_opt.export.controller); see @LIB@.h for the contract. */
#include <math.h>
#include "@LIB@.h"

#define HC_NZ (2 * HC_NQ)
#define HC_NM (HC_NZ + HC_NF)

@FUNCTIONS@
static const double hc_default_force_offset[HC_NF] = {@OFFSET@};

void hc_default_params(hc_params_t* params) {
  int i;
  params->saturation = HC_DEFAULT_SATURATION;
  for (i = 0; i < HC_NF; ++i) params->force_offset[i] = hc_default_force_offset[i];
}

int hc_init(hc_state_t* state, const hc_params_t* params) {
  int i;
  if (!(params->saturation > 0.0)) return HC_ERR_PARAMS;
  for (i = 0; i < HC_NF; ++i)
    if (!isfinite(params->force_offset[i])) return HC_ERR_PARAMS;
  state->params = *params;
  hc_reset(state);
  return HC_OK;
}

void hc_reset(hc_state_t* state) {
  int i;
  for (i = 0; i < HC_NW; ++i) state->reference[i] = 0.0;
  for (i = 0; i < HC_NU; ++i) state->command[i] = 0.0;
  for (i = 0; i < HC_NF; ++i) state->force[i] = 0.0;
  for (i = 0; i < HC_NM; ++i) state->last[i] = 0.0;
  state->phase = 0;
  state->pending_reset = 0;
  state->has_reference = 0;
}

void hc_set_reference(hc_state_t* state, const double reference[HC_NW]) {
  int i;
  for (i = 0; i < HC_NW; ++i) state->reference[i] = reference[i];
  state->has_reference = 1;
}

/* the reference before any reset: the measured link position(s), at rest */
static void hc_initial_reference(hc_state_t* state, const double* y) {
  int i;
  for (i = 0; i < HC_NW; ++i) state->reference[i] = 0.0;
  for (i = 0; i < HC_NW / 2; ++i) state->reference[i] = y[i];
  state->has_reference = 1;
}

int hc_step(hc_state_t* state, const hc_measurement_t* measurement, hc_output_t* out) {
  double y[HC_NM], u[HC_NU], w[HC_NW];
  int i, admittance, reset;
  for (i = 0; i < HC_NQ; ++i) {
    y[i] = measurement->position[i];
    y[HC_NQ + i] = measurement->velocity[i];
  }
  for (i = 0; i < HC_NF; ++i) y[HC_NZ + i] = measurement->force[i] - state->params.force_offset[i];
  for (i = 0; i < HC_NM; ++i) {
    if (!isfinite(y[i])) {
      for (i = 0; i < HC_NU; ++i) out->command[i] = state->command[i];
      for (i = 0; i < HC_NW; ++i) out->reference[i] = state->reference[i];
      out->admittance = state->phase >= HC_IMPEDANCE_SAMPLES;
      out->reset = 0;
      out->phase = state->phase;
      return HC_ERR_MEASUREMENT;
    }
  }
  if (!state->has_reference) hc_initial_reference(state, y);
  admittance = state->phase >= HC_IMPEDANCE_SAMPLES;
  reset = admittance && (state->phase == HC_IMPEDANCE_SAMPLES || state->pending_reset);
  if (!admittance) {
    hc_impedance(y, state->reference, &state->params.saturation, u, w);
  } else if (reset) {
    hc_reset_sample(y, state->reference, &state->params.saturation, u, w);
  } else {
    hc_admittance(y, state->reference, &state->params.saturation, u, w);
  }
  state->pending_reset = 0;
  for (i = 0; i < HC_NW; ++i) state->reference[i] = w[i];
  for (i = 0; i < HC_NU; ++i) state->command[i] = u[i];
  for (i = 0; i < HC_NF; ++i) state->force[i] = y[HC_NZ + i];
  for (i = 0; i < HC_NM; ++i) state->last[i] = y[i];
  for (i = 0; i < HC_NU; ++i) out->command[i] = u[i];
  for (i = 0; i < HC_NW; ++i) out->reference[i] = w[i];
  out->admittance = admittance;
  out->reset = reset;
  out->phase = state->phase;
  state->phase = state->phase + 1 == HC_PERIOD_SAMPLES ? 0 : state->phase + 1;
  return HC_OK;
}

void hc_skip(hc_state_t* state, long samples) {
  double y[HC_NM], u[HC_NU], w[HC_NW];
  long k;
  int i;
  for (k = 0; k < samples; ++k) {
    int admittance = state->phase >= HC_IMPEDANCE_SAMPLES;
    if (state->phase == 0) state->pending_reset = 0; /* a new period resets normally */
    if (admittance && state->phase == HC_IMPEDANCE_SAMPLES) state->pending_reset = 1;
    /* the held force reading drives the filter; the held command stays */
    for (i = 0; i < HC_NM; ++i) y[i] = state->last[i];
    for (i = 0; i < HC_NF; ++i) y[HC_NZ + i] = state->force[i];
    if (state->has_reference && !state->pending_reset && (admittance || @REF_IN_IMP@)) {
      if (admittance)
        hc_admittance(y, state->reference, &state->params.saturation, u, w);
      else
        hc_impedance(y, state->reference, &state->params.saturation, u, w);
      for (i = 0; i < HC_NW; ++i) state->reference[i] = w[i];
    }
    state->phase = state->phase + 1 == HC_PERIOD_SAMPLES ? 0 : state->phase + 1;
  }
  if (state->phase == 0) state->pending_reset = 0;
}
"""


def _fill(template: str, values: dict[str, str]) -> str:
    for k, v in values.items():
        template = template.replace(f"@{k}@", v)
    return template


def _names(ce: ControllerExport) -> dict[str, str]:
    lay, nq = ce.layout, ce.layout.nq
    pos = ", ".join(f"[{i}] {n}" for i, n in enumerate(ce.coord_names[:nq]))
    vel = ", ".join(f"[{i}] {n}" for i, n in enumerate(ce.coord_names[nq:]))
    if lay.ndof:
        force, command = "tau_ext (joint torques of the contact, J^T F_ext)", "joint torques tau"
    elif ce.model == "lwr-joint":
        force, command = "tau_ext (link-side joint torque of the contact)", "motor torque tau_m"
    elif ce.model.startswith("flexible"):
        force, command = "F_ext on the link", "motor force F_m"
    else:
        force, command = "F_ext on the mass", "actuator force F"
    return {"COORDS": f"positions {pos}; velocities {vel}", "FORCE": force,
            "COMMAND": command, "REFS": ", ".join(f"[{i}] {n}" for i, n in
                                                  enumerate(ce.ref_names))}


def render(ce: ControllerExport, name: str = LIB_NAME) -> tuple[str, str]:
    """``(header, source)`` of the library (module doc)."""
    emitted = {}
    cnames = {"impedance": "hc_impedance", "reset": "hc_reset_sample",
              "admittance": "hc_admittance"}
    docs = {"impedance": "impedance sample: the impedance law; reference "
                         + ("integrated" if ce.reference_in_impedance else "held"),
            "reset": "first admittance sample: reset, admittance law, reference filter",
            "admittance": "admittance sample: admittance law, reference filter"}
    for kind, fun in ce.functions.items():
        emitted[kind] = emit_function(fun, cnames[kind], ["y", "w", "u_max", "p", "s", "e"],
                                      ["u", "w_next"], doc=docs[kind],
                                      constants={3: "hc_p", 4: "hc_s", 5: "hc_e"})
    libm = sorted(set().union(*(e.libm for e in emitted.values())))
    m, sch, lay = ce.meta, ce.schedule, ce.layout
    libm_note = (" * LINKING: libm functions used: " + ", ".join(libm) + " (link with -lm);"
                 " isfinite is a macro.\n") if libm else \
        " * LINKING: no libm function is called (isfinite is a macro); -lm is harmless.\n"
    kh = m.get("k_h") or []
    rho = m.get("rho_phi")
    ref_note = "(its exact zero-order-hold discretisation at HC_SAMPLE_TIME)" \
        if not ce.reference_in_impedance else \
        (f"(in every sample, impedance ones too: {m.get('reference_substeps')} "
         f"{m.get('reference_method')} Runge-Kutta\n *      substeps over HC_SAMPLE_TIME, "
         "the simulator's own integration of the reference ODE)")
    common = {"LIB": name, "MODEL": ce.model, "VERSION": str(m.get("version", ""))}
    offset = np.asarray(m.get("force_offset") or [0.0], float)
    if offset.size == 1:
        offset = np.full(lay.nf, float(offset[0]))
    if offset.size != lay.nf or not np.all(np.isfinite(offset)):
        raise ExportError(f"force offset must be one number or {lay.nf} finite numbers")
    header = _fill(_HEADER, common | _names(ce) | {
        "GUARD": f"{name.upper()}_H", "MODEL_S": _c_string(ce.model),
        "PRESET_S": _c_string(m.get("preset")), "VERSION_S": _c_string(m.get("version")),
        "GAINS_S": _c_string(m.get("gains")), "TS": c_double(sch.sample_time),
        "DELTA": c_double(sch.samples * sch.sample_time), "N": c_double(sch.n),
        "NREQ": c_double(m.get("n_requested", sch.n)), "P": str(sch.samples),
        "PI": str(sch.impedance), "PA": str(sch.admittance), "D": str(sch.delay),
        "KE": c_double(m.get("k_e", 0.0)),
        "RHO": "NAN /* not computed for this model */" if rho is None else c_double(rho),
        "KPA": c_double(m.get("k_pa", 0.0)), "KH": _array_define("HC_K_H", kh),
        "SAT": c_double(m.get("saturation", math.inf)),
        "PARAMS": "\n".join(_param_lines(m)), "NQ": str(lay.nq), "NF": str(lay.nf),
        "NU": str(lay.nu), "NW": str(lay.nw), "LIBM": libm_note.rstrip("\n"),
        "REFNOTE": ref_note})
    used = set().union(*(e.constants for e in emitted.values()))
    arrays = "".join(
        f"static const double {cname}[{max(np.size(v), 1)}] = "
        f"{{{', '.join(c_double(x) for x in np.ravel(v)) or '0.0'}}};\n"
        for name, cname in (("p", "hc_p"), ("s", "hc_s"), ("e", "hc_e")) if cname in used
        for v in [ce.constants[name]])
    source = _fill(_SOURCE, common | {
        "FUNCTIONS": ("/* the parameters (p), environment model (s) and reference ZOH (e) of "
                      "the step, read-only */\n" + arrays + "\n"
                      + "\n".join(e.code for e in emitted.values())),
        "OFFSET": ", ".join(c_double(v) for v in offset),
        "REF_IN_IMP": "1" if ce.reference_in_impedance else "0"})
    return header, source


def write_library(ce: ControllerExport, out_dir, *, force: bool = False,
                  name: str = LIB_NAME) -> list[Path]:
    """Write ``<name>.h``, ``<name>.c`` and ``<name>.json`` into ``out_dir``.

    The folder must not exist or be empty (``force``: replace those files).  Everything
    is written to a temporary sibling first and moved into place when complete.

    Parameters
    ----------
    ce : ControllerExport
        The controller at its design point (:func:`controller_export`).
    out_dir : str or pathlib.Path
        Folder to write into (created).
    force : bool
        Write into a non-empty folder, replacing the three files.
    name : str
        Base name of the files and prefix of nothing else (the C symbols stay ``hc_``).

    Returns
    -------
    list of pathlib.Path
        The files written.

    Raises
    ------
    ExportError
        ``out_dir`` is a file, not empty (without ``force``), or its parent is missing.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ExportError(f"--out: {str(out)!r} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise ExportError(f"--out: {str(out)!r} exists and is not empty (use --force to "
                          "write into it)")
    parent = out.resolve().parent
    if not parent.is_dir():
        raise ExportError(f"--out: the parent folder of {str(out)!r} does not exist")
    header, source = render(ce, name)
    meta = dict(ce.meta) | {
        "files": [f"{name}.h", f"{name}.c"], "samples_per_period": ce.schedule.samples,
        "impedance_samples": ce.schedule.impedance,
        "admittance_samples": ce.schedule.admittance, "delay_samples": ce.schedule.delay,
        "sample_time": ce.schedule.sample_time, "n": ce.schedule.n,
        "coordinates": list(ce.coord_names), "reference": list(ce.ref_names)}
    try:
        text = json.dumps(meta, indent=1, allow_nan=True, default=float)
    except (TypeError, ValueError) as exc:
        raise ExportError(f"metadata is not JSON-serialisable: {exc}") from None
    files = {f"{name}.h": header, f"{name}.c": source, f"{name}.json": text + "\n"}
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=parent))
    try:
        for fname, body in files.items():
            (tmp / fname).write_text(body, encoding="utf-8")
        if not out.exists():
            os.replace(tmp, out)
        else:
            for fname in files:
                os.replace(tmp / fname, out / fname)
    except OSError as exc:
        raise ExportError(f"--out: cannot write {str(out)!r}: {exc}") from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return [out / f for f in files]


def controller_c(model: str, out_dir, *, force: bool = False, **kw) -> list[Path]:
    """Write the controller library of ``model`` (:func:`controller_export` options) into
    ``out_dir`` (:func:`write_library`); returns the files written.

    Parameters
    ----------
    model : str
        One of :data:`EXPORT_MODELS`.
    out_dir : str or pathlib.Path
        Folder to write into; checked before the design is computed.
    force : bool
        Write into a non-empty folder, replacing the files.
    **kw
        The keyword arguments of :func:`controller_export` (``sample_time``, ``delta``,
        ``n`` ...).

    Raises
    ------
    ExportError, LiftedInputError
        As :func:`controller_export` and :func:`write_library`.
    """
    out = Path(out_dir)
    if out.is_dir() and any(out.iterdir()) and not force:  # before any computation
        raise ExportError(f"--out: {str(out)!r} exists and is not empty (use --force to "
                          "write into it)")
    return write_library(controller_export(model, **kw), out_dir, force=force)

