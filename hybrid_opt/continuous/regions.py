"""Facts of a stability map on a grid: stable area, edges, connected regions, crossings.

A map is ``rho[i, j]`` of the one-period map (2.28) at ``(n[i], k_e[j])`` on a grid uniform
in ``n`` and ``log k_e`` (:func:`hybrid_opt.analysis.stability.stability_map`); ``stable = rho < 1``
(Theorem 2).  These are grid quantities: windows narrower than the grid spacing are not
resolved (the exact crossings at one ``n`` come from
:func:`hybrid_opt.analysis.stability.boundary`).
Used by the thesis's stability figures (:mod:`hybrid_opt.figures.stability`).
"""

from __future__ import annotations

import numpy as np
import scipy.ndimage
import scipy.optimize

from symbolic.numeric import mode_stability, numeric_model

__all__ = ["admittance_limit", "area", "n_edge", "components", "detached", "crossings_per_n"]


def admittance_limit(model: str, preset: str | None, lo: float, hi: float,
                     **params) -> float | None:
    """Smallest k_e in ``[lo, hi]`` at which the admittance mode ``A_a`` alone is not Hurwitz.

    The admittance closed loop (2.9), (2.16) of ``model`` (``rigid-1dof``) without
    switching: a log-spaced scan of ``max Re eig A_a`` then ``brentq`` on the first sign
    change.

    Parameters
    ----------
    model : str
        Model id with an admittance mode and ``k_e``.
    preset : str
        Parameter preset, ``"2.33"`` or ``"3.26"``.
    lo, hi : float
        Stiffness range in N/m.
    **params
        Parameter overrides.

    Returns
    -------
    float or None
        The stiffness in N/m, or None if ``A_a`` is Hurwitz on the whole range.
    """
    def x(k: float) -> float:
        _, _, mats = numeric_model(model, preset=preset, overrides={**params, "k_e": k})
        return mode_stability(mats)["admittance"]["max_real_part"]

    ks = np.geomspace(lo, hi, 57)
    xs = [x(float(k)) for k in ks]
    for j in range(len(ks) - 1):
        if xs[j] < 0 <= xs[j + 1]:
            return float(scipy.optimize.brentq(x, ks[j], ks[j + 1], rtol=1e-12))
    return None


def area(stable: np.ndarray) -> float:
    """Stable fraction of the (n, log k_e) window (uniform in both on the grids)."""
    return float(np.mean(stable))


def n_edge(stable: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Per k_e column: the largest grid n with ``[0, n]`` stable (-inf if n = 0 is not).

    Parameters
    ----------
    stable : numpy.ndarray
        Boolean ``(len(n), len(k_e))`` map.
    n : numpy.ndarray
        The grid's n, increasing.
    """
    bad = ~stable
    first_bad = np.where(bad.any(axis=0), bad.argmax(axis=0), n.size)
    return np.where(first_bad > 0, n[np.maximum(first_bad - 1, 0)], -np.inf)


def components(mask: np.ndarray) -> int:
    """Connected components of a grid set (8-neighbourhood)."""
    return int(scipy.ndimage.label(mask, structure=np.ones((3, 3)))[1])


def detached(unstable: np.ndarray, ke: np.ndarray, split: float) -> dict:
    """Unstable components (8-neighbourhood): the largest, and where the others lie in k_e
    (how many start above ``split``, N/m; stable components in all and above ``split``).

    Parameters
    ----------
    unstable : numpy.ndarray
        Boolean ``(len(n), len(k_e))`` map.
    ke : numpy.ndarray
        The grid's k_e (N/m).
    split : float
        Stiffness (N/m) above which components are counted separately.
    """
    lab, count = scipy.ndimage.label(unstable, structure=np.ones((3, 3)))
    out = {"components": int(count), "main_ke": [None, None], "detached_min_ke": None,
           "detached_above_split": 0,
           "stable_components": components(~unstable),
           "stable_components_above_split": components(~unstable[:, ke > split])}
    if count == 0:
        return out
    sizes = np.bincount(lab.ravel())[1:]
    main = int(np.argmax(sizes)) + 1
    cols = np.flatnonzero((lab == main).any(axis=0))
    out["main_ke"] = [float(ke[cols[0]]), float(ke[cols[-1]])]
    lows = []
    for c in range(1, count + 1):
        if c == main:
            continue
        lo = float(ke[np.flatnonzero((lab == c).any(axis=0))[0]])
        lows.append(lo)
        out["detached_above_split"] += int(lo > split)
    out["detached_min_ke"] = min(lows) if lows else None
    return out


def crossings_per_n(rho: np.ndarray) -> np.ndarray:
    """Per n row: sign changes of ``rho - 1`` along the k_e grid."""
    s = rho < 1
    return (s[:, 1:] != s[:, :-1]).sum(axis=1)
