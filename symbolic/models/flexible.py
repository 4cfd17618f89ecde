"""Flexible-joint single-DOF models of chapter 5.

Plant (5.1)-(5.3): link ``m xddot = F + F_ext``, motor ``B yddot + F = F_m``,
spring ``F = K_m (y - x)``. The thesis's ``M`` is the link inertia ``m`` here and its
``B_d`` the normalised actuator inertia ``B_theta`` of (5.58). Conventions
(docs/architecture.rst, Conventions): ``y_0 = x_0``, ``y_d = x_d``, ``F_d = 0``, ``D_c = D_theta``
(5.21) and the
torque feedback of (5.24)/(5.60) read literally, ``K_T K_m^-1 F = K_T (y - x)``.
"""

from __future__ import annotations

import sympy as sp

from ..engine import ideal_matrices
from ..model import Coord, DerivedModel, Law, ModelSpec, Param, Reference, Reset

pos = dict(positive=True)
x, xdot, xddot = sp.symbols("x xdot xddot", real=True)
y, ydot, yddot = sp.symbols("y ydot yddot", real=True)
x_d, xdot_d, xddot_d = sp.symbols("x_d xdot_d xddot_d", real=True)
F, Fdot, F_m, F_ext, x0 = sp.symbols("F Fdot F_m F_ext x_0", real=True)
m, m_hat, B, B_theta, K_m = sp.symbols("m m_hat B B_theta K_m", **pos)
K_p, K_d, M_theta, D_theta, K_theta, k_e = sp.symbols("K_p K_d M_theta D_theta K_theta k_e", **pos)
K_T, K_S = sp.symbols("K_T K_S", real=True)
e, edot, e_th, edot_th, e_d, edot_d = sp.symbols(
    "e edot e_theta edot_theta e_d edot_d", real=True
)


def passive_stiffness() -> sp.Expr:
    """K_c of (5.16), solved from the static balances (5.13)-(5.15) with y_0 = x_0 (5.12)."""
    x_ss, y_ss, f_e, k_c = sp.symbols("x_ss y_ss F_e K_c", real=True)
    eqs = [
        K_m * (x_ss - y_ss) - f_e,  # (5.13) the spring carries the external force
        K_theta * (x_ss - x0) - f_e,  # (5.14) the desired static compliance
        k_c * (y_ss - x0) - f_e,  # (5.15) the motor-side compliance
    ]
    sol = sp.solve(eqs, [x_ss, y_ss, k_c], dict=True)
    return sp.simplify(sol[0][k_c])


def passive_damping() -> sp.Expr:
    """D_c of (5.20)-(5.21): D_theta (xdot / ydot) with ydot = xdot + Fdot/K_m, K_m -> oo."""
    return sp.limit(D_theta * xdot / (xdot + Fdot / K_m), K_m, sp.oo)


K_C = passive_stiffness()
D_C = passive_damping()


def flexible_params() -> list[Param]:
    """Parameters of the flexible-joint models (names of the foundation issue)."""
    return [
        Param("m", m, "kg", "positive", "link inertia (the M of chapter 5)", 3.6),
        Param("m_hat", m_hat, "kg", "positive", "controller's estimate of m (default m)",
              None, lambda p: p["m"]),
        Param("B", B, "kg", "positive", "actuator inertia (5.2)", 1.5308),
        Param("B_theta", B_theta, "kg", "positive",
              "normalised actuator inertia, the B_d of (5.5), (5.24)", 0.34017),
        Param("K_m", K_m, "N/m", "positive", "joint stiffness (5.3); must exceed K_theta",
              22000.0),
        Param("K_p", K_p, "N/m", "positive", "motor position gain (5.24)", 113580.0),
        Param("K_d", K_d, "N s/m", "positive", "motor velocity gain (5.24)", 361.2),
        Param("K_T", K_T, "N/m", "real", "torque feedback gain (5.24)", 119470.0),
        Param("K_S", K_S, "N s/m", "real", "torque-rate feedback gain (5.24)", 3076.4),
        Param("M_theta", M_theta, "kg", "positive", "desired inertia (5.4)", 3.6344),
        Param("D_theta", D_theta, "N s/m", "positive", "desired damping (5.4)", 23.872),
        Param("K_theta", K_theta, "N/m", "positive", "desired stiffness (5.4)", 100.0),
        Param("k_e", k_e, "N/m", "nonnegative", "environment stiffness (5.33)", 100.0),
    ]


X_I = [(e, x - x0), (edot, xdot), (e_th, y - x0), (edot_th, ydot)]  # (5.36)-(5.38)
X_A = X_I + [(e_d, x_d - x0), (edot_d, xdot_d)]  # (5.41)-(5.42), y_d = x_d
# (5.28) with M_theta as the desired inertia (docs/architecture.rst, Conventions)
REFERENCE = Reference(
    [Coord(x_d, xdot_d, xddot_d)],
    [(F_ext - D_theta * xdot_d - K_theta * (x_d - x0)) / M_theta],
)
RATIO = B / B_theta
#: passive impedance (5.5), y_0 = x_0, xddot_0 = 0; the controller's link mass is m_hat
F_IMPEDANCE = RATIO * (
    m_hat / M_theta * (-K_C * (y - x0) - D_C * ydot) + (m_hat / M_theta - 1) * F_ext
) + (1 - RATIO) * F
F_ADMITTANCE = RATIO * (  # (5.24), F_d = 0
    -K_p * (y - x_d) - K_d * ydot - K_T / K_m * F - K_S / K_m * Fdot
) + (1 - RATIO) * F
F_ADMITTANCE_PD = RATIO * (  # (5.60), F_d = Fdot_d = 0
    -K_p * (y - x_d) - K_d * (ydot - xdot_d) - K_T / K_m * F - K_S / K_m * Fdot
) + (1 - RATIO) * F


def _gains(derived: DerivedModel) -> dict[str, sp.Matrix]:
    return {"K_c": sp.Matrix([[K_C]]), "D_c": sp.Matrix([[D_C]])}


def _desired(derived: DerivedModel) -> dict[str, sp.Matrix]:
    """The desired behaviours of 5.2.2 (and 5.3 for the measured model).

    * ``A_des_passive`` (5.89): the plant under ideal passive impedance, i.e. A_i with
      the controller's model exact (``m_hat = m``); ``B_des`` (5.137) likewise.
    * ``A_des_rigid`` (5.99): the rigid desired impedance (5.100) on (e, edot), zero on
      the motor states; ``C`` (5.105) selects the link states.
    """
    mats = derived.matrices
    exact = {m_hat: m}
    out = {"A_des_passive": mats["A_i"].xreplace(exact), "C": sp.eye(2).row_join(sp.zeros(2))}
    if "B_i" in mats:
        out["B_des"] = mats["B_i"].xreplace(exact)
    eom = M_theta * xddot + D_theta * xdot + K_theta * (x - x0) - F_ext
    a1, _ = ideal_matrices(derived.spec, eom, X_I[:2])
    out["A_des_rigid"] = sp.diag(a1, sp.zeros(2))
    out["A_des_rigid_block"] = a1
    return out


def _spec(model_id: str, section: str, title: str, admittance: sp.Expr, reset: Reset,
          *, measured: bool = False) -> ModelSpec:
    extras = {"gains": _gains, "desired": _desired}
    return ModelSpec(
        id=model_id,
        section=section,
        title=title,
        params=flexible_params(),
        coords=[Coord(x, xdot, xddot), Coord(y, ydot, yddot)],
        eom=[m * xddot - (F + F_ext), B * yddot + F - F_m],  # (5.1), (5.2)
        control=[F_m],
        impedance=Law("impedance", [F_IMPEDANCE]),
        admittance=Law("admittance", [admittance]),
        reference=REFERENCE,
        states_i=X_I,
        states_a=X_A,
        reset=reset,
        environment=None if measured else -k_e * (x - x0),  # (5.33)
        f_ext=[F_ext],
        aux={F: K_m * (y - x), Fdot: K_m * (ydot - xdot)},  # (5.3)
        estimates={m: m_hat},
        extras=extras,
        presets=("5.58", "6.5"),
    )


def flexible_1dof() -> ModelSpec:
    """5.1: passive impedance (5.5) / torque-feedback admittance (5.24); F_m, dF_m/dt continuous."""
    return _spec("flexible-1dof", "5.1", "flexible joint, passive impedance / admittance",
                 F_ADMITTANCE, Reset(("force", "force_rate")))


def flexible_1dof_pd() -> ModelSpec:
    """5.2: PD admittance (5.60), reset by F_m continuity (5.77), edot_d free."""
    return _spec("flexible-1dof-pd", "5.2", "flexible joint, PD admittance, edot_d free",
                 F_ADMITTANCE_PD, Reset(("force",), (edot_d,)))


def flexible_1dof_measured() -> ModelSpec:
    """5.3: as 5.2 with F_ext a measured input (5.112), (5.129)."""
    return _spec("flexible-1dof-measured", "5.3", "flexible joint, PD admittance, measured F_ext",
                 F_ADMITTANCE_PD, Reset(("force",), (edot_d,)), measured=True)
