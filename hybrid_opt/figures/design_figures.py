"""Figures of the robust designs: where a common Lyapunov certificate holds, and the
before/after curves of :mod:`hybrid_opt.design.robust` (matplotlib, Agg-safe).

:func:`certificate_map` computes, per admittance fraction ``n``, the largest ``k`` in
``[lo, hi]`` such that one common quadratic ``V = X^T P X`` (Theorem 2, (3.4)-(3.18), SDP of
:func:`hybrid_opt.design.lyapunov.lyapunov_certificate`) certifies every ``A(k_e)``,
``k_e in [0, k]`` - stability even under arbitrary switching of ``k_e`` - by bisection in
``log k`` (certifying ``[0, k]`` gets harder as ``k`` grows: the constraint set grows), and
the spectral radius ``rho`` on the ``n x k_e`` grid (Theorem 2 per fixed ``k_e``).  The
``n`` values run through :func:`hybrid_opt.executor.run_map`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["CertificateMap", "certificate_map", "certificate_figure", "robust_figure",
           "save_figure"]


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


def _rho_row(model, preset, params, delta, n, kes, gain, hi) -> tuple[np.ndarray, float]:
    """``rho`` at ``kes`` and the first ``k_e`` in ``[0, hi]`` with ``rho >= 1`` (scan of
    400 values uniform in ``log(1 + k_e)``, bisected: narrow windows are not missed by
    the plotting grid)."""
    from hybrid_opt.design.lyapunov import _Maps
    from hybrid_opt.design.robust import first_crossing

    maps = _Maps(model, delta, n, preset, dict(params), gain)

    def rho(ks):
        return np.array([float(np.abs(np.linalg.eigvals(maps(float(k)))).max()) for k in ks])

    return rho(kes), first_crossing(rho, 0.0, hi, points=400)


def _certificate_task(model, preset, params, delta, n, lo, hi, gain, ke_points, steps,
                      kes) -> tuple[float, list, float]:
    """Worker: (largest certified ``k``, ``rho`` row, first ``rho >= 1``) at one ``n``."""
    from hybrid_opt.design.lyapunov import lyapunov_certificate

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
        :func:`hybrid_opt.executor.run_map` (one task per ``n``).
    """
    from hybrid_opt.design._common import DesignError
    from hybrid_opt.executor import run_map
    from hybrid_opt.monodromy import validate_inputs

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
    from hybrid_opt.design.lyapunov import _Maps

    maps = _Maps(model, delta, float(ns[0]), preset, dict(params), g)  # validate here
    tasks = [(model, preset, dict(params), float(delta), float(v), lo, hi, g, int(ke_points),
              int(steps), kes) for v in ns]
    if len(tasks) == 1 and scheduler is None:
        executor = "serial"
    out = run_map(_certificate_task, tasks, executor=executor, scheduler=scheduler,
                  workers=workers)
    rho = np.array([r for _, r, _ in out])
    k_rho = np.array([k for _, _, k in out])
    kind = maps.kind if maps.kind != "given" else "fixed"
    return CertificateMap(model=maps.ctx.model_id, delta=float(delta), gain=kind, n=ns,
                          k_e=kes, rho=rho, k_cert=np.array([k for k, _, _ in out]),
                          k_rho=k_rho, params={k: float(v) for k, v in maps.ctx.values.items()})


def certificate_figure(cm: CertificateMap, *, ax=None, mark=None):
    """Stability-map-style figure: grey where ``rho >= 1``, the certified band
    ``k_e <= k_cert(n)`` hatched, and the first ``rho = 1`` crossing.

    ``mark``: optional ``(n, k)`` point (e.g. a robust design) drawn as a star.
    Returns the matplotlib Figure.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
    else:
        fig = ax.figure
    unstable = (cm.rho >= 1.0).astype(float).T
    ax.pcolormesh(cm.n, cm.k_e, unstable, cmap="Greys", vmin=0, vmax=2.5, shading="nearest")
    cert = np.where(cm.k_cert > 0, cm.k_cert, np.nan)
    ax.fill_between(cm.n, cm.k_e[0], np.where(np.isnan(cert), cm.k_e[0], cert),
                    facecolor="none", edgecolor="tab:blue", hatch="//", linewidth=0.0,
                    label="common quadratic certificate on [0, k]")
    ax.plot(cm.n, cert, "o-", color="tab:blue", ms=3)
    ax.plot(cm.n, cm.k_rho, "s--", color="tab:red", ms=3,
            label="first k_e with rho >= 1")
    if mark is not None:
        ax.plot([mark[0]], [mark[1]], "*", color="tab:green", ms=12, label="robust design")
    ax.fill_between([], [], [], color=plt.get_cmap("Greys")(1 / 2.5),
                    label="rho >= 1 on the map grid (unstable)")  # legend entry of the grey
    ax.set_yscale("log")
    ax.set_xlabel("admittance fraction n")
    ax.set_ylabel("k_e [N/m]")
    ax.set_title(f"Lyapunov certificate vs spectral radius: {cm.model}, delta={cm.delta:g}, "
                 f"gain {cm.gain}", fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig


def robust_figure(r):
    """Before/after of a :class:`~hybrid_opt.design.robust.RobustRange` (``rho`` vs ``k_e``)
    or :class:`~hybrid_opt.design.robust.RobustMinimax` (``J`` and ``rho`` vs ``k_e``)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2 if r.objective == "minimax" else 1, figsize=(9, 3.8),
                             squeeze=False)
    k = np.asarray(r.k_e_fine)
    x = np.where(k > 0, k, np.nan)
    if r.objective == "range":
        ax = axes[0, 0]
        ax.semilogx(x, r.rho_fine, "-", label=f"robust: n={r.n:.3g}, k_max={r.k_max:.3g}")
        b = r.baseline
        if "rho_fine" in b:  # the thesis design on the same grid
            ax.semilogx(x, b["rho_fine"], "-", color="tab:red", lw=0.9, alpha=0.8,
                        label=f"thesis ({b['gain']}, n={b['n']:g})")
        ax.axvline(b["k_max"], color="tab:red", ls="--",
                   label=f"thesis k_max={b['k_max']:.3g}")
        ax.axvline(r.k_max, color="tab:blue", ls=":")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhline(1.0 - r.settings["margin"], color="k", lw=0.5, ls=":")
        ax.set_ylabel("rho(A_closed)")
        ax.set_ylim(top=min(ax.get_ylim()[1], 3.0))
        ax.set_title(f"widest stable k_e range: {r.model} (x{r.widening:.3g})", fontsize=9)
    else:
        b = r.baseline
        ax = axes[0, 0]
        ax.semilogx(x, r.tracking_fine, label=f"minimax K (worst {r.worst_fine:.3g})")
        ax.semilogx(x, b["tracking_fine"], "--",
                    label=f"thesis scheduled K_h (worst {b['worst_fine']:.3g})")
        ax.set_yscale("log")
        ax.set_ylabel("tracking objective J")
        ax.set_title(f"minimax tracking: {r.model}, n={r.n:.3g}", fontsize=9)
        ax2 = axes[0, 1]
        ax2.semilogx(x, r.rho_fine, label="minimax K")
        ax2.semilogx(x, b["rho_fine"], "--", label="thesis scheduled K_h")
        ax2.axhline(1.0, color="k", lw=0.8)
        ax2.set_ylabel("rho(A_closed)")
        ax2.set_xlabel("k_e [N/m]")
        ax2.legend(fontsize=7)
    ax.set_xlabel("k_e [N/m]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def save_figure(fig, path) -> None:
    """Write ``fig`` to ``path`` atomically (temporary file, then rename) and close it."""
    import os
    import tempfile

    import matplotlib.pyplot as plt

    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.resolve().parent, suffix=path.suffix or ".png")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=120)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
        plt.close(fig)
