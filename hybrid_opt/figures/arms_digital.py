"""The arm's digital stability maps (:mod:`hybrid_opt.report.arms_digital`): ``rho`` over
``(n, k_e)`` for the continuous loop beside the digital loop at each sensor delay, and the
critical-delay map."""

from __future__ import annotations

import numpy as np
from matplotlib import colors

from hybrid_opt.figures import subplots

__all__ = ["arm_digital_figure"]


def arm_digital_figure(n, k_e, continuous, digital: dict, critical, *, title: str,
                       delay_cap: int):
    """``rho`` maps (log colour, the ``rho = 1`` contour in black) of the continuous loop
    (``continuous``, ``(len(n), len(k_e))``) and of the digital loop per delay in samples
    (``digital``: ``{d: map}``), and the critical delay (samples, ``-1``: unstable without
    delay; ``delay_cap``: stable up to the cap).

    Parameters
    ----------
    n : array_like
        The grid's ``n`` values (rows of the maps).
    k_e : array_like
        The grid's stiffnesses along z (N/m, columns of the maps, log axis).
    continuous : array_like
        ``rho(A_dis)`` of the continuous loop, ``(len(n), len(k_e))``.
    digital : dict
        ``{d: map}``: ``rho(Phi)`` per delay ``d`` in samples, each ``(len(n), len(k_e))``.
    critical : array_like
        The critical delay in samples per grid point, ``(len(n), len(k_e))``.
    title : str
        The figure's title.
    delay_cap : int
        The largest delay searched (samples): top of the critical-delay colour scale.
    """
    panels = [("continuous (A_dis)", continuous)] + [
        (f"digital, delay {d} sample{'s' if d != 1 else ''}", m) for d, m in digital.items()]
    fig, axes = subplots(1, len(panels) + 1, figsize=(3.2 * (len(panels) + 1), 3.4),
                         squeeze=False)
    axes = axes[0]
    ke, nn = np.asarray(k_e, float), np.asarray(n, float)
    norm = colors.LogNorm(0.1, 10.0)
    for ax, (name, m) in zip(axes, panels, strict=False):
        r = np.clip(np.where(np.isfinite(m), m, 10.0), 0.1, 10.0)
        im = ax.pcolormesh(ke, nn, r, norm=norm, cmap="RdYlGn_r", shading="nearest")
        if np.nanmin(r) < 1 < np.nanmax(r) and min(r.shape) > 1:
            ax.contour(ke, nn, r, levels=[1.0], colors="k", linewidths=1.2)
        ax.set(xscale="log", xlabel="k_e along z (N/m)", ylabel="n", title=name)
        ax.title.set_fontsize(9)
    fig.colorbar(im, ax=axes[len(panels) - 1], label="rho")
    ax = axes[-1]
    cm = ax.pcolormesh(ke, nn, np.asarray(critical, float), cmap="viridis",
                       vmin=-1, vmax=delay_cap, shading="nearest")
    ax.set(xscale="log", xlabel="k_e along z (N/m)", ylabel="n",
           title=f"critical delay (samples; -1 unstable, {delay_cap} = cap)")
    ax.title.set_fontsize(9)
    fig.colorbar(cm, ax=ax)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig
