"""The one-period map of the switched loop and its discrete equivalent system (DES).

One period delta runs impedance for (1 - n) delta, then admittance for n delta (2.13):

    A_dis = S_ia expm(A_a n delta) S_ai expm(A_i (1 - n) delta)          (2.28), (3.46)
    B_dis = S_ia expm(A_a n delta) B_ai                                  (3.47)

``B_dis`` exists where the model has a free reset input (``B_ai``); for the measured-force
models only the homogeneous part (the terms in ``u``, not those in ``F_ext``) is built.
The DES (2.31) is ``A_eq = logm(A_dis) / delta`` with eigenvalues (2.32)
``lambda_eq = (ln|lambda| + i arg lambda) / delta``; by Theorem 2 the loop is stable iff
the spectral radius of ``A_dis`` is below one.  The convex model (3.23) is one LTI system
``A``: its test is Hurwitz, ``max Re eig(A) < 0``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg

from hybrid_opt.models.bridge import ModelFunction
from hybrid_opt.models.inputs import validate_inputs
from hybrid_opt.numerics.expm import expm
from symbolic.errors import HybridOptError

__all__ = [
    "period_function",
    "spectral_radius_of",
    "discrete_equivalent",
    "DES",
]


@functools.lru_cache(maxsize=32)
def period_function(mf: ModelFunction) -> ca.Function:
    """CasADi function ``(p, delta, n) -> (A_dis, B_dis)`` of (2.28) and (3.47).

    Parameters
    ----------
    mf : ModelFunction
        The model's matrices (:mod:`hybrid_opt.models.bridge`); must have ``A_i``, ``A_a``,
        ``S_ai``, ``S_ia``.

    Returns
    -------
    casadi.Function
        SX function; ``B_dis`` is ``0 x 1`` where the model has no ``B_ai``.
    """
    need = ("A_i", "A_a", "S_ai", "S_ia")
    if not all(mf.has(k) for k in need):
        raise HybridOptError(f"{mf.model_id} has no one-period map (it is an LTI model)")
    p = ca.SX.sym("p", mf.fun.size1_in(0))
    delta = ca.SX.sym("delta")
    n = ca.SX.sym("n")
    M = mf.call(p)
    Ea = expm(M["A_a"] * (n * delta))
    Ei = expm(M["A_i"] * ((1 - n) * delta))
    A_dis = M["S_ia"] @ Ea @ M["S_ai"] @ Ei  # (2.28)
    B_dis = M["S_ia"] @ Ea @ M["B_ai"] if mf.has("B_ai") else ca.SX(0, 1)  # (3.47)
    name = "period_" + mf.model_id.replace("-", "_")
    return ca.Function(name, [p, delta, n], [A_dis, B_dis], ["p", "delta", "n"],
                       ["A_dis", "B_dis"])


def spectral_radius_of(A: np.ndarray) -> float:
    """Largest eigenvalue modulus of a square matrix (Theorem 2: stable iff < 1).

    Examples
    --------
    >>> spectral_radius_of([[0.5, 1.0], [0.0, -0.8]])
    0.8
    """
    return float(np.abs(np.linalg.eigvals(np.asarray(A, dtype=float))).max())


@dataclass(frozen=True)
class DES:
    """Discrete equivalent system of a one-period map (2.31)-(2.32).

    Attributes
    ----------
    eig_A_dis : numpy.ndarray
        Eigenvalues of ``A_dis`` (complex).
    eig_A_eq : numpy.ndarray
        ``(ln|lambda| + i arg lambda) / delta`` (2.32), complex; ``nan`` where
        ``lambda = 0`` (no logarithm).
    A_eq : numpy.ndarray or None
        ``logm(A_dis) / delta`` (2.31), real; None where it is undefined.
    reason : str or None
        Why ``A_eq`` is None (singular ``A_dis``, or a principal logarithm that is not real).
    """

    eig_A_dis: np.ndarray
    eig_A_eq: np.ndarray
    A_eq: np.ndarray | None
    reason: str | None


def discrete_equivalent(A_dis: np.ndarray, delta: float) -> DES:
    """The DES ``A_eq = logm(A_dis) / delta`` (2.31) and its eigenvalues (2.32).

    Parameters
    ----------
    A_dis : numpy.ndarray
        One-period map (2.28).
    delta : float
        Period in s (> 0).

    Returns
    -------
    DES
        ``A_eq`` is None, with a plain reason, where ``A_dis`` is singular or has a
        negative real eigenvalue (its principal logarithm is then not real).  No exception
        is raised for these cases.
    """
    validate_inputs(delta=delta)
    A = np.asarray(A_dis, dtype=float)
    lam = np.linalg.eigvals(A)
    mod = np.abs(lam)
    scale = max(float(np.abs(A).max()), np.finfo(float).tiny)
    with np.errstate(divide="ignore", invalid="ignore"):
        eig_eq = np.where(mod > 0, (np.log(mod) + 1j * np.angle(lam)) / delta, np.nan + 0j)
    tiny = 64 * np.finfo(float).eps * scale
    if np.any(mod <= tiny):
        return DES(lam, eig_eq, None,
                   "A_dis is singular (an eigenvalue is 0 to working precision): no logarithm")
    neg = (lam.real < 0) & (np.abs(lam.imag) <= 1e-12 * mod)
    if np.any(neg):
        v = float(lam[neg][0].real)
        return DES(lam, eig_eq, None,
                   f"A_dis has the negative real eigenvalue {v:.6g}: its principal "
                   "logarithm is not real")
    L = scipy.linalg.logm(A)
    L = np.asarray(L)
    if np.iscomplexobj(L):
        if np.abs(L.imag).max() > 1e-8 * max(np.abs(L.real).max(), 1.0):
            return DES(lam, eig_eq, None, "the principal logarithm of A_dis is not real")
        L = L.real
    if not np.all(np.isfinite(L)):
        return DES(lam, eig_eq, None, "logm(A_dis) did not converge")
    return DES(lam, eig_eq, L / delta, None)


def closed_form_rho2(a, b, c, d):
    """Spectral radius of ``[[a, b], [c, d]]`` from trace and determinant (CasADi or numpy).

    ``disc = ((a - d)/2)^2 + b c``; real eigenvalues: ``|a + d|/2 + sqrt(disc)``,
    complex ones: ``sqrt(((a + d)/2)^2 - disc)`` (a sum of non-negative terms, so no
    cancellation).
    """
    h = 0.5 * (a + d)
    g = 0.5 * (a - d)
    disc = g * g + b * c
    if isinstance(disc, ca.SX | ca.MX | ca.DM):
        return ca.if_else(disc >= 0, ca.fabs(h) + ca.sqrt(ca.fmax(disc, 0)),
                          ca.sqrt(h * h - ca.fmin(disc, 0)))
    return np.where(disc >= 0, np.abs(h) + np.sqrt(np.maximum(disc, 0)),
                    np.sqrt(h * h - np.minimum(disc, 0)))


def hurwitz_rho(A: np.ndarray, delta: float) -> tuple[float, float]:
    """(max Re eig(A), rho(expm(A delta)) = exp(delta max Re eig A)) for the LTI model (3.23)."""
    x = float(np.linalg.eigvals(np.asarray(A, dtype=float)).real.max())
    return x, math.exp(min(delta * x, 700.0))
