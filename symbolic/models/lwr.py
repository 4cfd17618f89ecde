"""One joint of the KUKA-DLR lightweight arm, chapter 6 (6.1)-(6.14).

Plant (6.1)-(6.3): ``m qddot + g(q) = tau + D_m K_m^-1 taudot + tau_ext``,
``B thetaddot + tau + D_m K_m^-1 taudot = tau_m``, ``tau = K_m (theta - q)``, gravity
``g(q) = -g_0 sin q`` (6.5). (6.2) prints ``D_m^-1 K_m taudot``; the dimensionally
consistent reading, the same term as in (6.1), is used (errata ledger).

Impedance (6.7) with the static link estimate ``qbar_l(theta) = h_l^-1(theta)``
(6.8)-(6.10); admittance (6.11) with reference (6.12); reset (6.14) by continuity of
``tau_m`` with ``qdot_d`` free (6.15). The external torque is measured. The model is
nonlinear: the matrices are its linearisation about the equilibrium
``q = q_d = q_0``, ``theta = q_0 + g(q_0)/K_m`` (free space), where (6.14) is solved
exactly by ``q_d = q_0``.
"""

from __future__ import annotations

import sympy as sp

from ..model import Coord, Law, ModelSpec, Param, Reference, Reset

pos = dict(positive=True)
q, qdot, qddot = sp.symbols("q qdot qddot", real=True)
th, thdot, thddot = sp.symbols("theta thetadot thetaddot", real=True)
q_d, qdot_d, qddot_d = sp.symbols("q_d qdot_d qddot_d", real=True)
tau, taudot, tau_m, tau_ext, q0 = sp.symbols("tau taudot tau_m tau_ext q_0", real=True)
m, m_hat, B, B_theta, K_m, D_m, g_0 = sp.symbols("m m_hat B B_theta K_m D_m g_0", **pos)
K_p, K_d, M_theta, D_theta, K_theta = sp.symbols("K_p K_d M_theta D_theta K_theta", **pos)
K_T, K_S = sp.symbols("K_T K_S", real=True)
e, edot, e_th, edot_th, e_d, edot_d = sp.symbols(
    "e edot e_theta edot_theta e_d edot_d", real=True
)


def gravity(angle: sp.Expr) -> sp.Expr:
    """g(q) of (6.5), amplitude ``g_0`` (73 Nm on the LWR joint)."""
    return -g_0 * sp.sin(angle)


def h_l(angle: sp.Expr) -> sp.Expr:
    """h_l(q) = q + K_m^-1 l(q), l(q) = g(q) - K_theta (q - q_0): (6.9), (6.10)."""
    return angle + (gravity(angle) - K_theta * (angle - q0)) / K_m


class qbar_l(sp.Function):  # noqa: N801 - the thesis's symbol
    """The static link estimate qbar_l(theta) = h_l^-1(theta) of (6.8).

    Its derivative is that of an inverse function, 1 / h_l'(qbar_l(theta)); its value is
    found by Newton iteration in the simulator.
    """

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        """The derivative of the inverse function: ``1 / h_l'(qbar_l(theta))``."""
        return 1 / sp.diff(h_l(q), q).xreplace({q: self})


THETA_STAR = h_l(q0)  # theta at the equilibrium: h_l(q_0) = q_0 + g(q_0)/K_m


def _qbar_at_equilibrium(arg: sp.Expr) -> sp.Expr:
    """qbar_l(h_l(q_0)) = q_0: the value of (6.8) at the equilibrium motor angle."""
    return q0 if sp.simplify(arg - THETA_STAR) == 0 else qbar_l(arg)


def lwr_params() -> list[Param]:
    """Parameters (6.5), (6.6), (6.13); names of the flexible models plus D_m, g_0, q_0."""
    return [
        Param("m", m, "kg m^2", "positive", "link inertia (6.5)", 3.6),
        Param("m_hat", m_hat, "kg m^2", "positive", "controller's estimate of m (default m)",
              None, lambda p: p["m"]),
        Param("B", B, "kg m^2", "positive", "motor inertia (6.5)", 1.5308),
        Param("B_theta", B_theta, "kg m^2", "positive", "normalised motor inertia, B/4.5 (6.6)",
              None, lambda p: p["B"] / 4.5),
        Param("K_m", K_m, "Nm/rad", "positive", "joint stiffness (6.5)", 24000.0),
        Param("D_m", D_m, "Nm s/rad", "positive", "joint damping (6.5)", 12.0),
        Param("g_0", g_0, "Nm", "positive", "gravity amplitude, g(q) = -g_0 sin q (6.5)", 73.0),
        Param("q_0", q0, "rad", "real", "virtual equilibrium / operating point", 0.0),
        Param("K_p", K_p, "Nm/rad", "positive", "motor position gain (6.13)", 6732.78),
        Param("K_d", K_d, "Nm s/rad", "positive", "motor velocity gain (6.13)", 292.09),
        Param("K_T", K_T, "Nm/rad", "real", "torque feedback gain (6.13)", -0.402),
        Param("K_S", K_S, "Nm s/rad", "real", "torque-rate feedback gain (6.13)", -0.00446),
        Param("M_theta", M_theta, "kg m^2", "positive", "desired inertia, = m (6.6)", None,
              lambda p: p["m"]),
        Param("D_theta", D_theta, "Nm s/rad", "positive", "desired damping (6.6)", None,
              lambda p: 1.4 * (p["K_theta"] * p["M_theta"]) ** 0.5),
        Param("K_theta", K_theta, "Nm/rad", "positive", "desired stiffness (6.6)", 100.0),
    ]


RATIO = B / B_theta
QBAR = qbar_l(th)
#: impedance (6.7), qdot_0 = qddot_0 = 0; the printed D_theta(theta - qdot_0) reads thetadot
TAU_IMPEDANCE = RATIO * (
    gravity(QBAR) + m_hat / M_theta * (-K_theta * (QBAR - q0) - D_theta * thdot)
    + (m_hat / M_theta - 1) * tau_ext
) + (1 - RATIO) * tau
TAU_ADMITTANCE = RATIO * (  # (6.11)
    -K_p * th - K_d * thdot - K_T * (th - q) - K_S * (thdot - qdot)
    + (K_m + K_T + K_p) / K_m * gravity(q_d) + K_p * q_d + K_d * qdot_d
) + (1 - RATIO) * tau

X_I = [(e, q - q0), (edot, qdot), (e_th, th - THETA_STAR), (edot_th, thdot)]
X_A = X_I + [(e_d, q_d - q0), (edot_d, qdot_d)]


def lwr_joint() -> ModelSpec:
    """The chapter-6 joint, linearised about its free-space equilibrium."""
    return ModelSpec(
        id="lwr-joint",
        section="6.1",
        title="KUKA-DLR LWR joint: flexible, gravity, motor damping (linearised)",
        params=lwr_params(),
        coords=[Coord(q, qdot, qddot), Coord(th, thdot, thddot)],
        eom=[
            m * qddot + gravity(q) - tau - D_m / K_m * taudot - tau_ext,  # (6.1)
            B * thddot + tau + D_m / K_m * taudot - tau_m,  # (6.2), D_m K_m^-1 read
        ],
        control=[tau_m],
        impedance=Law("impedance", [TAU_IMPEDANCE]),
        admittance=Law("admittance", [TAU_ADMITTANCE]),
        reference=Reference(  # (6.12), qdot_0 = qddot_0 = 0
            [Coord(q_d, qdot_d, qddot_d)],
            [(tau_ext - D_theta * qdot_d - K_theta * (q_d - q0)) / M_theta],
        ),
        states_i=X_I,
        states_a=X_A,
        reset=Reset(("force",), (edot_d,)),
        environment=None,
        f_ext=[tau_ext],
        aux={tau: K_m * (th - q), taudot: K_m * (thdot - qdot)},  # (6.3)
        estimates={m: m_hat},
        linearise={qbar_l: _qbar_at_equilibrium},
        presets=("6.5",),
        notes=["nonlinear: matrices are the linearisation about q = q_d = q_0"],
    )
