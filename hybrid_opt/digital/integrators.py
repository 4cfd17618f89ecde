"""Fixed-step explicit Runge-Kutta steps written in CasADi (any ``f(x) -> xdot``).

``dp5`` is the fifth-order solution of the Dormand-Prince pair (the "fixed time
Dormand-Prince" of thesis 2.8), ``rk4`` the classical fourth-order method.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca

_DP_A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
]
_DP_B = [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]
_RK4_A = [[], [0.5], [0.0, 0.5], [0.0, 0.0, 1.0]]
_RK4_B = [1 / 6, 1 / 3, 1 / 3, 1 / 6]
METHODS = {"dp5": (_DP_A, _DP_B, 5), "rk4": (_RK4_A, _RK4_B, 4)}


def order(method: str) -> int:
    """Convergence order of ``method``."""
    return METHODS[method][2]


def rk_step(f: Callable[[ca.SX], ca.SX], x: ca.SX, h: float | ca.SX, method: str = "dp5") -> ca.SX:
    """One explicit Runge-Kutta step of size ``h`` for the autonomous ODE ``xdot = f(x)``.

    Parameters
    ----------
    f : callable
        Right-hand side ``x -> xdot`` on CasADi expressions.
    x : casadi.SX
        State.
    h : float or casadi.SX
        Step size (s).
    method : {"dp5", "rk4"}
        The tableau (:data:`METHODS`).
    """
    a, b, _ = METHODS[method]
    ks: list[ca.SX] = []
    for row in a:
        xi = x
        for aij, kj in zip(row, ks, strict=False):
            if aij != 0.0:
                xi = xi + h * aij * kj
        ks.append(f(xi))
    out = x
    for bi, ki in zip(b, ks, strict=True):
        if bi != 0.0:
            out = out + h * bi * ki
    return out


def integrate(f: Callable[[ca.SX], ca.SX], x: ca.SX, h: float, substeps: int,
              method: str = "dp5") -> ca.SX:
    """``substeps`` steps of size ``h / substeps`` (unrolled into the expression graph).

    Parameters
    ----------
    f : callable
        Right-hand side ``x -> xdot`` on CasADi expressions.
    x : casadi.SX
        Initial state.
    h : float
        Total step (s).
    substeps : int
        Number of Runge-Kutta steps.
    method : {"dp5", "rk4"}
        The tableau.
    """
    hs = h / substeps
    for _ in range(substeps):
        x = rk_step(f, x, hs, method)
    return x
