"""Where a common Lyapunov certificate holds: :func:`certificate_map` (drawn by
:func:`hybrid_opt.figures.designs.certificate_figure`).

:func:`certificate_map` computes, per admittance fraction ``n``, the largest ``k`` in
``[lo, hi]`` such that one common quadratic ``V = X^T P X`` (Theorem 2, (3.4)-(3.18), SDP of
:func:`hybrid_opt.design.lyapunov.lyapunov_certificate`) certifies every ``A(k_e)``,
``k_e in [0, k]`` - stability even under arbitrary switching of ``k_e`` - by bisection in
``log k`` (certifying ``[0, k]`` gets harder as ``k`` grows: the constraint set grows), and
the spectral radius ``rho`` on the ``n x k_e`` grid (Theorem 2 per fixed ``k_e``).  The
``n`` values run through :func:`hybrid_opt.runtime.executor.run_map`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid_opt.design.context import DesignError
from hybrid_opt.design.infeasible import finite_or_none, guarded, infeasible_row, require_feasible
from hybrid_opt.design.lyapunov import PeriodMaps, lyapunov_certificate
from hybrid_opt.design.robust import first_crossing
from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.runtime.executor import run_map

__all__ = ["CertificateMap", "certificate_map"]


@dataclass(frozen=True)
class CertificateMap:
    """``k_cert[i]``: largest certified upper end at ``n[i]`` (0 if even ``[0, lo]`` fails,
    ``hi`` if ``[0, hi]`` holds); ``rho[i, j]`` at ``(n[i], k_e[j])``; ``k_rho[i]``: first
    ``k_e`` with ``rho >= 1`` (bisected; ``hi`` if none)."""

    model: str
    delta: float
    gain: str
    n: np.ndarray
    k_e: np.ndarray
    rho: np.ndarray
    k_cert: np.ndarray
    k_rho: np.ndarray
    params: dict
    infeasible: tuple = ()  # rows of the n where the map could not be evaluated

    def to_dict(self) -> dict:
        """The JSON document of ``hybrid-opt design --method lyapunov --plot`` (lists of
        floats, ``null`` where an ``n`` was infeasible, and then its ``infeasible`` rows;
        the CLI adds ``"method": "lyapunov"``)."""
        def fl(a):
            return [finite_or_none(v) for v in a]

        doc = {"model": self.model, "delta": self.delta, "gain": self.gain,
               "params": self.params, "n": self.n.tolist(), "k_cert": fl(self.k_cert),
               "k_rho": fl(self.k_rho), "k_e": self.k_e.tolist(),
               "rho": [fl(row) for row in self.rho]}
        if self.infeasible:
            doc["infeasible"] = [dict(r) for r in self.infeasible]
        return doc


def _rho_row(model, preset, params, delta, n, kes, gain, hi) -> tuple[np.ndarray, float]:
    """``rho`` at ``kes`` and the first ``k_e`` in ``[0, hi]`` with ``rho >= 1`` (scan of
    400 values uniform in ``log(1 + k_e)``, bisected: narrow windows are not missed by
    the plotting grid)."""
    maps = PeriodMaps(model, delta, n, preset, dict(params), gain)

    def rho(ks):
        return np.array([float(np.abs(np.linalg.eigvals(maps(float(k)))).max()) for k in ks])

    return rho(kes), first_crossing(rho, 0.0, hi, points=400)


def _certificate_task(model, preset, params, delta, n, lo, hi, gain, ke_points, steps,
                      kes) -> tuple[float, list, float]:
    """Worker: (largest certified ``k``, ``rho`` row, first ``rho >= 1``) at one ``n``."""
    def ok(k: float) -> bool:
        return bool(lyapunov_certificate(model, delta=delta, n=n, k_e=(0.0, k), preset=preset,
                                         gain=gain, ke_points=ke_points,
                                         **params)["certified"])

    rho, k_rho = _rho_row(model, preset, params, delta, n, kes, gain, hi)
    rho = rho.tolist()
    if ok(hi):
        return float(hi), rho, k_rho
    if not ok(lo):
        return 0.0, rho, k_rho
    a, b = np.log(lo), np.log(hi)
    for _ in range(int(steps)):
        c = 0.5 * (a + b)
        a, b = (c, b) if ok(float(np.exp(c))) else (a, c)
    return float(np.exp(a)), rho, k_rho


def certificate_map(model, *, delta: float, n, ke_range=(10.0, 1e6), preset: str | None = None,
                    gain=None, ke_points: int = 11, steps: int = 8, ke_count: int = 120,
                    executor: str = "pool", scheduler=None, workers: int | None = None,
                    **params) -> CertificateMap:
    """Common-certificate upper ends and the ``rho`` map over ``n`` (module doc).

    Parameters
    ----------
    model : str
        Any model with a one-period map and ``k_e``.
    delta : float
        Period in s.
    n : sequence
        Admittance fractions (2.13).
    ke_range : (float, float)
        ``(lo, hi)``, ``lo > 0``: the bisection interval of the upper end ``k`` and the
        (log-spaced) ``k_e`` axis of the ``rho`` map.
    gain : None, "none", "moore-penrose" or array_like
        As for :func:`hybrid_opt.design.lyapunov.lyapunov_certificate` (a fixed array: e.g.
        the robust gain ``RobustRange.K_h``).
    ke_points, steps, ke_count : int
        SDP grid per certificate (verified 10x finer), bisection steps, ``rho`` grid size.
    executor, scheduler, workers
        :func:`hybrid_opt.runtime.executor.run_map` (one task per ``n``).
    preset : str, optional
        Parameter preset.
    **params
        Parameter overrides.

    Returns
    -------
    CertificateMap
        An ``n`` whose map cannot be evaluated (it overflows) is a row of ``infeasible``
        (its ``k_cert``, ``k_rho`` and ``rho`` are NaN).

    Raises
    ------
    DesignError
        Invalid input, or no ``n`` could be evaluated.
    """
    ns = np.atleast_1d(np.asarray(n, dtype=float)).reshape(-1)
    validate_inputs(delta=delta, n=ns)
    try:
        lo, hi = (float(v) for v in ke_range)
    except (TypeError, ValueError):
        raise DesignError(f"ke_range must be a pair (lo, hi), got {ke_range!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise DesignError(f"ke_range must satisfy 0 < lo < hi (finite), got {ke_range!r}")
    if ns.size == 0 or ns.size > 200:
        raise DesignError("n: between 1 and 200 values")
    g = gain if gain is None or isinstance(gain, str) else [float(v) for v in
                                                             np.ravel(gain)]
    kes = np.logspace(np.log10(lo), np.log10(hi), int(ke_count))
    maps = PeriodMaps(model, delta, float(ns[0]), preset, dict(params), g)  # validate here
    tasks = [(model, preset, dict(params), float(delta), float(v), lo, hi, g, int(ke_points),
              int(steps), kes) for v in ns]
    if len(tasks) == 1 and scheduler is None:
        executor = "serial"
    out = run_map(guarded, [(_certificate_task, *t) for t in tasks], executor=executor,
                  scheduler=scheduler, workers=workers, desc="certificate map")
    require_feasible([why for _, why, _ in out], "n of the certificate map could be evaluated")
    nan = (np.nan, [np.nan] * kes.size, np.nan)  # an infeasible n: a row, not an abort
    res = [nan if r is None else r for r, _, _ in out]
    bad = tuple(infeasible_row(why, best, n=float(v))
                for v, (_, why, best) in zip(ns, out, strict=True) if why is not None)
    kind = maps.kind if maps.kind != "given" else "fixed"
    return CertificateMap(model=maps.ctx.model_id, delta=float(delta), gain=kind, n=ns,
                          k_e=kes, rho=np.array([r for _, r, _ in res], dtype=float),
                          k_cert=np.array([k for k, _, _ in res], dtype=float),
                          k_rho=np.array([k for _, _, k in res], dtype=float),
                          params={k: float(v) for k, v in maps.ctx.values.items()},
                          infeasible=bad)
