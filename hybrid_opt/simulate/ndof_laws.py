"""The CasADi functions of an N-DOF rigid model of chapter 4 (:class:`NdofLaws`, built by
:func:`ndof_laws`): plant, impedance and admittance laws, reference ODE and reset, with the
planar two-link arm (:func:`two_link_arm`) behind ``rigid-ndof-nonlinear`` (module doc of
:mod:`hybrid_opt.simulate.ndof`)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import sympy as sp

from hybrid_opt.models.bridge import sympy_to_casadi
from hybrid_opt.simulate.options import SimulationInputError
from symbolic.model import ModelSpec
from symbolic.models import MODELS, NDOF
from symbolic.models.ndof import sym_matrix

#: the planar two-link arm of ``rigid-ndof-nonlinear`` (kg, m, m/s^2)
ARM_DEFAULTS = {"m_1": 1.0, "m_2": 1.0, "l_1": 0.5, "l_2": 0.5, "g": 9.81}
#: entry of ``p`` for the controller's gravity constant (``g`` or 0, ``gravity_compensation``)
CONTROLLER_GRAVITY = "g_controller"
#: Newton steps of the reset (the conditions are affine: one is exact, one polishes)
RESET_NEWTON = 2
#: largest dof of the simulator (the laws' matrix inverses are numeric, not SymPy's)
SIM_MAX_DOF = 12


class NdofInputError(SimulationInputError):
    """An N-DOF simulation input that is inconsistent (dof, vector lengths, options)."""


def two_link_arm(q: list, qd: list, arm: dict[str, sp.Expr]) -> tuple[sp.Matrix, sp.Matrix,
                                                                       sp.Matrix]:
    """M(q), C(q, qdot), G(q) of a planar two-link arm, point masses at the link ends.

    ``q_1`` is measured from the horizontal, ``q_2`` relative to link 1; gravity along
    ``-y``. ``C`` is the Christoffel form (``Mdot - 2 C`` skew), so (4.35) holds with
    ``C(q, qdot) qdot`` the Coriolis and centrifugal torques.

    Parameters
    ----------
    q, qd : list
        Joint angle and velocity symbols.
    arm : dict
        The arm's parameters (masses, lengths, ``g``) as symbols.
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
    (``ca.solve`` on ``SX`` loses digits, docs/architecture.rst, Numerics).

    Parameters
    ----------
    a : casadi.SX
        Square matrix (nonzero leading minors).
    b : casadi.SX
        Right-hand side(s).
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
        """Length of the parameter vector ``p``: the matrix parameters (``dof^2`` each), the
        rest position, one scalar and the arm's parameters.
        """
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


def _arm_symbols(spec: ModelSpec, q: list, qd: list, tag: str, arm, z: ca.SX,
                 g: ca.SX) -> tuple[dict, dict]:
    """The nonlinear spec's M_ij(q), C_ij(q, qdot), G_i(q) -> symbols, and those symbols ->
    the arm's ``SX`` at ``(q* + q, qdot)`` (``arm.functions``) with gravity ``g``."""
    n = spec.dof
    M, C, G = arm.functions(z[:n], z[n:], g)
    subs: dict = {}
    sx: dict = {}
    for i in range(n):
        s_g = sp.Symbol(f"arm_{tag}_G_{i + 1}", real=True)
        subs[sp.Function(f"G_{i + 1}")(*q)], sx[s_g] = s_g, G[i]
        for j in range(n):
            a, b = min(i, j), max(i, j)
            s_m = sp.Symbol(f"arm_{tag}_M_{a + 1}{b + 1}", real=True)
            s_c = sp.Symbol(f"arm_{tag}_C_{i + 1}{j + 1}", real=True)
            subs[sp.Function(f"M_{a + 1}{b + 1}")(*q)], sx[s_m] = s_m, M[a, b]
            subs[sp.Function(f"C_{i + 1}{j + 1}")(*q, *qd)], sx[s_c] = s_c, C[i, j]
    return subs, sx


@cache
def ndof_laws(model_id: str, dof: int, arm=None) -> NdofLaws:
    """Build (once per process, ``dof`` and ``arm``) the CasADi functions of an N-DOF model.

    ``arm`` (``rigid-ndof-nonlinear`` only): an :class:`hybrid_opt.models.robots.ArmPlant`, whose
    ``M(q)``, ``C(q, qdot)``, ``g(q)`` replace the planar two-link arm (parameters ``g``
    only; the controller's mass matrix is ``m_hat M(q)``, its gravity ``g_controller``).

    Parameters
    ----------
    model_id : str
        An N-DOF model id.
    dof : int
        Number of joints.
    arm : ArmPlant, optional
        A URDF arm (``rigid-ndof-nonlinear`` only).
    """
    if model_id not in NDOF:
        raise NdofInputError(f"{model_id} is not an N-DOF model ({', '.join(sorted(NDOF))})")
    if isinstance(dof, bool) or not 1 <= int(dof) <= SIM_MAX_DOF:
        raise NdofInputError(f"dof must be an integer in 1..{SIM_MAX_DOF}, got {dof}")
    inverses: dict[str, sp.Matrix] = {}

    def inverse(m: sp.Matrix, name: str) -> sp.Matrix:  # bound below to solve(m, I) in SX
        inverses[name] = sym_matrix(f"{name}_inv", m.rows)
        return inverses[name]

    spec = MODELS[model_id](dof, inverse=inverse)
    nonlinear = model_id == "rigid-ndof-nonlinear"
    if arm is not None and (not nonlinear or arm.dof != dof):
        raise NdofInputError(f"an arm's M(q), C(q, qdot), g(q) are the plant of "
                             f"rigid-ndof-nonlinear with dof = {arm.dof}, not {model_id} "
                             f"with dof = {dof}")
    if nonlinear and arm is None and dof != 2:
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
    plant_arm = arm
    arm = {k: sp.Symbol(k, positive=True) for k in ARM_DEFAULTS} if nonlinear else {}
    if plant_arm is not None:
        arm = {"g": sp.Symbol("g", real=True)}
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

    def p_arm(k: int) -> ca.SX:  # the plant's (0) and the controller's (1) gravity
        return p[base + n + 1 + k]

    for name, sym in inverses.items():  # M_theta^-1, M_d^-1: Gaussian elimination in SX
        par = spec.param(name).symbol
        inv = solve(ca.vertcat(*[ca.horzcat(*[table[par[i, j]] for j in range(n)])
                                 for i in range(n)]), ca.SX.eye(n))
        table |= {sym[i, j]: inv[i, j] for i in range(n) for j in range(n)}

    if plant_arm is not None:  # M, C, G -> symbols that stand for the arm's SX
        true_subs, true_sx = _arm_symbols(spec, q, qd, "true", plant_arm, z, p_arm(0))
        est_subs, est_sx = _arm_symbols(spec, q, qd, "hat", plant_arm, z, p_arm(1))
        est_subs = {k: (m_hat * v if str(k.func).startswith("M_") else v)
                    for k, v in est_subs.items()}
        table |= true_sx | est_sx
    elif nonlinear:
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


__all__ = ["ARM_DEFAULTS", "CONTROLLER_GRAVITY", "NdofInputError", "NdofLaws", "ndof_laws",
           "solve", "two_link_arm"]
