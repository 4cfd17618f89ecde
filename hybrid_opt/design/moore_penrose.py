"""Moore-Penrose switching gain ``K_h`` (3.56)-(3.60), (5.94)-(5.98), (5.106)-(5.111).

``edot_d = K_h X_i(t_k)`` minimises ``|W X_des(t_k + delta) - W X_i(t_k + delta)|`` over one
period, i.e. ``K_h = pinv(W B_dis) (W A_d - W A_dis)`` with ``W = I`` (3.58), (5.96) or
``W = C = [I 0]`` (5.109).  ``pinv`` is applied as a least-squares solve
(:func:`numpy.linalg.lstsq`, SVD based) rather than by forming ``(B^T B)^-1 B^T``.

Behaviour at ``n = 0``
----------------------
``B_dis = S_ia B_ai = 0`` (``B_ai`` lies in the null space of ``S_ia``), so (3.58) is 0/0
or c/0:

* expand in ``n`` about 0 with the exact Taylor coefficients (``E_a = expm(A_a n delta)``,
  ``E_i = expm(A_i (1 - n) delta)``, Leibniz rule)::

      d^k B_dis / dn^k (0) = S_ia (A_a delta)^k B_ai
      d^k A_dis / dn^k (0) = sum_j C(k, j) S_ia (A_a delta)^(k-j) S_ai (-A_i delta)^j E_i(0)

  and let ``k`` be the lowest order with ``W d^k B_dis/dn^k != 0`` (``k = 2`` for
  ``rigid-1dof-pd``, whose ``S_ia A_a B_ai`` is 0);
* if ``W (A_d - A_dis)`` vanishes to the orders below ``k`` (as for the passive desired
  (5.89) = ``A_i`` (5.65), and for ``rigid-1dof-pd`` with ``m_hat = m``, where ``A_i`` is
  the ideal (3.51)), the limit exists (L'Hopital):
  ``K_h(0) = pinv(W B^(k)) (-W A_dis^(k))``.  It is returned, with ``limit=True``;
* otherwise (``desired="rigid"`` on ``flexible-1dof-pd``, as the thesis says after (5.110),
  or ``rigid-1dof-pd`` with ``m_hat != m``) ``K_h ~ c / n^k`` grows without bound and
  :class:`UnboundedGainError` is raised (one line).  For ``n > 0`` the (possibly huge)
  finite gain is returned; below ``n ~ 1e-6`` it carries a relative rounding error of about
  ``1e-16 / n^k`` from the difference ``A_d - A_dis``.

Gain at the switch (3.94)
-------------------------
``K_h`` multiplies the state at the *start* of the period, ``X_i(t_k)`` (3.93).  A
controller resets at the switch ``t_k + (1 - n) delta`` and has the state of that instant;
with ``F_ext = 0`` it is ``X_i(t_k + (1 - n) delta) = expm(A_i (1 - n) delta) X_i(t_k)``,
so the same input is (3.94), (6.16)::

    edot_d = K_switch X_i(t_k + (1 - n) delta),  K_switch = K_h expm(-A_i (1 - n) delta)

This is the gain :func:`hybrid_opt.simulate.simulate` expects as ``k_h`` (it multiplies the
state at the switch): :func:`switch_gain`, field ``K_switch`` of the result.  At ``n = 1``
``K_switch = K_h``.  ``A_i`` is that of the design point (``k_e`` included); where the
environment of a run differs from the design's ``k_e``, or ``F_ext != 0`` during the
impedance phase, the forced part of the state differs and the conversion is the thesis's
(3.94), not an identity of the two feedbacks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from hybrid_opt.design.context import DesignError, context, point_matrices, resolve_desired
from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.runtime.jsonable import float_list

__all__ = ["MoorePenroseGain", "UnboundedGainError", "moore_penrose_gain", "least_squares_gain",
           "combined_weight",
           "switch_gain", "to_switch_gain", "gain_at_point"]

#: relative size of ``W (A_d - A_dis(0))`` below which the ``n -> 0`` limit is taken to exist
ZERO_RESIDUAL_TOL = 1e-9


class UnboundedGainError(DesignError):
    """``K_h`` has no finite limit as ``n -> 0`` (``B_dis -> 0`` while ``A_d != A_dis``)."""


@dataclass(frozen=True)
class MoorePenroseGain:
    """Result of :func:`moore_penrose_gain`.

    Attributes
    ----------
    model, desired : str
        Model id and desired behaviour (``"rigid"``, ``"passive"``, ``"combined"``).
    delta, n, k_e : float
        Period, admittance fraction and environment stiffness.
    gamma : float or None
        Weight of ``K_h1`` (passive) in (5.111); None unless ``desired="combined"``.
    K_h : numpy.ndarray
        ``1 x nx`` gain (3.58), (5.96), (5.109) or (5.111), on ``X_i(t_k)`` (3.93).
    B_dis : numpy.ndarray
        ``nx`` vector (3.47), (5.84).
    A_dis, A_d, A_closed : numpy.ndarray
        One-period maps (3.46); desired (3.53), (5.92), (5.102) (for ``"combined"`` the rigid
        one, the behaviour the combination aims at); closed loop ``A_dis + B_dis K_h``
        (3.60), (5.98), (5.110).
    spectral_radius_closed, spectral_radius_desired, spectral_radius_open : float
        ``rho(A_closed)``, ``rho(A_d)``, ``rho(A_dis)`` (Theorem 2: stable iff < 1).
    limit : bool
        True where ``K_h`` is the ``n -> 0`` limit (``B_dis = 0`` exactly at ``n = 0``).
    params : dict
        Model parameter values used (without ``k_e``).
    K_switch : numpy.ndarray
        ``1 x nx`` gain on the state at the switch, ``K_h expm(-A_i (1 - n) delta)`` (3.94):
        the ``k_h`` of :func:`hybrid_opt.simulate.simulate` (module docstring).
    """

    model: str
    desired: str
    delta: float
    n: float
    k_e: float
    gamma: float | None
    K_h: np.ndarray
    B_dis: np.ndarray
    A_dis: np.ndarray
    A_d: np.ndarray
    A_closed: np.ndarray
    spectral_radius_closed: float
    spectral_radius_desired: float
    spectral_radius_open: float
    limit: bool
    params: dict
    K_switch: np.ndarray

    def to_dict(self) -> dict:
        """The JSON row of ``hybrid-opt design --method moore-penrose`` (lists of floats)."""
        return {"n": self.n, "k_e": self.k_e, "K_h": float_list(self.K_h.reshape(-1)),
                "K_switch": float_list(self.K_switch.reshape(-1)),  # (3.94): simulate's --k-h
                "B_dis": float_list(self.B_dis.reshape(-1)), "A_dis": float_list(self.A_dis),
                "A_d": float_list(self.A_d),
                "spectral_radius_closed": self.spectral_radius_closed,
                "spectral_radius_desired": self.spectral_radius_desired,
                "spectral_radius_open": self.spectral_radius_open, "gamma": self.gamma,
                "limit": self.limit}

    def to_statespace(self, closed: bool = False):
        """The one-period map as a discrete ``control.StateSpace``, ``dt = delta``: open
        (``A_dis``, input ``B_dis``) or ``closed`` (``A_closed``, no input)
        (:func:`hybrid_opt.models.interop.to_statespace`; needs python-control)."""
        from hybrid_opt.models.interop import to_statespace

        return to_statespace(self, closed=closed)


def to_switch_gain(K_h, A_i, *, delta: float, n: float) -> np.ndarray:
    """``K_h expm(-A_i (1 - n) delta)`` (3.94): ``K_h`` of ``X_i(t_k)`` as the gain on
    ``X_i(t_k + (1 - n) delta)``, for given matrices (``K_h`` ``m x nx``, ``A_i`` ``nx x nx``).

    Parameters
    ----------
    K_h : array_like
        ``m x nx`` gain on ``X_i(t_k)``.
    A_i : array_like
        ``nx x nx`` impedance matrix of the design point.
    delta, n : float
        Period (s) and admittance fraction: the impedance phase lasts ``(1 - n) delta``.

    Returns
    -------
    numpy.ndarray
        ``m x nx`` (``K_h`` itself, as a float copy, at ``n = 1``).
    """
    K = np.atleast_2d(np.asarray(K_h, dtype=float))
    A = np.asarray(A_i, dtype=float)
    t = (1.0 - float(n)) * float(delta)
    if K.shape[1] != A.shape[0]:
        raise DesignError(f"K_h has {K.shape[1]} columns, A_i is {A.shape[0]} x {A.shape[1]}")
    if t == 0.0:
        return K.copy()
    return K @ scipy.linalg.expm(-A * t)


def switch_gain(model, K_h, *, delta: float, n: float, k_e: float, preset: str | None = None,
                **params) -> np.ndarray:
    """The switch-time form (3.94) of a gain ``K_h`` on ``X_i(t_k)``: ``K_h expm(-A_i (1 - n)
    delta)``, the gain to pass as ``k_h`` to :func:`hybrid_opt.simulate.simulate`.

    Parameters
    ----------
    model : str or model object
        Model of the design (``"rigid-1dof-pd"``, ``"flexible-1dof-pd"``).
    K_h : array_like
        ``1 x nx`` gain of (3.59), (5.96), (5.109), (5.111) (e.g. ``moore_penrose_gain(...).K_h``).
    delta, n, k_e : float
        The design point (``A_i`` is taken at ``k_e``).
    preset : str, optional
        Parameter preset.
    **params
        Model parameter overrides.

    Returns
    -------
    numpy.ndarray
        ``1 x nx`` ``K_switch`` (``K_h`` at ``n = 1``).
    """
    validate_inputs(delta=delta, n=n, k_e=k_e)
    ctx = context(model, preset, params)
    A_i = np.asarray(ctx.mf.matrices(ctx.p(k_e))["A_i"], dtype=float)
    return to_switch_gain(K_h, A_i, delta=delta, n=n)


def combined_weight(n: float, gamma=None) -> float:
    """The weight ``gamma`` of the passive gain in ``K_h = gamma K_h1 + (1 - gamma) K_h2``
    (5.111): ``gamma`` itself (checked to lie in [0, 1]) or the default ``(1 - n)^2`` (6.21).

    Parameters
    ----------
    n : float
        Admittance fraction (for the default).
    gamma : float, optional
        The weight; default ``(1 - n)^2``.
    """
    g = (1.0 - float(n)) ** 2 if gamma is None else gamma
    try:
        g = float(g)
    except (TypeError, ValueError):
        raise DesignError(f"gamma must be a number in [0, 1], got {gamma!r}") from None
    if not 0.0 <= g <= 1.0:
        raise DesignError(f"gamma must lie in [0, 1] (5.111), got {g:g}")
    return g


def _rho(A: np.ndarray) -> float:
    return float(np.abs(np.linalg.eigvals(A)).max())


def least_squares_gain(B: np.ndarray, D: np.ndarray) -> np.ndarray:
    """``pinv(B) D`` by an SVD least-squares solve (3.57): the minimum-norm minimiser of
    ``|B K - D|_F``.

    Parameters
    ----------
    B : numpy.ndarray
        ``r x m`` input matrix (``W B_dis``).
    D : numpy.ndarray
        ``r x nx`` right-hand side (``W (A_d - A_dis)``).

    Returns
    -------
    numpy.ndarray
        ``m x nx`` gain.
    """
    B = np.asarray(B, dtype=float).reshape(np.shape(D)[0], -1)
    return np.linalg.lstsq(B, np.asarray(D, dtype=float), rcond=None)[0]


def _norm(M) -> float:
    return float(np.abs(np.asarray(M)).sum())


def _taylor(ctx, k_e: float, delta: float, order: int) -> tuple[list, list, list, list]:
    """``d^k A_dis/dn^k``, ``d^k B_dis/dn^k`` at ``n = 0`` (``k = 0..order``) and the sizes
    of the terms they are summed from (for a relative zero test)."""
    M = ctx.mf.matrices(ctx.p(k_e))
    Aa, Ai = M["A_a"] * delta, M["A_i"] * delta
    S_ia, S_ai, B_ai = M["S_ia"], M["S_ai"], M["B_ai"]
    Ei = scipy.linalg.expm(Ai)
    pa = [np.eye(Aa.shape[0])]
    pi = [np.eye(Ai.shape[0])]
    for _ in range(order):
        pa.append(pa[-1] @ Aa)
        pi.append(pi[-1] @ -Ai)
    dB = [S_ia @ pa[k] @ B_ai for k in range(order + 1)]
    sB = [_norm(S_ia) * _norm(pa[k]) * _norm(B_ai) for k in range(order + 1)]
    dA, sA = [], []
    for k in range(order + 1):
        terms = [math.comb(k, j) * (S_ia @ pa[k - j] @ S_ai @ pi[j] @ Ei) for j in range(k + 1)]
        dA.append(sum(terms))
        sA.append(sum(math.comb(k, j) * _norm(S_ia) * _norm(pa[k - j]) * _norm(S_ai)
                      * _norm(pi[j]) * _norm(Ei) for j in range(k + 1)))
    return dA, dB, sA, sB


def gain_at_point(m: dict, desired: str, ctx, n: float, k_e: float,
            delta: float) -> tuple[np.ndarray, bool]:
    """``(K_h, limit)`` for a non-combined desired behaviour at one point (3.58), (5.96),
    (5.109), with the ``n = 0`` limit rule; ``m`` holds ``A_dis, B_dis, A_d, W`` of
    :func:`hybrid_opt.design.context.point_matrices` and ``ctx`` is the resolved loop.

    Parameters
    ----------
    m : dict
        ``A_dis``, ``B_dis``, ``A_d``, ``W`` at the point.
    desired : {"passive", "rigid"}
        Desired behaviour (its ``W`` and ``A_d`` are in ``m``).
    ctx : hybrid_opt.models.loop.Loop
        The resolved loop (for the Taylor coefficients at ``n = 0``).
    n, k_e, delta : float
        The design point.
    """
    W = m["W"]
    B = W @ m["B_dis"]
    D = W @ m["A_d"] - W @ m["A_dis"]
    if n > 0:
        return least_squares_gain(B, D), False
    order = m["A_dis"].shape[0] + 1
    dA, dB, sA, sB = _taylor(ctx, k_e, delta, order)
    nw = _norm(W)
    for k in range(order + 1):
        if k == 0:
            Dk, sD = W @ m["A_d"] - W @ dA[0], nw * (_norm(m["A_d"]) + sA[0])
        else:
            Dk, sD = -(W @ dA[k]), nw * sA[k]
        Bk = W @ dB[k]
        if k > 0 and _norm(Bk) > ZERO_RESIDUAL_TOL * nw * sB[k]:
            return least_squares_gain(Bk, Dk), True
        if _norm(Dk) > ZERO_RESIDUAL_TOL * sD:
            raise UnboundedGainError(
                f"K_h of {ctx.model_id} (desired {desired}) is unbounded as n -> 0: "
                f"W(A_d - A_dis) = O(n^{k}) while B_dis -> 0 faster (thesis after (5.110)); "
                "use n > 0")
    raise UnboundedGainError(f"K_h of {ctx.model_id} has no limit at n = 0: B_dis vanishes "
                             f"to order {order}")


def moore_penrose_gain(model, *, delta: float, n: float, k_e: float, desired: str | None = None,
                       gamma: float | None = None, preset: str | None = None,
                       **params) -> MoorePenroseGain:
    """Moore-Penrose switching gain ``K_h`` at one point ``(delta, n, k_e)``.

    Parameters
    ----------
    model : str or model object
        ``"rigid-1dof-pd"`` (3.51)-(3.60) or ``"flexible-1dof-pd"`` (5.82)-(5.111).
    delta : float
        Period in s (> 0).
    n : float
        Admittance fraction in ``[0, 1]``.
    k_e : float
        Environment stiffness (>= 0, N/m).
    desired : {None, "passive", "rigid", "combined"}, optional
        Desired behaviour; None is the model default (``"passive"`` (5.89) for the flexible
        model, ``A_des`` (3.51) - called ``"rigid"`` - for the rigid one).  ``"combined"``
        is ``gamma K_h1 + (1 - gamma) K_h2`` (5.111).
    gamma : float, optional
        Weight in ``[0, 1]`` for ``"combined"``; default ``(1 - n)^2`` (6.21).
    preset : str, optional
        Parameter preset (e.g. ``"3.26"``, ``"5.58"``).
    **params
        Model parameter overrides (e.g. ``m=2.0``).

    Returns
    -------
    MoorePenroseGain

    Raises
    ------
    DesignError
        Invalid model, desired behaviour or gamma.
    UnboundedGainError
        At ``n = 0`` where ``K_h`` has no finite limit (see module docstring).
    hybrid_opt.continuous.period_map.StabilityInputError
        ``delta``, ``n`` or ``k_e`` out of range.

    Examples
    --------
    The rigid PD model at preset (3.26): the gain (3.58) brings the closed loop's
    spectral radius to that of the desired behaviour (3.53).

    >>> g = moore_penrose_gain("rigid-1dof-pd", delta=0.05, n=0.5, k_e=100, preset="3.26")
    >>> g.K_h.round(4)
    array([[-3.8616,  0.6699]])
    >>> round(g.spectral_radius_closed, 4), round(g.spectral_radius_desired, 4)
    (0.7047, 0.7047)
    """
    desired = resolve_desired(model, desired)
    if gamma is not None and desired != "combined":
        raise DesignError("gamma is only used with desired='combined' (5.111)")
    ctx = context(model, preset, params)
    if desired == "combined":
        g = combined_weight(n, gamma)
        mp = point_matrices(ctx, "passive", delta=delta, n=n, k_e=k_e)
        mr = point_matrices(ctx, "rigid", delta=delta, n=n, k_e=k_e)
        K1, l1 = gain_at_point(mp, "passive", ctx, float(n), k_e, delta) if g > 0 else (0.0, False)
        K2, l2 = gain_at_point(mr, "rigid", ctx, float(n), k_e, delta) if g < 1 else (0.0, False)
        K = g * K1 + (1.0 - g) * K2  # (5.111)
        m, limit = mr, l1 or l2
    else:
        g = None
        m = point_matrices(ctx, desired, delta=delta, n=n, k_e=k_e)
        K, limit = gain_at_point(m, desired, ctx, float(n), k_e, delta)
    K = np.asarray(K, dtype=float).reshape(1, -1)
    A_dis, B_dis, A_d = m["A_dis"], m["B_dis"].reshape(-1), m["A_d"]
    A_cl = A_dis + np.outer(B_dis, K)  # (3.60), (5.98), (5.110)
    A_i = np.asarray(ctx.mf.matrices(ctx.p(k_e))["A_i"], dtype=float)
    return MoorePenroseGain(
        model=ctx.model_id, desired=desired, delta=float(delta), n=float(n), k_e=float(k_e),
        gamma=g, K_h=K, B_dis=B_dis, A_dis=A_dis, A_d=A_d, A_closed=A_cl,
        spectral_radius_closed=_rho(A_cl), spectral_radius_desired=_rho(A_d),
        spectral_radius_open=_rho(A_dis), limit=limit, params=dict(ctx.values),
        K_switch=to_switch_gain(K, A_i, delta=delta, n=n))
