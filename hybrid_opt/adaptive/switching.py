"""Stability of a loop whose one-period map switches: common certificate or dwell time.

A scheduled controller changes its gains (and ``n``) with the estimated ``k_e``, and the true
``k_e`` changes too, so the sampled state obeys ``X_{k+1} = Phi_{sigma(k)} X_k`` with
``sigma(k)`` switching among the one-period maps ``Phi_j`` of Theorem 2, (3.4)-(3.18), (3.60)
of the schedule's cells.  The maps are given as plain matrices (this module knows nothing of
the model); a *cell* is the set of maps that can occur while one gain set is active (the map
at the cell's nominal ``k_e`` and, for the estimator's error, the maps at ``k_e`` +- that
error, :func:`certify_switching` ``neighbours=``).

(a) Common quadratic Lyapunov function (:func:`common_certificate`)
    ``P > 0`` with ``Phi_j^T P Phi_j - P < 0`` for every map of every cell, by the SDP of
    :mod:`hybrid_opt.design.lyapunov` (:func:`~hybrid_opt.design.lyapunov.certify_maps`:
    balanced, solved, verified by eigenvalues in both coordinates), with a required margin.
    It proves stability under *arbitrary* switching.

(b) Dwell time (:func:`dwell_time`), where no common ``P`` exists
    Per cell ``j`` a certificate ``P_j`` (common to the cell's maps) and, with
    ``V_j = X^T P_j X``,

    * ``lambda_j = max_{Phi in cell j} |Phi|_{P_j}`` (induced norm, ``sqrt`` of the largest
      generalised eigenvalue of ``(Phi^T P_j Phi, P_j)``), ``< 1``;
    * ``c_j(tau)`` = bound of ``|product of tau maps of cell j|^2_{P_j}``: ``|Phi_j^tau|^2``
      exactly for a one-map cell, ``lambda_j^(2 tau)`` otherwise (submultiplicativity);
    * ``mu_ij = lambda_max(P_j^-1 P_i)``, so ``V_i <= mu_ij V_j`` at a switch ``j -> i``.

    Over a stay of ``m >= tau`` periods in cell ``j`` followed by a switch to ``i``,
    ``V_i(end) <= mu_ij c_j(m) V_j(start) <= mu_ij c_j(tau) V_j(start)`` (``c_j`` does not
    increase, since ``lambda_j < 1``).  So every switching signal whose stays last at least
    ``tau`` periods is exponentially stable when ``max_ij mu_ij c_j(tau) < 1``; the dwell
    time is the least such ``tau``.  With ``c_j = lambda^(2 tau)`` this is the textbook bound
    ``tau > ln(mu) / (-2 ln(lambda))`` (``dwell_bound_closed_form``).

(b') Dwell time by LMIs (:func:`dwell_time_lmi`), one map per cell
    The least ``tau`` for which ``P_j > 0`` exist with ``Phi_j^T P_j Phi_j - P_j < 0`` and
    ``(Phi_j^tau)^T P_i Phi_j^tau - P_j < 0`` for all ``i != j`` (Geromel and Colaneri's
    discrete-time dwell-time condition; ``V_sigma`` decreases over every stay of ``>= tau``
    periods, since ``(Phi_j^m)^T P_i Phi_j^m < (Phi_j^(m-tau))^T P_j Phi_j^(m-tau) <= P_j``).
    The ``P_j`` are chosen jointly with the switch, so it is never larger than (b) and usually
    smaller; each solve is verified by eigenvalues.

    Both are verified independently by :func:`verify_dwell`: periodic switching ``j^tau i^tau``
    (spectral radius of the product, a necessary condition) and random switching sequences
    with stays ``>= tau`` (growth rate of the state-transition norm), seeded.

The estimator's worst-case error enters through ``neighbours``: the maps at
``k_e +- error`` with the cell's gains join the cell, and both (a) and (b) are recomputed.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from hybrid_opt.design.conic import solve_first
from hybrid_opt.design.context import DesignError
from hybrid_opt.design.lyapunov import MARGIN_TOL, certify_maps, verify_certificate

__all__ = ["common_certificate", "cell_certificates", "dwell_time", "dwell_time_lmi",
           "verify_dwell", "rerated_dwell", "no_common_certificate", "balancing", "balance",
           "certify_switching", "induced_norm", "TAU_MAX"]

#: largest dwell time (periods) searched
TAU_MAX = 100_000
#: solvers of the common-certificate SDP: Clarabel only (its "infeasible_inaccurate" is
#: taken as "none found"; the SCS fallback took 400-550 s on the 8-cell lifted maps,
#: issue 20)
COMMON_SOLVERS = ("CLARABEL",)


def _cells(cells) -> list[list[np.ndarray]]:
    """Normalise ``cells``: a list of matrices (one map per cell) or of lists of matrices."""
    if not isinstance(cells, list | tuple) or not cells:
        raise DesignError("cells must be a non-empty list of maps (or of lists of maps)")
    out = []
    for j, c in enumerate(cells):
        maps = [c] if np.ndim(c) == 2 else list(c)
        try:
            maps = [np.asarray(A, dtype=float) for A in maps]
        except (TypeError, ValueError):
            raise DesignError(f"cell {j}: maps must be matrices of numbers") from None
        if not maps:
            raise DesignError(f"cell {j} has no map")
        out.append(maps)
    shape = out[0][0].shape
    for j, maps in enumerate(out):
        for A in maps:
            if A.ndim != 2 or A.shape != shape or shape[0] != shape[1]:
                raise DesignError(f"cell {j}: every map must be square of one size {shape}")
            if not np.all(np.isfinite(A)):
                raise DesignError(f"cell {j}: a map has non-finite entries")
    return out


def induced_norm(A, P) -> float:
    """``|A|_P = max_x sqrt(x^T A^T P A x / x^T P x)`` (generalised eigenvalue, ``P > 0``).

    Parameters
    ----------
    A : array_like
        Square matrix.
    P : array_like
        Symmetric positive definite weight.
    """
    A, P = np.asarray(A, dtype=float), np.asarray(P, dtype=float)
    P = 0.5 * (P + P.T)
    Q = A.T @ P @ A
    ev = scipy.linalg.eigh(0.5 * (Q + Q.T), P, eigvals_only=True)
    return float(np.sqrt(max(float(ev.max()), 0.0)))


def balancing(maps) -> np.ndarray:
    """Diagonal power-of-two scaling ``t`` balancing ``sum |A|`` over ``maps``
    (:func:`scipy.linalg.matrix_balance`, no permutation; entries at rounding level dropped
    first, so an exactly-zero column of a state the switch overwrites keeps scale 1).

    ``A~ = T^-1 A T`` with ``T = diag(t)`` is exact in floating point; a certificate of the
    ``A~`` (``P~``) is one of the ``A`` (``P = T^-1 P~ T^-1``).  The lifted maps mix
    positions, velocities and forces (entries from 1e-4 to 1e3): in those coordinates a
    verified decrease of 1e-8 is below the rounding bound, in the balanced ones it is 0.1.
    """
    S = sum(np.abs(np.asarray(A, dtype=float)) for A in maps)
    S = S / max(float(S.max()), 1e-300)
    S[S <= 100 * S.shape[0] * np.finfo(float).eps] = 0.0
    _, (t, _perm) = scipy.linalg.matrix_balance(S, permute=False, separate=True)
    return np.asarray(t, dtype=float)


def balance(maps, t: np.ndarray) -> list[np.ndarray]:
    """``T^-1 A T`` for every map (``T = diag(t)``, :func:`balancing`).

    Parameters
    ----------
    maps : iterable of array_like
        Square one-period maps ``A``, each ``(N, N)``.
    t : array_like
        The ``N`` positive diagonal entries of the balancing transform ``T``
        (:func:`balancing`).
    """
    t = np.asarray(t, dtype=float)
    return [np.asarray(A, dtype=float) * t[None, :] / t[:, None] for A in maps]


def no_common_certificate(maps) -> str | None:
    """Why no common quadratic certificate can exist, from eigenvalues alone, or None.

    ``A^T P A < P`` for every map implies ``(A_i A_j)^T P (A_i A_j) < P`` for every product,
    so a map or a product of two maps with spectral radius >= 1 rules a common ``P`` out
    (a solver's "infeasible" is then confirmed, and none need be run).
    """
    rho = [float(np.abs(np.linalg.eigvals(A)).max()) for A in maps]
    worst = int(np.argmax(rho))
    if rho[worst] >= 1:
        return f"map {worst} has spectral radius {rho[worst]:.6g} >= 1"
    M = np.asarray(maps, dtype=float)
    prod = np.einsum("iab,jbc->ijac", M, M)
    r2 = np.abs(np.linalg.eigvals(prod.reshape(-1, *M.shape[1:]))).max(axis=-1)
    r2 = r2.reshape(len(maps), len(maps))
    i, j = np.unravel_index(int(np.argmax(r2)), r2.shape)
    if r2[i, j] >= 1:
        return (f"the product of maps {i} and {j} has spectral radius {r2[i, j]:.6g} >= 1 "
                "(switching between them diverges)")
    return None


def common_certificate(cells, *, min_margin: float = MARGIN_TOL) -> dict:
    """(a) One ``P`` for every map of every cell (module doc).

    Parameters
    ----------
    cells : list
        Maps, or lists of maps per cell (all square, one size).
    min_margin : float
        Least verified decrease ``-max_j lambda_max(Phi_j^T P Phi_j - P) / lambda_max(P)``.

    Returns
    -------
    dict
        ``certified``, ``P``, ``margin`` (verified, original coordinates), ``contraction``
        (``max |Phi|_P``, < 1 when certified), ``solver``, ``status``, ``maps`` (count).
    """
    if not (isinstance(min_margin, int | float) and math.isfinite(min_margin)
            and min_margin > 0):
        raise DesignError(f"min_margin must be a finite number > 0, got {min_margin!r}")
    maps = [A for c in _cells(cells) for A in c]
    why = no_common_certificate(maps)
    if why is not None:  # infeasible, confirmed by eigenvalues: no SDP solved
        return {"certified": False, "P": None, "margin": None, "contraction": None,
                "solver": "eigenvalues", "status": f"infeasible: {why}", "maps": len(maps)}
    res = certify_maps(maps, solvers=COMMON_SOLVERS)
    P = res["P"]
    out = {"certified": False, "P": None, "margin": None, "contraction": None,
           "solver": res["solver"], "status": res["status"], "maps": len(maps)}
    if P is None:
        return out
    v = verify_certificate(P, maps)
    if not v["p_margin"] > 0:  # not positive definite: no induced norm
        out.update(margin=float(v["margin"]))
        return out
    lam = max(induced_norm(A, P) for A in maps)
    ok = bool(res["certified"] and v["certified"] and v["margin"] >= min_margin and lam < 1)
    out.update(certified=ok, P=P, margin=float(v["margin"]), contraction=lam)
    return out


def cell_certificates(cells) -> list[dict]:
    """Per cell a ``P_j`` common to the cell's maps and its rate ``lambda_j`` (module doc)."""
    out = []
    for maps in _cells(cells):
        res = certify_maps(maps)
        P = res["P"]
        if P is None or not res["certified"]:
            out.append({"certified": False, "P": None, "rate": None,
                        "spectral_radius": max(float(np.abs(np.linalg.eigvals(A)).max())
                                               for A in maps)})
            continue
        P = 0.5 * (P + P.T) / float(np.linalg.eigvalsh(P).max())  # scale: lambda_max(P) = 1
        rate = max(induced_norm(A, P) for A in maps)
        out.append({"certified": bool(rate < 1), "P": P, "rate": rate,
                    "spectral_radius": max(float(np.abs(np.linalg.eigvals(A)).max())
                                           for A in maps)})
    return out


def _mu(Pi: np.ndarray, Pj: np.ndarray) -> float:
    """``lambda_max(P_j^-1 P_i)``: ``V_i <= mu V_j``."""
    return float(scipy.linalg.eigh(Pi, Pj, eigvals_only=True).max())


def dwell_time(cells, *, tau_max: int = TAU_MAX, certificates: list[dict] | None = None) -> dict:
    """(b) Least number of periods between switches that guarantees stability (module doc).

    Parameters
    ----------
    cells : list
        Maps, or lists of maps per cell.
    tau_max : int
        Largest dwell time searched.
    certificates : list of dict, optional
        Per-cell certificates from :func:`cell_certificates` (computed when absent).

    Returns
    -------
    dict
        ``dwell_periods`` (int, None when a cell has no certificate or none ``<= tau_max``
        works), ``per_cell`` (least ``tau_j`` per cell), ``mu`` (max ratio), ``mu_ij``
        (matrix), ``rates`` (``lambda_j``), ``closed_form`` (``ln mu / -2 ln lambda`` rounded
        up, the textbook bound with ``lambda = max lambda_j``), ``factor`` (``max mu_ij
        c_j(tau)`` at the dwell time, < 1), ``certificates``.
    """
    cl = _cells(cells)
    if isinstance(tau_max, bool) or not isinstance(tau_max, int) or tau_max < 1:
        raise DesignError(f"tau_max must be an integer >= 1, got {tau_max!r}")
    certs = cell_certificates(cl) if certificates is None else certificates
    if len(certs) != len(cl):
        raise DesignError("certificates must have one entry per cell")
    out = {"dwell_periods": None, "per_cell": None, "mu": None, "mu_ij": None,
           "rates": [c["rate"] for c in certs], "closed_form": None, "factor": None,
           "certificates": certs}
    if not all(c["certified"] for c in certs):
        return out
    m = len(cl)
    if m == 1:
        out.update(dwell_periods=1, per_cell=[1], mu=1.0, mu_ij=[[1.0]], closed_form=1,
                   factor=max(c["rate"] for c in certs) ** 2)
        return out
    mu = np.ones((m, m))
    for i in range(m):
        for j in range(m):
            if i != j:
                mu[i, j] = _mu(certs[i]["P"], certs[j]["P"])
    mu_out = mu.max(axis=0)  # leaving cell j: the worst next cell i
    per_cell, factors = [], []
    for j, maps in enumerate(cl):
        P, lam = certs[j]["P"], certs[j]["rate"]
        power = np.eye(P.shape[0])
        tau, found = 0, None
        while tau < tau_max:
            tau += 1
            if len(maps) == 1:
                power = maps[0] @ power
                c = induced_norm(power, P) ** 2
            else:
                c = lam ** (2 * tau)
            if mu_out[j] * c < 1:
                found = tau
                factors.append(mu_out[j] * c)
                break
            if len(maps) == 1 and not np.all(np.isfinite(power)):
                break
        if found is None:
            out.update(mu=float(mu.max()), mu_ij=mu.tolist())
            return out
        per_cell.append(found)
    lam = max(c["rate"] for c in certs)
    mu_max = float(mu.max())
    closed = 1 if mu_max <= 1 else int(math.floor(math.log(mu_max) / (-2 * math.log(lam)))) + 1
    out.update(dwell_periods=int(max(per_cell)), per_cell=per_cell, mu=mu_max,
               mu_ij=mu.tolist(), closed_form=closed, factor=float(max(factors)))
    return out


def rerated_dwell(cells, certificates: list[dict], *, tau_max: int = TAU_MAX) -> dict:
    """:func:`dwell_time` with the given per-cell ``P_j`` but each rate ``lambda_j``
    re-measured on ``cells`` (the worst contraction in ``P_j`` of any of the cell's maps).

    For certificates found on a coarse grid of a cell's maps and checked on a finer one:
    where a map between the grid points contracts less than the coarse rate, the bound with
    the re-measured rates still holds on every given map (``dwell_periods`` None when one of
    them does not contract in its cell's ``P_j``).

    Parameters
    ----------
    cells : sequence of sequences of numpy.ndarray
        Per cell the maps to re-rate on (the finer grid).
    certificates : list of dict
        Per cell its ``P`` (and rate) from the coarse grid.
    tau_max : int
        Largest dwell (periods) sought.
    """
    cl = _cells(cells)
    if len(certificates) != len(cl):
        raise DesignError("certificates must have one entry per cell")
    rerated = []
    for c, maps in zip(certificates, cl, strict=True):
        if c["P"] is None:
            rerated.append(c)
            continue
        rate = max(induced_norm(A, c["P"]) for A in maps)
        rerated.append({**c, "rate": float(rate), "certified": bool(rate < 1)})
    return dwell_time(cl, tau_max=tau_max, certificates=rerated)


def _lmi_feasible(maps: list[np.ndarray], tau: int) -> tuple[list[np.ndarray] | None, float]:
    """``P_j`` of (b') at ``tau`` (scaled to ``I <= P_j <= t I``), verified; or None."""
    import cvxpy as cp

    m, nx = len(maps), maps[0].shape[0]
    eye = np.eye(nx)
    powers = [np.linalg.matrix_power(A, tau) for A in maps]
    P = [cp.Variable((nx, nx), symmetric=True) for _ in range(m)]
    t = cp.Variable()
    cons = [t <= 1e9]
    for j in range(m):
        cons += [P[j] >> eye, P[j] << t * eye]
        Q = maps[j].T @ P[j] @ maps[j] - P[j]
        cons.append(0.5 * (Q + Q.T) << -eye)
        for i in range(m):
            if i != j:
                Q = powers[j].T @ P[i] @ powers[j] - P[j]
                cons.append(0.5 * (Q + Q.T) << -eye)
    prob = cp.Problem(cp.Minimize(t), cons)
    solve_first(prob)
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or any(p.value is None for p in P):
        return None, math.inf
    Ps = [0.5 * (p.value + p.value.T) for p in P]
    # verification by eigenvalues (never the solver status alone)
    worst = -math.inf
    for j in range(m):
        scale = float(np.linalg.eigvalsh(Ps[j]).max())
        if np.linalg.eigvalsh(Ps[j]).min() <= 0:
            return None, math.inf
        Q = maps[j].T @ Ps[j] @ maps[j] - Ps[j]
        worst = max(worst, float(np.linalg.eigvalsh(0.5 * (Q + Q.T)).max()) / scale)
        for i in range(m):
            if i != j:
                Q = powers[j].T @ Ps[i] @ powers[j] - Ps[j]
                worst = max(worst, float(np.linalg.eigvalsh(0.5 * (Q + Q.T)).max()) / scale)
    if not worst < -MARGIN_TOL:
        return None, math.inf
    return Ps, -worst


def dwell_time_lmi(cells, *, tau_max: int = 64) -> dict:
    """(b') Least ``tau <= tau_max`` with the dwell-time LMIs feasible (module doc).

    Parameters
    ----------
    cells : list
        One map per cell (a multi-map cell would need every product of ``tau`` maps; such
        cells are refused).
    tau_max : int
        Largest dwell time tried (bisection over ``1 .. tau_max``; feasibility at ``tau``
        implies it at ``tau + 1`` only approximately, so the least feasible ``tau`` found by
        bisection is then confirmed by a downward scan of a few steps).

    Returns
    -------
    dict
        ``dwell_periods`` (None when none ``<= tau_max`` is feasible), ``P`` (per cell),
        ``margin`` (verified worst relative decrease), ``tried``.
    """
    cl = _cells(cells)
    if any(len(c) != 1 for c in cl):
        raise DesignError("dwell_time_lmi takes one map per cell")
    if isinstance(tau_max, bool) or not isinstance(tau_max, int) or tau_max < 1:
        raise DesignError(f"tau_max must be an integer >= 1, got {tau_max!r}")
    maps = [c[0] for c in cl]
    tried: dict[int, bool] = {}
    sols: dict[int, tuple] = {}

    def ok(tau: int) -> bool:
        if tau not in tried:
            P, margin = _lmi_feasible(maps, tau)
            tried[tau] = P is not None
            if P is not None:
                sols[tau] = (P, margin)
        return tried[tau]

    if not ok(tau_max):
        return {"dwell_periods": None, "P": None, "margin": None, "tried": sorted(tried)}
    lo, hi = 0, tau_max  # ok(hi), not ok(lo) (tau = 0 means nothing)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ok(mid):
            hi = mid
        else:
            lo = mid
    while hi > 1 and ok(hi - 1):  # not exactly monotone: scan down while feasible
        hi -= 1
    P, margin = sols[hi]
    return {"dwell_periods": int(hi), "P": P, "margin": float(margin), "tried": sorted(tried)}


def verify_dwell(cells, tau: int, *, sequences: int = 200, length: int | None = None,
                 seed: int = 0) -> dict:
    """Check a dwell time by brute force (module doc): periodic and random switching.

    Parameters
    ----------
    cells : list
        Maps, or lists of maps per cell.
    tau : int
        Dwell time (periods) to check: every stay lasts ``tau + G`` periods with ``G``
        geometric (mean 1) and the next cell drawn among the others; inside a multi-map cell
        each period's map is drawn at random (``numpy.random.default_rng(seed)``).
    sequences : int
        Number of random switching sequences.
    length : int, optional
        Periods per sequence (default ``max(200, 40 tau)``).

    Returns
    -------
    dict
        ``periodic_radius`` (max over pairs ``j != i`` of ``rho(Phi_i^tau Phi_j^tau)^(1/2tau)``
        with the cells' first maps), ``growth_rate`` (max over sequences of
        ``log |Pi_N|_F / N``), ``max_final_norm``, ``stable`` (both < 1 / < 0).
    """
    cl = _cells(cells)
    if isinstance(tau, bool) or not isinstance(tau, int | np.integer) or tau < 1:
        raise DesignError(f"tau must be an integer >= 1, got {tau!r}")
    tau = int(tau)
    length = max(200, 40 * tau) if length is None else int(length)
    rng = np.random.default_rng(seed)
    m = len(cl)
    per = 0.0
    for j in range(m):
        for i in range(m):
            if i != j:
                M = np.linalg.matrix_power(cl[i][0], tau) @ np.linalg.matrix_power(cl[j][0], tau)
                per = max(per, float(np.abs(np.linalg.eigvals(M)).max()) ** (1 / (2 * tau)))
    if m == 1:
        per = float(np.abs(np.linalg.eigvals(cl[0][0])).max())
    # all sequences at once: the map index of every period of every sequence
    flat = np.array([A for c in cl for A in c])
    offset = np.cumsum([0] + [len(c) for c in cl])
    sizes = np.array([len(c) for c in cl])
    S = int(sequences)
    index = np.empty((S, length), dtype=np.int64)
    for q in range(S):
        stays = tau + rng.geometric(0.5, size=length // tau + 1) - 1
        steps = rng.integers(1, m, size=stays.size) if m > 1 else np.zeros(stays.size, int)
        cell_of = (int(rng.integers(m)) + np.concatenate([[0], np.cumsum(steps[1:])])) % m
        cell = np.repeat(cell_of, stays)[:length]
        pick = np.floor(rng.random(length) * sizes[cell]).astype(np.int64)
        index[q] = offset[cell] + pick
    nx = flat.shape[1]
    X = np.broadcast_to(np.eye(nx), (S, nx, nx)).copy()
    log_scale = np.zeros(S)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for k in range(length):
            X = flat[index[:, k]] @ X
            nrm = np.sqrt(np.einsum("sij,sij->s", X, X))  # Frobenius: same growth rate
            log_scale += np.log(nrm)
            X /= np.where(nrm > 0, nrm, 1.0)[:, None, None]
    log_scale = np.where(np.isnan(log_scale), np.inf, log_scale)
    worst_rate = float(log_scale.max()) / length
    worst_norm = float(np.exp(min(float(log_scale.max()), 700.0)))
    return {"tau": tau, "periodic_radius": per, "growth_rate": float(worst_rate),
            "max_final_norm": worst_norm, "sequences": int(sequences), "length": length,
            "seed": int(seed), "stable": bool(per < 1 and worst_rate < 0)}


def certify_switching(cells, *, neighbours=None, min_margin: float = MARGIN_TOL,
                      tau_max: int = TAU_MAX, lmi_tau_max: int = 64, verify: bool = True,
                      seed: int = 0) -> dict:
    """(a), else (b), for the schedule's cells, nominal and with the estimator's error.

    Parameters
    ----------
    cells : list
        One-period maps per cell (a matrix or a list of matrices each), e.g.
        ``Phi(k_e_j, gains_j)`` at the cell centres and edges.
    neighbours : list, optional
        Per cell, the maps under the estimator's worst-case error: ``Phi(k_e_j +- err,
        gains_j)`` (the true stiffness differs from the one the gains were scheduled on).
        When given, the result carries ``"with_error"``: (a) and (b) with each cell's
        neighbours added to it.
    min_margin, tau_max : float, int
        See :func:`common_certificate`, :func:`dwell_time`.
    lmi_tau_max : int
        Largest ``tau`` of :func:`dwell_time_lmi` (tried when every cell has one map).
    verify : bool
        Run :func:`verify_dwell` on a dwell time found.
    seed : int
        Seed of the brute-force check.

    Returns
    -------
    dict
        ``certified`` (a common ``P`` exists), ``dwell_periods`` (None when certified - no
        dwell needed - or when none was found; else the smaller of (b) and (b'), both
        sufficient), ``common``, ``dwell`` ((b), None when certified), ``dwell_lmi`` ((b'),
        None when certified or a cell has several maps), ``verification`` and, with
        ``neighbours``, ``with_error`` (the same keys).  These are the ``"certified"`` /
        ``"dwell_periods"`` of the schedule JSON (issue 13).
    """
    def one(cl) -> dict:
        common = common_certificate(cl, min_margin=min_margin)
        if common["certified"]:
            return {"certified": True, "dwell_periods": None, "common": common, "dwell": None,
                    "dwell_lmi": None, "verification": None}
        dw = dwell_time(cl, tau_max=tau_max)
        lmi = None
        if all(len(c) == 1 for c in cl):
            lmi = dwell_time_lmi(cl, tau_max=min(tau_max, lmi_tau_max))
        found = [d["dwell_periods"] for d in (dw, lmi) if d and d["dwell_periods"] is not None]
        tau = min(found) if found else None
        ver = verify_dwell(cl, tau, seed=seed) if verify and tau is not None else None
        return {"certified": False, "dwell_periods": tau, "common": common, "dwell": dw,
                "dwell_lmi": lmi, "verification": ver}

    cl = _cells(cells)
    merged = None
    if neighbours is not None:  # validated before any solve
        nb = list(neighbours)
        if len(nb) != len(cl):
            raise DesignError(f"neighbours must have one entry per cell ({len(cl)}), got "
                              f"{len(nb)}")
        nbc = _cells([n if len(n) else cl[j] for j, n in enumerate(nb)])
        merged = [cl[j] + nbc[j] for j in range(len(cl))]
    out = one(cl)
    if merged is not None:
        out["with_error"] = one(merged)
    return out
