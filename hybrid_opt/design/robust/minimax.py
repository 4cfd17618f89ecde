"""Minimax tracking over a stiffness interval with one fixed reset gain ``K`` (and ``n``,
``delta``): :func:`robust_minimax` (method: :mod:`hybrid_opt.design.robust`)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from hybrid_opt.design.context import DesignError
from hybrid_opt.design.lyapunov import FINE, ke_grids
from hybrid_opt.design.robust.model import (
    EXCHANGE_ROUNDS,
    POINTS,
    SQUARINGS,
    TINY,
    VERIFY_POINTS,
    RobustModel,
    RobustSolveError,
    decode_period,
    period_variables,
    solve_delta,
)
from hybrid_opt.design.robust.results import RobustMinimax
from hybrid_opt.design.robust.settings import RobustSettings, check_bounds, check_common
from hybrid_opt.design.robust.starts import run_starts
from hybrid_opt.models.loop import Loop

__all__ = ["robust_minimax", "minimax_task"]


def minimax_task(s: RobustSettings, n_start: float) -> RobustMinimax:
    """One minimax NLP from ``n_start`` (a worker task of :func:`robust_minimax`).

    Parameters
    ----------
    s : RobustSettings
        The design's validated settings.
    n_start : float
        Start value of ``n``.
    """
    model, preset, params, desired, periods = s.model, s.preset, s.params, s.desired, s.periods
    delta, n_bounds, delta_bounds, ke_range = s.delta, s.n_bounds, s.delta_bounds, s.ke_range
    points, margin, ipopt = s.points, s.margin, s.ipopt
    m = RobustModel(model, preset, params, desired, periods)
    if not m.gain:
        raise DesignError(f"{m.model_id} has no reset gain: minimax tracking needs "
                          "rigid-1dof-pd or flexible-1dof-pd")
    nx = m.nx
    grid = ke_grids(tuple(ke_range), points)[0]
    fine = ke_grids(tuple(ke_range), max(points, VERIFY_POINTS))[1]
    bound = np.log(1.0 - margin)
    # baselines: the thesis's scheduled Moore-Penrose gain; best fixed Moore-Penrose gain
    Jb, rb = m.evaluate_scheduled(n_start, delta, grid)
    Jbf, rbf = m.evaluate_scheduled(n_start, delta, fine)
    cands = m.mp_gains(n_start, delta, grid)
    best_K, best_w, best_rho = None, np.inf, np.inf
    for K in cands:
        J, rho = m.evaluate(K, n_start, delta, grid)
        w = float(J.max()) if rho.max() < 1.0 - margin else np.inf
        best_rho = min(best_rho, float(rho.max()))
        if w < best_w:
            best_K, best_w = K, w
    if best_K is None:
        raise RobustSolveError(f"no fixed Moore-Penrose gain of the k_e grid keeps rho <= "
                               f"{1 - margin:g} on [{ke_range[0]:g}, {ke_range[1]:g}] at "
                               f"n={n_start:g}: no feasible start", best_rho)
    Jfix_f, rfix_f = m.evaluate(best_K, n_start, delta, fine)
    t = ca.MX.sym("t")
    Kv = ca.MX.sym("K", nx)
    zs, lbx, ubx = [t, Kv], [-np.inf] * (nx + 1), [np.inf] * (nx + 1)
    x0 = [float(np.log(best_w * 1.01 + TINY))] + list(best_K)
    nv, dv, di, log_d0 = period_variables(zs, lbx, ubx, x0, n_start, n_bounds, delta,
                                           delta, delta_bounds)
    z = ca.vertcat(*zs)
    pts, zk, rounds = grid.copy(), np.array(x0, dtype=float), []
    for rnd in range(EXCHANGE_ROUNDS + 1):  # semi-infinite exchange on the fine grid
        J, s, _ = m.point.map(pts.size)(Kv, nv, dv, ca.DM(pts).T)
        g = ca.vertcat((ca.log(J + TINY) - t).T, s.T)  # log epigraph: J spans decades
        lbg = [-np.inf] * (2 * pts.size)
        ubg = [0.0] * pts.size + [bound] * pts.size
        zk, status = solve_delta(z, t, g, zk, lbx, ubx, lbg, ubg, ipopt,
                                  f"minimax tracking of {m.model_id} from n={n_start:g}",
                                  di, log_d0)
        K_o = zk[1:1 + nx]
        n_o, d_o, _ = decode_period(zk, 1 + nx, n_start, n_bounds, delta, delta_bounds)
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
    n_opt, d_opt, _ = decode_period(zopt, 1 + nx, n_start, n_bounds, delta, delta_bounds)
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

    The baseline is the thesis's Moore-Penrose gain (3.58) at the (first) ``n``, recomputed
    at every ``k_e``, and the best of those gains used fixed.

    Parameters
    ----------
    model : str or hybrid_opt.models.loop.Loop
        ``rigid-1dof-pd`` or ``flexible-1dof-pd``.
    delta : float
        Period in s (the start value if ``delta_bounds`` is given).
    n : float or sequence
        Admittance fraction(s) > 0; several values are a sweep of starts (one NLP each,
        run by ``executor``), the best verified design is returned.
    ke_range : (float, float)
        The stiffness interval ``(k_lo, k_hi)`` (N/m), its grid uniform in
        ``log(1 + k_e)``.
    preset : str, optional
        Parameter preset.
    n_bounds, delta_bounds : (float, float), optional
        Make ``n`` / ``delta`` decision variables within these bounds.
    points : int
        Design-grid size; the verification grid is 10x finer.
    margin : float
        ``rho <= 1 - margin`` on the design grid.
    desired : {None, "rigid", "passive"}
        Target of the tracking objective (default: the model's).
    periods : int
        Periods of the tracking objective.
    ipopt : dict, optional
        IPOPT options.
    executor, scheduler, workers
        :func:`hybrid_opt.runtime.executor.run_map` (default: process pool).
    **params
        Model parameter overrides.

    Raises
    ------
    RobustSolveError
        IPOPT failed or no stable fixed start gain exists.
    DesignError, hybrid_opt.continuous.period_map.StabilityInputError
        Invalid input.
    """
    ns = check_common(delta, n, margin, points, periods)
    if np.any(ns <= 0):
        raise DesignError("minimax tracking needs n > 0 (the Moore-Penrose start gain)")
    try:
        lo, hi = (float(v) for v in ke_range)
    except (TypeError, ValueError):
        raise DesignError(f"ke_range must be a pair (lo, hi), got {ke_range!r}") from None
    ke_grids((lo, hi), points)  # validates 0 <= lo < hi
    n_bounds = check_bounds(n_bounds, "n_bounds", 1e-6, 1.0)
    delta_bounds = check_bounds(delta_bounds, "delta_bounds", 1e-9, np.inf)
    RobustModel(model, preset, params, desired, periods)
    settings = RobustSettings(
        model=model if isinstance(model, str | Loop) else model.id, preset=preset,
        params=dict(params), desired=desired, periods=int(periods), delta=float(delta),
        n_bounds=n_bounds, delta_bounds=delta_bounds, points=int(points),
        margin=float(margin), ipopt=ipopt, ke_range=(lo, hi))
    tasks = [(settings, float(v)) for v in ns]
    results, failed = run_starts(minimax_task, tasks, executor, scheduler, workers, ns)
    best = min(results, key=lambda r: (not r.verified, r.worst_fine))
    starts = [{"n_start": r.settings["n_start"], "n": r.n, "worst_fine": r.worst_fine,
               "verified": r.verified, "status": r.solver["return_status"]} for r in results]
    starts += failed
    return RobustMinimax(**{**best.__dict__, "starts": starts})


