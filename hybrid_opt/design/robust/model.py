"""Shared machinery of :mod:`hybrid_opt.design.robust`: the symbolic closed map
``A(K, n, delta; k_e)`` with its tracking objective and surrogate (:class:`RobustModel`),
the decision variables ``n``, ``log delta``, the first-crossing bisection and the IPOPT
solves."""

from __future__ import annotations

import casadi as ca
import numpy as np

from hybrid_opt.continuous.period_map import period_function
from hybrid_opt.design.context import (
    SUPPORTED,
    DesignError,
    context,
    design_function,
    resolve_desired,
)
from hybrid_opt.design.moore_penrose import least_squares_gain
from hybrid_opt.design.nlp import (
    ROBUST_IPOPT,
    ipopt_options,
    log_root_norm,
    solve_checked,
    tracking_error,
)
from hybrid_opt.models.loop import as_loop, model_id_of
from symbolic.models import NDOF

__all__ = ["RobustSolveError", "RobustModel", "first_crossing", "period_variables",
           "decode_period", "solve_delta", "bisect_levels", "SQUARINGS", "POINTS",
           "VERIFY_POINTS", "TINY", "REFINE", "EXCHANGE_ROUNDS"]

#: squarings of the surrogate ``|A^P|_F^(1/P)`` (``P = 1024``: excess ``c^(1/1024)``)
SQUARINGS = 10
#: default design-grid size (levels of the range search, uniform in log(1 + k_e))
POINTS = 25
#: the verification grids are 10x finer than ``max(points, VERIFY_POINTS)`` values
VERIFY_POINTS = 41
#: floor of ``J`` inside the logarithm of the minimax epigraph
TINY = 1e-30
#: bisection steps (in log(1 + k_e)) refining the range between two design-grid levels
REFINE = 5
#: rounds adding the worst points of the 10x finer grid to the constraints (exchange)
EXCHANGE_ROUNDS = 6


class RobustSolveError(DesignError):
    """IPOPT did not converge (``stats()['success']`` false) or found no feasible design
    (``best_rho``: the best spectral radius reached, when known)."""

    def __init__(self, message: str, best_rho: float | None = None) -> None:
        super().__init__(message)
        self.best_rho = best_rho


def _x0(nx: int) -> np.ndarray:
    """Default initial conditions: unit position error, unit velocity error (rest of X_i
    equal).  Columns: unit ``e`` and unit ``edot`` (for the flexible joint with the motor states
    equal, the spring relaxed) - as :data:`hybrid_opt.design.gamma.DEFAULT_X0`."""
    if nx == 2:
        return np.eye(2)
    if nx == 4:
        return np.array([[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 1.0]]).T
    return np.eye(nx)[:, :2]


def period_variables(zs: list, lbx: list, ubx: list, z0: list, n_start: float, n_bounds,
                      delta: float, d_start: float, delta_bounds):
    """Append ``n`` and ``log delta`` to an NLP's decision vector where they are free.

    ``(nv, dv, di, log_d0)``: ``n`` and ``delta`` as symbols (or the fixed numbers), the
    index of ``log delta`` in ``z0`` (None if fixed) and its start value.

    Parameters
    ----------
    zs, lbx, ubx, z0 : list
        The NLP's decision symbols, bounds and start, appended to in place.
    n_start : float
        Start (or fixed value) of ``n``.
    n_bounds : (float, float) or None
        Bounds of a free ``n``; None: ``n`` fixed at ``n_start``.
    delta : float
        The fixed period (s) when ``delta_bounds`` is None.
    d_start : float
        Start of a free ``delta`` (s).
    delta_bounds : (float, float) or None
        Bounds of a free ``delta`` (s); None: fixed.
    """
    if n_bounds is not None:
        nv = ca.MX.sym("n")
        zs.append(nv)
        lbx.append(n_bounds[0])
        ubx.append(n_bounds[1])
        z0.append(float(np.clip(n_start, *n_bounds)))
    else:
        nv = float(n_start)
    if delta_bounds is None:
        return nv, float(delta), None, 0.0
    ld = ca.MX.sym("log_delta")
    zs.append(ld)
    lbx.append(np.log(delta_bounds[0]))
    ubx.append(np.log(delta_bounds[1]))
    di, log_d0 = len(z0), float(np.log(np.clip(d_start, *delta_bounds)))
    z0.append(log_d0)
    return nv, ca.exp(ld), di, log_d0


def decode_period(z, i: int, n_start: float, n_bounds, delta: float,
                  delta_bounds) -> tuple[float, float, int]:
    """``(n, delta, j)`` read from ``z[i:]`` as :func:`period_variables` laid them out
    (``n`` if free, then ``log delta`` if free; else the fixed values), and the index ``j``
    after them.

    Parameters
    ----------
    z : array_like
        The NLP's solution.
    i : int
        Index of the first period variable in ``z``.
    n_start, n_bounds, delta, delta_bounds
        As given to :func:`period_variables`.
    """
    n_o = float(z[i]) if n_bounds is not None else float(n_start)
    i += n_bounds is not None
    d_o = float(np.exp(z[i])) if delta_bounds is not None else float(delta)
    i += delta_bounds is not None
    return n_o, d_o, i


class RobustModel:
    """Symbolic closed map ``A(K, n, delta; k_e)``, tracking ``J`` and surrogate.

    ``model`` is a model id or a :class:`hybrid_opt.models.loop.Loop` (then ``preset`` None and
    ``params`` empty); ``nx`` is the size of the state ``X_i``.
    """

    def __init__(self, model, preset: str | None, params: dict, desired: str | None,
                 periods: int):
        model_id = model_id_of(model)
        self.gain = model_id in SUPPORTED
        if self.gain:
            self.desired = resolve_desired(model_id, desired)
            if self.desired == "combined":
                raise DesignError("desired='combined' is a gain, not a target: choose rigid "
                                  "or passive for the robust design")
            ctx = context(model, preset, dict(params))
            self.mf, self.p0, self.ke_index = ctx.mf, ctx.p0, ctx.ke_index
            self.model_id, self.values = ctx.model_id, dict(ctx.values)
        else:
            if model_id in NDOF:
                raise DesignError(f"the robust design is for the 1-DOF models (a CasADi "
                                  f"one-period map), not {model_id}")
            if desired is not None:
                raise DesignError(f"{model_id} has no reset input and no desired map: "
                                  "desired is not used")
            c = as_loop(model, preset, dict(params))
            if c.convex or c.ke_index is None or not c.mf.has("S_ia"):
                raise DesignError(f"{c.model_id}: the robust design needs a one-period map "
                                  "and a stiffness k_e")
            self.desired = None
            self.mf, self.p0, self.ke_index = c.mf, c.p0, c.ke_index
            self.model_id = c.model_id
            self.values = {k: float(v) for k, v in c.values.items()}
        self.preset, self.params, self.periods = preset, dict(params), int(periods)
        K = ca.SX.sym("K", self.nx)
        n, d, ke = ca.SX.sym("n"), ca.SX.sym("delta"), ca.SX.sym("k_e")
        i = self.ke_index
        p = ca.vertcat(ca.DM(self.p0[:i]), ke, ca.DM(self.p0[i + 1:]))
        if self.gain:
            A_dis, B_dis, A_d, W = design_function(self.mf, self.desired)(p, d, n)
            A = A_dis + B_dis @ K.T  # (3.60), (5.110)
            r = W.size1()
            A_d1 = (W @ A_d)[:, :r]  # A_d (3.53), (5.92) or A_d1 (5.103)
            self.x0 = _x0(self.nx)
            J = tracking_error(A, A_d1, self.x0, self.periods) / self.x0.shape[1]
        else:
            A, _ = period_function(self.mf)(p, d, n)
            J = ca.SX(0)
        s = log_root_norm(A, SQUARINGS)
        self.point = ca.Function("robust_point", [K, n, d, ke], [J, s, A])

    @property
    def nx(self) -> int:
        """Size of the state ``X_i`` (rows of the one-period map)."""
        return int(period_function(self.mf).size1_out(0))

    def evaluate(self, K, n: float, delta: float, kes) -> tuple[np.ndarray, np.ndarray]:
        """``(J, rho)`` at the stiffnesses ``kes`` (exact ``rho`` by ``eigvals``); ``K`` is
        one gain (``nx``) or one per stiffness (``N x nx``).

        Parameters
        ----------
        K : array_like or None
            One gain (``nx``), one per stiffness (``N x nx``) or None (no reset gain).
        n, delta : float
            Admittance fraction and period (s).
        kes : array_like
            Stiffnesses (N/m).
        """
        kes = np.asarray(kes, dtype=float).reshape(-1)
        nx = self.nx
        K = np.zeros(nx) if K is None else np.asarray(K, dtype=float)
        Kc = K.reshape(-1, nx).T  # nx x 1 or nx x N
        f = self.point.map(kes.size)
        J, _, A = f(ca.DM(Kc), float(n), float(delta), ca.DM(kes).T)
        A = np.array(A, dtype=float).reshape(nx, nx, kes.size, order="F").transpose(2, 0, 1)
        return np.array(J, dtype=float).reshape(-1), np.abs(np.linalg.eigvals(A)).max(axis=1)

    def mp_gains(self, n: float, delta: float, kes) -> np.ndarray:
        """Moore-Penrose gains (3.58), (5.96), (5.109) at each ``k_e`` (``n > 0``), N x nx.

        Parameters
        ----------
        n, delta : float
            Admittance fraction (> 0) and period (s).
        kes : array_like
            Stiffnesses (N/m).
        """
        if not n > 0:
            raise DesignError("the Moore-Penrose baseline needs n > 0 (B_dis = 0 at n = 0)")
        kes = np.asarray(kes, dtype=float).reshape(-1)
        nx = self.nx
        P = np.repeat(self.p0[:, None], kes.size, axis=1)
        P[self.ke_index] = kes
        out = design_function(self.mf, self.desired).map(kes.size)(ca.DM(P), delta, n)
        A_dis, B_dis, A_d, W = (np.array(v, dtype=float) for v in out)
        r = W.shape[0]
        Ks = []
        for j in range(kes.size):
            Wj = W[:, j * nx:(j + 1) * nx]
            D = Wj @ A_d[:, j * nx:(j + 1) * nx] - Wj @ A_dis[:, j * nx:(j + 1) * nx]
            Ks.append(least_squares_gain((Wj @ B_dis[:, j]).reshape(r, 1), D).reshape(-1))
        return np.array(Ks)

    def evaluate_scheduled(self, n: float, delta: float, kes) -> tuple[np.ndarray, np.ndarray]:
        """``(J, rho)`` with the thesis's gain ``K_h(k_e)`` recomputed at each ``k_e``.

        Parameters
        ----------
        n, delta : float
            Admittance fraction (> 0) and period (s).
        kes : array_like
            Stiffnesses (N/m).
        """
        return self.evaluate(self.mp_gains(n, delta, kes), n, delta, kes)


def first_crossing(rho_of, lo: float, hi: float, points: int = 400,
                   tol: float = 1e-6) -> float:
    """First ``k_e`` in ``[lo, hi]`` with ``rho >= 1`` (``hi`` if none on the scan grid).

    Scans ``points`` values uniform in ``log(1 + k_e)`` and bisects the first sign change
    to relative tolerance ``tol``.  ``rho_of`` maps an array of ``k_e`` to ``rho``.

    Parameters
    ----------
    rho_of : callable
        Array of ``k_e`` -> array of ``rho``.
    lo, hi : float
        The interval (N/m), ``0 <= lo < hi``.
    points : int
        Scan size.
    tol : float
        Relative tolerance of the bisection.
    """
    grid = np.expm1(np.linspace(np.log1p(lo), np.log1p(hi), int(points)))
    rho = np.asarray(rho_of(grid), dtype=float)
    bad = np.flatnonzero(rho >= 1.0)
    if bad.size == 0:
        return float(hi)
    if bad[0] == 0:
        return float(lo)
    a, b = float(grid[bad[0] - 1]), float(grid[bad[0]])
    while b - a > tol * b:
        m = 0.5 * (a + b)
        if float(np.asarray(rho_of(np.array([m])))[0]) >= 1.0:
            b = m
        else:
            a = m
    return a


def bisect_levels(level, points: int, z0) -> tuple[int, int, object, object]:
    """Bisection on the level ``L`` of a range design: ``level(L, z_start)`` returns
    ``(z, status)`` for a verified design stable on the first ``L`` grid points or ``(None,
    None)``; feasibility is monotone (nested constraint sets). Returns ``(lo, hi, best,
    best_status)``: the largest feasible level ``lo`` (0: none) and the smallest infeasible
    one ``hi`` (``points + 1``: none), each solve warm-started from the last feasible.

    Parameters
    ----------
    level : callable
        ``level(L, z_start) -> (z, status)`` or ``(None, None)``.
    points : int
        Number of grid levels.
    z0 : array_like
        Start of the first solve.
    """
    lo, hi, best, best_st, z_lo, L = 0, int(points) + 1, None, None, z0, int(points)
    while True:
        z, st = level(L, z_lo)
        if z is not None:
            lo, best, best_st, z_lo = L, z, st, z
        else:
            hi = L
        if hi - lo <= 1:
            return lo, hi, best, best_st
        L = (lo + hi) // 2


def _solve(x, f, g, x0, lbx, ubx, lbg, ubg, options, what: str) -> tuple[np.ndarray, dict]:
    return solve_checked(x, f, g, x0, lbx, ubx, lbg, ubg,
                         ipopt_options(ROBUST_IPOPT, options, ("print_time", "expand")), what,
                         error=RobustSolveError, name="robust_nlp")


def solve_delta(x, f, g, x0, lbx, ubx, lbg, ubg, options, what: str, di: int | None,
                 log_d0: float) -> tuple[np.ndarray, dict]:
    """:func:`_solve` with ``log delta`` (index ``di`` of ``x``) free, staged.

    With ``delta`` free the NLP is much harder (IPOPT runs out of iterations where the
    fixed-``delta`` problem converges), so it is first solved with ``delta`` pinned at the
    start value ``exp(log_d0)``, then with ``delta`` free warm-started from that solution.
    If the free solve fails the pinned solution (a successful solve of the same NLP with
    the bound ``delta = delta_0``, which lies in the bounds) is returned; if the pinned
    solve fails the free one is tried from ``x0``.  ``status['delta']`` tells which.  Every
    returned point comes from a successful IPOPT solve; else :class:`RobustSolveError`.

    Parameters
    ----------
    x, f, g : casadi.MX
        Decision variables, objective and constraints.
    x0, lbx, ubx, lbg, ubg : array_like
        Start and bounds.
    options : dict
        nlpsol options.
    what : str
        What is solved, for the error message.
    di : int or None
        Index of ``log delta`` in ``x`` (None: ``delta`` fixed, one plain solve).
    log_d0 : float
        Start value of ``log delta``.
    """
    if di is None:
        return _solve(x, f, g, x0, lbx, ubx, lbg, ubg, options, what)
    if len(lbx) == 1:  # delta is the only variable: nothing to solve with it pinned
        z, st = _solve(x, f, g, x0, lbx, ubx, lbg, ubg, options, what)
        return z, {**st, "delta": "free"}
    lbp, ubp, xp = list(lbx), list(ubx), np.array(x0, dtype=float)
    lbp[di] = ubp[di] = xp[di] = float(log_d0)
    try:
        zp, stp = _solve(x, f, g, xp, lbp, ubp, lbg, ubg, options, what + " (delta pinned)")
    except RobustSolveError:
        z, st = _solve(x, f, g, x0, lbx, ubx, lbg, ubg, options, what)
        return z, {**st, "delta": "free"}
    try:
        z, st = _solve(x, f, g, zp, lbx, ubx, lbg, ubg, options, what)
    except RobustSolveError as exc:
        return zp, {**stp, "delta": "pinned at the start value (free solve: "
                                    f"{str(exc).rsplit(': ', 1)[-1]})"}
    return z, {**st, "delta": "free (warm-started with delta pinned)"}
