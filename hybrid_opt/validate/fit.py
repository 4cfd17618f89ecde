"""The measured per-period growth rate of the error, fitted on period-boundary states.

At the period boundaries ``t_j = j delta`` the loop state ``S_j`` (the plant's positions and
velocities as MuJoCo has them, and the controller's sensor FIFO, the states ``Phi`` acts on,
:func:`hybrid_opt.digital.lifted.active_states`) obeys ``S_{j+1} - S* = Phi (S_j - S*)``
where the loop is linear (in contact, no saturation). The differences ``D_j = S_{j+1} - S_j``
remove the unknown fixed point ``S*``: ``D_{j+1} = Phi D_j``. :func:`growth_rate` fits that
map by least squares on the measured ``D_j`` (each state scaled by its spread, the fit
truncated to the rank the data carry, as in dynamic mode decomposition) and returns the
largest modulus of its eigenvalues: the measured counterpart of ``rho(Phi)``.
:func:`norm_rate` is the cruder ``(|D_last| / |D_first|)^(1/(J-1))``, shown beside it.

The fit uses the boundaries up to the last one before contact was lost, and stops where
the error has decayed to the floor of double precision (``FLOOR`` of its start).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["FLOOR", "Fit", "growth_rate", "norm_rate"]

#: the error is fitted while ``|D_j|`` stays above this fraction of ``|D_0|`` (rounding below)
FLOOR = 1e-9
#: singular values below this fraction of the largest are dropped: the data's rank, above
#: the second-order (nonlinear) residue of an arm's run (1e-8 keeps spurious modes there)
RANK_TOL = 1e-6


class Fit(dict):
    """``rate`` (the largest eigenvalue modulus), ``eigenvalues``, ``periods`` used, ``rank``,
    ``norm_rate``; a dict (JSON-ready)."""


def _window(S: np.ndarray) -> np.ndarray:
    D = np.diff(S, axis=0)
    if len(D) == 0:
        return D
    scale = np.linalg.norm(D, axis=1)
    top = scale[0] if scale[0] > 0 else scale.max()
    keep = len(D)
    below = np.nonzero(scale < FLOOR * top)[0]
    if below.size:
        keep = int(below[0])
    return D[:keep]


def growth_rate(S) -> Fit:
    """The fitted per-period growth rate of the period-boundary states ``S`` (``(J, N)``,
    one row per boundary; module doc)."""
    S = np.asarray(S, dtype=float)
    D = _window(S)
    if len(D) < 3:
        return Fit(rate=math.nan, eigenvalues=[], periods=int(len(D)), rank=0,
                   norm_rate=math.nan)
    spread = np.abs(D).max(axis=0)
    live = spread > 1e-300
    Dn = D[:, live] / spread[live]
    X0, X1 = Dn[:-1].T, Dn[1:].T
    U, sv, Vt = np.linalg.svd(X0, full_matrices=False)
    r = int(np.sum(sv > RANK_TOL * sv[0]))
    r = max(1, min(r, X0.shape[1] - 1)) if X0.shape[1] > 1 else 1
    U, sv, V = U[:, :r], sv[:r], Vt[:r].T
    A = U.T @ X1 @ V / sv
    ev = np.linalg.eigvals(A)
    order = np.argsort(-np.abs(ev))
    return Fit(rate=float(np.abs(ev).max()), eigenvalues=[[float(e.real), float(e.imag)]
                                                          for e in ev[order]],
               periods=int(len(D)), rank=r, norm_rate=norm_rate(D))


def norm_rate(D) -> float:
    """``(|D_last| / |D_first|)^(1/(J-1))`` of the differences ``D`` (module doc)."""
    D = np.asarray(D, dtype=float)
    if len(D) < 2:
        return math.nan
    a, b = np.linalg.norm(D[0]), np.linalg.norm(D[-1])
    if a == 0 or b == 0:
        return math.nan
    return float((b / a) ** (1.0 / (len(D) - 1)))
