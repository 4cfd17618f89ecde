"""The widest stable ``k_e`` range ``[0, k_max]`` of one fixed reset gain, designed on the
digital loop's ``Phi``.

The continuous robust design (:func:`hybrid_opt.design.robust.robust_range`) finds one gain
``K`` (on ``X_i(t_k)``) that keeps ``rho(A_dis + B_dis K) <= 1 - margin`` on the largest
interval ``[0, k_max]``. A digital controller applies its gain at the reset sample to the
delayed measured ``X_i`` (:mod:`hybrid_opt.digital.lifted`), and its one-period map is affine in the
gain, ``Phi(K; k_e) = Phi_0 + g K L`` (:mod:`hybrid_opt.design.digital.moore_penrose`). The digital
design swaps that map in, with the same pieces as the continuous one:

* the design grid ``G`` of ``points`` values uniform in ``log(1 + k_e)`` on ``[0, ke_cap]``
  and levels ``L``: stability on ``G[:L]`` by the smooth bound ``|Phi^P|_F^(1/P) <= 1 -
  margin`` (:func:`hybrid_opt.design.nlp.log_root_norm`, ``P = 2^10``), ``Phi``
  restricted to the active loop states;
* the objective: the one-period tracking error of ``Phi(K)`` at the nominal stiffness
  (:func:`hybrid_opt.design.digital.moore_penrose.phi_tracking`, squared; its unconstrained
  minimiser
  is the digital Moore-Penrose gain), by IPOPT (:func:`hybrid_opt.design.nlp.solve_checked`);
* bisection on the level (feasibility is monotone: nested constraint sets), each level's
  IPOPT point accepted only if the exact ``rho(Phi)`` meets the margin on ``G[:L]``;
* the verified range: the first ``rho(Phi) = 1`` crossing on a 10x finer scan, bisected
  (:func:`hybrid_opt.design.robust.model.first_crossing`).

In the same run the continuous robust design is applied to the digital loop: its gain in the
switch form (3.94), ``K_switch = K expm(-A_i (1 - n) delta)`` with ``A_i`` at the nominal
stiffness (:func:`hybrid_opt.design.moore_penrose.switch_gain`), at the reset sample; its
verified range on ``Phi`` is the comparison, beside the range of the same switch-form gain
on the continuous loop (like with like: the continuous design's own range is that of its
gain on ``X_i(t_k)``, another feedback away from ``k_nominal``). The NLP starts from that
gain and, should its verified range come out narrower, the continuous gain is kept
(``kept_continuous``), so the digital range is never the narrower one.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg

from hybrid_opt.design.context import DesignError, context, point_matrices, resolve_desired
from hybrid_opt.design.digital.moore_penrose import closed_phi, lifted_gain_structure, phi_tracking
from hybrid_opt.design.moore_penrose import switch_gain
from hybrid_opt.design.nlp import ROBUST_IPOPT, ipopt_options, log_root_norm, solve_checked
from hybrid_opt.design.robust import robust_range
from hybrid_opt.design.robust.model import (
    SQUARINGS,
    RobustSolveError,
    bisect_levels,
    first_crossing,
)
from hybrid_opt.digital.lifted import sampled_loop, sampled_rho_grid, schedule

__all__ = ["DigitalRobust", "digital_robust_range", "DIGITAL_POINTS"]

#: default design-grid size on Phi (every level point costs one lifted structure)
DIGITAL_POINTS = 13


@dataclass(frozen=True)
class DigitalRobust:
    """Result of :func:`digital_robust_range`.

    ``K_h`` is the digital gain (on the delayed measured ``X_i`` at the reset sample),
    ``K_continuous`` the continuous robust gain in its switch form; ``k_max_*`` their
    verified ranges on ``Phi``; on the continuous loop, ``k_max_continuous_switch_loop`` is
    the range of ``K_continuous`` (the switch form, as the controller applies it: the
    like-for-like comparison with ``k_max_continuous_design``) and
    ``k_max_continuous_loop`` the range of the gain as designed, on ``X_i(t_k)`` (the
    continuous design's own result; the two forms agree only at ``k_nominal``). ``rho_*``
    is the largest ``rho(Phi)`` on the fine grid of ``[0, k_max_digital]`` (the continuous
    gain above 1 there: it fails inside the digital range); ``tracking_*`` the one-period
    tracking error at ``k_nominal``.
    """

    model: str
    desired: str
    delta: float
    n: float
    n_requested: float
    sample_time: float
    delay: float
    k_nominal: float
    ke_cap: float
    K_h: list
    K_continuous: list
    k_max_digital: float
    k_max_continuous_design: float
    k_max_continuous_switch_loop: float
    k_max_continuous_loop: float
    k_max_nlp: float
    rho_digital: float
    rho_continuous_design: float
    tracking_digital: float
    tracking_continuous_design: float
    kept_continuous: bool
    solver: dict
    settings: dict


def _structures(model, preset, params, delta, n, sample_time, delay, kes) -> list:
    return [lifted_gain_structure(model, delta=delta, n=n, k_e=float(k),
                                  sample_time=sample_time, delay=delay, preset=preset,
                                  **params) for k in kes]


def _rho_grid(model, preset, params, K, delta, n, sample_time, d: int, kes) -> np.ndarray:
    lp = sampled_loop(model, preset, k_h=np.ravel(K), **params)
    return sampled_rho_grid(lp, delta, [n], np.asarray(kes, dtype=float), sample_time, d)[0][0]


def digital_robust_range(model="rigid-1dof-pd", *, delta: float = 0.05, n: float = 0.5,
                         sample_time: float, delay: float = 0.0, preset: str | None = None,
                         ke_cap: float = 1e6, points: int = DIGITAL_POINTS,
                         margin: float = 0.01, desired: str | None = None,
                         k_nominal: float = 0.0, ipopt: dict | None = None,
                         continuous=None, **params) -> DigitalRobust:
    """Widest stable ``[0, k_max]`` over one gain on ``Phi`` (module doc).

    Parameters
    ----------
    model : str
        ``"rigid-1dof-pd"`` or ``"flexible-1dof-pd"``.
    delta, n : float
        Period (s) and admittance fraction (rounded to whole samples; both designs use it).
    sample_time, delay : float
        The digital loop (s; the delay a whole number of samples).
    preset, **params
        Parameters.
    ke_cap : float
        Largest ``k_max`` sought (N/m).
    points : int
        Design-grid size (the verification scan is 10x finer).
    margin : float
        ``rho <= 1 - margin`` on the design grid.
    desired : {None, "rigid", "passive"}
        Target of the tracking objective (default the model's).
    k_nominal : float
        Stiffness of the tracking objective and of ``A_i`` in the continuous gain's switch
        form.
    ipopt : dict, optional
        IPOPT options.
    continuous : hybrid_opt.design.robust.RobustRange, optional
        The continuous design at the same whole-sample ``n`` if already computed (default:
        computed here with the same ``points``, ``ke_cap``, ``margin``, ``desired``).

    Raises
    ------
    RobustSolveError
        Even at ``k_e = 0`` no gain found keeps ``rho(Phi) <= 1 - margin`` (nor does the
        continuous one), or the continuous design fails.
    DesignError, hybrid_opt.digital.lifted.LiftedInputError
        Invalid inputs.
    """
    if not (np.isfinite(ke_cap) and ke_cap > 1.0):
        raise DesignError(f"ke_cap must be a finite number > 1, got {ke_cap!r}")
    if int(points) < 2:
        raise DesignError(f"points must be an integer >= 2, got {points!r}")
    desired = resolve_desired(model, desired)
    sch = schedule(delta, n, sample_time, delay)
    nu, d = sch.n, sch.delay
    cont = continuous or robust_range(model, delta=delta, n=[nu], preset=preset,
                                      ke_cap=ke_cap, points=int(points), margin=margin,
                                      desired=desired, k_nominal=(k_nominal,),
                                      executor="serial", **params)
    if not (np.isclose(cont.n, nu) and np.isclose(cont.delta, delta) and cont.K_h):
        raise DesignError(f"continuous: a robust design with a gain at n={nu:g}, "
                          f"delta={delta:g} is needed (got n={cont.n:g}, delta={cont.delta:g})")
    Kc = switch_gain(model, np.asarray(cont.K_h, dtype=float).reshape(1, -1), delta=delta,
                     n=nu, k_e=k_nominal, preset=preset, **params).reshape(-1)
    G = np.expm1(np.linspace(0.0, np.log1p(ke_cap), int(points)))
    G[0], G[-1] = 0.0, ke_cap
    sts = _structures(model, preset, params, delta, nu, sample_time, delay, G)
    st0 = sts[0] if k_nominal == 0.0 else _structures(model, preset, params, delta, nu,
                                                       sample_time, delay, [k_nominal])[0]
    ctx = context(model, preset, dict(params))
    m = point_matrices(ctx, desired, delta=delta, n=nu, k_e=st0["k_e"])
    W, A_d = m["W"], m["A_d"]
    nx = Kc.size
    K = ca.SX.sym("K", nx)
    act, nz = st0["active"], st0["T"].shape[1]
    TEz = (st0["T"] @ np.eye(st0["phi0"].shape[0])[:nz])
    target = W @ A_d @ TEz
    E = W @ TEz @ (st0["phi0"] + ca.DM(st0["g"]) @ (K.T @ ca.DM(st0["L"]))) - target
    f = ca.sumsqr(E[:, act.tolist()]) / float(np.linalg.norm(target[:, act]) ** 2)
    surr = []
    for st in sts:
        a = st["active"].tolist()
        phi = ca.DM(st["phi0"]) + ca.DM(st["g"]) @ (K.T @ ca.DM(st["L"]))
        surr.append(log_root_norm(phi[a, a], SQUARINGS))
    bound = 1.0 - margin
    opts = ipopt_options(ROBUST_IPOPT, ipopt, ("print_time", "expand"))
    log = []

    def exact(z, L) -> bool:
        return max(float(np.abs(np.linalg.eigvals(closed_phi(st, z))).max())
                   for st in sts[:L]) <= bound + 1e-9

    def level(L, z0):
        try:
            z, status = solve_checked(K, f, ca.vertcat(*surr[:L]), z0, -np.inf, np.inf,
                                      -np.inf, np.log(bound), opts, f"level {L}",
                                      error=RobustSolveError, name="digital_robust_nlp")
        except RobustSolveError as exc:
            log.append({"k_max": float(G[L - 1]), "feasible": False,
                        "status": str(exc).rsplit(": ", 1)[-1]})
            return None, None
        ok = exact(z, L)
        log.append({"k_max": float(G[L - 1]), "feasible": ok,
                    "status": status["return_status"]})
        return (z, status) if ok else (None, None)

    lo, _, best, best_st = bisect_levels(level, int(points), Kc)

    def k_max_of(Kv) -> float:
        return first_crossing(lambda k: _rho_grid(model, preset, params, Kv, delta, nu,
                                                  sample_time, d, k), 0.0, ke_cap,
                              points=10 * int(points))

    k_c = k_max_of(Kc)

    def rho_switch_continuous(kes) -> np.ndarray:
        """rho of the continuous loop with ``Kc`` applied at the switch: on ``X_i(t_k)``
        it is ``Kc expm(A_i(k_e) (1 - n) delta)`` at each ``k_e`` (the impedance phase
        is autonomous, ``k_e`` in ``A_i``)."""
        out = []
        for k in np.atleast_1d(kes):
            try:
                mk = point_matrices(ctx, desired, delta=delta, n=nu, k_e=float(k))
            except DesignError:  # the map overflows: unstable
                out.append(np.inf)
                continue
            A_i = np.asarray(ctx.mf.matrices(ctx.p(float(k)))["A_i"], dtype=float)
            K_eq = Kc @ scipy.linalg.expm(A_i * (1.0 - nu) * delta)
            out.append(float(np.abs(np.linalg.eigvals(
                mk["A_dis"] + np.outer(mk["B_dis"].reshape(-1), K_eq))).max()))
        return np.array(out)

    k_cs = first_crossing(rho_switch_continuous, 0.0, ke_cap, points=10 * int(points))
    k_d = k_max_of(best) if best is not None else -1.0
    kept = best is None or k_d < k_c
    if kept:
        if not float(_rho_grid(model, preset, params, Kc, delta, nu, sample_time, d,
                               [0.0])[0]) < 1.0:
            raise RobustSolveError(f"{ctx.model_id}: no gain keeps the digital loop stable "
                                   f"at k_e = 0 (T_s={sample_time:g} s, delay {delay:g} s)")
        best, k_d = Kc, k_c
        best_st = best_st or {"return_status": "no level solved"}
    fine = np.expm1(np.linspace(0.0, np.log1p(max(k_d, 0.0)), 10 * int(points)))

    def rho_max(Kv) -> float:
        return float(_rho_grid(model, preset, params, Kv, delta, nu, sample_time, d,
                               fine).max())

    return DigitalRobust(
        model=ctx.model_id, desired=desired, delta=float(delta), n=float(nu),
        n_requested=float(n), sample_time=sch.sample_time, delay=d * sch.sample_time,
        k_nominal=float(k_nominal), ke_cap=float(ke_cap),
        K_h=[float(v) for v in np.ravel(best)], K_continuous=[float(v) for v in Kc],
        k_max_digital=float(k_d), k_max_continuous_design=float(k_c),
        k_max_continuous_switch_loop=float(k_cs), k_max_continuous_loop=float(cont.k_max),
        k_max_nlp=float(G[lo - 1]) if lo > 0 else 0.0,
        rho_digital=rho_max(best), rho_continuous_design=rho_max(Kc),
        tracking_digital=phi_tracking(st0, W, A_d, best),
        tracking_continuous_design=phi_tracking(st0, W, A_d, Kc),
        kept_continuous=bool(kept), solver={**best_st, "levels": log},
        settings={"points": int(points), "margin": float(margin),
                  "surrogate_power": 2 ** SQUARINGS, "fine_factor": 10})
