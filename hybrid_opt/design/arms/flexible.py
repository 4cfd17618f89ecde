"""Moore-Penrose switching gain ``K_h`` for the N-DOF flexible-joint arm (5.82)-(5.111).

The one-period map with the free reset input ``edot_d`` (N values) is (5.82)-(5.85)::

    X_i(t_k + delta) = A_dis X_i(t_k) + B_dis edot_d,
    A_dis = S_ia E_a S_ai E_i,  B_dis = S_ia E_a B_ai,
    E_a = expm(A_a n delta),  E_i = expm(A_i (1 - n) delta),

``A_dis`` is 4N x 4N and ``B_dis`` 4N x N. The gain ``edot_d = K_h X_i(t_k)`` (N x 4N)
minimises ``|W (A_d - A_dis - B_dis K_h)|_F`` (3.57), i.e. ``K_h = pinv(W B_dis) W (A_d -
A_dis)`` (:func:`hybrid_opt.design.moore_penrose.least_squares_gain`):

* ``desired="passive"``: ``A_d = expm(A_des_passive delta)`` (5.89)-(5.92), ``W = I``;
* ``desired="rigid"``: ``A_d = diag(expm(A_des_rigid_block delta), 0)`` (5.99)-(5.103),
  ``W = C = [I 0]`` (5.105): only the 2N link states are matched (5.109);
* ``desired="combined"``: ``K_h = gamma K_h1 + (1 - gamma) K_h2`` (5.111), passive and
  rigid, default ``gamma = (1 - n)^2`` (6.21).

The matrices come from the matrix route (:func:`hybrid_opt.models.ndof.resolve.matrix_model`), the
exponentials from :func:`scipy.linalg.expm`. ``n = 0`` is refused here (``B_dis = 0``
there; the 1-DOF :func:`~hybrid_opt.design.moore_penrose.moore_penrose_gain` takes the limit).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from hybrid_opt.continuous.period_map import spectral_radius_of
from hybrid_opt.design.context import DesignError
from hybrid_opt.design.moore_penrose import combined_weight, least_squares_gain, to_switch_gain
from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.models.ndof.resolve import matrix_model

__all__ = ["FlexibleGain", "flexible_ndof_gain", "period_maps", "MODELS", "DESIRED"]

MODELS = ("flexible-ndof-linear", "flexible-ndof-nonlinear")
DESIRED = ("passive", "rigid", "combined")


@dataclass(frozen=True)
class FlexibleGain:
    """Result of :func:`flexible_ndof_gain`.

    Attributes
    ----------
    model, desired : str
    dof : int
    delta, n : float
    gamma : float or None
        Weight of the passive gain in (5.111) (``desired="combined"`` only).
    K_h : numpy.ndarray
        ``N x 4N`` gain on ``X_i(t_k)`` (5.96), (5.109), (5.111).
    K_switch : numpy.ndarray
        The same feedback on the state at the switch, ``K_h expm(-A_i (1 - n) delta)`` (3.94).
    A_dis, B_dis, A_d, A_closed : numpy.ndarray
        One-period maps; ``A_closed = A_dis + B_dis K_h`` (5.98), (5.110).
    spectral_radius_open, spectral_radius_closed, spectral_radius_desired : float
    values : dict
        Resolved parameters (N x N arrays, ``k_e`` included).
    """

    model: str
    desired: str
    dof: int
    delta: float
    n: float
    gamma: float | None
    K_h: np.ndarray
    K_switch: np.ndarray
    A_dis: np.ndarray
    B_dis: np.ndarray
    A_d: np.ndarray
    A_closed: np.ndarray
    spectral_radius_open: float
    spectral_radius_closed: float
    spectral_radius_desired: float
    values: dict


def period_maps(mats: dict[str, np.ndarray], *, delta: float, n: float) -> tuple[np.ndarray,
                                                                                  np.ndarray]:
    """``(A_dis, B_dis)`` of (5.83)-(5.84) from a model's float matrices.

    Parameters
    ----------
    mats : dict
        The model's float matrices (``A_i``, ``A_a``, ``S_ai``, ``B_ai``, ``S_ia``).
    delta, n : float
        Period (s) and admittance fraction.
    """
    Ea = scipy.linalg.expm(mats["A_a"] * (n * delta))
    Ei = scipy.linalg.expm(mats["A_i"] * ((1.0 - n) * delta))
    return mats["S_ia"] @ Ea @ mats["S_ai"] @ Ei, mats["S_ia"] @ Ea @ mats["B_ai"]


def _single(mats, desired, A_dis, B_dis, delta):
    if desired == "passive":
        A_d = scipy.linalg.expm(mats["A_des_passive"] * delta)  # (5.92)
        W = np.eye(A_dis.shape[0])
    else:
        block = scipy.linalg.expm(mats["A_des_rigid_block"] * delta)  # (5.103)
        A_d = np.zeros_like(A_dis)
        k = block.shape[0]
        A_d[:k, :k] = block  # (5.102)
        W = mats["C"]  # (5.105)
    return least_squares_gain(W @ B_dis, W @ A_d - W @ A_dis), A_d


def flexible_ndof_gain(model: str = "flexible-ndof-linear", *, delta: float, n: float,
                       k_e=None, desired: str = "passive", gamma: float | None = None,
                       dof: int | None = None, preset: str | None = None,
                       overrides: dict | None = None) -> FlexibleGain:
    """Moore-Penrose ``K_h`` of the N-DOF flexible arm at one point (module docstring).

    Parameters
    ----------
    model : {"flexible-ndof-linear", "flexible-ndof-nonlinear"}
    delta : float
        Period (s, > 0).
    n : float
        Admittance fraction in ``(0, 1]``.
    k_e : float, sequence or array, optional
        Environment stiffness: ``k_e I``, N diagonal values or an N x N PSD matrix
        (default: the model's).
    desired : {"passive", "rigid", "combined"}
    gamma : float, optional
        Weight in ``[0, 1]`` of the passive gain for ``"combined"`` (default ``(1 - n)^2``).
    dof : int, optional
        Number of joints (default 2).
    preset, overrides
        Parameter preset and overrides (``M``, ``K_m``, ``G`` ...).

    Returns
    -------
    FlexibleGain

    Raises
    ------
    DesignError
        Unknown model or desired behaviour, ``gamma`` out of range or without
        ``"combined"``, ``n = 0``.
    """
    if model not in MODELS:
        raise DesignError(f"the N-DOF flexible design is for {', '.join(MODELS)}; got {model!r}")
    if desired not in DESIRED:
        raise DesignError(f"desired must be one of {', '.join(DESIRED)}, got {desired!r}")
    if gamma is not None and desired != "combined":
        raise DesignError("gamma is only used with desired='combined' (5.111)")
    validate_inputs(delta=delta, n=n, k_e=None if k_e is None or np.ndim(k_e) else k_e)
    if float(n) <= 0.0:
        raise DesignError("n must be > 0 for the N-DOF flexible design (B_dis = 0 at n = 0)")
    delta, n = float(delta), float(n)
    mm = matrix_model(model, dof=dof, preset=preset, overrides=overrides, k_e=k_e)
    mats = mm.matrices
    A_dis, B_dis = period_maps(mats, delta=delta, n=n)
    g = None
    if desired == "combined":
        g = combined_weight(n, gamma)
        K1, _ = _single(mats, "passive", A_dis, B_dis, delta)
        K2, A_d = _single(mats, "rigid", A_dis, B_dis, delta)
        K = g * K1 + (1.0 - g) * K2  # (5.111)
    else:
        K, A_d = _single(mats, desired, A_dis, B_dis, delta)
    A_cl = A_dis + B_dis @ K  # (5.98), (5.110)
    return FlexibleGain(
        model=model, desired=desired, dof=mm.dof, delta=delta, n=n, gamma=g, K_h=K,
        K_switch=to_switch_gain(K, mats["A_i"], delta=delta, n=n), A_dis=A_dis, B_dis=B_dis,
        A_d=A_d, A_closed=A_cl, spectral_radius_open=spectral_radius_of(A_dis),
        spectral_radius_closed=spectral_radius_of(A_cl),
        spectral_radius_desired=spectral_radius_of(A_d), values=mm.values)
