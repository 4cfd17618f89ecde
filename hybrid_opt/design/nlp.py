"""Pieces shared by the NLP designs (:mod:`hybrid_opt.design.gamma`,
:mod:`hybrid_opt.design.robust`): IPOPT options, one checked solve, the smooth spectral
radius surrogate and the tracking objective.

The surrogate of ``rho(A)`` is ``|A^P|_F^(1/P)`` with ``P = 2^s`` (Gelfand's formula: it
tends to ``rho(A)`` from above as ``P`` grows and, unlike ``rho``, is smooth in the entries
of ``A``), computed by renormalised squaring so that ``A^P`` never over- or underflows.
The tracking objective compares the closed one-period map (3.60), (5.110) with the desired
one (3.53), (5.92), (5.103) over ``K`` periods.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from hybrid_opt.design.context import DesignError

__all__ = ["GAMMA_IPOPT", "ROBUST_IPOPT", "ipopt_options", "solve_checked",
           "log_root_norm", "tracking_error"]

#: IPOPT defaults of the optimal-gamma NLP (one variable: tight tolerances)
GAMMA_IPOPT = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
               "ipopt.tol": 1e-12, "ipopt.constr_viol_tol": 1e-10}
#: IPOPT defaults of the robust NLPs (expanded SX graph, bounded iterations)
ROBUST_IPOPT = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "expand": True, "ipopt.tol": 1e-10, "ipopt.constr_viol_tol": 1e-10,
                "ipopt.max_iter": 500}


def ipopt_options(defaults: dict, options: dict | None,
                  plain: tuple[str, ...] = ("print_time",)) -> dict:
    """``defaults`` updated by the user's ``options``; a key without a dot (other than the
    nlpsol options in ``plain``) is an IPOPT option (``tol`` -> ``ipopt.tol``).

    Parameters
    ----------
    defaults : dict
        The design's nlpsol options.
    options : dict or None
        The user's, by IPOPT name (``tol``) or full name (``ipopt.tol``).
    plain : tuple of str
        nlpsol options that are not IPOPT's (kept without the prefix).
    """
    return {**defaults, **{(k if "." in k or k in plain else f"ipopt.{k}"): v
                           for k, v in (options or {}).items()}}


def solve_checked(x, f, g, x0, lbx, ubx, lbg, ubg, options: dict, what: str, *,
                  error: type[DesignError] = DesignError,
                  name: str = "nlp") -> tuple[np.ndarray, dict]:
    """Solve ``min f(x) s.t. lbg <= g(x) <= ubg, lbx <= x <= ubx`` by IPOPT from ``x0``.

    ``options`` are the complete nlpsol options (:func:`ipopt_options`).  Returns the
    solution and a status dict (``solver``, ``return_status``, ``success``,
    ``iterations``); raises ``error`` naming ``what`` if IPOPT reports no success.

    Parameters
    ----------
    x, f, g : casadi.SX or casadi.MX
        Decision variables, objective and constraints.
    x0, lbx, ubx, lbg, ubg : array_like
        Start point and bounds.
    options : dict
        nlpsol options.
    what : str
        What is solved, for the error message (``"level 3"``).
    error : type
        The :class:`DesignError` subclass to raise.
    name : str
        Name of the CasADi solver.
    """
    solver = ca.nlpsol(name, "ipopt", {"x": x, "f": f, "g": g}, options)
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    st = solver.stats()
    status = {"solver": "ipopt", "return_status": str(st.get("return_status")),
              "success": bool(st.get("success", False)),
              "iterations": int(st.get("iter_count", -1))}
    if not status["success"]:
        raise error(f"IPOPT failed for {what}: {st.get('return_status')}")
    return np.array(sol["x"], dtype=float).reshape(-1), status


def log_root_norm(A, squarings: int):
    """``log |A^P|_F / P`` with ``P = 2^squarings``, by renormalised squaring (smooth).

    Parameters
    ----------
    A : casadi.SX or casadi.MX
        A square matrix expression.
    squarings : int
        ``log2 P``.
    """
    M, L = A, 0
    for _ in range(squarings):
        c = ca.sqrt(ca.sumsqr(M))
        M, L = M / c, L + ca.log(c)
        M, L = M @ M, 2 * L
    return (L + 0.5 * ca.log(ca.sumsqr(M))) / 2 ** squarings


def tracking_error(A, A_d1, x0: np.ndarray, periods: int, output: np.ndarray | None = None):
    """Tracking term of ``J`` (:mod:`hybrid_opt.design.gamma`): ``sum_x0 sum_k
    |C A^k x0 - A_d1^k C x0|^2 / sum_k |A_d1^k C x0|^2``.

    Parameters
    ----------
    A : casadi.SX, casadi.MX or casadi.DM
        Closed one-period map ``A_dis + B_dis K_h`` (3.60), (5.110), ``nx x nx``.
    A_d1 : numpy.ndarray or CasADi matrix
        Desired one-period map of the matched states ``C X = X[:r]`` (``r x r``): ``A_d``
        (3.53) for ``rigid-1dof-pd``, ``A_d1`` (5.103) or ``A_d`` (5.92) for
        ``flexible-1dof-pd``.  A CasADi ``A_d1`` (depending on ``delta``) is allowed.
    x0 : numpy.ndarray
        Initial conditions as columns (``nx x m``).
    periods : int
        Number ``K`` of periods.
    output : numpy.ndarray, optional
        The matched states ``C X`` read off a larger state (``r x nx``): for the digital
        loop's lifted map ``Phi`` (:mod:`hybrid_opt.design.digital.gamma`) ``C`` takes
        ``(e, edot)`` from the plant rows of the loop state. Default ``C = [I 0]``.

    Returns
    -------
    CasADi expression
        The sum over the columns of ``x0`` (not averaged).
    """
    r = A_d1.shape[0]
    symbolic = not isinstance(A_d1, np.ndarray)
    C = None if output is None else np.asarray(output, dtype=float)
    track = 0
    for x0c in x0.T:
        x = ca.DM(x0c)
        y0 = x0c[:r] if C is None else C @ x0c  # C x0 with C = [I 0] (5.105) by default
        y = ca.DM(y0) if symbolic else y0 + 0.0
        num, den = 0, 0.0
        for _ in range(periods):
            x = A @ x
            y = A_d1 @ y
            cx = x[:r] if C is None else ca.DM(C) @ x
            num += ca.sumsqr(cx - (y if symbolic else ca.DM(y)))
            den += ca.sumsqr(y) if symbolic else float(y @ y)
        track += num / den
    return track
