"""Figures of stability maps: the spectral radius over an ``(n, k_e)`` grid and the stable
``k_e`` intervals of a boundary scan (what ``hybrid-opt stability --plot`` and ``boundary
--plot`` draw).

Each function returns a :class:`matplotlib.figure.Figure` (no pyplot state, no backend
switch); write it with :func:`hybrid_opt.figures.save_figure`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

__all__ = ["stability_map_figure", "boundary_figure"]


def stability_map_figure(model: str, n, k_e, rho, delta: float) -> Figure:
    """``log10 rho`` over ``(n, k_e)`` with the ``rho = 1`` contour (Theorem 2), or ``rho``
    along the one axis of more than one value.

    Parameters
    ----------
    model : str
        Model id (title).
    n, k_e : array_like
        Grid axes (1-D).
    rho : array_like
        Spectral radius of the one-period map (2.28), shape ``(len(n), len(k_e))``.
    delta : float
        Period in s (title).

    Returns
    -------
    matplotlib.figure.Figure
    """
    ns, kes, R = np.asarray(n, float), np.asarray(k_e, float), np.asarray(rho, float)
    fig = Figure(figsize=(6, 4.5))
    ax = fig.subplots()
    if ns.size > 1 and kes.size > 1:
        im = ax.pcolormesh(ns, kes, np.log10(R.T), shading="nearest", cmap="coolwarm",
                           vmin=-1, vmax=1)
        ax.contour(ns, kes, R.T, levels=[1.0], colors="k")
        fig.colorbar(im, ax=ax, label="log10 spectral radius")
        ax.set_xlabel("n")
    else:
        x = kes if kes.size > 1 else ns
        ax.plot(x, R.ravel())
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xlabel("k_e [N/m]" if kes.size > 1 else "n")
    if kes.size > 1 and np.all(kes > 0):
        if ns.size > 1:
            ax.set_yscale("log")
            ax.set_ylabel("k_e [N/m]")
        else:
            ax.set_xscale("log")
    ax.set_title(f"{model}: stability, delta = {delta:g} s")
    return fig


def boundary_figure(model: str, boundaries: Sequence, lo: float, hi: float,
                    delta: float) -> Figure:
    """The stable ``k_e`` intervals (green) and ``rho = 1`` crossings (dots) per ``n``.

    Parameters
    ----------
    model : str
        Model id (title).
    boundaries : sequence of hybrid_opt.analysis.stability.Boundary
        One per ``n`` (:func:`hybrid_opt.analysis.stability.boundary`).
    lo, hi : float
        The scanned ``k_e`` range.
    delta : float
        Period in s (title).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(6, 4.5))
    ax = fig.subplots()
    for b in boundaries:
        for a, c in b.stable_intervals:
            ax.plot([b.n, b.n], [max(a, lo if lo > 0 else 1e-12), c], color="tab:green", lw=2)
        if b.crossings:
            ax.plot([b.n] * len(b.crossings), b.crossings, "k.", ms=3)
    ax.set_yscale("log")
    ax.set_xlabel("n")
    ax.set_ylabel("k_e [N/m]")
    ax.set_title(f"{model}: stable k_e (green), delta = {delta:g} s")
    return fig
