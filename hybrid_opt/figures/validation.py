"""Figures of the MuJoCo validation (:mod:`hybrid_opt.validate`): one run's traces, and a
grid's observed verdicts under the predicted ``rho = 1`` boundary.

Each function returns a :class:`matplotlib.figure.Figure`; write it with
:func:`hybrid_opt.figures.save_figure`.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

__all__ = ["run_figure", "grid_figure"]


def _g(v) -> str:
    return "n/a" if v is None else f"{v:.4f}"


def run_figure(run) -> Figure:
    """Penetration and contact force of a :class:`~hybrid_opt.validate.ValidationRun` over
    time, the period boundaries marked; the title compares the measured growth rate with
    ``rho(Phi)`` and ``rho(A_dis)``."""
    fig = Figure(figsize=(7, 5))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    t = np.asarray(run.t)
    ax1.plot(t, 1e3 * np.asarray(run.position), lw=1)
    ax1.set_ylabel("penetration (mm)" if run.k_e is not None else "link angle (mrad)")
    ax2.plot(t, -np.asarray(run.force), lw=1, color="C3")
    ax2.set_ylabel("contact force (N)")
    ax2.set_xlabel("t (s)")
    if t.size:
        for tb in np.arange(0.0, t[-1] + 1e-12, run.delta):
            for ax in (ax1, ax2):
                ax.axvline(tb, color="0.85", lw=0.5, zorder=0)
    if run.stop_at is not None:
        for ax in (ax1, ax2):
            ax.axvline(run.stop_at, color="k", ls="--", lw=0.8)
    ke = "free space" if run.k_e is None else f"k_e = {run.k_e:.4g} N/m"
    fig.suptitle(f"{run.model} on MuJoCo: n = {run.n_used:.3g}, {ke}, "
                 f"delay {run.delay_samples} samples\nmeasured rate {_g(run.growth_rate)}, "
                 f"rho(Phi) {_g(run.rho_phi)}, rho(A_dis) {_g(run.rho_adis)}"
                 + (f"; {run.stop} at {run.stop_at:.3g} s" if run.stop else ""), fontsize=9)
    return fig


def grid_figure(grid) -> Figure:
    """The predicted ``rho = 1`` boundary (``rho(Phi)``, else ``rho(A_dis)``) over the
    observed verdicts of a :class:`~hybrid_opt.validate.ValidationGrid` (o stable,
    x unstable; grey: within 3 % of rho = 1, not counted)."""
    ns, kes = np.asarray(grid.n, float), np.asarray(grid.k_e, float)
    R = np.array([np.nan if r.rho_predicted is None else r.rho_predicted
                  for r in grid.runs]).reshape(ns.size, kes.size)
    fig = Figure(figsize=(6.5, 4.5))
    ax = fig.subplots()
    if ns.size > 1 and kes.size > 1 and np.isfinite(R).any():
        im = ax.pcolormesh(kes, ns, np.log10(R), shading="nearest", cmap="coolwarm",
                           vmin=-1, vmax=1)
        ax.contour(kes, ns, R, levels=[1.0], colors="k")
        fig.colorbar(im, ax=ax, label="log10 predicted rho")
    for i, nv in enumerate(ns):
        for j, kv in enumerate(kes):
            r = grid.runs[i * kes.size + j]
            color = "0.5" if r.near_one else ("k" if r.observed_stable == r.predicted_stable
                                              else "m")
            ax.plot(kv, nv, "o" if r.observed_stable else "x", color=color, mfc="none", ms=7)
    if kes.size > 1 and kes.min() > 0:
        ax.set_xscale("log")
    ax.set_xlabel("k_e (N/m)")
    ax.set_ylabel("n")
    t = grid.table
    agree = t["agreement"]
    ax.set_title(f"{grid.model} on MuJoCo: observed (o stable, x unstable) vs predicted rho = 1"
                 f"\nagreement {'n/a' if agree is None else f'{100 * agree:.0f} %'} of "
                 f"{t['counted']} points ({t['skipped_near_one']} within 3 % of 1 skipped)",
                 fontsize=9)
    return fig
