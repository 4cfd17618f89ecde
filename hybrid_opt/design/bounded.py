"""Switching gain ``K_h`` with a hardware bound on the commanded reset ``edot_d`` (cvxpy).

The Moore-Penrose gain (3.56)-(3.58), (5.94)-(5.96), (5.106)-(5.109) is the minimiser of the
one-period matching error::

    min_K  | W (A_d - A_dis) - W B_dis K |_F^2                                (3.57)

over the row vector ``K`` (one reset input ``edot_d = K X_i(t_k)``, (3.45)).  A real drive
cannot command an arbitrary jump of ``edot_d``; :func:`bounded_gain` adds a bound
``|edot_d| <= u_max`` over a set of states the loop is expected to visit:

* ``states`` (rows ``x_j``): ``|K x_j| <= u_max`` for each row;  by default the unit vectors,
  i.e. the entry bound ``|K_i| <= u_max``;
* ``box`` (half widths ``b``): ``|K x| <= u_max`` for every ``|x_i| <= b_i``, which is
  ``sum_i |K_i| b_i <= u_max``.

The problem is a convex quadratic programme, solved with cvxpy (CLARABEL, else OSQP/SCS).
Because it is convex, the unconstrained minimiser - the Moore-Penrose ``K_h`` - is the
solution whenever it satisfies the bound; it is then returned exactly (``active=False``)
and the solver result is kept only as ``solver_deviation``.  ``W B_dis != 0`` (``n > 0``)
makes the objective strictly convex in each entry of ``K``, so the minimiser is unique.  At
``n = 0`` (``B_dis = 0``, every ``K`` gives the same map) the Moore-Penrose limit is
returned if it satisfies the bound; otherwise the problem is degenerate and a
:class:`~hybrid_opt.design.DesignError` is raised.

Since ``W B_dis`` is one column ``B``, ``|D - B K|_F^2 = |B|^2 |K - K_mp|^2 + |D - B K_mp|_F^2``:
the bounded gain is the Euclidean projection of ``K_mp`` onto the bound set, and the
residual grows as ``sqrt(res_mp^2 + |B|^2 |K - K_mp|^2)``.  After the QP the active
constraints are identified and the equality-constrained least-squares problem on them is
solved in closed form (KKT, "polish"); the polished gain replaces the solver's when it is
feasible to ``1e-9`` relative and not worse (to ``1e-6``, the solver's
slack) than the solver's, which gives ``|K x_j| = u_max`` to rounding.

Scaling: the QP is solved as that projection, ``min |y - K_mp / s|^2`` with ``K = s y`` and
``s = |K_mp|``, so it sees numbers of order one even where ``K_h`` has entries ~1e3 next
to entries ~1 (``rigid-1dof-pd``, preset ``3.26``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid_opt.design.conic import solve_first
from hybrid_opt.design.context import DesignError, context, point_matrices, resolve_desired
from hybrid_opt.design.moore_penrose import moore_penrose_gain
from hybrid_opt.runtime.jsonable import float_list

__all__ = ["BoundedGain", "bounded_gain", "solve_bounded_ls"]

#: relative slack on ``u_max`` within which a constraint counts as active / satisfied
ACTIVE_TOL = 1e-7


@dataclass(frozen=True)
class BoundedGain:
    """Result of :func:`bounded_gain`.

    Attributes
    ----------
    model, desired : str
        Model id and desired behaviour.
    delta, n, k_e, u_max : float
        Period, admittance fraction, environment stiffness and the bound on ``|edot_d|``.
    K_h : numpy.ndarray
        ``1 x nx`` bounded gain.
    K_mp : numpy.ndarray
        ``1 x nx`` Moore-Penrose gain (3.58) (unconstrained minimiser).
    states : numpy.ndarray
        ``m x nx`` states ``x_j`` of the bound ``|K x_j| <= u_max`` (None for a box).
    box : numpy.ndarray or None
        Half widths of the box bound ``sum |K_i| b_i <= u_max``.
    active : bool
        True when the Moore-Penrose gain violates the bound (the constraint is active).
    max_command : float
        ``max_j |K_h x_j|`` (or ``sum |K_i| b_i``), <= ``u_max`` up to the solver tolerance.
    residual, residual_mp : float
        ``|W (A_d - A_dis - B_dis K)|_F`` for ``K_h`` and for ``K_mp`` (3.57).
    A_dis, B_dis, A_d, A_closed : numpy.ndarray
        One-period maps (3.46), (3.47), (3.53); ``A_closed = A_dis + B_dis K_h`` (3.60).
    spectral_radius_closed, spectral_radius_mp : float
        ``rho(A_closed)`` and ``rho(A_dis + B_dis K_mp)`` (Theorem 2: stable iff < 1).
    solver, status : str
        cvxpy solver and status ("exact" solver when the bound is inactive at ``n = 0``).
    solver_deviation : float or None
        Relative difference of the QP solution to ``K_mp`` when the bound is inactive.
    params : dict
        Model parameters used (without ``k_e``).
    """

    model: str
    desired: str
    delta: float
    n: float
    k_e: float
    u_max: float
    K_h: np.ndarray
    K_mp: np.ndarray
    states: np.ndarray | None
    box: np.ndarray | None
    active: bool
    max_command: float
    residual: float
    residual_mp: float
    A_dis: np.ndarray
    B_dis: np.ndarray
    A_d: np.ndarray
    A_closed: np.ndarray
    spectral_radius_closed: float
    spectral_radius_mp: float
    solver: str
    status: str
    solver_deviation: float | None
    params: dict

    def to_dict(self) -> dict:
        """The JSON row of ``hybrid-opt design --method bounded`` (lists of floats)."""
        return {"n": self.n, "k_e": self.k_e, "u_max": self.u_max,
                "K_h": float_list(self.K_h.reshape(-1)), "K_mp": float_list(self.K_mp.reshape(-1)),
                "active": self.active, "max_command": self.max_command,
                "residual": self.residual, "residual_mp": self.residual_mp,
                "B_dis": float_list(self.B_dis), "A_dis": float_list(self.A_dis),
                "A_d": float_list(self.A_d), "A_closed": float_list(self.A_closed),
                "spectral_radius_closed": self.spectral_radius_closed,
                "spectral_radius_mp": self.spectral_radius_mp,
                "spectral_radius_desired": float(np.abs(np.linalg.eigvals(self.A_d)).max()),
                "spectral_radius_open": float(np.abs(np.linalg.eigvals(self.A_dis)).max()),
                "solver": self.solver, "status": self.status}


def _rho(A: np.ndarray) -> float:
    return float(np.abs(np.linalg.eigvals(A)).max())


def _command(K: np.ndarray, states: np.ndarray | None, box: np.ndarray | None) -> float:
    k = np.asarray(K, dtype=float).reshape(-1)
    if box is not None:
        return float(np.abs(k) @ box)
    return float(np.abs(states @ k).max())


def solve_bounded_ls(B: np.ndarray, D: np.ndarray, u_max: float, *,
                     states: np.ndarray | None = None,
                     box: np.ndarray | None = None) -> tuple[np.ndarray, str, str]:
    """Solve ``min |D - B K|_F^2`` s.t. the bound on ``K`` (QP by cvxpy, scaled).

    Parameters
    ----------
    B : numpy.ndarray
        ``r`` vector ``W B_dis`` (nonzero).
    D : numpy.ndarray
        ``r x nx`` right-hand side ``W (A_d - A_dis)`` (3.57).
    u_max : float
        Bound on ``|K x|``.
    states, box : numpy.ndarray, optional
        ``m x nx`` states ``x_j`` (``|K x_j| <= u_max``) or ``nx`` half widths
        (``sum |K_i| b_i <= u_max``); exactly one is given.

    Returns
    -------
    K : numpy.ndarray
        ``1 x nx`` solution.
    solver, status : str
        cvxpy solver name and status.
    """
    import cvxpy as cp

    B = np.asarray(B, dtype=float).reshape(-1)
    D = np.asarray(D, dtype=float).reshape(B.size, -1)
    nx = D.shape[1]
    bn = float(np.linalg.norm(B))
    if bn == 0.0:
        raise DesignError("W B_dis = 0: the reset input has no effect on the period map")
    K_mp = (B @ D) / bn**2  # the unconstrained minimiser (3.58)
    s = max(float(np.linalg.norm(K_mp)), u_max * 1e-6, 1e-300)
    y = cp.Variable(nx)  # K = s y
    # |D - B K|_F^2 = |B|^2 |K - K_mp|^2 + const: a projection, scaled to |K_mp| = 1
    objective = cp.Minimize(cp.sum_squares(y - K_mp / s))
    if box is not None:
        cons = [cp.sum(cp.multiply(np.asarray(box) * (s / u_max), cp.abs(y))) <= 1.0]
    else:
        cons = [cp.abs(np.asarray(states) @ y) * (s / u_max) <= 1.0]
    prob = cp.Problem(objective, cons)
    solver, status = solve_first(prob, ("CLARABEL", "OSQP", "SCS"),
                                 (cp.OPTIMAL, cp.OPTIMAL_INACCURATE))
    if y.value is None or prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise DesignError(f"bounded K_h: the QP was not solved (solver {solver}, status "
                          f"{status})")
    Kv = s * np.asarray(y.value, dtype=float)
    Kp = _polish(B, D, u_max, Kv, s, states, box)
    if Kp is not None:
        return Kp.reshape(1, -1), solver, status + "+polished"
    return Kv.reshape(1, -1), solver, status


def _polish(B, D, u, K, s, states, box) -> np.ndarray | None:
    """Equality-constrained LS on the active set of ``K`` (KKT), or None if not better."""
    b2 = float(B @ B)
    K_mp = (B @ D) / b2
    tol = 1e-3
    if box is not None:
        small = np.abs(K) <= tol * min(s, u / box[box > 0].max())
        rows = [np.where(small, 0.0, np.sign(K) * box)]
        f = [u]
        for i in np.flatnonzero(small & (box > 0)):
            rows.append(np.eye(K.size)[i])
            f.append(0.0)
    else:
        cmd = states @ K
        act = np.abs(cmd) >= u * (1 - tol)
        if not act.any():
            return None
        rows = list(np.sign(cmd[act])[:, None] * states[act])
        f = [u] * len(rows)
    E, f = np.array(rows, dtype=float), np.array(f, dtype=float)
    for _ in range(len(f)):
        nu = np.linalg.lstsq(E @ E.T, E @ K_mp - f, rcond=None)[0]
        drop = nu < 0 if box is None else np.zeros(len(f), bool)
        if not drop.any():
            break
        E, f = E[~drop], f[~drop]
        if f.size == 0:
            return None
    Kp = K_mp - E.T @ nu
    if _command(Kp, states, box) > u * (1 + 1e-9):
        return None
    if np.sum((Kp - K_mp) ** 2) > np.sum((K - K_mp) ** 2) * (1 + 1e-6):
        return None
    return Kp


def _bound_set(nx: int, states, box) -> tuple[np.ndarray | None, np.ndarray | None]:
    if states is not None and box is not None:
        raise DesignError("give either states (|K x_j| <= u_max) or box, not both")
    if box is not None:
        b = np.asarray(box, dtype=float).reshape(-1)
        if b.size != nx or not np.all(np.isfinite(b)) or np.any(b < 0) or not np.any(b > 0):
            raise DesignError(f"box must be {nx} finite half widths >= 0, not all 0")
        return None, b
    if states is None:
        return np.eye(nx), None
    S = np.atleast_2d(np.asarray(states, dtype=float))
    if S.shape[1] != nx or not np.all(np.isfinite(S)):
        raise DesignError(f"states must be finite rows of length {nx} (the state X_i)")
    return S, None


def bounded_gain(model, *, delta: float, n: float, k_e: float, u_max: float,
                 states=None, box=None, desired: str | None = None,
                 preset: str | None = None, **params) -> BoundedGain:
    """Least-squares switching gain (3.57) with the hardware bound ``|edot_d| <= u_max``.

    Parameters
    ----------
    model : str or model object
        ``"rigid-1dof-pd"`` (3.45)-(3.60) or ``"flexible-1dof-pd"`` (5.82)-(5.109).
    delta, n, k_e : float
        Period (s, > 0), admittance fraction in ``[0, 1]`` and environment stiffness (N/m).
    u_max : float
        Bound (> 0) on the commanded reset ``|edot_d| = |K x|``.
    states : array_like, optional
        ``m x nx`` states ``x_j`` with ``|K x_j| <= u_max``; default the unit vectors
        (``|K_i| <= u_max``).
    box : array_like, optional
        ``nx`` half widths ``b``: ``|K x| <= u_max`` on the box ``|x_i| <= b_i``.
    desired : {None, "passive", "rigid"}, optional
        Desired behaviour (as for :func:`~hybrid_opt.design.moore_penrose_gain`; the
        gamma-combination (5.111) is not a single least-squares problem and is refused).
    preset : str, optional
        Parameter preset (``"3.26"``, ``"5.58"``).
    **params
        Model parameter overrides.

    Returns
    -------
    BoundedGain

    Raises
    ------
    DesignError
        Bad bound, ``desired="combined"``, a QP that fails, or ``n = 0`` with an active bound.
    """
    try:
        u = float(u_max)
    except (TypeError, ValueError):
        raise DesignError(f"u_max must be a number > 0, got {u_max!r}") from None
    if not (np.isfinite(u) and u > 0):
        raise DesignError(f"u_max must be a finite number > 0 (bound on |edot_d|), got {u:g}")
    desired = resolve_desired(model, desired)
    if desired == "combined":
        raise DesignError("bounded K_h needs one desired map: choose passive or rigid (the "
                          "gamma-combination (5.111) is not one least-squares problem)")
    mp = moore_penrose_gain(model, delta=delta, n=n, k_e=k_e, desired=desired, preset=preset,
                            **params)
    ctx = context(model, preset, params)
    m = point_matrices(ctx, desired, delta=delta, n=n, k_e=k_e)
    W = m["W"]
    B = (W @ m["B_dis"]).reshape(-1)
    D = W @ m["A_d"] - W @ m["A_dis"]
    nx = D.shape[1]
    S, b = _bound_set(nx, states, box)
    K_mp = mp.K_h
    feasible = _command(K_mp, S, b) <= u * (1 + ACTIVE_TOL)
    deviation = None
    if float(np.linalg.norm(B)) == 0.0:
        if not feasible:
            raise DesignError("at n = 0 B_dis = 0 and every K gives the same period map; the "
                              "Moore-Penrose limit violates the bound - use n > 0")
        K, solver, status = K_mp, "exact", "optimal"
    else:
        K, solver, status = solve_bounded_ls(B, D, u, states=S, box=b)
        if feasible:  # convex QP: the feasible unconstrained minimiser is the optimum
            deviation = float(np.linalg.norm(K - K_mp) / max(np.linalg.norm(K_mp), 1e-300))
            K = K_mp
    A_cl = m["A_dis"] + np.outer(m["B_dis"].reshape(-1), K)  # (3.60)
    res = float(np.linalg.norm(D - np.outer(B, K)))
    res_mp = float(np.linalg.norm(D - np.outer(B, K_mp)))
    return BoundedGain(
        model=ctx.model_id, desired=desired, delta=float(delta), n=float(n), k_e=float(k_e),
        u_max=u, K_h=np.asarray(K, dtype=float).reshape(1, -1), K_mp=K_mp, states=S, box=b,
        active=not feasible, max_command=_command(K, S, b), residual=res, residual_mp=res_mp,
        A_dis=m["A_dis"], B_dis=m["B_dis"].reshape(-1), A_d=m["A_d"], A_closed=A_cl,
        spectral_radius_closed=_rho(A_cl), spectral_radius_mp=mp.spectral_radius_closed,
        solver=solver, status=status, solver_deviation=deviation, params=dict(ctx.values))
