"""Figures of the robust designs: where a common Lyapunov certificate holds
(:func:`hybrid_opt.design.certificate_map.certificate_map`, drawn by
:func:`certificate_figure`), and the before/after curves of
:mod:`hybrid_opt.design.robust` (matplotlib, Agg-safe)."""

from __future__ import annotations

import math
import os

import numpy as np
from matplotlib import colormaps, rcParams

from hybrid_opt.design.certificate_map import CertificateMap, certificate_map
from hybrid_opt.design.kpa import THESIS_FIGURES
from hybrid_opt.figures import (
    save_figure,  # noqa: F401 - re-exported for callers
    subplots,
)

__all__ = ["CertificateMap", "certificate_map", "certificate_figure", "robust_figure",
           "gain_figure", "gamma_figure", "montecarlo_figure", "plot_kpa", "save_figure"]


def certificate_figure(cm: CertificateMap, *, ax=None, mark=None):
    """Stability-map-style figure: grey where ``rho >= 1``, the certified band
    ``k_e <= k_cert(n)`` hatched, and the first ``rho = 1`` crossing.

    ``mark``: optional ``(n, k)`` point (e.g. a robust design) drawn as a star.
    Returns the matplotlib Figure.

    Parameters
    ----------
    cm : CertificateMap
        The certificate map (:func:`hybrid_opt.design.certificate_map.certificate_map`).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (default: a new figure).
    mark : (float, float), optional
        A point ``(n, k_e)`` to mark.
    """
    if ax is None:
        fig, ax = subplots(figsize=(6.4, 4.4))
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
    ax.fill_between([], [], [], color=colormaps["Greys"](1 / 2.5),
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
    fig, axes = subplots(1, 2 if r.objective == "minimax" else 1, figsize=(9, 3.8),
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


def _set_scale(axis, values, name: str) -> None:
    """Log axis (``set_xscale``/``set_yscale`` of ``axis``, ``name`` "x" or "y") when the
    positive ``values`` span a decade or more; symlog (linear below the smallest positive
    value) when they also contain 0; else linear."""
    v = np.asarray(values, dtype=float)
    pos = v[v > 0]
    setter = getattr(axis, f"set_{name}scale")
    if pos.size >= 1 and v.max() >= 10 * pos.min() and np.all(v >= 0):
        if np.all(v > 0):
            setter("log")
        else:
            setter("symlog", linthresh=float(pos.min()), linscale=0.5)
            if name == "x":  # no empty negative half (autoscale margins)
                axis.set_xlim(left=-0.2 * float(pos.min()))


def _gain_scale(ax, values) -> None:
    """symlog y when the nonzero |gain entries| span more than two decades (signed gains)."""
    a = np.abs(np.asarray(values, dtype=float))
    a = a[np.isfinite(a) & (a > 0)]
    if a.size and a.max() > 100 * a.min():
        lt = max(a.min(), 1e-3 * a.max())  # at most ~3 decades of the linear band below
        ax.set_yscale("symlog", linthresh=float(10 ** np.floor(np.log10(lt))))


def gain_figure(rows, method: str):
    """Switching gains of ``hybrid-opt design --method moore-penrose|eigen-match|bounded``.

    ``rows``: the ``to_dict()`` rows of the gain results (``MoorePenroseGain``,
    ``EigenMatchGain``, ``BoundedGain``:
    ``n``, ``k_e``, ``spectral_radius_closed/open/desired``, ``K_h`` or ``K_ei``; bounded also
    ``K_mp``, ``spectral_radius_mp``, ``u_max``), so the figure shows the CLI's numbers.
    Left: closed-loop ``rho`` (solid; gid ``rho_closed``), open-loop ``rho(A_dis)`` (dashed),
    desired ``rho(A_d)`` (dotted) and ``rho = 1`` against ``k_e`` (one line per ``n``; against
    ``n`` if the grid has one ``k_e``).  Right: the gain entries on the same axis; bounded
    also the Moore-Penrose gain (thin dashed) and the bound ``+-u_max``.

    Parameters
    ----------
    rows : list of dict
        The results' ``to_dict()`` rows.
    method : {"moore-penrose", "eigen-match", "bounded"}
        Which design they come from (names the gain and the extra curves).
    """
    if not rows:
        raise ValueError("gain_figure: no design points")
    gain = "K_ei" if method == "eigen-match" else "K_h"
    ns = list(dict.fromkeys(float(r["n"]) for r in rows))
    kes = list(dict.fromkeys(float(r["k_e"]) for r in rows))
    by_ke = len(kes) > 1
    if by_ke:
        groups = [(f"n={nv:g}", nv, sorted((r for r in rows if float(r["n"]) == nv),
                                          key=lambda r: r["k_e"])) for nv in ns]
        xkey, xlabel = "k_e", "k_e [N/m]"
    else:
        groups = [(f"k_e={kes[0]:g}", None, sorted(rows, key=lambda r: r["n"]))]
        xkey, xlabel = "n", "admittance fraction n"
    fig, (a1, a2) = subplots(1, 2, figsize=(10.5, 4.2))
    colors = rcParams["axes.prop_cycle"].by_key()["color"]
    markers = "osD^vP*X"
    styles = ("-", "--", "-.", ":")
    gains = []
    for gi, (label, _, grp) in enumerate(groups):
        c = colors[gi % len(colors)]
        x = np.array([float(r[xkey]) for r in grp])
        a1.plot(x, [r["spectral_radius_closed"] for r in grp], "o-", ms=3, color=c,
                label=f"closed loop, {label}", gid="rho_closed")
        a1.plot(x, [r["spectral_radius_open"] for r in grp], "--", color=c, lw=1.0,
                label=f"open loop rho(A_dis), {label}", gid="rho_open")
        a1.plot(x, [r["spectral_radius_desired"] for r in grp], ":", color=c, lw=1.2,
                label=f"desired rho(A_d), {label}", gid="rho_desired")
        if method == "bounded":
            a1.plot(x, [r["spectral_radius_mp"] for r in grp], "x", color=c, ms=4,
                    label=f"Moore-Penrose gain, {label}", gid="rho_mp")
        K = np.array([r[gain] for r in grp], dtype=float).reshape(len(grp), -1)
        gains.append(K)
        for j in range(K.shape[1]):
            a2.plot(x, K[:, j], linestyle=styles[j % len(styles)], marker=markers[j % 8],
                    ms=3, color=c, gid=f"{gain}[{j}]")
        if method == "bounded":
            Kmp = np.array([r["K_mp"] for r in grp], dtype=float).reshape(len(grp), -1)
            gains.append(Kmp)
            for j in range(Kmp.shape[1]):
                a2.plot(x, Kmp[:, j], linestyle="--", color=c, lw=0.7, alpha=0.6,
                        gid=f"K_mp[{j}]")
    a1.axhline(1.0, color="k", lw=0.8, label="rho = 1")
    a1.set_ylabel("spectral radius rho")
    a1.set_title(f"{method}: one-period map, Theorem 2", fontsize=9)
    # legend of the entries (line style / marker) and, for several n, of the colours
    nent = gains[0].shape[1]
    for j in range(nent):
        a2.plot([], [], linestyle=styles[j % len(styles)], marker=markers[j % 8], ms=3,
                color="0.3", label=f"{gain}[{j}]")
    if method == "bounded":
        u = float(rows[0]["u_max"])
        a2.axhline(u, color="tab:red", lw=0.8, ls=":", label=f"bound +-u_max={u:g}")
        a2.axhline(-u, color="tab:red", lw=0.8, ls=":")
        a2.plot([], [], "--", color="0.3", lw=0.7, label="Moore-Penrose K_mp")
    if len(groups) > 1:
        for gi, (label, _, _) in enumerate(groups):
            a2.plot([], [], "-", color=colors[gi % len(colors)], lw=3, label=label)
    _gain_scale(a2, np.concatenate([g.ravel() for g in gains]))
    a2.set_ylabel(f"gain entries {gain}")
    a2.set_title(f"switching gain {gain} ({method})", fontsize=9)
    xs = kes if by_ke else ns
    for ax in (a1, a2):
        if by_ke:
            _set_scale(ax, xs, "x")
        ax.set_xlabel(xlabel)
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=6.5, loc="best")
    fig.tight_layout()
    return fig


def gamma_figure(r):
    """Optimal weight ``gamma(n)`` of (5.111) (:class:`~hybrid_opt.design.gamma.OptimalGamma`).

    Left: ``gamma`` per ``n`` (IPOPT, markers), the smooth fit clipped to ``[0, 1]`` and the
    thesis ``(1 - n)^2`` (6.21, dashed).  Right: the objective ``J`` for the optimal ``gamma``
    and for ``(1 - n)^2`` (log axis).
    """
    from hybrid_opt.design.gamma import fit_law

    fig, (a1, a2) = subplots(1, 2, figsize=(10, 3.8))
    nn = np.linspace(0, 1, 201)
    a1.plot(r.n, r.gamma, "o", label="optimal gamma (IPOPT, per n)")
    a1.plot(nn, np.clip(fit_law(r.fit_coefficients, nn), 0, 1), "-", label="smooth law fit")
    a1.plot(nn, (1 - nn) ** 2, "--", label="thesis (1 - n)^2 (6.21)")
    a1.set(xlabel="n", ylabel="gamma", title="weight gamma(n) of (5.111)")
    a1.legend(fontsize=8)
    a2.semilogy(r.n, r.objective, "o-", label="optimal gamma")
    a2.semilogy(r.n, r.objective_thesis_gamma, "s--", label="gamma = (1 - n)^2")
    a2.set(xlabel="n", ylabel="objective J", title="tracking objective (lower is better)")
    a2.legend(fontsize=8)
    fig.suptitle(f"{r.model}, delta={r.delta:g} s, k_e = "
                 + ", ".join(f"{k:g}" for k in r.k_e) + " N/m", fontsize=9)
    fig.tight_layout()
    return fig


def _edges(ax, values, name: str) -> np.ndarray:
    """Cell edges of ``values`` (midpoints in the axis' scale, half a step beyond the ends)."""
    tr = getattr(ax, f"{name}axis").get_transform()
    t = tr.transform(np.asarray(values, dtype=float))
    if t.size == 1:
        mid, ends = np.array([]), (t[0] - 0.5, t[0] + 0.5)
    else:
        mid = 0.5 * (t[1:] + t[:-1])
        ends = (t[0] - 0.5 * (t[1] - t[0]), t[-1] + 0.5 * (t[-1] - t[-2]))
    return tr.inverted().transform(np.r_[ends[0], mid, ends[1]])


def montecarlo_figure(r):
    """Monte Carlo robustness (:class:`~hybrid_opt.design.montecarlo.MonteCarloResult`).

    Both ``n`` and ``k_e`` with several values: maps over ``(n, k_e)`` of the fraction of
    samples with ``rho < 1`` (left) and the largest ``rho`` (right, white at ``rho = 1``),
    ``k_e`` on a log axis where it spans decades, values written in the cells of small
    grids.  One axis with a single value: line plots against the other axis (stable
    fraction; mean and max ``rho`` with ``rho = 1``).
    """
    n, ke = np.asarray(r.n, dtype=float), np.asarray(r.k_e, dtype=float)
    spread = ", ".join(f"{k} +-{100 * w:g} %" for k, w in r.spread.items())
    title = (f"{r.model}, delta={r.delta:g} s: {r.samples} samples, seed {r.seed} "
             f"({spread})")
    fig, (a1, a2) = subplots(1, 2, figsize=(10.5, 4.2))
    if n.size > 1 and ke.size > 1:
        for ax in (a1, a2):
            _set_scale(ax, ke, "y")
            ax.set_xlabel("admittance fraction n")
            ax.set_ylabel("k_e [N/m]")
        xe, ye = _edges(a1, n, "x"), _edges(a1, ke, "y")
        m1 = a1.pcolormesh(xe, ye, r.stable_fraction.T, cmap="RdYlGn", vmin=0, vmax=1)
        fig.colorbar(m1, ax=a1, label="fraction with rho < 1")
        d = max(float(np.max(np.abs(r.rho_max - 1.0))), 1e-3)  # symmetric about rho = 1
        m2 = a2.pcolormesh(xe, ye, r.rho_max.T, cmap="RdBu_r", vmin=1.0 - d, vmax=1.0 + d)
        fig.colorbar(m2, ax=a2, label="max rho over the samples")
        if n.size * ke.size <= 150:
            for i, nv in enumerate(n):
                for j, kv in enumerate(ke):
                    f, m = r.stable_fraction[i, j], r.rho_max[i, j]
                    a1.text(nv, kv, f"{f:.0%}", ha="center", va="center", fontsize=6,
                            color="w" if abs(f - 0.5) > 0.35 else "k")
                    a2.text(nv, kv, f"{m:.3g}", ha="center", va="center", fontsize=6,
                            color="w" if abs(m - 1.0) > 0.7 * d else "k")
        a1.set_title("stable fraction", fontsize=9)
        a2.set_title("worst-case spectral radius", fontsize=9)
    else:
        by_ke = ke.size > 1
        x = ke if by_ke else n
        idx = (0, slice(None)) if by_ke else (slice(None), 0)
        fixed = f"n={n[0]:g}" if by_ke else f"k_e={ke[0]:g} N/m"
        a1.plot(x, r.stable_fraction[idx], "o-", ms=3, gid="stable_fraction",
                label=f"fraction with rho < 1, {fixed}")
        a1.set_ylim(-0.05, 1.05)
        a1.set_ylabel("stable fraction")
        a2.plot(x, r.rho_mean[idx], "o-", ms=3, gid="rho_mean", label="mean rho")
        a2.plot(x, r.rho_max[idx], "s--", ms=3, gid="rho_max", label="max rho")
        a2.axhline(1.0, color="k", lw=0.8, label="rho = 1")
        a2.set_ylabel("spectral radius rho")
        for ax in (a1, a2):
            if by_ke:
                _set_scale(ax, x, "x")
            ax.set_xlabel("k_e [N/m]" if by_ke else "admittance fraction n")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def plot_kpa(r, path: str | os.PathLike[str]) -> None:
    """Objective vs ``K_pa`` (the scan), with the optimum, the kernel gain and the thesis
    values marked; written atomically.  ``r`` is a :class:`hybrid_opt.design.kpa.KpaDesign`.

    Parameters
    ----------
    r : hybrid_opt.design.kpa.KpaDesign
        The design and its scan.
    path : str or path-like
        Destination file.
    """
    fig, ax = subplots(figsize=(7.5, 4.5))
    ys = np.array([np.nan if not math.isfinite(v) else v for v in r.scan["objective"]])
    ax.plot(r.scan["k_pa"], ys, "o-", ms=3, color="tab:blue", label="scan (lwr-joint)")
    dense = r.scan.get("dense")
    if dense:
        yd = np.array([np.nan if not math.isfinite(v) else v for v in dense["objective"]])
        ax.plot(dense["k_pa"], yd, ".", ms=2, color="tab:purple", label="dense scan")
    ax.plot([r.k_pa], [r.objective], "*", color="tab:red", ms=14,
            label=f"optimum K_pa = {r.k_pa:.4g}, J = {r.objective:.3g}")
    tk = [t["k_pa"] for t in r.thesis]
    tj = [t["objective"] if math.isfinite(t["objective"]) else np.nan for t in r.thesis]
    ax.plot(tk, tj, "s", color="tab:orange", ms=6, label="thesis values (Figs "
            + (", ".join(THESIS_FIGURES.get(r.desired, ())) or "-") + ")")
    if math.isfinite(r.model["objective"]) and r.bounds[0] <= r.k_pa_model <= r.bounds[1]:
        ax.plot([r.k_pa_model], [r.model["objective"]], "D", color="tab:green", ms=7,
                label=f"kernel constant-force K_pa (6.20) = {r.k_pa_model:.4g}")
    ax.set_yscale("log")
    ax.set_xlabel("K_pa (rad/s per Nm)")
    ax.set_ylabel("J (relative RMS of q - q_ideal, soft and hard)")
    ax.set_title(f"K_pa objective: desired {r.desired}, n = {r.n:g}, delta = "
                 f"{r.delta * 1e3:g} ms, k_e = "
                 + ", ".join(f"{v:g}" for v in r.environments.values()), fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)
