"""Optimal weight ``gamma(n)`` of the combined switching gain (5.111).

The thesis combines the passive gain ``K_h1`` (5.96) and the rigid gain ``K_h2`` (5.109) as
``K_h = gamma K_h1 + (1 - gamma) K_h2`` with ``gamma(0) = 1``, ``gamma(1) = 0`` and picks
``gamma = (1 - n)^2`` by trial and error (6.21).  Here ``gamma`` is chosen by an NLP.

Objective ``J(gamma; n)`` (``flexible-1dof-pd``)
------------------------------------------------
For fixed ``(n, delta, k_e)`` the gains ``K_h1``, ``K_h2`` are numbers, so the closed
one-period map ``A(gamma) = A_dis + B_dis (gamma K_h1 + (1 - gamma) K_h2)`` is affine in
``gamma`` and ``J`` below is a polynomial (smooth CasADi expression) of ``gamma``::

    J(gamma; n) = mean over k_e in KE, x0 in X0 of
                     sum_{k=1..K} |C A(gamma)^k x0 - A_d1^k C x0|^2
                     / sum_{k=1..K} |A_d1^k C x0|^2
                + w * mean over k_e of |K_h(gamma)|^2 / |K_h1|^2

* ``C = [I 0]`` (5.105) takes the link states ``(e, edot)``; ``A_d1 = expm(A_des1 delta)``
  (5.100), (5.103) is the rigid desired one-period map: the tracking term is the relative
  squared deviation of the sampled link response from the rigid desired response over
  ``K`` periods (default 20, i.e. 0.5 s at ``delta = 0.025``);
* ``X0`` (default): ``[1, 0, 1, 0]`` (unit ``e`` with the motor at the same offset, the
  joint spring relaxed) and ``[0, 1, 0, 1]`` (unit ``edot``, likewise); each term is
  normalised by the energy of its desired response so that all ``k_e`` and ``x0`` count
  alike;
* ``KE`` default ``{0, 100, 1000}`` N/m;
* the gain penalty is relative to the passive gain, ``w = 1e-4`` by default: it only breaks
  near-ties in favour of smaller gains (at ``n = 0.1`` ``|K_h2| / |K_h1| ~ 13``, so
  ``gamma = 0`` costs ``~0.02``).

Stability constraint
--------------------
``rho(A(gamma)) <= 1 - margin`` (default ``margin = 0.01``) for every ``k_e`` of ``KE``.
``rho`` is not smooth in ``gamma``; inside the NLP it is replaced by the smooth upper bound
``r_P(gamma) = |A(gamma)^P|_F^(1/P) >= rho(A(gamma))`` with ``P = 256`` (8 squarings with
renormalisation, evaluated as a logarithm so that unstable maps do not overflow).  The
bound is sufficient (``r_P <= 1 - margin`` implies ``rho <= 1 - margin``) and tends to
``rho`` as ``P -> inf``; its excess is ``c^(1/P)`` for a transient growth ``c`` (about 3 %
for ``c = 1e3``).  After every solve the true ``rho`` is computed by ``eigvals`` and the
point is flagged (``feasible = False``) if it exceeds ``1 - margin``.

Per-``n`` solve and smooth fit
------------------------------
For each ``n`` in ``(0, 1]`` IPOPT minimises ``J`` over ``gamma in [0, 1]`` subject to the
surrogate, started from the best surrogate-feasible point of a 51-point scan (``J`` is a
polynomial of degree ``2K`` and may have several local minima).  At ``n = 0`` ``K_h2`` is
unbounded (after (5.110)) and ``gamma = 1`` is fixed by the boundary condition.  A failed
solve (``stats()['success']`` false) raises :class:`GammaSolveError`.

The smooth law is ``gamma(n) = (1 - n) (1 + sum_{k=1..d} c_k n^k)`` (so ``gamma(0) = 1``,
``gamma(1) = 0`` exactly; ``(1 - n)^2`` is ``c = (-1, 0, ...)``), fitted by one NLP that
minimises the mean of ``J(gamma(n_j); n_j)`` over the interior grid points ``0 < n_j < 1``
subject to ``0 <= gamma(n_j) <= 1`` and the surrogate at every ``(n_j, k_e)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from hybrid_opt.design.context import DesignError, context, point_matrices
from hybrid_opt.design.moore_penrose import gain_at_point
from hybrid_opt.design.nlp import (
    GAMMA_IPOPT,
    ipopt_options,
    log_root_norm,
    solve_checked,
    tracking_error,
)
from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.runtime.executor import run_map

__all__ = ["GammaSolveError", "OptimalGamma", "GammaProblem", "gamma_problem",
           "optimal_gamma", "optimise_gamma", "gamma_inputs", "fit_gamma", "fit_law",
           "with_function", "tracking_error", "DEFAULT_N", "DEFAULT_KE", "DEFAULT_X0",
           "SCAN_POINTS"]

DEFAULT_N = tuple(round(0.1 * i, 10) for i in range(1, 10))
DEFAULT_KE = (0.0, 100.0, 1000.0)
#: initial conditions (e, edot, e_theta, edot_theta): unit e and unit edot, spring relaxed
DEFAULT_X0 = ((1.0, 0.0, 1.0, 0.0), (0.0, 1.0, 0.0, 1.0))
#: number of squarings of the surrogate ``|A^P|_F^(1/P)``, ``P = 2^SQUARINGS``
SQUARINGS = 8
SCAN_POINTS = 51


class GammaSolveError(DesignError):
    """IPOPT did not converge, or no ``gamma`` in ``[0, 1]`` meets the stability bound."""


def _rho(A: np.ndarray) -> float:
    return float(np.abs(np.linalg.eigvals(A)).max())


@dataclass(frozen=True)
class GammaProblem:
    """``J(gamma; n)`` and the surrogate at one ``n`` for all ``k_e`` (see module doc).

    ``A0[i] + gamma * dA[i]`` is the closed map at ``k_e[i]``; ``K2[i] + gamma * dK[i]`` the
    gain.  ``fixed`` is True at ``n = 0`` (only ``gamma = 1`` is defined).  ``loop``: for a
    larger one-period map (the digital loop's ``Phi``, :mod:`hybrid_opt.design.digital.gamma`)
    one ``(x0, C)`` per ``k_e``: the initial loop states (columns) and the rows ``C`` that
    read ``(e, edot)`` off the loop state; empty: ``x0`` and ``C = [I 0]``.
    """

    n: float
    k_e: tuple
    A0: tuple
    dA: tuple
    K2: tuple
    dK: tuple
    K1norm2: tuple
    A_d1: tuple
    x0: np.ndarray
    periods: int
    weight: float
    fixed: bool
    _fun: ca.Function = field(repr=False, compare=False)
    loop: tuple = ()

    def expr(self, g):
        """``(J, [log r_P per k_e])`` as CasADi expressions of the scalar ``g``."""
        track, surr, pen = 0, [], 0
        for i, (A0, dA, K2, dK, k1, Ad1) in enumerate(zip(
                self.A0, self.dA, self.K2, self.dK, self.K1norm2, self.A_d1, strict=True)):
            A = ca.DM(A0) + g * ca.DM(dA)
            x0, C = self.loop[i] if self.loop else (self.x0, None)
            track += tracking_error(A, Ad1, x0, self.periods, C)
            pen += ca.sumsqr(ca.DM(K2) + g * ca.DM(dK)) / k1
            surr.append(log_root_norm(A, SQUARINGS))
        nk = len(self.k_e)
        J = track / (nk * self.x0.shape[1]) + self.weight * pen / nk
        return J, surr

    def __call__(self, gamma):
        """``(J, r_P)`` as float arrays (``r_P``: ``len(gamma) x len(k_e)``) at ``gamma``."""
        g = np.atleast_1d(np.asarray(gamma, dtype=float)).reshape(1, -1)
        J, s = self._fun.map(g.shape[1])(g)
        return np.array(J, dtype=float).reshape(-1), np.exp(np.array(s, dtype=float).T)

    def closed(self, gamma: float) -> tuple[list, list]:
        """Closed maps and gains at ``gamma`` (one per ``k_e``)."""
        A = [a + gamma * d for a, d in zip(self.A0, self.dA, strict=True)]
        K = [k + gamma * d for k, d in zip(self.K2, self.dK, strict=True)]
        return A, K

    def metrics(self, gamma: float) -> dict:
        """``J``, ``rho`` and ``|K_h|`` (max over ``k_e``) at ``gamma``."""
        A, K = self.closed(gamma)
        J, s = self(gamma)
        return {"objective": float(J[0]), "surrogate": float(s.max()),
                "spectral_radius": max(_rho(a) for a in A),
                "gain_norm": max(float(np.linalg.norm(k)) for k in K)}


def gamma_problem(ctx, *, delta: float, n: float, k_e, periods: int = 20,
                  weight: float = 1e-4, x0=DEFAULT_X0) -> GammaProblem:
    """Build :class:`GammaProblem` at one ``n`` (``ctx`` from
    :func:`hybrid_opt.design.context.context`).

    Parameters
    ----------
    ctx : hybrid_opt.models.loop.Loop
        The resolved ``flexible-1dof-pd`` loop.
    delta, n : float
        Period (s) and admittance fraction (``n = 0``: only ``gamma = 1`` is defined).
    k_e : sequence of float
        Environment stiffnesses (N/m) the objective sums over.
    periods : int
        ``K``, periods of the tracking term.
    weight : float
        ``w`` of the relative gain penalty.
    x0 : array_like
        Initial impedance states, one row each (:data:`DEFAULT_X0`).
    """
    x0 = np.asarray(x0, dtype=float).T
    A0s, dAs, K2s, dKs, k1s, Ad1s = [], [], [], [], [], []
    fixed = float(n) == 0.0
    for ke in k_e:
        mp = point_matrices(ctx, "passive", delta=delta, n=n, k_e=ke)
        mr = point_matrices(ctx, "rigid", delta=delta, n=n, k_e=ke)
        K1 = gain_at_point(mp, "passive", ctx, float(n), ke, delta)[0].reshape(-1)
        K2 = K1 if fixed else gain_at_point(mr, "rigid", ctx, float(n), ke, delta)[0].reshape(-1)
        B = mp["B_dis"].reshape(-1)
        A0s.append(mp["A_dis"] + np.outer(B, K2))
        dAs.append(np.outer(B, K1 - K2))
        K2s.append(K2)
        dKs.append(K1 - K2)
        k1s.append(float(K1 @ K1) or 1.0)
        Ad1s.append(mr["A_d"][:2, :2])  # A_d1 (5.103)
    if x0.shape[0] != A0s[0].shape[0]:
        raise DesignError(f"initial conditions must have {A0s[0].shape[0]} entries")
    proto = GammaProblem(float(n), tuple(float(v) for v in k_e), tuple(A0s), tuple(dAs),
                         tuple(K2s), tuple(dKs), tuple(k1s), tuple(Ad1s), x0, int(periods),
                         float(weight), fixed, None)
    return with_function(proto)


def with_function(proto: GammaProblem) -> GammaProblem:
    """``proto`` with its compiled ``(J, log r_P)`` function (``_fun`` of a prototype built
    with ``None``)."""
    g = ca.SX.sym("gamma")
    J, s = proto.expr(g)
    fun = ca.Function("gamma_objective", [g], [J, ca.vertcat(*s)])
    return GammaProblem(**{**proto.__dict__, "_fun": fun})


def _solve(x, f, gcon, x0, lbx, ubx, lbg, ubg, options, what: str) -> np.ndarray:
    return solve_checked(x, f, gcon, x0, lbx, ubx, lbg, ubg,
                         ipopt_options(GAMMA_IPOPT, options), what, error=GammaSolveError,
                         name="gamma_nlp")[0]


def optimise_gamma(prob: GammaProblem, bound: float, options) -> float:
    """The optimal ``gamma`` at one ``n``: IPOPT on ``J`` s.t. the surrogate bound, started
    from the best feasible scan point (module doc); :class:`GammaSolveError` if none.

    Parameters
    ----------
    prob : GammaProblem
        ``J`` and the surrogate at one ``n`` (:func:`gamma_problem`).
    bound : float
        ``1 - margin``: the surrogate ``|A^P|_F^(1/P)`` must stay below it at every ``k_e``.
    options : dict or None
        IPOPT options.
    """
    grid = np.linspace(0.0, 1.0, SCAN_POINTS)
    J, s = prob(grid)
    ok = s.max(axis=1) <= bound
    if not ok.any():
        raise GammaSolveError(f"n={prob.n:g}: no gamma in [0, 1] meets the smooth bound "
                              f"|A^P|_F^(1/P) <= {bound:g} for all k_e (best "
                              f"{s.max(axis=1).min():.6g})")
    start = float(grid[ok][np.argmin(J[ok])])
    g = ca.SX.sym("gamma")
    f, surr = prob.expr(g)
    lg = np.log(bound)
    out = _solve(g, f, ca.vertcat(*surr), start, 0.0, 1.0, -np.inf, lg, options, f"n={prob.n:g}")
    return float(np.clip(out[0], 0.0, 1.0))


def _gamma_task(model_id: str, preset: str | None, params: dict, delta: float, n: float,
                k_e: tuple, periods: int, weight: float, bound: float,
                ipopt) -> tuple[float, str | None]:
    """Worker task of :func:`optimal_gamma`: ``(gamma, None)``, the optimal ``gamma`` at one
    ``n`` (IPOPT), or ``(gamma, reason)`` for an infeasible point: the ``gamma`` of the scan
    with the smallest surrogate (the best ``rho`` reached) and why no optimum exists."""
    ctx = context(model_id, preset, dict(params))
    prob = gamma_problem(ctx, delta=delta, n=n, k_e=k_e, periods=periods, weight=weight)
    if prob.fixed:
        return 1.0, None
    try:
        return optimise_gamma(prob, bound, ipopt), None
    except GammaSolveError as exc:
        grid = np.linspace(0.0, 1.0, SCAN_POINTS)
        _, sur = prob(grid)
        return float(grid[int(np.argmin(sur.max(axis=1)))]), str(exc)


@dataclass(frozen=True)
class OptimalGamma:
    """Result of :func:`optimal_gamma` (per-``n`` arrays; ``rho`` and ``|K_h|`` are the
    maxima over ``k_e``).

    ``gamma``/``objective``/``spectral_radius``/``gain_norm``: the per-``n`` optimum;
    ``*_thesis``: at ``gamma = (1 - n)^2`` (6.21); ``*_fit``: at the smooth law
    ``gamma_fit(n) = (1 - n)(1 + sum_k fit_coefficients[k-1] n^k)``.  ``feasible``: true
    ``rho <= 1 - margin`` at the optimum for all ``k_e``; ``fixed``: ``n = 0`` (gamma = 1).
    ``reason``: per ``n``, None or why no ``gamma`` meets the bound (then ``gamma`` is the
    scan point of the smallest surrogate, ``spectral_radius`` the best ``rho`` reached, the
    point is left out of the fit and ``feasible`` is false).
    """

    model: str
    delta: float
    k_e: tuple
    n: np.ndarray
    gamma: np.ndarray
    objective: np.ndarray
    spectral_radius: np.ndarray
    gain_norm: np.ndarray
    surrogate: np.ndarray
    feasible: np.ndarray
    fixed: np.ndarray
    gamma_thesis: np.ndarray
    objective_thesis_gamma: np.ndarray
    spectral_radius_thesis: np.ndarray
    gain_norm_thesis: np.ndarray
    fit_coefficients: np.ndarray
    gamma_fit: np.ndarray
    objective_fit: np.ndarray
    spectral_radius_fit: np.ndarray
    feasible_fit: np.ndarray
    settings: dict
    params: dict
    reason: tuple = ()

    def gamma_law(self, n):
        """The fitted smooth ``gamma(n)`` (not clipped)."""
        return fit_law(self.fit_coefficients, n)


def fit_law(c, n):
    """``(1 - n)(1 + sum_k c_k n^k)``.

    Parameters
    ----------
    c : sequence of float
        The coefficients ``c_1 .. c_d``.
    n : float or array_like
        Admittance fractions.
    """
    n = np.asarray(n, dtype=float)
    return (1.0 - n) * (1.0 + sum(ck * n ** (k + 1) for k, ck in enumerate(c)))


def fit_gamma(probs, gammas, degree, bound, options) -> np.ndarray:
    """Coefficients of the smooth law through the interior ``n`` (module doc).

    Parameters
    ----------
    probs : sequence of GammaProblem
        One per ``n`` (those at ``n = 0`` and ``n = 1`` are left out: the law is exact there).
    gammas : sequence of float
        The per-``n`` optima (the law's objective is summed ``J``, not a fit to these; they
        pair with ``probs``).
    degree : int
        Number ``d`` of coefficients.
    bound : float
        ``1 - margin``, imposed on the law at every ``n``.
    options : dict or None
        IPOPT options.
    """
    inner = [(p, g) for p, g in zip(probs, gammas, strict=True) if 0.0 < p.n < 1.0]
    d = min(int(degree), len(inner))
    if d == 0:
        return np.zeros(0)
    c = ca.SX.sym("c", d)
    f, gcon, lbg, ubg = 0, [], [], []
    lg = np.log(bound)
    for p, _ in inner:
        gj = (1 - p.n) * (1 + sum(c[k] * p.n ** (k + 1) for k in range(d)))
        J, s = p.expr(gj)
        f += J / len(inner)
        gcon += [gj, *s]
        lbg += [0.0] + [-np.inf] * len(s)
        ubg += [1.0] + [lg] * len(s)
    ns = np.array([p.n for p, _ in inner])
    gs = np.array([g for _, g in inner])
    V = np.stack([(1 - ns) * ns ** (k + 1) for k in range(d)], axis=1)
    starts = [np.linalg.lstsq(V, gs - (1 - ns), rcond=None)[0],
              np.r_[-1.0, np.zeros(d - 1)]]  # least squares through the optima; (6.21)
    F = ca.Function("fit", [c], [f, ca.vertcat(*gcon)])
    best, best_f = starts[0], np.inf
    for s0 in starts:
        fv, gv = (np.array(v, dtype=float).reshape(-1) for v in F(s0))
        if np.all(gv <= np.array(ubg) + 1e-12) and np.all(gv >= np.array(lbg) - 1e-12) \
                and fv[0] < best_f:
            best, best_f = s0, fv[0]
    return _solve(c, f, ca.vertcat(*gcon), best, -np.inf, np.inf, lbg, ubg, options,
                  "the smooth gamma(n) fit")


def gamma_inputs(model, preset: str | None, params: dict, delta: float, n,
                 k_e) -> tuple:
    """``(ctx, n array, k_e tuple)`` of the gamma designs, checked (``flexible-1dof-pd``,
    non-empty grids, valid values).

    Parameters
    ----------
    model : str or model object
        Must be ``flexible-1dof-pd``.
    preset : str or None
        Parameter preset.
    params : dict
        Parameter overrides.
    delta : float
        Period (s).
    n, k_e : float or array_like
        Admittance fractions and stiffnesses (N/m), not empty.
    """
    ctx = context(model, preset, params)
    if ctx.model_id != "flexible-1dof-pd":
        raise DesignError("optimal gamma (5.111) is defined for flexible-1dof-pd only")
    ns = np.atleast_1d(np.asarray(n, dtype=float)).reshape(-1)
    kes = tuple(float(v) for v in np.atleast_1d(np.asarray(k_e, dtype=float)).reshape(-1))
    if ns.size == 0 or not kes:
        raise DesignError("n and k_e must not be empty")
    validate_inputs(delta=delta, n=ns, k_e=np.array(kes))
    return ctx, ns, kes


def optimal_gamma(model="flexible-1dof-pd", *, delta: float = 0.025, n=DEFAULT_N,
                  k_e=DEFAULT_KE, preset: str | None = None, periods: int = 20,
                  weight: float = 1e-4, margin: float = 0.01, degree: int = 3,
                  ipopt: dict | None = None, executor: str = "pool", scheduler=None,
                  workers: int | None = None, **params) -> OptimalGamma:
    """Optimal ``gamma`` of (5.111) per ``n`` and a smooth ``gamma(n)`` fit (module doc).

    Parameters
    ----------
    model : str
        ``"flexible-1dof-pd"`` (the only model with ``desired="combined"``).
    delta : float
        Period in s.
    n : float or sequence
        Admittance fractions in ``[0, 1]``; default ``0.1, ..., 0.9``.
    k_e : sequence
        Environment stiffnesses (N/m) summed in ``J``; default ``(0, 100, 1000)``.
    preset : str, optional
        Parameter preset.
    periods : int
        ``K``, periods of the tracking term (default 20).
    weight : float
        ``w`` of the relative gain penalty (default 1e-4).
    margin : float
        Required ``rho <= 1 - margin`` (default 0.01).
    degree : int
        Number ``d`` of coefficients of the smooth law (default 3).
    ipopt : dict, optional
        IPOPT options (e.g. ``{"max_iter": 0}``).
    executor, scheduler, workers
        Where the per-``n`` NLPs run (:func:`hybrid_opt.runtime.executor.run_map`; default a
        process pool - IPOPT is not safe in threads; one ``n`` runs in this process).
        The result does not depend on them.
    **params
        Model parameter overrides.

    Raises
    ------
    GammaSolveError
        At no ``n`` of the sweep a feasible ``gamma`` exists or IPOPT succeeded (an
        infeasible point among feasible ones is a row with ``feasible`` false and its
        ``reason``).
    DesignError, hybrid_opt.continuous.period_map.StabilityInputError
        Invalid inputs.
    """
    ctx, ns, kes = gamma_inputs(model, preset, params, delta, n, k_e)
    if not (isinstance(periods, int | np.integer) and periods >= 1):
        raise DesignError(f"periods must be an integer >= 1, got {periods!r}")
    if not (0.0 <= margin < 1.0) or not (weight >= 0.0) or int(degree) < 0:
        raise DesignError("need 0 <= margin < 1, weight >= 0 and degree >= 0")
    bound = 1.0 - margin
    probs = [gamma_problem(ctx, delta=delta, n=v, k_e=kes, periods=periods, weight=weight)
             for v in ns]
    tasks = [(ctx.model_id, preset, dict(params), float(delta), float(v), kes, int(periods),
              float(weight), bound, ipopt) for v in ns]
    if len(tasks) == 1 and scheduler is None:
        executor = "serial"
    out = run_map(_gamma_task, tasks, executor=executor, scheduler=scheduler,
                  workers=workers, desc="gamma per n")
    gam = np.array([g for g, _ in out], dtype=float)
    reasons = tuple(r for _, r in out)
    if all(r is not None for r in reasons):
        raise GammaSolveError(reasons[0] if len(reasons) == 1 else
                              f"no n of the sweep has a feasible gamma ({reasons[0]})")
    ok = [r is None for r in reasons]  # the fit runs through the feasible points only
    coef = fit_gamma([p for p, k in zip(probs, ok, strict=True) if k], gam[ok], degree, bound,
                ipopt)
    thesis = (1.0 - ns) ** 2
    gfit = np.clip(fit_law(coef, ns), 0.0, 1.0)
    mo = [p.metrics(g) for p, g in zip(probs, gam, strict=True)]
    mt = [p.metrics(g) for p, g in zip(probs, thesis, strict=True)]
    mf = [p.metrics(g) for p, g in zip(probs, gfit, strict=True)]

    def col(ms, key):
        return np.array([m[key] for m in ms])

    return OptimalGamma(
        model=ctx.model_id, delta=float(delta), k_e=kes, n=ns, gamma=gam,
        objective=col(mo, "objective"), spectral_radius=col(mo, "spectral_radius"),
        gain_norm=col(mo, "gain_norm"), surrogate=col(mo, "surrogate"),
        feasible=(col(mo, "spectral_radius") <= bound + 1e-9) & np.array(ok),
        fixed=np.array([p.fixed for p in probs]), gamma_thesis=thesis,
        objective_thesis_gamma=col(mt, "objective"),
        spectral_radius_thesis=col(mt, "spectral_radius"),
        gain_norm_thesis=col(mt, "gain_norm"), fit_coefficients=coef, gamma_fit=gfit,
        objective_fit=col(mf, "objective"), spectral_radius_fit=col(mf, "spectral_radius"),
        feasible_fit=col(mf, "spectral_radius") <= bound + 1e-9,
        settings={"periods": int(periods), "weight": float(weight), "margin": float(margin),
                  "degree": int(degree), "surrogate_power": 2 ** SQUARINGS,
                  "x0": [list(x) for x in DEFAULT_X0]},
        params=dict(ctx.values), reason=reasons)


def to_json(r: OptimalGamma) -> dict:
    """JSON document of an :class:`OptimalGamma` (lists of floats)."""
    def fl(a):
        return [float(v) for v in np.asarray(a, dtype=float)]

    return {"model": r.model, "method": "gamma", "desired": "combined", "delta": r.delta,
            "k_e": list(r.k_e), "params": r.params, "settings": r.settings,
            "n": fl(r.n), "gamma": fl(r.gamma), "objective": fl(r.objective),
            "spectral_radius": fl(r.spectral_radius), "gain_norm": fl(r.gain_norm),
            "surrogate": fl(r.surrogate), "feasible": [bool(v) for v in r.feasible],
            "fixed": [bool(v) for v in r.fixed], "gamma_thesis": fl(r.gamma_thesis),
            "objective_thesis_gamma": fl(r.objective_thesis_gamma),
            "spectral_radius_thesis": fl(r.spectral_radius_thesis),
            "gain_norm_thesis": fl(r.gain_norm_thesis),
            "fit_law": "gamma(n) = (1 - n) * (1 + sum_k c_k n^k), k = 1..d",
            "fit_coefficients": fl(r.fit_coefficients), "gamma_fit": fl(r.gamma_fit),
            "objective_fit": fl(r.objective_fit),
            "spectral_radius_fit": fl(r.spectral_radius_fit),
            "feasible_fit": [bool(v) for v in r.feasible_fit],
            **({"reason": list(r.reason)} if any(v is not None for v in r.reason) else {})}
