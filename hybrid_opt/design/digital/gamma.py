"""Optimal ``gamma(n)`` of the combined gain (5.111) designed on the digital loop's ``Phi``.

The continuous design (:mod:`hybrid_opt.design.gamma`) minimises ``J(gamma; n)`` over the
closed one-period map ``A_dis + B_dis K_h(gamma)``, affine in ``gamma``. On the digital loop
(:mod:`hybrid_opt.digital.lifted`: sampled at ``T_s``, delayed by ``d`` samples, the gain applied at
the reset sample to the delayed measured ``X_i``) the one-period map is affine in the gain,
``Phi(K) = Phi_0 + g K L`` (:mod:`hybrid_opt.design.digital.moore_penrose`), so with the digital
passive and rigid gains ``K_1``, ``K_2`` (Moore-Penrose on ``Phi``, (5.96), (5.109))::

    Phi(gamma) = Phi(K_2) + gamma (Phi(K_1) - Phi(K_2))

is affine in ``gamma`` too, and the *same* NLP (:class:`hybrid_opt.design.gamma.GammaProblem`,
:func:`~hybrid_opt.design.gamma.optimise_gamma`, :func:`~hybrid_opt.design.gamma.fit_gamma`)
runs with ``A_dis -> Phi`` restricted to the active loop states
(:func:`hybrid_opt.digital.lifted.active_states`) and the tracking term read through ``C``:

* ``C`` takes ``(e, edot)`` off the plant rows of the loop state (``C = [I 0] T E_z``,
  ``T = dX_i/dz``);
* the gain penalty ``|K|^2 / |K_1|^2`` is taken on the gains expressed on ``X_i(t_k)``
  (:func:`penalty_coordinates`), the continuous design's coordinates;
* the initial loop states are the continuous design's ``X0`` (:data:`~hybrid_opt.design.gamma.
  DEFAULT_X0`) put on the plant, ``z_0 = T^-1 x_0``, with the delay buffer holding the
  measurement of ``z_0`` (``[z_0; F_ext(z_0)]``: the loop has been reading that state); the
  held command, force and reference are overwritten before they are read (not active).

With ``d = 0`` the active loop state is the plant state and ``Phi(gamma) -> T^-1
A(gamma) T`` as ``T_s -> 0``: the digital ``J`` and ``gamma`` tend to the continuous ones.

The optimum over the family must not be worse than the continuous design applied to
``Phi``, which is not on that line: the continuous design's own line, ``Phi(K_c2 + gamma
(K_c1 - K_c2))`` with its passive and rigid gains in the switch form (3.94) applied at the
reset sample, is affine in ``gamma`` as well and holds the continuous design's point
``gamma_c``. :func:`digital_optimal_gamma` optimises ``J`` on both lines (the same NLP,
the same gain penalty, normalised by the digital passive gain), scores the continuous
point itself, and keeps the best ``J`` among the candidates with ``rho(Phi) <= 1 -
margin`` (``family`` says which line it is on). So the optimised objective is the same
``J`` on ``Phi`` for every candidate, and the result's ``J`` is never above the
continuous design's where that one meets the bound.

:func:`digital_optimal_gamma` returns, in the same run, the continuous optimum (its
``gamma`` and its continuous gains ``K_switch``, (3.94), applied at the reset sample of the
same digital loop) with ``rho(Phi)`` and the tracking term on ``Phi`` of both designs.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import casadi as ca
import numpy as np

from hybrid_opt.design.context import DesignError, context, point_matrices
from hybrid_opt.design.digital.moore_penrose import closed_phi, lifted_gain_structure, phi_gain
from hybrid_opt.design.gamma import (
    DEFAULT_KE,
    DEFAULT_N,
    DEFAULT_X0,
    SCAN_POINTS,
    GammaProblem,
    GammaSolveError,
    fit_gamma,
    gamma_inputs,
    optimal_gamma,
    optimise_gamma,
    with_function,
)
from hybrid_opt.design.moore_penrose import moore_penrose_gain
from hybrid_opt.design.nlp import tracking_error
from hybrid_opt.digital.lifted import schedule
from hybrid_opt.runtime.jsonable import finite_or_none

__all__ = ["DigitalGamma", "digital_gamma_problem", "digital_optimal_gamma", "loop_initial",
           "penalty_coordinates",            "to_json"]


def loop_initial(st: dict, x0) -> tuple[np.ndarray, np.ndarray]:
    """``(X0, C)`` on the active loop states of ``st`` (:func:`lifted_gain_structure`):
    the impedance states ``x0`` (columns) put on the plant, the buffer holding their
    measurement, and the rows ``C`` reading ``(e, edot)`` (module doc).

    Parameters
    ----------
    st : dict
        The lifted structure at one ``k_e``.
    x0 : array_like
        Initial impedance states ``X_i``, one column each.
    """
    T, Ai, act = st["T"], st["A_imp"], st["active"]
    nz, N, d = T.shape[1], st["phi0"].shape[0], st["schedule"].delay
    z0 = np.linalg.solve(T, np.asarray(x0, dtype=float))
    X = np.zeros((N, z0.shape[1]))
    X[:nz] = z0
    if d:
        m = nz + 1  # one measurement [z; F_ext]: the newest buffer rows of A_imp read it
        M = Ai[N - m:, :nz]
        for j in range(d):
            X[N - (j + 1) * m:N - j * m] = M @ z0
    C = np.zeros((2, N))
    C[:, :nz] = T[:2]
    return X[act], C[:, act]


def penalty_coordinates(st: dict) -> np.ndarray:
    """``E = L_z T^-1``: a digital gain ``K`` (on the delayed measured ``X_i`` at the reset
    sample) as the gain ``K E`` on ``X_i(t_k)``, the coordinates of the continuous design's
    gain penalty (``L_z``: the plant columns of ``L``; with ``d = 0`` and ``T_s -> 0``,
    ``E -> expm(A_i (1 - n) delta)`` and ``K E -> K_h`` of (3.94))."""
    nz = st["T"].shape[1]
    return np.linalg.solve(st["T"].T, st["L"][:, :nz].T).T


def _rho(A: np.ndarray) -> float:
    return float(np.abs(np.linalg.eigvals(A)).max())


def digital_gamma_problem(model, *, delta: float, n: float, k_e, sample_time: float,
                          delay: float = 0.0, preset: str | None = None, periods: int = 20,
                          weight: float = 1e-4, x0=DEFAULT_X0, gains=None,
                          **params) -> tuple[GammaProblem, list]:
    """:class:`GammaProblem` on ``Phi`` at one whole-sample ``n`` for all ``k_e`` (module
    doc) and the lifted structures per ``k_e``.

    Parameters
    ----------
    model, delta, n, k_e, preset, periods, weight, x0, **params
        As for :func:`hybrid_opt.design.gamma.optimal_gamma` at one ``n`` (rounded to
        whole samples).
    sample_time, delay : float
        The digital loop (s; the delay a whole number of samples).
    gains : sequence of (array_like, array_like), optional
        Per ``k_e`` the passive and rigid gains ``(K_1, K_2)`` spanning the family
        ``K_2 + gamma (K_1 - K_2)``, on the delayed measured ``X_i`` at the reset sample;
        default the Moore-Penrose gains on ``Phi``. The gain penalty is normalised by the
        digital passive gain either way, so that ``J`` of two families compares.

    Returns
    -------
    tuple
        ``(problem, structures)``: the :class:`GammaProblem` and the lifted structures
        (:func:`hybrid_opt.design.digital.moore_penrose.lifted_gain_structure`) per ``k_e``.
    """
    ctx = context(model, preset, dict(params))
    x0 = np.asarray(x0, dtype=float).T
    A0s, dAs, K2s, dKs, k1s, Ad1s, loop, sts = [], [], [], [], [], [], [], []
    for i, ke in enumerate(k_e):
        st = lifted_gain_structure(model, delta=delta, n=n, k_e=ke, sample_time=sample_time,
                                   delay=delay, preset=preset, **params)
        nu = st["schedule"].n
        mp = point_matrices(ctx, "passive", delta=delta, n=nu, k_e=st["k_e"])
        mr = point_matrices(ctx, "rigid", delta=delta, n=nu, k_e=st["k_e"])
        K1d = phi_gain(st, mp["W"], mp["A_d"])[0].reshape(-1)
        K1, K2 = ((K1d, phi_gain(st, mr["W"], mr["A_d"])[0].reshape(-1)) if gains is None
                  else (np.ravel(gains[i][0]).astype(float), np.ravel(gains[i][1]).astype(float)))
        A2 = closed_phi(st, K2)
        A0s.append(A2)
        dAs.append(closed_phi(st, K1) - A2)  # exact: Phi is affine in K
        E = penalty_coordinates(st)
        K2s.append(K2 @ E)
        dKs.append((K1 - K2) @ E)
        k1s.append(float((K1d @ E) @ (K1d @ E)) or 1.0)
        Ad1s.append(mr["A_d"][:2, :2])  # A_d1 (5.103)
        loop.append(loop_initial(st, x0))
        sts.append(st)
    proto = GammaProblem(float(sts[0]["schedule"].n), tuple(float(v) for v in k_e),
                         tuple(A0s), tuple(dAs), tuple(K2s), tuple(dKs), tuple(k1s),
                         tuple(Ad1s), x0, int(periods), float(weight), False, None,
                         tuple(loop))
    return with_function(proto), sts


def _tracking(prob: GammaProblem, maps: list) -> float:
    """Mean tracking term of ``J`` (no gain penalty) of the maps (one per ``k_e``)."""
    tot = 0.0
    for A, Ad1, (X0, C) in zip(maps, prob.A_d1, prob.loop, strict=True):
        tot += float(tracking_error(ca.DM(A), Ad1, X0, prob.periods, C)) / X0.shape[1]
    return tot / len(maps)


@dataclass(frozen=True)
class DigitalGamma:
    """Result of :func:`digital_optimal_gamma` (per-``n`` arrays, ``rho``: max over ``k_e``).

    ``gamma_digital`` is the optimum on ``Phi`` (``feasible``/``reason`` as in
    :class:`hybrid_opt.design.gamma.OptimalGamma`), ``gamma_continuous`` the continuous
    optimum at the same whole-sample ``n``. ``rho_*``/``tracking_*`` are ``rho(Phi)`` and the
    tracking term on ``Phi`` of the digital design and of the continuous design applied to
    the digital loop (``objective_continuous_design`` its ``J`` on ``Phi``, the same
    objective); ``rho_continuous_closed`` the continuous design on ``A_dis``. ``family``
    per ``n``: ``"digital"`` if the optimum lies on the line of the Moore-Penrose gains on
    ``Phi``, ``"continuous"`` if on the line of the continuous gains applied at the reset
    sample (which holds the continuous design's point; module doc).
    """

    model: str
    delta: float
    sample_time: float
    delay: float
    k_e: tuple
    n_requested: np.ndarray
    n: np.ndarray
    gamma_digital: np.ndarray
    objective_digital: np.ndarray
    rho_digital: np.ndarray
    tracking_digital: np.ndarray
    feasible: np.ndarray
    reason: tuple
    fit_coefficients_digital: np.ndarray
    gamma_continuous: np.ndarray
    rho_continuous_design: np.ndarray
    tracking_continuous_design: np.ndarray
    objective_continuous_design: np.ndarray
    family: tuple
    rho_continuous_closed: np.ndarray
    fit_coefficients_continuous: np.ndarray
    settings: dict
    params: dict


def digital_optimal_gamma(model="flexible-1dof-pd", *, delta: float = 0.025, n=DEFAULT_N,
                          k_e=DEFAULT_KE, sample_time: float, delay: float = 0.0,
                          preset: str | None = None, periods: int = 20, weight: float = 1e-4,
                          margin: float = 0.01, degree: int = 3, ipopt: dict | None = None,
                          continuous=None, **params) -> DigitalGamma:
    """Optimal ``gamma`` of (5.111) per ``n`` on the digital loop's ``Phi`` (module doc).

    Parameters
    ----------
    model, delta, n, k_e, preset, periods, weight, margin, degree, ipopt, **params
        As for :func:`hybrid_opt.design.gamma.optimal_gamma` (``n``: each value is rounded
        to whole samples, :func:`hybrid_opt.digital.lifted.schedule`; both designs use that ``n``).
    sample_time, delay : float
        The digital loop (s; the delay a whole number of samples).
    continuous : hybrid_opt.design.gamma.OptimalGamma, optional
        The continuous design on the whole-sample ``n`` and the same ``k_e`` if already
        computed (default: computed here with the same settings).

    Returns
    -------
    DigitalGamma
        The digital design and the continuous one applied to the same loop.

    Raises
    ------
    GammaSolveError
        The continuous design fails (an ``n`` where no ``gamma`` meets the bound on ``Phi``
        is a row with ``feasible`` false and its ``reason``; with none feasible there is no
        fit).
    DesignError, hybrid_opt.digital.lifted.LiftedInputError
        Invalid inputs (an ``n`` with no admittance sample, a model other than
        ``flexible-1dof-pd``).
    """
    ctx, ns, kes = gamma_inputs(model, preset, dict(params), delta, n, k_e)
    nu = np.array([schedule(delta, v, sample_time, delay).n for v in ns])
    bound = 1.0 - margin
    cont = continuous or optimal_gamma(model, delta=delta, n=nu, k_e=kes, preset=preset,
                                       periods=periods, weight=weight, margin=margin,
                                       degree=degree, ipopt=ipopt, executor="serial",
                                       **params)
    if not (np.allclose(cont.n, nu) and tuple(cont.k_e) == kes):
        raise DesignError(f"continuous: a gamma design on n = {nu.tolist()} and k_e = "
                          f"{list(kes)} is needed")
    rows, probs, gam, reasons, family = [], [], [], [], []
    for i, v in enumerate(nu):
        prob, sts = digital_gamma_problem(model, delta=delta, n=v, k_e=kes,
                                          sample_time=sample_time, delay=delay, preset=preset,
                                          periods=periods, weight=weight, **params)
        gc = float(cont.gamma[i])

        def k_switch(g, ke, v=v):
            return moore_penrose_gain(model, delta=delta, n=float(v), k_e=ke,
                                      desired="combined", gamma=g, preset=preset,
                                      **params).K_switch
        # the continuous design's family (its passive and rigid gains in the switch form,
        # applied at the reset sample): it holds the continuous design's point gc
        probc, _ = digital_gamma_problem(model, delta=delta, n=v, k_e=kes,
                                         sample_time=sample_time, delay=delay, preset=preset,
                                         periods=periods, weight=weight,
                                         gains=[(k_switch(1.0, ke), k_switch(0.0, ke))
                                                for ke in kes], **params)
        cands, why = [], None
        try:
            cands.append(("digital", prob, optimise_gamma(prob, bound, ipopt)))
        except GammaSolveError as exc:
            why = str(exc)
        with contextlib.suppress(GammaSolveError):
            cands.append(("continuous", probc, optimise_gamma(probc, bound, ipopt)))
        cands.append(("continuous", probc, gc))
        scored = [(pr.metrics(g), fam, pr, g) for fam, pr, g in cands]
        good = [c for c in scored if c[0]["spectral_radius"] <= bound + 1e-9]
        if good:  # the best J of either family: never worse than the continuous point
            m, fam, best, g = min(good, key=lambda c: c[0]["objective"])
            why = None
        else:  # no gamma meets the bound: the digital scan's best surrogate, and why
            grid = np.linspace(0.0, 1.0, SCAN_POINTS)
            g = float(grid[int(np.argmin(prob(grid)[1].max(axis=1)))])
            fam, best, m = "digital", prob, prob.metrics(g)
            why = why or (f"n={v:g}: no gamma of either family keeps rho(Phi) <= {bound:g} "
                          "for all k_e")
        Ac, _ = probc.closed(gc)
        Ad, _ = best.closed(g)
        rows.append({"objective": m["objective"], "rho": m["spectral_radius"],
                     "tracking": _tracking(best, Ad), "rho_c": max(_rho(a) for a in Ac),
                     "tracking_c": _tracking(probc, Ac),
                     "objective_c": probc.metrics(gc)["objective"]})
        probs.append(best)
        gam.append(g)
        reasons.append(why)
        family.append(fam)
    ok = [r is None for r in reasons]  # no feasible n: no fit, every row flagged
    coef = fit_gamma([p for p, k in zip(probs, ok, strict=True) if k],
                     np.array(gam)[ok], degree, bound, ipopt) if any(ok) else np.zeros(0)

    def col(key):
        return np.array([r[key] for r in rows])

    sch = schedule(delta, float(nu[0]), sample_time, delay)
    return DigitalGamma(
        model=ctx.model_id, delta=float(delta), sample_time=sch.sample_time,
        delay=sch.delay * sch.sample_time, k_e=kes, n_requested=ns, n=nu,
        gamma_digital=np.array(gam), objective_digital=col("objective"),
        rho_digital=col("rho"), tracking_digital=col("tracking"),
        feasible=(col("rho") <= bound + 1e-9) & np.array(ok), reason=tuple(reasons),
        fit_coefficients_digital=coef, gamma_continuous=np.asarray(cont.gamma, dtype=float),
        rho_continuous_design=col("rho_c"), tracking_continuous_design=col("tracking_c"),
        objective_continuous_design=col("objective_c"), family=tuple(family),
        rho_continuous_closed=np.asarray(cont.spectral_radius, dtype=float),
        fit_coefficients_continuous=np.asarray(cont.fit_coefficients, dtype=float),
        settings={**cont.settings, "initial_loop_state": "X0 on the plant, the buffer "
                  "holding its measurement"},
        params=dict(cont.params))


def to_json(r: DigitalGamma) -> dict:
    """JSON document of a :class:`DigitalGamma`: one row per ``n`` with both designs (null
    where a value is not finite: the tracking of a diverging design)."""
    def fl(a):
        return [float(v) for v in np.asarray(a, dtype=float)]

    rows = [{"n_requested": float(r.n_requested[i]), "n": float(r.n[i]),
             "digital": {"gamma": float(r.gamma_digital[i]),
                         "spectral_radius": float(r.rho_digital[i]),
                         "tracking": float(r.tracking_digital[i]),
                         "objective": float(r.objective_digital[i]),
                         "family": r.family[i],
                         "feasible": bool(r.feasible[i]),
                         **({"reason": r.reason[i]} if r.reason[i] else {})},
             "continuous_applied": {"gamma": float(r.gamma_continuous[i]),
                                    "spectral_radius": float(r.rho_continuous_design[i]),
                                    "tracking": float(r.tracking_continuous_design[i]),
                                    "objective": float(r.objective_continuous_design[i]),
                                    "spectral_radius_continuous_loop":
                                        float(r.rho_continuous_closed[i])}}
            for i in range(r.n.size)]
    return {"model": r.model, "method": "gamma", "analysis": "sampled", "desired": "combined",
            "delta": r.delta, "sample_time": r.sample_time, "delay": r.delay,
            "k_e": list(r.k_e), "params": r.params, "settings": r.settings,
            "fit_law": "gamma(n) = (1 - n) * (1 + sum_k c_k n^k), k = 1..d",
            "fit_coefficients": {"digital": fl(r.fit_coefficients_digital),
                                 "continuous": fl(r.fit_coefficients_continuous)},
            "points": finite_or_none(rows)}  # a diverging design's inf tracking: null
