"""Quadratic Lyapunov certificates of the one-period map (Theorem 2, (3.4)-(3.18)), by SDP.

Theorem 2 proves stability of ``X(t_{k+1}) = A X(t_k)`` with ``V = X^T P X``, ``P = P^T > 0``
and ``A^T P A - P < 0`` (the difference ``V(t_{k+1}) - V(t_k)`` of (3.4)-(3.18)).
:func:`lyapunov_certificate` finds such a ``P`` with cvxpy and then checks it itself:

* **one point** ``k_e``: ``A = A_closed = A_dis + B_dis K`` (3.60) for a gain ``K``, or
  ``A = A_dis`` (2.28), (3.46) without one;
* **a range / list of** ``k_e``: one common ``P`` for all ``A(k_e_j)`` on a grid.  A common
  quadratic Lyapunov function certifies stability even when ``k_e`` switches arbitrarily
  from one period to the next (free space -> soft -> hard contact): ``V`` decreases along
  every product ``A(k_e_{j_k}) ... A(k_e_{j_1})``, which the per-``k_e`` spectral radius
  cannot show.  With ``gain="moore-penrose"`` the gain ``K_h(k_e)`` of (3.58) is recomputed
  for each ``k_e`` (a gain scheduled on the current stiffness); with an explicit array the
  same ``K`` is used at every ``k_e``; with ``gain=None`` it is the open map ``A_dis``.

SDP (``eps = 1``, feasibility is invariant to scaling ``P``)::

    minimise t   s.t.   I <= P <= t I,   A_j^T P A_j - P <= -I  (all j),   t <= T_MAX

Minimising ``t`` maximises the certified decrease ``eps / t`` per period: the result obeys
``A_j^T P A_j <= (1 - 1/t) P``.

Scaling.  Entries of ``A`` reach ~1e6 at large ``K_p``/``k_e``.  The SDP is solved for
``A~_j = T^-1 A_j T`` with ``T = diag`` of powers of two from
:func:`scipy.linalg.matrix_balance` of ``sum_j |A_j|`` (so ``A~`` is computed without
rounding); ``P = T^-T P~ T^-1`` is the certificate in the original state, and
``A^T P A - P = T^-T (A~^T P~ A~ - P~) T^-1`` has the same inertia (Sylvester).

Verification (never the solver status alone): with :func:`numpy.linalg.eigvalsh`, in the
balanced coordinates and again in the original ones,

* ``p_margin = lambda_min(P) / lambda_max(P) > P_TOL``;
* ``margin = -max_j lambda_max(A_j^T P A_j - P) / lambda_max(P) > max(MARGIN_TOL,
  rounding bound 100 nx eps max_j |A_j|_2^2)``.

``certified`` needs both checks in both coordinates, on the design grid and - for a range -
on a 10x finer grid (the worst margin is reported; a failure there means
``certified=False``).  A positive ``margin`` gives ``V(t_{k+1}) <= (1 - margin) V(t_k)``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.linalg

from hybrid_opt.continuous.period_map import period_function
from hybrid_opt.design.conic import solve_first
from hybrid_opt.design.context import NO_RESET_INPUT, DesignError, no_reset_input
from hybrid_opt.design.moore_penrose import moore_penrose_gain
from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.models.loop import as_loop

__all__ = ["lyapunov_certificate", "verify_certificate", "ke_grids", "PeriodMaps",
           "certify_maps", "T_MAX",
           "MARGIN_TOL",
           "P_TOL"]

#: largest condition number bound ``t`` of ``P`` allowed in the SDP
T_MAX = 1e9
#: smallest relative decrease ``-lambda_max(A^T P A - P) / lambda_max(P)`` accepted
MARGIN_TOL = 1e-9
#: smallest ``lambda_min(P) / lambda_max(P)`` accepted
P_TOL = 1e-12
#: default number of grid points of a ``k_e`` range
KE_POINTS = 21
#: refinement factor of the verification grid
FINE = 10
#: entries of ``sum_j |A_j|`` below ``ROUNDING nx eps`` times its largest are rounding
#: noise for the scaling of :func:`_balance` (the SDP and the checks use the maps as given)
ROUNDING = 16.0


def verify_certificate(P, A_list) -> dict:
    """Check ``P > 0`` and ``A_j^T P A_j - P < 0`` with a margin, by ``numpy.linalg.eigvalsh``.

    Parameters
    ----------
    P : array_like
        ``nx x nx`` candidate (symmetrised before the test).
    A_list : sequence of array_like
        One-period maps ``A_j`` (3.46), (3.60).

    Returns
    -------
    dict
        ``p_margin`` (``lambda_min(P)/lambda_max(P)``), ``margin`` (worst
        ``-lambda_max(A_j^T P A_j - P)/lambda_max(P)``), ``worst_index``, ``required``
        (the margin needed: :data:`MARGIN_TOL` or the rounding bound), ``margins`` (per ``j``)
        and ``certified``.
    """
    P = np.asarray(P, dtype=float)
    P = 0.5 * (P + P.T)
    if not np.all(np.isfinite(P)):
        return {"p_margin": float("nan"), "margin": float("nan"), "worst_index": 0,
                "required": MARGIN_TOL, "margins": [], "certified": False}
    ev = np.linalg.eigvalsh(P)
    scale = float(np.abs(ev).max()) or 1.0
    p_margin = float(ev.min()) / scale
    margins, worst_a = [], 0.0
    for A in A_list:
        A = np.asarray(A, dtype=float)
        Q = A.T @ P @ A - P
        Q = 0.5 * (Q + Q.T)
        margins.append(-float(np.linalg.eigvalsh(Q).max()) / scale)
        worst_a = max(worst_a, float(np.linalg.norm(A, 2)) ** 2)
    nx = P.shape[0]
    required = max(MARGIN_TOL, 100.0 * nx * np.finfo(float).eps * max(1.0, worst_a))
    j = int(np.argmin(margins))
    ok = p_margin > P_TOL and margins[j] > required
    return {"p_margin": p_margin, "margin": margins[j], "worst_index": j,
            "required": required, "margins": margins, "certified": bool(ok)}


def _balance(A_list) -> np.ndarray:
    """Diagonal power-of-two scaling ``T`` (vector) balancing ``sum_j |A_j|``.

    Entries at rounding level (``<= ROUNDING nx eps max |S|``) are set to zero first: a
    state that the switch overwrites (the reference ``e_d, edot_d`` of the rigid models
    at ``n < 1``, kept columns only in ``S_ai``) has an exactly zero column in ``A_dis``,
    which a numerically computed exponential fills with ~1e-16 noise; balancing that
    noise scaled the state by ~2^25, so ``P = T^-T P~ T^-1`` was ~1e-15 there and failed
    :data:`P_TOL` (LAPACK's balancing skips a zero column, leaving its scale at 1).
    """
    S = sum(np.abs(np.asarray(A, dtype=float)) for A in A_list)
    S = S / max(float(S.max()), 1e-300)
    S[S <= ROUNDING * S.shape[0] * np.finfo(float).eps] = 0.0
    _, (t, _perm) = scipy.linalg.matrix_balance(S, permute=False, separate=True)
    return np.asarray(t, dtype=float)


def _solve_sdp(A_list, solvers=None) -> tuple[np.ndarray | None, float | None, str, str]:
    """The SDP of the module docstring; returns ``P, t, solver, status``."""
    import cvxpy as cp

    nx = A_list[0].shape[0]
    P = cp.Variable((nx, nx), symmetric=True)
    t = cp.Variable()
    eye = np.eye(nx)
    cons = [P >> eye, P << t * eye, t <= T_MAX]
    for A in A_list:
        Q = A.T @ P @ A - P
        cons.append(0.5 * (Q + Q.T) << -eye)
    prob = cp.Problem(cp.Minimize(t), cons)
    solver, status = solve_first(prob) if solvers is None else solve_first(prob, solvers)
    if P.value is None or prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        return None, None, solver, status
    return np.asarray(P.value, dtype=float), float(t.value), solver, status


def _certify(A_list, fine_list=None, solvers=None) -> dict:
    """Scale, solve, verify (balanced and original coordinates, grid and fine grid)."""
    T = _balance(A_list)
    Tinv = 1.0 / T
    bal = [Tinv[:, None] * A * T[None, :] for A in A_list]  # exact: T is powers of two
    Pb, t, solver, status = _solve_sdp(bal, solvers)
    out = {"solver": solver, "status": status, "scaling": T.tolist(), "t": t}
    if Pb is None:
        out.update(P=None, certified=False, margin=None, p_margin=None, margin_original=None,
                   margins=None, worst_index=None)
        if fine_list is not None:
            out.update(margin_fine=None, worst_index_fine=None)
        return out
    Pb = 0.5 * (Pb + Pb.T)
    P = Tinv[:, None] * Pb * Tinv[None, :]  # P = T^-T P~ T^-1
    vb = verify_certificate(Pb, bal)
    vo = verify_certificate(P, A_list)
    ok = vb["certified"] and vo["certified"]
    out.update(P=P, margin=vb["margin"], p_margin=vb["p_margin"], margins=vb["margins"],
               worst_index=vb["worst_index"], required=vb["required"],
               margin_original=vo["margin"], p_margin_original=vo["p_margin"],
               decay_bound=float(np.sqrt(max(0.0, 1.0 - vb["margin"])))
               if vb["margin"] > 0 else None)
    if fine_list is not None:
        fb = verify_certificate(Pb, [Tinv[:, None] * A * T[None, :] for A in fine_list])
        fo = verify_certificate(P, fine_list)
        out.update(margin_fine=fb["margin"], worst_index_fine=fb["worst_index"],
                   margin_fine_original=fo["margin"])
        ok = ok and fb["certified"] and fo["certified"]
    out["certified"] = bool(ok)
    return out


def certify_maps(A_list, fine_list=None, *, solvers=None) -> dict:
    """Common ``P`` for any list of one-period maps: scale, SDP, verify (module doc).

    Parameters
    ----------
    A_list : sequence of array_like
        The maps ``A_j`` (same square size) of the SDP.
    fine_list : sequence of array_like, optional
        Further maps the certificate is only checked on.
    solvers : sequence of str, optional
        cvxpy solvers tried in turn (default: those of
        :func:`hybrid_opt.design.conic.solve_first`).

    Returns
    -------
    dict
        ``P`` (None when the SDP found none), ``certified``, ``margin``, ``margins``,
        ``worst_index``, ``p_margin``, ``margin_original``, ``decay_bound``, ``scaling``,
        ``t``, ``solver``, ``status`` (and ``margin_fine`` with ``fine_list``).
    """
    A_list = [np.asarray(A, dtype=float) for A in A_list]
    if not A_list or any(A.ndim != 2 or A.shape != A_list[0].shape or A.shape[0] != A.shape[1]
                         or not np.all(np.isfinite(A)) for A in A_list):
        raise DesignError("maps must be a non-empty list of finite square matrices of one size")
    fine = None if fine_list is None else [np.asarray(A, dtype=float) for A in fine_list]
    return _certify(A_list, fine, solvers)


def ke_grids(k_e, points: int = KE_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """Design grid and 10x finer verification grid for a ``k_e`` range or list.

    A ``(lo, hi)`` range gives ``points`` values uniform in ``log(1 + k_e)`` (linear near 0,
    logarithmic for large ``k_e``, and ``lo = 0`` allowed); a list is used as given.  The
    fine grid puts :data:`FINE` - 1 extra points (uniform in ``log(1 + k_e)``) between
    neighbours, so it contains the design grid.

    Parameters
    ----------
    k_e : (float, float) or sequence of float
        A range ``(lo, hi)`` (N/m, ``0 <= lo < hi``) or the values themselves.
    points : int
        Design-grid size of a range (>= 2).
    """
    if isinstance(k_e, tuple) and len(k_e) == 2:
        lo, hi = (float(v) for v in k_e)
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi):
            raise DesignError(f"k_e range must be 0 <= lo < hi (finite), got {k_e!r}")
        if int(points) < 2:
            raise DesignError("a k_e range needs at least 2 grid points")
        grid = np.expm1(np.linspace(np.log1p(lo), np.log1p(hi), int(points)))
        grid[0], grid[-1] = lo, hi
    else:
        grid = np.unique(np.asarray(k_e, dtype=float).reshape(-1))
        if grid.size < 1 or not np.all(np.isfinite(grid)) or np.any(grid < 0):
            raise DesignError("k_e values must be finite and >= 0")
    if grid.size == 1:
        return grid, grid.copy()
    g = np.log1p(grid)
    fine = np.concatenate([np.linspace(a, b, FINE, endpoint=False) for a, b in
                           zip(g[:-1], g[1:], strict=True)] + [g[-1:]])
    fine = np.expm1(fine)
    fine[::FINE] = grid  # exact design values
    return grid, fine


class PeriodMaps:
    """``A(k_e)`` for a fixed model, period and duty cycle, with or without a gain.

    ``ctx`` is the resolved :class:`hybrid_opt.models.loop.Loop`; calling the object with a
    stiffness gives the closed one-period map (3.60) (or the open map (2.28) without a
    gain) as a float array.
    """

    def __init__(self, model, delta: float, n: float, preset, params: dict, gain):
        self.model, self.delta, self.n = model, float(delta), float(n)
        self.preset, self.params = preset, dict(params)
        self.ctx = as_loop(model, preset, dict(params))
        if self.ctx.convex:
            raise DesignError(f"{self.ctx.model_id} is one LTI system (3.23): it has no "
                              "one-period map to certify")
        if self.ctx.ke_index is None:
            raise DesignError(f"{self.ctx.model_id} has no environment stiffness k_e")
        self.ctx.check(delta, n, 0.0)
        fam = self.ctx.family  # N-DOF: batched numpy (hybrid_opt.continuous.ndof_rho), no SX expm
        self.per = None if fam is not None else period_function(self.ctx.mf)
        self.has_b = self.ctx.mf.has("B_ai")
        if gain is None or (isinstance(gain, str) and gain == "none"):
            self.kind, self.K = "none", None
        elif isinstance(gain, str):
            if gain != "moore-penrose":
                raise DesignError(f"gain must be None, 'none', 'moore-penrose' or a row "
                                  f"vector, got {gain!r}")
            self.kind, self.K = "moore-penrose", None
        else:
            self.kind = "given"
            self.K = np.asarray(gain, dtype=float).reshape(-1)
        if self.kind != "none" and self.ctx.model_id in NO_RESET_INPUT:
            raise DesignError(no_reset_input(self.ctx.model_id))
        if self.kind != "none" and not self.has_b:
            raise DesignError(f"{self.ctx.model_id} has no free reset input (B_ai): use "
                              "gain=None")

    def __call__(self, k_e: float) -> np.ndarray:
        if self.kind == "moore-penrose":
            return moore_penrose_gain(self.model, delta=self.delta, n=self.n, k_e=k_e,
                                      preset=self.preset, **self.params).A_closed
        if self.per is None:
            from hybrid_opt.continuous.ndof_rho import a_dis

            A, B = a_dis(self.ctx.family, self.delta, self.n, float(k_e))
        else:
            A, B = self.per(ca.DM(self.ctx.p(k_e)), self.delta, self.n)
            A = np.array(A, dtype=float)
        if self.kind == "given":
            B = np.array(B, dtype=float).reshape(-1)
            if self.K.size != A.shape[0]:
                raise DesignError(f"gain must have {A.shape[0]} entries (the state X_i)")
            A = A + np.outer(B, self.K)  # (3.60)
        if not np.isfinite(A).all():
            raise DesignError(f"n={self.n:g}, k_e={float(k_e):g}: the one-period map is not "
                              f"finite (it overflows at delta={self.delta:g}); use a smaller "
                              "delta")
        return A


def _rho(A) -> float:
    return float(np.abs(np.linalg.eigvals(A)).max())


def lyapunov_certificate(model, *, delta: float, n: float, k_e, preset: str | None = None,
                         gain=None, ke_points: int = KE_POINTS, **params) -> dict:
    """Quadratic Lyapunov certificate ``V = X^T P X`` of Theorem 2 ((3.4)-(3.18)) by SDP.

    Parameters
    ----------
    model : str or model object
        Any model with a one-period map and ``k_e`` (``rigid-1dof``, ``rigid-1dof-pd``,
        ``flexible-1dof-pd``, ...); gains need a free reset input (the ``-pd`` models).
    delta : float
        Period in s (> 0).
    n : float
        Admittance fraction in ``[0, 1]`` (2.13).
    k_e : float, tuple or sequence
        A number: one point, ``A = A_closed`` (or ``A_dis``).  A ``(lo, hi)`` tuple: a grid of
        ``ke_points`` values (see :func:`ke_grids`) and one common ``P``.  A list: those
        values and one common ``P``.
    preset : str, optional
        Parameter preset (``"2.33"``, ``"3.26"``, ``"5.58"``).
    gain : None, "none", "moore-penrose" or array_like, optional
        None / "none": ``A = A_dis`` (2.28).  "moore-penrose": ``A = A_dis + B_dis K_h(k_e)``
        with (3.58) recomputed at each ``k_e``.  An array: that fixed ``K`` at every ``k_e``.
    ke_points : int, optional
        Grid size for a ``(lo, hi)`` range (default 21).
    **params
        Model parameter overrides.

    Returns
    -------
    dict
        One point: ``P``, ``A_closed``, ``spectral_radius``.  Range/list: ``k_e`` (grid),
        ``P`` (None when the SDP found none), ``spectral_radius`` per grid value,
        ``k_e_fine_count``, ``margin_fine``, ``worst_k_e``, ``worst_k_e_fine``.  Both:
        ``certified``, ``margin``, ``p_margin``, ``margin_original``, ``decay_bound``,
        ``scaling`` (``T``), ``t``, ``solver``, ``status``, ``gain``, ``model``, ``delta``,
        ``n``, ``params``.

    Raises
    ------
    DesignError
        Bad ``k_e``, gain, or a model without a one-period map / ``k_e``.
    hybrid_opt.continuous.period_map.StabilityInputError
        ``delta``, ``n`` or ``k_e`` out of range.
    """
    for name, v in (("delta", delta), ("n", n)):
        if np.ndim(v) != 0:
            raise DesignError(f"{name} must be a scalar")
    maps = PeriodMaps(model, delta, n, preset, params, gain)
    head = {"model": maps.ctx.model_id, "delta": float(delta), "n": float(n),
            "gain": maps.kind, "params": {k: np.asarray(v, dtype=float).tolist()
                                                for k, v in maps.ctx.values.items()}}
    if np.ndim(k_e) == 0 and not isinstance(k_e, tuple):
        validate_inputs(k_e=k_e)
        A = maps(float(k_e))
        res = _certify([A])
        res.pop("margins", None)
        res.pop("worst_index", None)
        return {**head, "k_e": float(k_e), "A_closed": A, "spectral_radius": _rho(A), **res}
    grid, fine = ke_grids(k_e, ke_points)
    validate_inputs(k_e=grid)
    A_grid = [maps(float(v)) for v in grid]
    A_fine = [A_grid[i // FINE] if i % FINE == 0 else maps(float(v))
              for i, v in enumerate(fine)] if fine.size > grid.size else A_grid
    res = _certify(A_grid, A_fine)
    rho = [_rho(A) for A in A_grid]
    wi, wf = res.pop("worst_index"), res.pop("worst_index_fine")
    res.pop("margins", None)
    return {**head, "k_e": grid.tolist(), "k_e_fine_count": int(fine.size),
            "spectral_radius": rho, "spectral_radius_max": max(rho),
            "worst_k_e": None if wi is None else float(grid[wi]),
            "worst_k_e_fine": None if wf is None else float(fine[wf]), **res}
