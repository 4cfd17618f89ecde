"""The widest stable ``k_e`` range ``[0, k_max]`` over a fixed reset gain ``K`` (and ``n``,
``delta``): :func:`robust_range` (method: :mod:`hybrid_opt.design.robust`)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from hybrid_opt.analysis.stability import stability_map
from hybrid_opt.design.context import DesignError
from hybrid_opt.design.lyapunov import FINE, ke_grids
from hybrid_opt.design.robust.model import (
    EXCHANGE_ROUNDS,
    POINTS,
    REFINE,
    SQUARINGS,
    VERIFY_POINTS,
    RobustModel,
    RobustSolveError,
    bisect_levels,
    decode_period,
    first_crossing,
    period_variables,
    solve_delta,
)
from hybrid_opt.design.robust.results import RobustRange
from hybrid_opt.design.robust.settings import RobustSettings, check_bounds, check_common
from hybrid_opt.design.robust.starts import run_starts
from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.models.loop import Loop

__all__ = ["robust_range", "range_task", "baseline", "bisect_range", "refine", "assess"]


def baseline(m: RobustModel, s: RobustSettings, n_start: float) -> dict:
    """The thesis design compared with: the scheduled Moore-Penrose gain at ``baseline_n``
    (its nominal tracking ``J_ref`` and stable range ``k_base``), that gain fixed at
    ``k_nominal[0]`` (``K_fix``, ``k_fix``) and the start gain ``K_start`` at ``n_start``;
    for a model without a reset input the open map at ``baseline_n``.  ``rho_base(k)`` is
    the baseline's spectral radius.

    Parameters
    ----------
    m : RobustModel
        The symbolic closed map of the model.
    s : RobustSettings
        The design's settings (``delta``, ``ke_cap``, ``baseline_n``, ``k_nominal``).
    n_start : float
        The start ``n`` of this NLP (for ``K_start``).
    """
    delta, ke_cap, baseline_n = s.delta, s.ke_cap, s.baseline_n
    kn = np.asarray(s.k_nominal, dtype=float)
    if m.gain:
        J_b, _ = m.evaluate_scheduled(baseline_n, delta, kn)

        def rho_base(k):
            return m.evaluate_scheduled(baseline_n, delta, k)[1]
        k_base = first_crossing(rho_base, 0.0, ke_cap)
        K_fix = m.mp_gains(baseline_n, delta, kn[:1])[0]
        k_fix = first_crossing(lambda k: m.evaluate(K_fix, baseline_n, delta, k)[1],
                               0.0, ke_cap)
        K_start = m.mp_gains(n_start, delta, kn[:1])[0] if n_start > 0 else K_fix
        return {"J_ref": float(J_b.mean()), "rho_base": rho_base, "k_base": k_base,
                "K_fix": K_fix, "k_fix": k_fix, "K_start": K_start}

    def rho_open(k):
        return m.evaluate(None, baseline_n, delta, k)[1]
    return {"J_ref": None, "rho_base": rho_open, "k_base": first_crossing(rho_open, 0.0, ke_cap),
            "K_fix": None, "k_fix": None, "K_start": None}


class _RangeProblem:
    """The range NLP from one start: decision vector ``z = [n, log delta, K]`` (the free
    parts), levels ``L`` (stability on the design grid ``G[:L]``), :meth:`level` solves one."""

    def __init__(self, m: RobustModel, s: RobustSettings, n_start: float, d_start: float,
                 base: dict) -> None:
        self.m, self.s, self.n_start = m, s, n_start
        nx = m.nx
        G = np.expm1(np.linspace(0.0, np.log1p(s.ke_cap), s.points))
        G[0], G[-1] = 0.0, s.ke_cap
        self.G = G
        zs, lbx, ubx, z0 = [], [], [], []
        self.nv, self.dv, self.di, self.log_d0 = period_variables(
            zs, lbx, ubx, z0, n_start, s.n_bounds, s.delta, d_start, s.delta_bounds)
        if m.gain:
            self.Kv = ca.MX.sym("K", nx)
            zs.append(self.Kv)
            lbx += [-np.inf] * nx
            ubx += [np.inf] * nx
            z0 += list(base["K_start"])
        else:
            self.Kv = ca.DM.zeros(nx)
        self.zs, self.lbx, self.ubx, self.z0 = zs, lbx, ubx, z0
        self.bound = np.log(1.0 - s.margin)
        self.J_cap = None
        if m.gain:
            kn = np.asarray(s.k_nominal, dtype=float)
            Jn, _, _ = m.point.map(kn.size)(self.Kv, self.nv, self.dv, ca.DM(kn).T)
            self.J_nom = ca.sum2(Jn) / kn.size
            self.J_cap = base["J_ref"] + s.track_tol
            f = self.J_nom / self.J_cap
        else:
            f = 0
        if s.n_bounds is not None:
            f = f + 1e-3 * (self.nv - z0[0]) ** 2  # break ties towards the start value
        self.f = f
        self.log: list[dict] = []

    def decode(self, z):
        s = self.s
        n_o, d_o, i = decode_period(z, 0, self.n_start, s.n_bounds, s.delta, s.delta_bounds)
        return n_o, d_o, (np.asarray(z[i:i + self.m.nx], dtype=float) if self.m.gain else None)

    def rho_at(self, z, kes):
        if not self.zs:
            return self.m.evaluate(None, self.n_start, self.s.delta, kes)[1]
        n_o, d_o, K_o = self.decode(z)
        return self.m.evaluate(K_o, n_o, d_o, kes)[1]

    def level(self, L: int, start, top: float | None = None):
        """Level ``L`` (stability on ``G[:L]`` and ``top`` if given, exchange points from
        the 10x finer grid of ``[0, top]``, ``top = G[L-1]`` by default): ``(z, status)``,
        or ``(None, None)`` if no verified design was found."""
        m, s, G, margin = self.m, self.s, self.G, self.s.margin
        kt = float(G[L - 1]) if top is None else float(top)
        fine = ke_grids((0.0, kt), max(L, VERIFY_POINTS))[1] if kt > 0 else G[:1]
        extra: list[float] = []
        z = np.asarray(start, dtype=float)
        st = {"solver": "none", "return_status": "no decision variables", "success": True,
              "iterations": 0}
        for rnd in range(EXCHANGE_ROUNDS + 1):
            pts = np.unique(np.r_[G[:L], [kt], extra])
            if self.zs:
                _, sL, _ = m.point.map(pts.size)(self.Kv, self.nv, self.dv, ca.DM(pts).T)
                g, lbg, ubg = [sL.T], [-np.inf] * pts.size, [self.bound] * pts.size
                if m.gain:
                    g.append(self.J_nom)
                    lbg.append(-np.inf)
                    ubg.append(self.J_cap)
                try:
                    z, st = solve_delta(ca.vertcat(*self.zs), self.f, ca.vertcat(*g), z,
                                        self.lbx, self.ubx, lbg, ubg, s.ipopt, f"level {L}",
                                        self.di, self.log_d0)
                except RobustSolveError as exc:
                    self.log.append({"k_max": kt, "round": rnd,
                                     "status": str(exc).rsplit(": ", 1)[-1],
                                     "feasible": False})
                    return None, None
            if self.rho_at(z, pts).max() > 1.0 - margin + 1e-9:
                self.log.append({"k_max": kt, "round": rnd,
                                 "status": st["return_status"], "feasible": False})
                return None, None
            rf = self.rho_at(z, fine)
            bad = rf > 1.0 - 0.5 * margin
            self.log.append({"k_max": kt, "round": rnd, "status": st["return_status"],
                             "feasible": not bad.any(), "exchange_points": len(extra),
                             **({"delta": st["delta"]} if "delta" in st else {})})
            if not bad.any():
                return z, st
            if not self.zs:
                return None, None
            # add the local maxima of rho above the bound (semi-infinite exchange)
            idx = [i for i in np.flatnonzero(bad)
                   if rf[i] >= rf[max(i - 1, 0)] and rf[i] >= rf[min(i + 1, rf.size - 1)]]
            extra += [float(fine[i]) for i in idx]
        return None, None


def bisect_range(prob: _RangeProblem) -> tuple[int, int, np.ndarray, dict]:
    """:func:`~hybrid_opt.design.robust.model.bisect_levels` on the range problem, from
    the start ``z0``: ``(lo, hi, z, status)`` with ``lo`` the highest feasible level, ``hi``
    the lowest infeasible one (``points + 1`` if all are feasible).

    Raises
    ------
    RobustSolveError
        Not even level 1 (``k_e = 0``) is feasible; ``best_rho`` is the start design's
        ``rho`` at ``k_e = 0``.
    """
    lo, hi, best, best_st = bisect_levels(prob.level, prob.s.points,
                                          np.array(prob.z0, dtype=float))
    if best is None:  # best rho reached: the start design's at k_e = 0
        raise RobustSolveError(f"{prob.m.model_id}: no design from n={prob.n_start:g} keeps "
                               f"rho <= {1 - prob.s.margin:g} even at k_e = 0 (every solve "
                               "failed or was infeasible)",
                               float(prob.rho_at(np.array(prob.z0), prob.G[:1]).max()))
    return lo, hi, best, best_st


def refine(prob: _RangeProblem, lo: int, hi: int, best, best_st: dict):
    """Refine the upper end between the last feasible level ``lo`` and the first infeasible
    ``hi`` (``REFINE`` bisection steps in ``log(1 + k)``): ``(z, status, k_nlp)``.

    Parameters
    ----------
    prob : _RangeProblem
        The range NLP of one start.
    lo, hi : int
        The last feasible and the first infeasible level (:func:`bisect_range`).
    best : array_like
        The design at level ``lo``.
    best_st : dict
        Its solver status.
    """
    k_nlp = float(prob.G[lo - 1])
    if prob.zs and hi <= prob.s.points:
        a, b = np.log1p(k_nlp), np.log1p(float(prob.G[hi - 1]))
        for _ in range(REFINE):
            top = float(np.expm1(0.5 * (a + b)))
            z, st = prob.level(lo, best, top)
            if z is not None:
                a, best, best_st, k_nlp = np.log1p(top), z, st, top
            else:
                b = np.log1p(top)
    return best, best_st, k_nlp


def assess(prob: _RangeProblem, z, k_level: float | None) -> dict | None:
    """The design ``z``'s whole first stable interval, verified on a 10x finer grid: the
    end ``k_c`` (first ``rho >= 1``, at least ``k_level``), ``rho`` on the design and fine
    grids, and the verified end ``k_ver`` (cut back to the last stable fine point,
    ``shrunk``).  ``k_level=None``: ``z`` is not an NLP optimum, its level is where the
    exact ``rho`` meets the margin on ``G[:j]`` (``None`` if not even at ``k_e = 0``).

    Parameters
    ----------
    prob : _RangeProblem
        The range NLP of one start.
    z : array_like
        The design (decision vector) to assess.
    k_level : float or None
        The level (N/m) the NLP reached with ``z``, or None: the level is then the last
        design-grid point where the exact rho meets the margin.
    """
    m, G, points, margin = prob.m, prob.G, prob.s.points, prob.s.margin
    n_o, d_o, K_o = prob.decode(z)
    if m.gain:
        def rho_of(k):
            return m.evaluate(K_o, n_o, d_o, k)[1]
    else:
        def rho_of(k):
            return stability_map(m.model_id, delta=d_o, n=[n_o], k_e=k, preset=m.preset,
                                 **m.params)[0]
    if k_level is None:
        ok = rho_of(G) <= 1.0 - margin + 1e-9
        k_level = float(G[np.argmin(ok) - 1]) if not ok.all() else float(G[-1])
        if not ok[0]:
            return None
    k_c = max(k_level, first_crossing(rho_of, 0.0, prob.s.ke_cap, points=10 * points))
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


def range_task(s: RobustSettings, n_start: float,
               delta_start: float | None = None) -> RobustRange:
    """One range NLP from ``n_start`` and ``delta_start`` (default ``delta``, the thesis
    design's period) (a worker task of :func:`robust_range`): :func:`baseline`, the levels
    (:func:`bisect_range`, :func:`refine`) and the verification (:func:`assess`).

    Parameters
    ----------
    s : RobustSettings
        The design's validated settings.
    n_start : float
        Start value of ``n``.
    delta_start : float, optional
        Start value of ``delta`` (s) when it is free.
    """
    delta, n_bounds, delta_bounds, ke_cap = s.delta, s.n_bounds, s.delta_bounds, s.ke_cap
    d_start = float(delta if delta_start is None else delta_start)
    m = RobustModel(s.model, s.preset, s.params, s.desired, s.periods)
    kn = np.asarray(s.k_nominal, dtype=float)
    base = baseline(m, s, n_start)
    prob = _RangeProblem(m, s, n_start, d_start, base)
    lo, hi, best, best_st = bisect_range(prob)
    best, best_st, k_nlp = refine(prob, lo, hi, best, best_st)
    best_a = assess(prob, best, k_nlp)
    di, log_d0 = prob.di, prob.log_d0
    if di is not None and not np.isclose(best[di], log_d0, rtol=0.0, atol=1e-12):
        # the NLP is local (the stable range is not monotone nor unimodal in delta): the
        # same n, K with delta at its start value is kept if it is verified wider
        zp = np.array(best, dtype=float)
        zp[di] = log_d0
        pin = assess(prob, zp, None)
        if pin is not None and pin["k_ver"] > best_a["k_ver"] and not pin["shrunk"]:
            best_st = {**best_st, "delta": "start value kept: the NLP optimum's verified "
                                           f"range was narrower ({best_a['k_ver']:.6g})"}
            best_a = pin
    status = {**best_st, "levels": prob.log}
    best, k_nlp = best_a["z"], best_a["k_level"]
    n_opt, d_opt, K_opt = prob.decode(best)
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
    k_base, K_fix, k_fix = base["k_base"], base["K_fix"], base["k_fix"]
    return RobustRange(
        model=m.model_id, objective="range", delta=d_opt, n=n_opt,
        K_h=None if K_opt is None else [float(v) for v in K_opt], k_max_nlp=k_nlp,
        k_max=k_ver, shrunk=bool(shrunk), verified=bool(np.all(rho_f[fine <= k_ver] < 1.0)),
        at_cap=bool(at_cap), k_e=grid.tolist(), rho=[float(v) for v in rho],
        k_e_fine=fine.tolist(), rho_fine=[float(v) for v in rho_f],
        tracking_nominal=Jn_opt, tracking_bound=prob.J_cap,
        baseline={"n": float(s.baseline_n), "delta": float(delta), "k_max": float(k_base),
                  "gain": "moore-penrose scheduled" if m.gain else "none",
                  "tracking_nominal": base["J_ref"],
                  "K_h_fixed": None if K_fix is None else [float(v) for v in K_fix],
                  "k_max_fixed": k_fix, "k_max_scheduled_at_optimal_n": k_sched_opt,
                  "rho_fine": [float(v) for v in base["rho_base"](fine)]},
        widening=k_ver / k_base if k_base > 0 else float("inf"),
        widening_fixed=(k_ver / k_fix) if (k_fix is not None and k_fix > 0) else None,
        solver=status,
        settings={"points": int(s.points), "fine_factor": FINE, "margin": float(s.margin),
                  "n_start": float(n_start), "ke_cap": float(ke_cap),
                  "track_tol": float(s.track_tol),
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
    model : str or hybrid_opt.models.loop.Loop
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
        :func:`hybrid_opt.runtime.executor.run_map` (default: process pool; one task runs here).
    **params
        Model parameter overrides.

    Raises
    ------
    RobustSolveError
        IPOPT failed.
    DesignError, hybrid_opt.continuous.period_map.StabilityInputError
        Invalid input.
    """
    ns = check_common(delta, n, margin, points, periods)
    n_bounds = check_bounds(n_bounds, "n_bounds", 0.0, 1.0)
    delta_bounds = check_bounds(delta_bounds, "delta_bounds", 1e-9, np.inf)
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
    RobustModel(model, preset, params, desired, periods)  # validate before spawning workers
    # delta free: the range is neither monotone nor unimodal in delta and IPOPT is local,
    # so delta starts at delta and at both bounds (a tie keeps the start value ``delta``)
    ds = [None] if delta_bounds is None else list(dict.fromkeys(
        [float(np.clip(delta, *delta_bounds)), *map(float, delta_bounds)]))
    settings = RobustSettings(
        model=model if isinstance(model, str | Loop) else model.id, preset=preset,
        params=dict(params), desired=desired, periods=int(periods), delta=float(delta),
        n_bounds=n_bounds, delta_bounds=delta_bounds, points=int(points),
        margin=float(margin), ipopt=ipopt, ke_cap=float(ke_cap), track_tol=float(track_tol),
        k_nominal=tuple(kn.tolist()), baseline_n=bn)
    tasks = [(settings, float(v), d) for v in ns for d in ds]
    results, failed = run_starts(range_task, tasks, executor, scheduler, workers,
                                 [v for v in ns for _ in ds])
    best = max(results, key=lambda r: r.k_max)
    starts = [{"n_start": r.settings["n_start"], "delta_start": r.settings["delta_start"],
               "n": r.n, "delta": r.delta, "k_max": r.k_max,
               "status": r.solver["return_status"]} for r in results]
    starts += failed
    return RobustRange(**{**best.__dict__, "starts": starts})


