"""Time simulation of the N-DOF rigid models of chapter 4 (``rigid-ndof-linear``, 4.1, and
``rigid-ndof-nonlinear``, 4.2) with the actual control laws on the plant.

The laws come from the models' :class:`~symbolic.model.ModelSpec` (``dof`` joints),
translated by :func:`hybrid_opt.bridge.sympy_to_casadi` into CasADi ``SX`` functions of the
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
parameters); with ``gravity_compensation=False`` the controller's G(q) uses ``g = 0``
while the plant keeps gravity. In both models the reference ODE also runs in the
impedance mode (the spec's ``carries_reference``, (4.19) and (4.49) rows 3-4), unlike the
1-DOF simulator, which holds it: this is what makes the state at ``t = k delta`` equal
``A_dis^k X_0``.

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
Runge-Kutta substeps (option ``plant``). The reference ODE is always integrated.

Results name the states after the spec's symbols, ``q_1 .. q_N, qdot_1 .. qdot_N`` and
``q_d_1 .. q_d_N, qdot_d_1 .. qdot_d_N`` (as the 1-DOF results use ``x, xdot, x_d,
xdot_d``); ``force`` and ``control`` are ``(N, steps + 1)`` arrays. Metrics
(:func:`ndof_metrics`): the 1-DOF metrics of every joint (keys suffixed ``_q_<j>``), and the
1-DOF keys themselves as joint-space aggregates (Euclidean norms over the joints, worst
joint for overshoot and settling time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import cache, lru_cache

import casadi as ca
import numpy as np
import sympy as sp

from hybrid_opt.bridge import sympy_to_casadi
from symbolic.model import ModelSpec
from symbolic.models import NDOF, get_spec
from symbolic.numeric import resolve

from .integrators import integrate
from .kernels import Accumulator, compile_disabled
from .metrics import run_metrics, switch_jumps
from .options import Options, SimulationInputError
from .run import (
    SimulationResult,
    _check_divergence,
    _grid,
    _options,
    divergence_time,
    substeps_for,
    switch_schedule,
    zoh_discretisation,
)
from .steps import delayed, zoh_apply

#: the planar two-link arm of ``rigid-ndof-nonlinear`` (kg, m, m/s^2)
ARM_DEFAULTS = {"m_1": 1.0, "m_2": 1.0, "l_1": 0.5, "l_2": 0.5, "g": 9.81}
#: entry of ``p`` for the controller's gravity constant (``g`` or 0, ``gravity_compensation``)
CONTROLLER_GRAVITY = "g_controller"
#: Newton steps of the reset (the conditions are affine: one is exact, one polishes)
RESET_NEWTON = 2
#: options of the 1-DOF simulator that have no meaning here
_UNSUPPORTED = {"k_h": (), "k_pa": 0.0, "surface": 0.5}


class NdofInputError(SimulationInputError):
    """An N-DOF simulation input that is inconsistent (dof, vector lengths, options)."""


def two_link_arm(q: list, qd: list, arm: dict[str, sp.Expr]) -> tuple[sp.Matrix, sp.Matrix,
                                                                       sp.Matrix]:
    """M(q), C(q, qdot), G(q) of a planar two-link arm, point masses at the link ends.

    ``q_1`` is measured from the horizontal, ``q_2`` relative to link 1; gravity along
    ``-y``. ``C`` is the Christoffel form (``Mdot - 2 C`` skew), so (4.35) holds with
    ``C(q, qdot) qdot`` the Coriolis and centrifugal torques.
    """
    m1, m2, l1, l2, g = (arm[k] for k in ("m_1", "m_2", "l_1", "l_2", "g"))
    c1, c2, s2, c12 = sp.cos(q[0]), sp.cos(q[1]), sp.sin(q[1]), sp.cos(q[0] + q[1])
    m11 = (m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2
    m12 = m2 * l2**2 + m2 * l1 * l2 * c2
    M = sp.Matrix([[m11, m12], [m12, m2 * l2**2]])
    h = m2 * l1 * l2 * s2
    C = sp.Matrix([[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0]])
    G = sp.Matrix([(m1 + m2) * g * l1 * c1 + m2 * g * l2 * c12, m2 * g * l2 * c12])
    return M, C, G


def solve(a: ca.SX, b: ca.SX) -> ca.SX:
    """``a^-1 b`` by Gaussian elimination without pivoting, unrolled in ``SX``.

    For the matrices met here: the SPD mass matrix of (4.1) / (4.35), and the reset
    Jacobian, block-triangular with ``K_p``-like SPD diagonal blocks (4.21)-(4.22), whose
    leading minors are nonzero. Exact arithmetic of the entries, no symbolic QR
    (``ca.solve`` on ``SX`` loses digits, DESIGN section 5).
    """
    n = a.size1()
    rows = [[a[i, j] for j in range(n)] + [b[i, k] for k in range(b.size2())]
            for i in range(n)]
    for k in range(n):
        for i in range(k + 1, n):
            f = rows[i][k] / rows[k][k]
            rows[i] = [rows[i][j] - f * rows[k][j] if j > k else ca.SX(0)
                       for j in range(len(rows[i]))]
    x = [None] * n
    for i in reversed(range(n)):
        acc = [rows[i][n + k] for k in range(b.size2())]
        for j in range(i + 1, n):
            acc = [acc[k] - rows[i][j] * x[j][k] for k in range(b.size2())]
        x[i] = [v / rows[i][i] for v in acc]
    return ca.vertcat(*[ca.horzcat(*r) for r in x])


@dataclass(frozen=True, eq=False)
class NdofLaws:
    """CasADi functions of one N-DOF model's plant, laws, reference ODE and reset (module doc).

    ``p`` holds the spec's matrix parameters (row-major, ``dof^2`` entries each, in
    ``spec.params`` order), then ``q_0`` (``dof``), ``m_hat``, and the arm parameters of
    the nonlinear model. ``K`` is the controller's spring model ``K_e`` (row-major).
    """

    model_id: str
    dof: int
    spec: ModelSpec
    param_names: tuple[str, ...]  # the spec's matrix parameters in p
    arm_names: tuple[str, ...]
    coord_names: tuple[str, ...]
    ref_names: tuple[str, ...]
    plant: ca.Function  # (z, u, f_tot, p) -> zdot
    law_i: ca.Function  # (z, f, p) -> tau
    law_a: ca.Function  # (z, w, f, p) -> tau
    reference: ca.Function  # (w, f, p) -> wdot
    reset: ca.Function  # (z, f, K, p) -> w
    reference_in_impedance: bool

    @property
    def n_p(self) -> int:
        return len(self.param_names) * self.dof**2 + self.dof + 1 + len(self.arm_names)


def _undefined(spec: ModelSpec, q: list, qd: list, scale: sp.Expr,
               arm: dict[str, sp.Symbol]) -> dict:
    """The nonlinear spec's M_ij(q), C_ij(q, qdot), G_i(q) -> the arm (M scaled by ``scale``)."""
    M, C, G = two_link_arm(q, qd, arm)
    n = spec.dof
    out: dict = {}
    for i in range(n):
        out[sp.Function(f"G_{i + 1}")(*q)] = G[i]
        for j in range(n):
            a, b = min(i, j), max(i, j)
            out[sp.Function(f"M_{a + 1}{b + 1}")(*q)] = scale * M[a, b]
            out[sp.Function(f"C_{i + 1}{j + 1}")(*q, *qd)] = C[i, j]
    return out


@cache
def ndof_laws(model_id: str, dof: int) -> NdofLaws:
    """Build (once per process and ``dof``) the CasADi functions of an N-DOF model."""
    if model_id not in NDOF:
        raise NdofInputError(f"{model_id} is not an N-DOF model ({', '.join(sorted(NDOF))})")
    spec = get_spec(model_id, dof)
    nonlinear = model_id == "rigid-ndof-nonlinear"
    if nonlinear and dof != 2:
        raise NdofInputError(f"simulate {model_id} needs dof = 2 (its plant is a planar "
                             f"two-link arm), got dof = {dof}")
    n = dof
    q = [c.pos for c in spec.coords]
    qd = [c.vel for c in spec.coords]
    qdd = [c.acc for c in spec.coords]
    rq = [c.pos for c in spec.reference.coords]
    rqd = [c.vel for c in spec.reference.coords]
    mats = [p for p in spec.params if p.is_matrix]
    m_hat = sp.Symbol("m_hat", positive=True)
    arm = {k: sp.Symbol(k, positive=True) for k in ARM_DEFAULTS} if nonlinear else {}
    if nonlinear:  # the controller's gravity: g, or 0 without gravity compensation
        arm[CONTROLLER_GRAVITY] = sp.Symbol(CONTROLLER_GRAVITY, real=True)
    q0 = [sp.Symbol(f"q_0_{i + 1}", real=True) for i in range(n)]
    rates0 = {sp.Symbol(f"{s}_{i + 1}", real=True): sp.Integer(0)
              for s in ("qdot_0", "qddot_0") for i in range(n)}  # (4.11)

    z, w = ca.SX.sym("z", 2 * n), ca.SX.sym("w", 2 * n)
    u, f, fdd = ca.SX.sym("u", n), ca.SX.sym("f", n), ca.SX.sym("qdd", n)
    K = ca.SX.sym("K", n * n)
    p = ca.SX.sym("p", len(mats) * n * n + n + 1 + len(arm))
    table: dict[sp.Symbol, ca.SX] = {}
    for k, par in enumerate(mats):
        for i in range(n):
            for j in range(n):
                table[par.symbol[i, j]] = p[(k * n + i) * n + j]
    base = len(mats) * n * n
    table |= {s: p[base + i] for i, s in enumerate(q0)} | {m_hat: p[base + n]}
    table |= {s: p[base + n + 1 + i] for i, s in enumerate(arm.values())}
    table |= {s: z[i] for i, s in enumerate(q + qd)} | {s: w[i] for i, s in enumerate(rq + rqd)}
    table |= {s: f[i] for i, s in enumerate(spec.f_ext)} | {s: u[i] for i, s in
                                                           enumerate(spec.control)}
    table |= {s: fdd[i] for i, s in enumerate(qdd)}

    if nonlinear:
        true_subs = _undefined(spec, q, qd, sp.Integer(1), arm)
        est_subs = _undefined(spec, q, qd, m_hat, arm | {"g": arm[CONTROLLER_GRAVITY]})
    else:
        true_subs = {}
        M = spec.param("M").symbol
        est_subs = {M[i, j]: m_hat * M[i, j] for i in range(n) for j in range(n)}

    def ca_list(exprs: list, subs: dict) -> ca.SX:
        memo: dict = {}
        return ca.vertcat(*[sympy_to_casadi(sp.sympify(e).xreplace(subs).xreplace(rates0),
                                            table, memo) for e in exprs])

    def accel(eom: ca.SX, tau: ca.SX, force: ca.SX) -> ca.SX:
        """qddot of ``eom(qddot) = 0`` with ``tau``, ``force`` substituted (a linear solve)."""
        e = ca.substitute(eom, ca.vertcat(u, f), ca.vertcat(tau, force))
        mass = ca.jacobian(e, fdd)
        return solve(mass, -ca.substitute(e, fdd, ca.DM.zeros(n)))

    eom_true = ca_list(spec.eom, true_subs)
    eom_hat = ca_list(spec.eom, est_subs)
    plant = ca.Function("plant", [z, u, f, p], [ca.vertcat(z[n:], accel(eom_true, u, f))],
                        ["z", "u", "f", "p"], ["zdot"])
    tau_i = ca_list(spec.impedance.expr, est_subs)
    tau_a = ca_list(spec.admittance.expr, est_subs)
    wdot = ca.vertcat(w[n:], ca_list(spec.reference.accel, {}))
    law_i = ca.Function("law_i", [z, f, p], [tau_i], ["z", "f", "p"], ["tau"])
    law_a = ca.Function("law_a", [z, w, f, p], [tau_a], ["z", "w", "f", "p"], ["tau"])
    reference = ca.Function("reference", [w, f, p], [wdot], ["w", "f", "p"], ["wdot"])

    # reset (4.21)-(4.22) / (4.61): tau and dtau/dt continuous, on the controller's model
    f_rate = -ca.reshape(K, n, n).T @ z[n:]  # K row-major
    zdot_i = ca.vertcat(z[n:], accel(eom_hat, tau_i, f))
    zdot_a = ca.vertcat(z[n:], accel(eom_hat, tau_a, f))
    rate_i = ca.jtimes(tau_i, ca.vertcat(z, f), ca.vertcat(zdot_i, f_rate))
    rate_a = ca.jtimes(tau_a, ca.vertcat(z, w, f), ca.vertcat(zdot_a, wdot, f_rate))
    resid = ca.vertcat(tau_a - tau_i, rate_a - rate_i)
    update = w - solve(ca.jacobian(resid, w), resid)
    guess = z  # q_d = q, qdot_d = qdot: the solution of (4.64)
    for _ in range(RESET_NEWTON):
        guess = ca.substitute(update, w, guess)
    reset = ca.Function("reset", [z, f, K, p], [guess], ["z", "f", "K", "p"], ["w"])
    return NdofLaws(
        model_id=model_id, dof=n, spec=spec, param_names=tuple(p_.name for p_ in mats),
        arm_names=tuple(arm), coord_names=tuple(str(s) for s in q + qd),
        ref_names=tuple(str(s) for s in rq + rqd), plant=plant, law_i=law_i, law_a=law_a,
        reference=reference, reset=reset,
        reference_in_impedance=spec.impedance.carries_reference,
    )


# --------------------------------------------------------------------------------------
# step functions; s = [K_e (n^2, row-major), rest (n), b, c, u_max]
# --------------------------------------------------------------------------------------


def n_sim(dof: int) -> int:
    return dof * dof + dof + 3


def _env(q: ca.SX, s: ca.SX, n: int) -> ca.SX:
    """tau_ext = -K_e (q - rest), (4.10) / (4.44)."""
    return -ca.reshape(s[:n * n], n, n).T @ (q - s[n * n:n * n + n])


def _friction(qd: ca.SX, s: ca.SX, n: int) -> ca.SX:
    b, c = s[n * n + n], s[n * n + n + 1]
    return -b * qd - c * ca.sign(qd)


def _sat(u: ca.SX, s: ca.SX, n: int) -> ca.SX:
    top = s[n * n + n + 2]
    return ca.fmin(ca.fmax(u, -top), top)


def _symbols(laws: NdofLaws, nx: int, nc: int | None):
    n = laws.dof
    X = ca.SX.sym("X", nx)
    c = None if nc is None else ca.SX.sym("c", nc)
    return X, c, ca.SX.sym("p", laws.n_p), ca.SX.sym("s", n_sim(n))


@cache
def continuous_step(model_id: str, dof: int, dt: float, substeps: int,
                    method: str) -> ca.Function:
    """``(X = [z; w], c = [mode, reset], p, s) -> (X1, y)``: laws inside the integrator.

    ``y = [tau, tau_i, tau_a, tau_a before the reset, tau_ext]`` at the step's start.
    """
    laws = ndof_laws(model_id, dof)
    n = dof
    X, c, p, s = _symbols(laws, 4 * n, 2)
    mode, reset = c[0], c[1]
    z, w = X[:2 * n], X[2 * n:]
    f0 = _env(z[:n], s, n)
    w0 = ca.if_else(reset > 0.5, laws.reset(z, f0, s[:n * n], p), w)
    ui0 = _sat(laws.law_i(z, f0, p), s, n)
    ua0 = _sat(laws.law_a(z, w0, f0, p), s, n)
    gate = 1 if laws.reference_in_impedance else mode

    def rhs(Y: ca.SX) -> ca.SX:
        zz, ww = Y[:2 * n], Y[2 * n:]
        f = _env(zz[:n], s, n)
        tau = ca.if_else(mode > 0.5, laws.law_a(zz, ww, f, p), laws.law_i(zz, f, p))
        zdot = laws.plant(zz, _sat(tau, s, n), f + _friction(zz[n:], s, n), p)
        return ca.vertcat(zdot, gate * laws.reference(ww, f, p))

    X1 = integrate(rhs, ca.vertcat(z, w0), dt, substeps, method)
    ua_pre = _sat(laws.law_a(z, w, f0, p), s, n)
    y = ca.vertcat(ca.if_else(mode > 0.5, ua0, ui0), ui0, ua0, ua_pre, f0)
    return ca.Function("ndof_continuous_step", [X, c, p, s], [X1, y],
                       ["X", "c", "p", "s"], ["X1", "y"])


@cache
def sampled_step(model_id: str, dof: int, dt: float, substeps: int, method: str,
                 delay: int, exact: bool) -> ca.Function:
    """``(X = [z; w; tau_held; f_held; buffer], c = [mode, reset, update, noise], p, s, e)``.

    At an update the controller samples the (delayed, noisy) ``q, qdot, tau_ext``, resets
    the reference if asked and holds its command and force reading (ZOH); the plant is
    advanced under the held command by ``e = [Phi, Gamma]`` (``exact``, a linear plant) or
    by Runge-Kutta substeps (``e`` unused). ``y = [tau, tau_ext]``.
    """
    laws = ndof_laws(model_id, dof)
    n = dof
    nm = 3 * n
    X, c, p, s = _symbols(laws, 6 * n + delay * nm, 3 + nm)
    e = ca.SX.sym("e", 2 * n * (3 * n + 1))
    mode, reset, update, noise = c[0], c[1], c[2], c[3:]
    z, w = X[:2 * n], X[2 * n:4 * n]
    u_held, f_held, buf = X[4 * n:5 * n], X[5 * n:6 * n], X[6 * n:]
    f_true = _env(z[:n], s, n)
    now = ca.vertcat(z, f_true) + noise
    meas, buf1 = delayed(now, buf, update, nm, delay)
    zm, fm = meas[:2 * n], meas[2 * n:]
    w0 = ca.if_else(reset * update > 0.5, laws.reset(zm, fm, s[:n * n], p), w)
    tau = ca.if_else(mode > 0.5, laws.law_a(zm, w0, fm, p), laws.law_i(zm, fm, p))
    u1 = ca.if_else(update > 0.5, _sat(tau, s, n), u_held)
    f1 = ca.if_else(update > 0.5, fm, f_held)
    gate = 1 if laws.reference_in_impedance else mode

    def plant(zz: ca.SX) -> ca.SX:
        f = _env(zz[:n], s, n)
        return laws.plant(zz, u1, f + _friction(zz[n:], s, n), p)

    z1 = zoh_apply(e, z, u1) if exact else integrate(plant, z, dt, substeps, method)
    w1 = integrate(lambda ww: gate * laws.reference(ww, f1, p), w0, dt, substeps, method)
    X1 = ca.vertcat(z1, w1, u1, f1, buf1)
    return ca.Function("ndof_sampled_step", [X, c, p, s, e], [X1, ca.vertcat(u1, f_true)],
                       ["X", "c", "p", "s", "e"], ["X1", "y"])


@cache
def plant_linearisation(model_id: str, dof: int) -> ca.Function:
    """``(z, p, s) -> (A, B, c)``: ``zdot = A z + B tau + c`` of the plant with the spring
    environment and viscous friction (no Coulomb), at ``z`` (exact for the linear model)."""
    laws = ndof_laws(model_id, dof)
    n = dof
    z, _, p, s = _symbols(laws, 2 * n, None)
    u = ca.SX.sym("u", n)
    ftot = _env(z[:n], s, n) - s[n * n + n] * z[n:]
    rhs = laws.plant(z, u, ftot, p)
    a, b = ca.jacobian(rhs, z), ca.jacobian(rhs, u)
    c0 = ca.substitute(rhs - a @ z - b @ u, ca.vertcat(z, u), ca.DM.zeros(3 * n))
    return ca.Function("ndof_plant_lin", [z, p, s], [a, b, c0])


@cache
def ideal_step(model_id: str, dof: int, dt: float, substeps: int, method: str) -> ca.Function:
    """The desired impedance (4.2) / (4.36) with the environment, on ``(q, qdot)``."""
    laws = ndof_laws(model_id, dof)
    n = dof
    X, _, p, s = _symbols(laws, 2 * n, None)
    X1 = integrate(lambda Y: laws.reference(Y, _env(Y[:n], s, n), p), X, dt, substeps, method)
    return ca.Function("ndof_ideal_step", [X, p, s], [X1, _env(X[:n], s, n)],
                       ["X", "p", "s"], ["X1", "y"])


@cache
def jacobians(model_id: str, dof: int) -> ca.Function:
    """``(X = [z; w], p, s) ->`` Jacobians of the impedance and admittance closed loops, of
    the plant alone (``u`` fixed) and of the ideal dynamics, for the substep choice."""
    laws = ndof_laws(model_id, dof)
    n = dof
    X, _, p, s = _symbols(laws, 4 * n, None)
    z, w = X[:2 * n], X[2 * n:]
    f = _env(z[:n], s, n)
    ftot = f + _friction(z[n:], s, n)
    outs = []
    for tau in (laws.law_i(z, f, p), laws.law_a(z, w, f, p)):
        rhs = ca.vertcat(laws.plant(z, tau, ftot, p), laws.reference(w, f, p))
        outs.append(ca.jacobian(rhs, X))
    outs.append(ca.jacobian(laws.plant(z, ca.DM.zeros(n), ftot, p), z))
    outs.append(ca.jacobian(laws.reference(z, f, p), z))
    return ca.Function("ndof_jacobians", [X, p, s], outs)


@lru_cache(maxsize=64)
def _kernel(kind: str, args: tuple, no_compile: bool) -> Accumulator:
    del no_compile  # part of the key (see hybrid_opt.simulate.kernels.accumulator)
    builder = {"continuous": continuous_step, "sampled": sampled_step, "ideal": ideal_step}
    return Accumulator(builder[kind](*args), mapped=kind != "ideal")


def kernel(kind: str, *args) -> Accumulator:
    """The memoised, compiled accumulated step ``kind`` (``continuous``, ``sampled``,
    ``ideal``) of :mod:`hybrid_opt.simulate.kernels`, built from this module's steps."""
    return _kernel(kind, tuple(args), compile_disabled())


# --------------------------------------------------------------------------------------
# inputs
# --------------------------------------------------------------------------------------


def per_joint(name: str, value, dof: int, default: float) -> np.ndarray:
    """A number (the same for every joint) or ``dof`` numbers, as a float vector."""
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
                q0: np.ndarray, m_hat: float,
                gravity_compensation: bool) -> tuple[dict, np.ndarray]:
    """Resolved model parameters (``K_e = k_e I``) with the arm's, and the vector ``p``."""
    over = dict(overrides)
    arm = dict(ARM_DEFAULTS)
    for name in list(over):
        if name in ARM_DEFAULTS:
            if not laws.arm_names:
                raise NdofInputError(f"{name} is a parameter of the two-link arm of "
                                     "rigid-ndof-nonlinear only")
            arm[name] = over.pop(name)
    for name, v in arm.items():
        try:
            arm[name] = float(v)
        except (TypeError, ValueError):
            raise NdofInputError(f"{name} must be a number, got {v!r}") from None
        if not (math.isfinite(arm[name]) and (arm[name] > 0 or name == "g")):
            raise NdofInputError(f"arm parameter {name} must be > 0, got {v!r}")
    over["k_e"] = k_e  # K_e = k_e I, (4.10)
    values = resolve(laws.spec, preset, over)
    p = [np.asarray(values[nm], dtype=float).ravel() for nm in laws.param_names]
    arm[CONTROLLER_GRAVITY] = arm["g"] if gravity_compensation else 0.0
    p += [q0, [m_hat], [arm[k] for k in laws.arm_names]]
    if laws.arm_names:
        values |= {k: arm[k] for k in ARM_DEFAULTS}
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
    """
    out: dict[str, float] = {}
    per = []
    for j in range(q.shape[0]):
        m = run_metrics(t, q[j], q_ideal[j], force[j], x0=float(q0[j]),
                        x_init=float(q_init[j]), jumps_ai=jumps_ai[j], jumps_ia=jumps_ia[j])
        per.append(m)
        out |= {f"{k}_q_{j + 1}": v for k, v in m.items()}
    norm = np.linalg.norm
    out |= {
        "steady_state_error": float(norm(q[:, -1] - q_ideal[:, -1])),
        "final_error_vs_x0": float(norm(q[:, -1] - q0)),
        "final_position": float(norm(q[:, -1])),
        "overshoot_percent": max(m["overshoot_percent"] for m in per),
        "settling_time": max(m["settling_time"] for m in per),
        "rms_vs_ideal": float(np.sqrt(np.mean(np.sum((q - q_ideal) ** 2, axis=0)))),
        "peak_force": float(norm(force, axis=0).max()),
    }
    out |= switch_jumps(norm(jumps_ai, axis=0), norm(jumps_ia, axis=0))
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
    """
    dof = _dof(options.pop("dof", None))
    laws = ndof_laws(model, dof)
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
                            getattr(o, "gravity_compensation", True))
    kmat = np.zeros((dof, dof)) if o.environment == "free" else np.asarray(values["k_e"])
    s = np.concatenate([kmat.ravel(), rest, list(o.friction), [o.saturation]])
    grid = _grid(o, None)  # the 1-DOF schedule: it needs no model
    steps = grid["steps"]
    t = np.arange(steps + 1) * o.dt
    z0 = np.concatenate([q_init, np.zeros(dof)])
    w0 = z0.copy()
    jac = [np.array(a) for a in jacobians(model, dof)(np.concatenate([z0, w0]), p, s)]
    need_ideal = metrics or o.controller == "ideal"
    ideal = None
    if need_ideal:
        sub = substeps_for(o, _rho([jac[3]]))
        Xs, _ = kernel("ideal", model, dof, o.dt, sub, o.method).run(z0, (p, s), n=steps)
        ideal = np.column_stack([z0, Xs.T])
    scale = max(1.0, *np.abs(q0), *np.abs(q_init), *np.abs(rest))
    params = dict(values) | {f.name: getattr(o, f.name) for f in fields(Options)
                             if f.name not in ("controller", "surface", "k_h", "k_pa")}
    params |= {"dof": dof, "m_hat": m_hat, "x0": q0, "q_0": q0, "x_init": q_init,
               "env_rest": rest}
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
                          o.method)
            Xs, Ys = kern.run(X0, (p, s), np.column_stack([grid["mode"], grid["reset"]]))
        else:
            f_init = -kmat @ (q_init - rest)
            meas0 = np.concatenate([z0, f_init])
            X0 = np.concatenate([z0, w0, np.zeros(dof), f_init,
                                 np.tile(meas0, grid["delay"])])
            if exact:  # the plant's Phi, Gamma; the substeps serve the reference only
                a, b, c0 = (np.array(m) for m in plant_linearisation(model, dof)(z0, p, s))
                e = zoh_discretisation(a, b, c0, o.dt)
                sub = substeps_for(o, _rho(jac[3:]))
            else:
                e = np.zeros(2 * dof * (3 * dof + 1))
                sub = substeps_for(o, _rho(jac[2:]))
            c = np.zeros((steps, 3 + 3 * dof))
            c[:, 0], c[:, 1], c[:, 2] = grid["mode"], grid["reset"], grid["update"]
            if o.noise or o.noise_states:
                rng = np.random.default_rng(o.seed)
                noise = rng.standard_normal((3 * dof, steps))
                noise[:2 * dof] *= o.noise_states
                noise[2 * dof:] *= o.noise
                noise[:, grid["update"] == 0] = 0.0
                c[:, 3:] = noise.T
            kern = kernel("sampled", model, dof, o.dt, sub, o.method, grid["delay"], exact)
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
