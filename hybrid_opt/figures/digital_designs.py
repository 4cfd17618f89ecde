"""Figure of a design on the digital loop beside the continuous design applied to it
(``hybrid-opt design MODEL --sample-time T_S [--delay T_D] --plot FILE``; matplotlib,
Agg-safe)."""

from __future__ import annotations

import numpy as np

from hybrid_opt.figures import subplots

__all__ = ["digital_design_figure", "PARAMETERS", "CLIP"]

#: the designed parameter drawn in the third panel, per JSON key
PARAMETERS = {"gamma": "gamma of (5.111)", "k_pa": "K_pa (6.20)", "k_max": "k_max (N/m)"}


#: tracking values above this are drawn at it (a diverging loop's tracking is astronomic)
CLIP = 1e3


def _positive(v) -> np.ndarray:
    a = np.asarray([np.inf if x is None else x for x in v], dtype=float)  # null: diverges
    return np.minimum(np.where(a > 0, a, np.nan), CLIP)


def digital_design_figure(doc: dict, x: str = "n"):
    """``rho(Phi)`` and the tracking on ``Phi`` of the digital design and of the continuous
    design applied to the digital loop, against ``x`` (a key of each point of
    ``doc["points"]``, whose ``"digital"`` and ``"continuous_applied"`` hold
    ``spectral_radius`` and ``tracking``); a third panel draws the designed parameter
    (:data:`PARAMETERS`) where the points carry one.  Returns the matplotlib Figure.

    Parameters
    ----------
    doc : dict
        The JSON document of a digital design (``points`` with ``digital`` and
        ``continuous_applied``).
    x : str
        The key of each point drawn on the horizontal axis (``"n"`` or ``"k_e"``).
    """
    pts = doc["points"]
    xs = np.array([p[x] for p in pts], dtype=float)
    par = next((k for k in PARAMETERS if k in pts[0]["digital"]), None)
    fig, axs = subplots(1, 3 if par else 2, figsize=(12 if par else 8.5, 3.8))
    order = np.argsort(xs, kind="stable")
    for ax, key, label in ((axs[0], "spectral_radius", "rho(Phi)"),
                           (axs[1], "tracking", f"tracking on Phi (clipped at {CLIP:g})")):
        for side, style, name in (("digital", "o-", "designed on Phi"),
                                  ("continuous_applied", "s--", "continuous design on Phi")):
            ax.semilogy(xs[order], _positive([pts[i][side][key] for i in order])
                        if key == "tracking" else
                        np.array([pts[i][side][key] for i in order], dtype=float),
                        style, label=name)
        if key == "spectral_radius":
            ax.axhline(1.0, color="k", lw=0.7)
        ax.set(xlabel=x, ylabel=label)
        ax.legend(fontsize=8)
    if par:
        ax = axs[2]
        for side, style in (("digital", "o-"), ("continuous_applied", "s--")):
            ax.plot(xs[order], [pts[i][side][par] for i in order], style, label=side)
        ax.set(xlabel=x, ylabel=PARAMETERS[par])
        ax.legend(fontsize=8)
    fig.suptitle(f"{doc['model']} --method {doc['method']}: digital loop T_s="
                 f"{doc['sample_time']:g} s, delay {doc['delay']:g} s, delta {doc['delta']:g} s",
                 fontsize=9)
    fig.tight_layout()
    return fig
