"""Robust design beyond the thesis: the widest stable ``k_e`` range and minimax tracking.

The thesis designs ``K_h`` (3.58), (5.96), (5.111) at one known stiffness ``k_e`` and picks
``n`` by inspecting stability maps (Figures 3.x, 5.x).  Here ``n`` (optionally ``delta``) and
one **fixed** reset gain ``K`` (``edot_d = K X_i``, the same at every ``k_e``: the controller
does not know the environment) are chosen by IPOPT through the differentiable CasADi
one-period map (3.45)-(3.48) :func:`hybrid_opt.monodromy.period_function`::

    A(K, n, delta; k_e) = A_dis + B_dis K                                    (3.60), (5.110)

Stability (Theorem 2) on a ``k_e`` grid is imposed with the smooth upper bound
``r_P(A) = |A^P|_F^(1/P) >= rho(A)`` of :mod:`hybrid_opt.design.gamma`
(``P = 2^SQUARINGS``): ``r_P <= 1 - margin`` implies ``rho <= 1 - margin``.

Widest stable range (:func:`robust_range`)
------------------------------------------
Decision variables ``K`` (models with a free reset input), ``n`` and ``delta`` when bounds
are given.  The upper end is searched over a fixed grid ``G`` of ``points`` values uniform
in ``log(1 + k_e)`` on ``[0, ke_cap]`` (linear near 0, logarithmic for large ``k_e``): for a
level ``L`` IPOPT solves::

    min J_nom(K, n, delta)
    s.t. log r_P(A(K, n, delta; k)) <= log(1 - margin)   for k in G[:L] and exchange points
         J_nom(K, n, delta) <= J_nom(thesis design) + track_tol

and level ``L`` is accepted only if the solve succeeds, the exact ``rho`` meets the bound and
``rho <= 1 - margin/2`` on a 10x finer grid of ``[0, G[L-1]]``; otherwise the local maxima
of ``rho`` on the fine grid are added as constraints and the NLP re-solved (a
semi-infinite exchange, up to :data:`EXCHANGE_ROUNDS` rounds: stable sets in ``k_e`` are
not intervals, narrow unstable windows fall between grid points).  Feasibility is monotone
in ``L`` (nested constraints), so ``L`` is found by bisection, warm-started.  ``J_nom`` is
the tracking objective of :func:`hybrid_opt.design.gamma.tracking_error` (deviation of the
sampled response over ``periods`` periods from the desired ``A_d`` (3.53), (5.92), (5.103)),
averaged over the nominal stiffnesses ``k_nominal`` (default free space): without it
``K = 0`` (no reset correction) is a trivially robust and useless answer.  The thesis
design it is compared with is the Moore-Penrose gain (3.58) at ``n = baseline_n``
recomputed at every ``k_e`` (``scheduled``: it needs the stiffness), and the same gain
fixed at ``k_nominal[0]``.  The reported ``k_max`` is the end of the chosen design's first
stable interval (``rho < 1``, bisected like the baseline's), verified on a 10x finer grid.

Between the last feasible and the first infeasible level the upper end is refined by
:data:`REFINE` bisection steps in ``log(1 + k_e)`` (stability on ``G[:L]`` and the trial end).

With ``delta`` free (``delta_bounds``) each NLP is solved first with ``delta`` pinned at its
start value, then free from that solution (the free problem alone often runs out of
iterations); if the free solve fails the pinned solution is kept (``solver['delta']`` says
which).  The range is neither monotone nor unimodal in ``delta`` (rigid-1dof, preset 2.33:
first ``rho >= 1`` at about 3.0e4, 2.2e4, 1.8e4, 2.2e4 N/m for ``delta`` = 0.01, 0.05,
0.07, 0.1 s at ``n = 0.5``) and IPOPT is local, so :func:`robust_range` starts ``delta`` at
the given value and at both bounds, and a task keeps its optimum's ``n``, ``K`` with
``delta`` at the start value if that is verified wider.

Minimax tracking (:func:`robust_minimax`)
-----------------------------------------
Epigraph form over a grid ``k_j`` of ``[k_lo, k_hi]``::

    min t   s.t.   log J(K, n, delta; k_j) <= t,   log r_P(A(K, n, delta; k_j)) <= log(1 - margin)

started from the best Moore-Penrose gain of the grid used as a fixed gain; the local maxima
of ``J`` on the 10x finer grid that exceed ``t`` are added to the grid and the NLP re-solved
(exchange, as for the range).  ``J`` of one fixed gain varies by orders of magnitude over
``k_e`` (the plant and the desired map (3.53) both change with ``k_e``; the thesis's
scheduled gain (3.58) is recomputed for each, a fixed gain cannot be).

Both are verified after the solve, never by the solver status alone: IPOPT must report
success (else :class:`RobustSolveError`), and ``rho`` (``numpy.linalg.eigvals``) and ``J``
are evaluated on a grid 10x finer (:func:`hybrid_opt.design.lyapunov.ke_grids`).  For the
range, ``k_max`` is cut back to the last fine-grid point before the first ``rho >= 1`` if
the fine grid finds one (``shrunk``); models without a reset input (``rigid-1dof``) are
verified with :func:`hybrid_opt.stability.stability_map` itself.

Sweeps (several start values of ``n``, the certificate map of
:mod:`hybrid_opt.figures.design_figures`) run through :func:`hybrid_opt.executor.run_map`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np

from hybrid_opt.design._common import DesignError
from hybrid_opt.design.lyapunov import FINE, ke_grids
from hybrid_opt.design.robust_model import (
    EXCHANGE_ROUNDS,
    POINTS,
    REFINE,
    SQUARINGS,
    TINY,
    VERIFY_POINTS,
    RobustSolveError,
    _Model,
    _period_variables,
    _solve_delta,
    first_crossing,
)
from hybrid_opt.executor import run_map
from hybrid_opt.monodromy import validate_inputs

__all__ = ["RobustSolveError", "RobustRange", "RobustMinimax", "robust_range",
           "robust_minimax", "first_crossing", "to_json", "SQUARINGS"]


@dataclass(frozen=True)
class RobustRange:
    """Result of :func:`robust_range` (widest stable ``k_e`` interval ``[0, k_max]``).

    ``k_max_nlp`` is the largest level the NLP made stable with the margin; ``k_max`` the
    end of the design's first stable interval (first ``rho >= 1``, bisected, at least
    ``k_max_nlp``), verified on a grid 10x finer than ``points`` (cut back to the last stable
    fine point if needed, ``shrunk``); ``rho``/``rho_fine`` are ``rho(A)`` at the optimum on
    ``k_e`` (``points`` values) and the 10x finer ``k_e_fine`` of ``[0, k_max]``.
    ``baseline``: the thesis design (Moore-Penrose gain scheduled on ``k_e`` at
    ``baseline_n``; ``k_max_fixed``: that gain fixed at ``k_nominal[0]``; for models without
    a reset input the open map at ``baseline_n``).  ``widening = k_max / baseline k_max``.
    """

    model: str
    objective: str
    delta: float
    n: float
    K_h: list | None
    k_max_nlp: float
    k_max: float
    shrunk: bool
    verified: bool
    at_cap: bool
    k_e: list
    rho: list
    k_e_fine: list
    rho_fine: list
    tracking_nominal: float | None
    tracking_bound: float | None
    baseline: dict
    widening: float
    widening_fixed: float | None
    solver: dict
    settings: dict
    params: dict
    starts: list = field(default_factory=list)


@dataclass(frozen=True)
class RobustMinimax:
    """Result of :func:`robust_minimax` (worst-case tracking over ``[k_lo, k_hi]``).

    ``worst`` is the NLP's ``t``; ``worst_fine`` the maximum of ``J`` on the 10x finer grid;
    ``baseline`` holds ``J`` and ``rho`` of the thesis's scheduled Moore-Penrose gain and of
    the best fixed Moore-Penrose gain on both grids.  ``improvement = baseline worst_fine /
    worst_fine`` (against the scheduled gain).
    """

    model: str
    objective: str
    delta: float
    n: float
    K_h: list
    worst: float
    worst_fine: float
    verified: bool
    k_e: list
    tracking: list
    rho: list
    k_e_fine: list
    tracking_fine: list
    rho_fine: list
    baseline: dict
    improvement: float
    improvement_fixed: float
    solver: dict
    settings: dict
    params: dict
    starts: list = field(default_factory=list)


def _check_common(delta, n, margin, points, periods) -> np.ndarray:
    ns = np.atleast_1d(np.asarray(n, dtype=float)).reshape(-1)
    if ns.size == 0:
        raise DesignError("n must not be empty")
    validate_inputs(delta=delta, n=ns)
    if np.ndim(delta) != 0:
        raise DesignError("delta must be a scalar")
    if not (0.0 <= margin < 1.0):
        raise DesignError(f"margin must lie in [0, 1), got {margin!r}")
    if not (isinstance(points, int | np.integer) and 3 <= points <= 400):
        raise DesignError(f"points must be an integer in [3, 400], got {points!r}")
    if not (isinstance(periods, int | np.integer) and periods >= 1):
        raise DesignError(f"periods must be an integer >= 1, got {periods!r}")
    return ns


def _bounds(b, name: str, lo: float, hi: float) -> tuple[float, float] | None:
    if b is None:
        return None
    try:
        a, c = (float(v) for v in b)
    except (TypeError, ValueError):
        raise DesignError(f"{name} must be a pair (lo, hi), got {b!r}") from None
    if not (lo <= a < c <= hi):
        raise DesignError(f"{name} must satisfy {lo:g} <= lo < hi <= {hi:g}, got {b!r}")
    return a, c


def _range_task(model, preset, params, desired, periods, delta, n_start, n_bounds,
                delta_bounds, ke_cap, points, margin, track_tol, k_nominal, baseline_n,
                ipopt, delta_start=None) -> RobustRange:
    """One range NLP from ``n_start`` and ``delta_start`` (default ``delta``, the thesis
    design's period) (a worker task of :func:`robust_range`)."""
    d_start = float(delta if delta_start is None else delta_start)
    m = _Model(model, preset, params, desired, periods)
    nx = m._nx()
    kn = np.asarray(k_nominal, dtype=float)
    # --- baseline (thesis): scheduled Moore-Penrose gain at baseline_n; fixed gain --------
    if m.gain:
        J_b, _ = m.evaluate_scheduled(baseline_n, delta, kn)
        J_ref = float(J_b.mean())

        def rho_base(k):
            return m.evaluate_scheduled(baseline_n, delta, k)[1]
        k_base = first_crossing(rho_base, 0.0, ke_cap)
        K_fix = m.mp_gains(baseline_n, delta, kn[:1])[0]
        k_fix = first_crossing(lambda k: m.evaluate(K_fix, baseline_n, delta, k)[1],
                               0.0, ke_cap)
        K_start = m.mp_gains(n_start, delta, kn[:1])[0] if n_start > 0 else K_fix
    else:
        J_ref, K_fix, k_fix, K_start = None, None, None, None

        def rho_base(k):
            return m.evaluate(None, baseline_n, delta, k)[1]
        k_base = first_crossing(rho_base, 0.0, ke_cap)
    # --- decision vector z = [n, log delta, K]; levels L: stability on G[:L] -------------
    G = np.expm1(np.linspace(0.0, np.log1p(ke_cap), points))
    G[0], G[-1] = 0.0, ke_cap
    zs, lbx, ubx, z0 = [], [], [], []
    nv, dv, di, log_d0 = _period_variables(zs, lbx, ubx, z0, n_start, n_bounds, delta,
                                           d_start, delta_bounds)
    if m.gain:
        Kv = ca.MX.sym("K", nx)
        zs.append(Kv)
        lbx += [-np.inf] * nx
        ubx += [np.inf] * nx
        z0 += list(K_start)
    else:
        Kv = ca.DM.zeros(nx)
    bound = np.log(1.0 - margin)
    J_cap = None
    if m.gain:
        Jn, _, _ = m.point.map(kn.size)(Kv, nv, dv, ca.DM(kn).T)
        J_nom = ca.sum2(Jn) / kn.size
        J_cap = J_ref + track_tol
        f = J_nom / J_cap
    else:
        f = 0
    if n_bounds is not None:
        f = f + 1e-3 * (nv - z0[0]) ** 2  # break ties towards the start value
    log = []

    def decode(z):
        i = 0
        n_o = float(z[i]) if n_bounds is not None else float(n_start)
        i += n_bounds is not None
        d_o = float(np.exp(z[i])) if delta_bounds is not None else float(delta)
        i += delta_bounds is not None
        return n_o, d_o, (np.asarray(z[i:i + nx], dtype=float) if m.gain else None)

    def rho_at(z, kes):
        if not zs:
            return m.evaluate(None, n_start, delta, kes)[1]
        n_o, d_o, K_o = decode(z)
        return m.evaluate(K_o, n_o, d_o, kes)[1]

    def level(L: int, start, top: float | None = None):
        """Level ``L`` (stability on ``G[:L]`` and ``top`` if given, exchange points from
        the 10x finer grid of ``[0, top]``, ``top = G[L-1]`` by default): ``(z, status)``,
        or ``(None, None)`` if no verified design was found."""
        kt = float(G[L - 1]) if top is None else float(top)
        fine = ke_grids((0.0, kt), max(L, VERIFY_POINTS))[1] if kt > 0 else G[:1]
        extra: list[float] = []
        z = np.asarray(start, dtype=float)
        st = {"solver": "none", "return_status": "no decision variables", "success": True,
              "iterations": 0}
        for rnd in range(EXCHANGE_ROUNDS + 1):
            pts = np.unique(np.r_[G[:L], [kt], extra])
            if zs:
                _, sL, _ = m.point.map(pts.size)(Kv, nv, dv, ca.DM(pts).T)
                g, lbg, ubg = [sL.T], [-np.inf] * pts.size, [bound] * pts.size
                if m.gain:
                    g.append(J_nom)
                    lbg.append(-np.inf)
                    ubg.append(J_cap)
                try:
                    z, st = _solve_delta(ca.vertcat(*zs), f, ca.vertcat(*g), z, lbx, ubx,
                                         lbg, ubg, ipopt, f"level {L}", di, log_d0)
                except RobustSolveError as exc:
                    log.append({"k_max": kt, "round": rnd,
                                "status": str(exc).rsplit(": ", 1)[-1], "feasible": False})
                    return None, None
            if rho_at(z, pts).max() > 1.0 - margin + 1e-9:
                log.append({"k_max": kt, "round": rnd,
                            "status": st["return_status"], "feasible": False})
                return None, None
            rf = rho_at(z, fine)
            bad = rf > 1.0 - 0.5 * margin
            log.append({"k_max": kt, "round": rnd, "status": st["return_status"],
                        "feasible": not bad.any(), "exchange_points": len(extra),
                        **({"delta": st["delta"]} if "delta" in st else {})})
            if not bad.any():
                return z, st
            if not zs:
                return None, None
            # add the local maxima of rho above the bound (semi-infinite exchange)
            idx = [i for i in np.flatnonzero(bad)
                   if rf[i] >= rf[max(i - 1, 0)] and rf[i] >= rf[min(i + 1, rf.size - 1)]]
            extra += [float(fine[i]) for i in idx]
        return None, None

    lo, hi, best, best_st = 0, points + 1, None, None
    z_lo = np.array(z0, dtype=float)
    L = points
    while True:  # bisection on the level: feasibility is monotone (nested constraint sets)
        z, st = level(L, z_lo)
        if z is not None:
            lo, best, best_st, z_lo = L, z, st, z
        else:
            hi = L
        if hi - lo <= 1:
            break
        L = (lo + hi) // 2
    if best is None:
        raise RobustSolveError(f"{m.model_id}: no design from n={n_start:g} keeps rho <= "
                               f"{1 - margin:g} even at k_e = 0 (every solve failed or was "
                               "infeasible)")
    k_nlp = float(G[lo - 1])
    if zs and hi <= points:  # refine between the last feasible and first infeasible level
        a, b = np.log1p(k_nlp), np.log1p(float(G[hi - 1]))
        for _ in range(REFINE):
            top = float(np.expm1(0.5 * (a + b)))
            z, st = level(lo, best, top)
            if z is not None:
                a, best, best_st, k_nlp = np.log1p(top), z, st, top
            else:
                b = np.log1p(top)
    # --- the design's whole first stable interval, verified on a 10x finer grid ----------
    def assess(z, k_level):
        n_o, d_o, K_o = decode(z)
        if m.gain:
            def rho_of(k):
                return m.evaluate(K_o, n_o, d_o, k)[1]
        else:
            from hybrid_opt.stability import stability_map

            def rho_of(k):
                return stability_map(m.model_id, delta=d_o, n=[n_o], k_e=k, preset=m.preset,
                                     **m.params)[0]
        if k_level is None:  # not an NLP optimum: the exact rho meets the margin on G[:j]
            ok = rho_of(G) <= 1.0 - margin + 1e-9
            k_level = float(G[np.argmin(ok) - 1]) if not ok.all() else float(G[-1])
            if not ok[0]:
                return None
        k_c = max(k_level, first_crossing(rho_of, 0.0, ke_cap, points=10 * points))
        if k_c > 0:
            gr = ke_grids((0.0, k_c), points)[0]
            fi = ke_grids((0.0, k_c), max(points, VERIFY_POINTS))[1]
        else:
            gr, fi = G[:1], G[:1]
        r_g, r_f = rho_of(gr), rho_of(fi)
        bd = np.flatnonzero(r_f >= 1.0)
        k_v = float(fi[bd[0] - 1]) if bd.size else k_c
        return {"z": z, "k_level": k_level, "grid": gr, "fine": fi, "rho": r_g, "rho_f": r_f,
                "shrunk": bd.size > 0, "k_ver": k_v}

    best_a = assess(best, k_nlp)
    if di is not None and not np.isclose(best[di], log_d0, rtol=0.0, atol=1e-12):
        # the NLP is local (the stable range is not monotone nor unimodal in delta): the
        # same n, K with delta at its start value is kept if it is verified wider
        zp = np.array(best, dtype=float)
        zp[di] = log_d0
        pin = assess(zp, None)
        if pin is not None and pin["k_ver"] > best_a["k_ver"] and not pin["shrunk"]:
            best_st = {**best_st, "delta": "start value kept: the NLP optimum's verified "
                                           f"range was narrower ({best_a['k_ver']:.6g})"}
            best_a = pin
    status = {**best_st, "levels": log}
    best, k_nlp = best_a["z"], best_a["k_level"]
    n_opt, d_opt, K_opt = decode(best)
    if m.gain:
        Jn_opt = float(m.evaluate(K_opt, n_opt, d_opt, kn)[0].mean())
    else:
        Jn_opt = None
    grid, fine, rho, rho_f = best_a["grid"], best_a["fine"], best_a["rho"], best_a["rho_f"]
    shrunk, k_ver = best_a["shrunk"], best_a["k_ver"]
    at_cap = k_ver >= ke_cap * (1 - 1e-6)
    k_sched_opt = None
    if m.gain and n_opt > 0:  # the thesis gain at the optimal n (is n or K the gain?)
        k_sched_opt = first_crossing(lambda k: m.evaluate_scheduled(n_opt, d_opt, k)[1],
                                     0.0, ke_cap)
    return RobustRange(
        model=m.model_id, objective="range", delta=d_opt, n=n_opt,
        K_h=None if K_opt is None else [float(v) for v in K_opt], k_max_nlp=k_nlp,
        k_max=k_ver, shrunk=bool(shrunk), verified=bool(np.all(rho_f[fine <= k_ver] < 1.0)),
        at_cap=bool(at_cap), k_e=grid.tolist(), rho=[float(v) for v in rho],
        k_e_fine=fine.tolist(), rho_fine=[float(v) for v in rho_f],
        tracking_nominal=Jn_opt, tracking_bound=J_cap,
        baseline={"n": float(baseline_n), "delta": float(delta), "k_max": float(k_base),
                  "gain": "moore-penrose scheduled" if m.gain else "none",
                  "tracking_nominal": J_ref,
                  "K_h_fixed": None if K_fix is None else [float(v) for v in K_fix],
                  "k_max_fixed": k_fix, "k_max_scheduled_at_optimal_n": k_sched_opt,
                  "rho_fine": [float(v) for v in rho_base(fine)]},
        widening=k_ver / k_base if k_base > 0 else float("inf"),
        widening_fixed=(k_ver / k_fix) if (k_fix is not None and k_fix > 0) else None,
        solver=status,
        settings={"points": int(points), "fine_factor": FINE, "margin": float(margin),
                  "n_start": float(n_start), "ke_cap": float(ke_cap), "track_tol": float(track_tol),
                  "delta_start": None if delta_bounds is None else float(np.exp(log_d0)),
                  "k_nominal": [float(v) for v in kn], "periods": int(m.periods),
                  "desired": m.desired, "surrogate_power": 2 ** SQUARINGS,
                  "n_bounds": None if n_bounds is None else list(n_bounds),
                  "delta_bounds": None if delta_bounds is None else list(delta_bounds)},
        params=dict(m.values))


def robust_range(model="rigid-1dof-pd", *, delta: float = 0.05, n=0.5,
                 preset: str | None = None, n_bounds=None, delta_bounds=None,
                 ke_cap: float = 1e6, points: int = POINTS, margin: float = 0.01,
                 track_tol: float = 0.01, k_nominal=(0.0,), baseline_n: float | None = None,
                 desired: str | None = None, periods: int = 20, ipopt: dict | None = None,
                 executor: str = "pool", scheduler=None, workers: int | None = None,
                 **params) -> RobustRange:
    """Widest stable interval ``[0, k_max]`` over ``K`` (and ``n``, ``delta``): module doc.

    Parameters
    ----------
    model : str
        ``rigid-1dof-pd`` / ``flexible-1dof-pd`` (``K`` free, tracking constraint) or a model
        without a reset input (``rigid-1dof``: ``n`` and ``delta`` only, (2.28)).
    delta : float
        Period in s (the start value if ``delta_bounds`` is given).
    n : float or sequence
        Admittance fraction(s) (2.13).  Several values are a sweep: one NLP each (fixed
        ``n``, or a start value if ``n_bounds`` is given), run by ``executor``; the widest
        verified range is returned (all in ``starts``).
    preset : str, optional
        Parameter preset (``"3.26"``, ``"2.33"``, ``"5.58"``).
    n_bounds, delta_bounds : (float, float), optional
        Make ``n`` / ``delta`` decision variables within these bounds (``delta`` is started
        at ``delta`` and at both bounds: one task per ``n`` start and ``delta`` start).
    ke_cap : float
        Largest ``k_max`` sought (N/m).
    points : int
        Design-grid size ``M``; the verification grid is 10x finer.
    margin : float
        ``rho <= 1 - margin`` on the design grid.
    track_tol : float
        Allowed increase of the nominal tracking objective ``J`` (a relative squared
        deviation from the desired response, dimensionless) over the thesis design.
    k_nominal : sequence
        Stiffnesses of the nominal tracking objective (the first also fixes the fixed
        Moore-Penrose baseline gain).
    baseline_n : float, optional
        ``n`` of the thesis design compared with (default: the first ``n``).
    desired : {None, "rigid", "passive"}
        Target of the tracking objective (default: the model's).
    periods : int
        Periods of the tracking objective (default 20).
    ipopt : dict, optional
        IPOPT options.
    executor, scheduler, workers
        :func:`hybrid_opt.executor.run_map` (default: process pool; one task runs here).
    **params
        Model parameter overrides.

    Raises
    ------
    RobustSolveError
        IPOPT failed.
    DesignError, hybrid_opt.monodromy.StabilityInputError
        Invalid input.
    """
    ns = _check_common(delta, n, margin, points, periods)
    n_bounds = _bounds(n_bounds, "n_bounds", 0.0, 1.0)
    delta_bounds = _bounds(delta_bounds, "delta_bounds", 1e-9, np.inf)
    if not (np.isfinite(ke_cap) and ke_cap > 1.0):
        raise DesignError(f"ke_cap must be a finite number > 1, got {ke_cap!r}")
    if not (np.isfinite(track_tol) and track_tol >= 0):
        raise DesignError(f"track_tol must be >= 0, got {track_tol!r}")
    kn = np.atleast_1d(np.asarray(k_nominal, dtype=float)).reshape(-1)
    if kn.size == 0:
        raise DesignError("k_nominal must not be empty")
    validate_inputs(k_e=kn)
    bn = float(ns[0]) if baseline_n is None else float(baseline_n)
    validate_inputs(n=bn)
    _Model(model, preset, params, desired, periods)  # validate before spawning workers
    # delta free: the range is neither monotone nor unimodal in delta and IPOPT is local,
    # so delta starts at delta and at both bounds (a tie keeps the start value ``delta``)
    ds = [None] if delta_bounds is None else list(dict.fromkeys(
        [float(np.clip(delta, *delta_bounds)), *map(float, delta_bounds)]))
    tasks = [(model if isinstance(model, str) else model.id, preset, dict(params), desired,
              int(periods), float(delta), float(v), n_bounds, delta_bounds, float(ke_cap),
              int(points), float(margin), float(track_tol), tuple(kn.tolist()), bn, ipopt, d)
             for v in ns for d in ds]
    results, failed = _run(_range_task, tasks, executor, scheduler, workers,
                           [v for v in ns for _ in ds])
    best = max(results, key=lambda r: r.k_max)
    starts = [{"n_start": r.settings["n_start"], "delta_start": r.settings["delta_start"],
               "n": r.n, "delta": r.delta, "k_max": r.k_max,
               "status": r.solver["return_status"]} for r in results]
    starts += failed
    return RobustRange(**{**best.__dict__, "starts": starts})


def _guard(func, *args):
    """Worker wrapper: ``(result, None)`` or ``(None, message)`` for a failed solve."""
    try:
        return func(*args), None
    except RobustSolveError as exc:
        return None, str(exc)


def _run(func, tasks, executor, scheduler, workers, ns) -> tuple[list, list]:
    """Run the start tasks; failed solves are recorded, and refused only if all fail."""
    if len(tasks) == 1 and scheduler is None:
        executor = "serial"
    out = run_map(_guard, [(func, *t) for t in tasks], executor=executor,
                  scheduler=scheduler, workers=workers, desc="robust starts")
    ok = [r for r, _ in out if r is not None]
    if not ok:
        raise RobustSolveError(out[0][1] if len(out) == 1 else
                               f"every start failed; first: {out[0][1]}")
    failed = [{"n_start": float(v), "error": e} for v, (_, e) in zip(ns, out, strict=True)
              if e is not None]
    return ok, failed


def _minimax_task(model, preset, params, desired, periods, delta, n_start, n_bounds,
                  delta_bounds, ke_range, points, margin, ipopt) -> RobustMinimax:
    """One minimax NLP from ``n_start`` (a worker task of :func:`robust_minimax`)."""
    m = _Model(model, preset, params, desired, periods)
    if not m.gain:
        raise DesignError(f"{m.model_id} has no reset gain: minimax tracking needs "
                          "rigid-1dof-pd or flexible-1dof-pd")
    nx = m._nx()
    grid = ke_grids(tuple(ke_range), points)[0]
    fine = ke_grids(tuple(ke_range), max(points, VERIFY_POINTS))[1]
    bound = np.log(1.0 - margin)
    # baselines: the thesis's scheduled Moore-Penrose gain; best fixed Moore-Penrose gain
    Jb, rb = m.evaluate_scheduled(n_start, delta, grid)
    Jbf, rbf = m.evaluate_scheduled(n_start, delta, fine)
    cands = m.mp_gains(n_start, delta, grid)
    best_K, best_w = None, np.inf
    for K in cands:
        J, rho = m.evaluate(K, n_start, delta, grid)
        w = float(J.max()) if rho.max() < 1.0 - margin else np.inf
        if w < best_w:
            best_K, best_w = K, w
    if best_K is None:
        raise RobustSolveError(f"no fixed Moore-Penrose gain of the k_e grid keeps rho <= "
                               f"{1 - margin:g} on [{ke_range[0]:g}, {ke_range[1]:g}] at "
                               f"n={n_start:g}: no feasible start")
    Jfix_f, rfix_f = m.evaluate(best_K, n_start, delta, fine)
    t = ca.MX.sym("t")
    Kv = ca.MX.sym("K", nx)
    zs, lbx, ubx = [t, Kv], [-np.inf] * (nx + 1), [np.inf] * (nx + 1)
    x0 = [float(np.log(best_w * 1.01 + TINY))] + list(best_K)
    nv, dv, di, log_d0 = _period_variables(zs, lbx, ubx, x0, n_start, n_bounds, delta,
                                           delta, delta_bounds)
    z = ca.vertcat(*zs)
    pts, zk, rounds = grid.copy(), np.array(x0, dtype=float), []
    for rnd in range(EXCHANGE_ROUNDS + 1):  # semi-infinite exchange on the fine grid
        J, s, _ = m.point.map(pts.size)(Kv, nv, dv, ca.DM(pts).T)
        g = ca.vertcat((ca.log(J + TINY) - t).T, s.T)  # log epigraph: J spans decades
        lbg = [-np.inf] * (2 * pts.size)
        ubg = [0.0] * pts.size + [bound] * pts.size
        zk, status = _solve_delta(z, t, g, zk, lbx, ubx, lbg, ubg, ipopt,
                                  f"minimax tracking of {m.model_id} from n={n_start:g}",
                                  di, log_d0)
        K_o = zk[1:1 + nx]
        i = 1 + nx
        n_o = float(zk[i]) if n_bounds is not None else float(n_start)
        i += n_bounds is not None
        d_o = float(np.exp(zk[i])) if delta_bounds is not None else float(delta)
        Jf, rf = m.evaluate(K_o, n_o, d_o, fine)
        over = Jf > np.exp(zk[0]) * (1 + 1e-3) + 1e-12
        rounds.append({"round": rnd, "points": int(pts.size), "worst": float(np.exp(zk[0])),
                       "worst_fine": float(Jf.max()), "status": status["return_status"]})
        if not over.any() or rnd == EXCHANGE_ROUNDS:
            break
        idx = [j for j in np.flatnonzero(over)
               if Jf[j] >= Jf[max(j - 1, 0)] and Jf[j] >= Jf[min(j + 1, Jf.size - 1)]]
        pts = np.unique(np.r_[pts, fine[idx]])
        zk = np.r_[max(zk[0], float(np.log(Jf.max() + TINY))), zk[1:]]
    status = {**status, "rounds": rounds}
    zopt = zk
    K_opt = zopt[1:1 + nx]
    i = 1 + nx
    n_opt = float(zopt[i]) if n_bounds is not None else float(n_start)
    i += n_bounds is not None
    d_opt = float(np.exp(zopt[i])) if delta_bounds is not None else float(delta)
    Jg, rg = m.evaluate(K_opt, n_opt, d_opt, grid)
    Jf, rf = m.evaluate(K_opt, n_opt, d_opt, fine)
    worst = float(np.exp(zopt[0]))
    verified = bool(np.all(rf < 1.0) and np.all(rg <= 1.0 - margin + 1e-9)
                    and Jf.max() <= worst * (1 + 1e-3) + 1e-12)

    def fl(a):
        return [float(v) for v in a]

    base = {"n": float(n_start), "delta": float(delta), "gain": "moore-penrose scheduled",
            "tracking": fl(Jb), "rho": fl(rb), "tracking_fine": fl(Jbf), "rho_fine": fl(rbf),
            "worst": float(Jb.max()), "worst_fine": float(Jbf.max()),
            "rho_max_fine": float(rbf.max()), "K_h_fixed": fl(best_K),
            "worst_fixed": best_w, "worst_fixed_fine": float(Jfix_f.max()),
            "rho_max_fixed_fine": float(rfix_f.max())}
    return RobustMinimax(
        model=m.model_id, objective="minimax", delta=d_opt, n=n_opt, K_h=fl(K_opt),
        worst=worst, worst_fine=float(Jf.max()), verified=verified, k_e=grid.tolist(),
        tracking=fl(Jg), rho=fl(rg), k_e_fine=fine.tolist(), tracking_fine=fl(Jf),
        rho_fine=fl(rf), baseline=base, improvement=float(Jbf.max()) / float(Jf.max()),
        improvement_fixed=float(Jfix_f.max()) / float(Jf.max()), solver=status,
        settings={"points": int(points), "fine_factor": FINE, "margin": float(margin),
                  "n_start": float(n_start), "ke_range": [float(v) for v in ke_range],
                  "periods": int(m.periods),
                  "desired": m.desired, "surrogate_power": 2 ** SQUARINGS,
                  "n_bounds": None if n_bounds is None else list(n_bounds),
                  "delta_bounds": None if delta_bounds is None else list(delta_bounds)},
        params=dict(m.values))


def robust_minimax(model="rigid-1dof-pd", *, delta: float = 0.05, n=0.5,
                   ke_range=(0.0, 1e4), preset: str | None = None, n_bounds=None,
                   delta_bounds=None, points: int = POINTS, margin: float = 0.01,
                   desired: str | None = None, periods: int = 20, ipopt: dict | None = None,
                   executor: str = "pool", scheduler=None, workers: int | None = None,
                   **params) -> RobustMinimax:
    """Fixed ``K`` (and ``n``, ``delta``) minimising the worst tracking objective over
    ``k_e in [k_lo, k_hi]`` (epigraph form, module doc), verified on a 10x finer grid.

    Parameters are those of :func:`robust_range`; ``ke_range = (k_lo, k_hi)`` is the
    stiffness interval (grid uniform in ``log(1 + k_e)``).  The baseline is the thesis's
    Moore-Penrose gain (3.58) at the (first) ``n``, recomputed at every ``k_e``, and the best
    of those gains used fixed.

    Raises
    ------
    RobustSolveError
        IPOPT failed or no stable fixed start gain exists.
    DesignError, hybrid_opt.monodromy.StabilityInputError
        Invalid input.
    """
    ns = _check_common(delta, n, margin, points, periods)
    if np.any(ns <= 0):
        raise DesignError("minimax tracking needs n > 0 (the Moore-Penrose start gain)")
    try:
        lo, hi = (float(v) for v in ke_range)
    except (TypeError, ValueError):
        raise DesignError(f"ke_range must be a pair (lo, hi), got {ke_range!r}") from None
    ke_grids((lo, hi), points)  # validates 0 <= lo < hi
    n_bounds = _bounds(n_bounds, "n_bounds", 1e-6, 1.0)
    delta_bounds = _bounds(delta_bounds, "delta_bounds", 1e-9, np.inf)
    _Model(model, preset, params, desired, periods)
    tasks = [(model if isinstance(model, str) else model.id, preset, dict(params), desired,
              int(periods), float(delta), float(v), n_bounds, delta_bounds, (lo, hi),
              int(points), float(margin), ipopt) for v in ns]
    results, failed = _run(_minimax_task, tasks, executor, scheduler, workers, ns)
    best = min(results, key=lambda r: (not r.verified, r.worst_fine))
    starts = [{"n_start": r.settings["n_start"], "n": r.n, "worst_fine": r.worst_fine,
               "verified": r.verified, "status": r.solver["return_status"]} for r in results]
    starts += failed
    return RobustMinimax(**{**best.__dict__, "starts": starts})


def to_json(r: RobustRange | RobustMinimax) -> dict:
    """JSON document (plain floats, lists, dicts) of a robust result."""
    def clean(v):
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [clean(x) for x in v]
        if isinstance(v, np.floating | np.integer):
            return float(v)
        if isinstance(v, float) and not np.isfinite(v):
            return None
        return v

    return {"method": "robust", **clean(asdict(r))}
