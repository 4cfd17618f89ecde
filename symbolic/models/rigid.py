"""Rigid single-DOF models of chapters 2 and 3.

Plant (2.1): ``m xddot = F + F_ext``; desired impedance (2.2):
``M_theta eddot + D_theta edot + K_theta e = F_ext`` with ``e = x - x_0`` (2.3).
The controller's estimate of the mass is ``m_hat`` (default: the true mass); the
reset maps are the controller's computation, so they use ``m_hat`` too.
"""

from __future__ import annotations

import sympy as sp

from ..engine import ideal_matrices
from ..model import Coord, DerivedModel, Law, ModelSpec, Param, Reference, Reset

pos = dict(positive=True)
x, xdot, xddot = sp.symbols("x xdot xddot", real=True)
x_d, xdot_d, xddot_d = sp.symbols("x_d xdot_d xddot_d", real=True)
F, F_ext, x0 = sp.symbols("F F_ext x_0", real=True)
m, m_hat, M_theta, D_theta, K_theta, K_p, K_d, k_e = sp.symbols(
    "m m_hat M_theta D_theta K_theta K_p K_d k_e", **pos
)
n = sp.Symbol("n", nonnegative=True)
e, edot, e_d, edot_d = sp.symbols("e edot e_d edot_d", real=True)

X_I = [(e, x - x0), (edot, xdot)]  # (2.17)
X_A = X_I + [(e_d, x_d - x0), (edot_d, xdot_d)]  # (2.19), (2.20)


def rigid_params(*, convex: bool = False) -> list[Param]:
    """Parameters of the rigid 1-DOF models, named as in the thesis (ASCII)."""
    out = [
        Param("m", m, "kg", "positive", "mass of the plant (2.1)", 1.0),
        Param("m_hat", m_hat, "kg", "positive", "controller's estimate of m (default m)",
              None, lambda p: p["m"]),
        Param("M_theta", M_theta, "kg", "positive", "desired inertia (2.2)", 1.0),
        Param("D_theta", D_theta, "N s/m", "positive", "desired damping (2.2)", None,
              lambda p: 1.4 * (p["K_theta"] * p["M_theta"]) ** 0.5),
        Param("K_theta", K_theta, "N/m", "positive", "desired stiffness (2.2)", 100.0),
        Param("K_p", K_p, "N/m", "positive", "position gain of the admittance loop (2.9)", 1e6),
        Param("K_d", K_d, "N s/m", "positive", "velocity gain of the admittance loop (2.9)",
              None, lambda p: 1.4 * (p["K_p"] * p["m"]) ** 0.5),
        Param("k_e", k_e, "N/m", "nonnegative", "environment stiffness (2.14)", 100.0),
    ]
    if convex:
        out.append(Param("n", n, "1", "unit", "weight of the admittance law (3.20)", 0.5))
    return out


COORD = Coord(x, xdot, xddot)
REFERENCE = Reference(  # the desired admittance ODE (2.10), M_theta as in (2.2)
    [Coord(x_d, xdot_d, xddot_d)],
    [(F_ext - D_theta * xdot_d - K_theta * (x_d - x0)) / M_theta],
)
#: impedance law (2.7) with xddot_0 = xdot_0 = 0 (2.15); the controller's mass is m_hat
F_IMPEDANCE = (m_hat / M_theta - 1) * F_ext - m_hat / M_theta * (
    D_theta * xdot + K_theta * (x - x0)
)
F_ADMITTANCE_P = K_p * (x_d - x) - K_d * xdot  # (2.9)
F_ADMITTANCE_PD = -K_p * (x - x_d) - K_d * (xdot - xdot_d)  # (3.28)


def _desired(derived: DerivedModel) -> dict[str, sp.Matrix]:
    """A_des (3.51) / (3.83), B_des (3.84): the desired impedance (2.2) on its own."""
    spec = derived.spec
    eom = M_theta * xddot + D_theta * xdot + K_theta * (x - x0) - F_ext
    a, b = ideal_matrices(spec, eom, X_I)
    return {"A_des": a, "B_des": b} if spec.measured else {"A_des": a}


def _spec(model_id: str, section: str, title: str, admittance: sp.Expr, reset: Reset,
          *, measured: bool = False, convex: bool = False, extras=None) -> ModelSpec:
    law_a = Law("admittance", [admittance])
    law_i = Law("impedance", [F_IMPEDANCE])
    if convex:  # (3.20): F = n F_a + (1 - n) F_i, the reference ODE always running
        law_i = Law("convex combination", [n * admittance + (1 - n) * F_IMPEDANCE], True)
    return ModelSpec(
        id=model_id,
        section=section,
        title=title,
        params=rigid_params(convex=convex),
        coords=[COORD],
        eom=[m * xddot - (F + F_ext)],  # (2.1)
        control=[F],
        impedance=law_i,
        admittance=law_a,
        reference=REFERENCE,
        states_i=X_I,
        states_a=X_A,
        reset=reset,
        environment=None if measured else -k_e * (x - x0),  # (2.14)
        f_ext=[F_ext],
        estimates={m: m_hat},
        extras=extras or {},
        presets=("2.33", "2.34", "3.26"),
        convex=convex,
    )


def rigid_1dof() -> ModelSpec:
    """Chapter 2: P+D admittance (2.9), reset by continuity of F and dF/dt (2.22)-(2.23)."""
    return _spec("rigid-1dof", "2.1-2.7", "rigid 1-DOF mass, impedance (2.7) / admittance (2.9)",
                 F_ADMITTANCE_P, Reset(("force", "force_rate")))


def rigid_1dof_convex() -> ModelSpec:
    """Section 3.2: the convex combination F = n F_a + (1 - n) F_i, one LTI system (3.23)."""
    return _spec("rigid-1dof-convex", "3.2", "convex combination of impedance and admittance",
                 F_ADMITTANCE_P, Reset(()), convex=True)


def rigid_1dof_pd() -> ModelSpec:
    """Section 3.5: PD admittance (3.28), reset by F continuity (3.39), edot_d free."""
    return _spec("rigid-1dof-pd", "3.5", "rigid 1-DOF with PD admittance, edot_d free",
                 F_ADMITTANCE_PD, Reset(("force",), (edot_d,)), extras={"desired": _desired})


def rigid_1dof_measured() -> ModelSpec:
    """Section 3.6: as 3.5 with F_ext a measured input (3.61), (3.65), (3.75)."""
    return _spec("rigid-1dof-measured", "3.6", "rigid 1-DOF, PD admittance, measured F_ext",
                 F_ADMITTANCE_PD, Reset(("force",), (edot_d,)), measured=True,
                 extras={"desired": _desired})
