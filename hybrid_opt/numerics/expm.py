"""Differentiable matrix exponential built from plain CasADi operations.

``casadi.expm`` needs the SLICOT plugin, which the pip wheel does not ship, so
this module provides a scaling-and-squaring exponential made only of matrix
products, absolute values, comparisons and ``if_else``.  It therefore works on
``SX`` and ``MX`` symbols as well as on ``DM``/numpy data, can be
differentiated to any order and can be code-generated.

Algorithm
---------
* Approximant: the diagonal [13/13] Padé approximant (Higham 2005) for
  matrices up to 6 x 6, whose denominator is inverted with
  ``casadi.inv_minor`` (exact cofactor formula; symbolic QR via
  ``casadi.solve`` on ``SX`` loses about six digits), and the degree-18
  Taylor polynomial, which needs products only, for larger matrices.
* Scaling: the number of squarings ``s`` is chosen from
  ``eta = max(||A^6||_1^(1/6), ||A^8||_1^(1/8))`` as in Al-Mohy & Higham
  (2009), not from ``||A||_1``; for strongly non-normal matrices (entries
  ``1e6`` next to ``1``) the norm-based choice overscales and loses three to
  four digits.  (For Taylor-18, whose backward-error series is not odd, the
  same theory gives ``eta = max(||A^4||_1^(1/4), ||A^5||_1^(1/5))``.)
* Differentiability: ``s`` is data dependent, so the graph always contains
  ``max_squarings`` candidate squarings.  Squaring ``k`` is applied when
  ``eta > theta * 2**(k - 1)``, a comparison done as ``||A^p||_1 >
  (theta * 2**(k - 1))**p`` so that no root, logarithm or division of a norm
  appears: at ``A = 0`` (for instance ``A * t`` with ``t = 0``) all flags are
  false, the result is the identity and every derivative is finite.  The
  flags are piecewise constant, so derivatives are those of the selected
  branch, i.e. of the exact scaling-and-squaring formula.

References
----------
N. J. Higham, "The scaling and squaring method for the matrix exponential
revisited", SIAM J. Matrix Anal. Appl. 26(4), 1179-1193, 2005.

A. H. Al-Mohy and N. J. Higham, "A new scaling and squaring algorithm for the
matrix exponential", SIAM J. Matrix Anal. Appl. 31(3), 970-989, 2009.

P. Bader, S. Blanes and F. Casas, "Computing the matrix exponential with an
optimized Taylor polynomial approximation", Mathematics 7(12), 1174, 2019
(value of ``theta_18``).
"""

from __future__ import annotations

import functools
import math
from typing import Any, Literal

import casadi as ca
import numpy as np

__all__ = ["expm", "expm_function", "MAX_PADE_SIZE"]

#: Largest matrix size for which the Padé denominator is inverted by cofactors.
MAX_PADE_SIZE = 6

# Coefficients b_0 .. b_13 of the [13/13] Padé numerator (Higham 2005); the denominator has
# the same coefficients with alternating signs.  They are divided by b_0 below, so that
# the approximant at B = 0 is inv_minor(I) @ I = I exactly.
_PADE13_INT = (
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
)
_PADE13 = tuple(c / _PADE13_INT[0] for c in _PADE13_INT)
# Backward-error thresholds for double precision (unit roundoff 2**-53).
_THETA13 = 5.371920351148152  # Higham 2005
_THETA18 = 1.090863719290036  # Taylor degree 18, Bader, Blanes & Casas 2019

Method = Literal["auto", "pade13", "taylor18"]


def _norm1(M: Any) -> Any:
    """Induced 1-norm (largest absolute column sum) as a CasADi expression."""
    return ca.mmax(ca.sum1(ca.fabs(M)))


def _squaring_flags(norms: dict[int, Any], theta: float, max_squarings: int) -> list[Any]:
    """Flags ``eta > theta * 2**(k-1)``, k = 1..max_squarings, ``eta = max_p ||A^p||^(1/p)``.

    The number of true flags is ``s = max(0, ceil(log2(eta / theta)))`` capped at
    ``max_squarings``; the test is done on ``||A^p||`` against ``(theta 2^(k-1))^p`` so
    that nothing singular at ``A = 0`` enters the graph.
    """
    flags = []
    for k in range(1, max_squarings + 1):
        x = theta * 2.0 ** (k - 1)
        tests = [nrm > x**p for p, nrm in norms.items()]
        flag = tests[0]
        for test in tests[1:]:
            flag = ca.logic_or(flag, test)
        flags.append(flag)
    return flags


def _scale_factor(flags: list[Any]) -> Any:
    """``2**-s`` where ``s`` is the number of true flags (exact in floating point)."""
    scale = 1.0
    for flag in flags:
        scale = ca.if_else(flag, 0.5 * scale, scale)
    return scale


def _pade13(A: Any, max_squarings: int) -> tuple[Any, list[Any]]:
    """Scaled [13/13] Padé approximant and the squaring flags (Higham 2005, Alg. 2.3)."""
    n = A.shape[0]
    b = _PADE13
    eye = ca.DM.eye(n)
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    A8 = A4 @ A4
    # The Padé backward-error function is odd with terms from x**27, so the relative bound
    # holds with eta = max(d6, d8) (Al-Mohy & Higham 2009, Sec. 4 and Alg. 6.1).
    flags = _squaring_flags({6: _norm1(A6), 8: _norm1(A8)}, _THETA13, max_squarings)
    c = _scale_factor(flags)
    # Powers of B = c * A, with c a power of two: the scaling is exact.
    B, B2, B4, B6 = c * A, c**2 * A2, c**4 * A4, c**6 * A6
    U = B @ (
        B6 @ (b[13] * B6 + b[11] * B4 + b[9] * B2) + b[7] * B6 + b[5] * B4 + b[3] * B2 + b[1] * eye
    )
    V = B6 @ (b[12] * B6 + b[10] * B4 + b[8] * B2) + b[6] * B6 + b[4] * B4 + b[2] * B2 + b[0] * eye
    return ca.inv_minor(V - U) @ (V + U), flags


def _taylor18(A: Any, max_squarings: int) -> tuple[Any, list[Any]]:
    """Scaled degree-18 Taylor polynomial (Paterson-Stockmeyer) and the squaring flags."""
    n = A.shape[0]
    eye = ca.DM.eye(n)
    A2 = A @ A
    A3 = A2 @ A
    A4 = A2 @ A2
    # The Taylor backward-error series starts at x**19 and is not odd, so Al-Mohy & Higham's
    # bound with ||A^k|| <= max(d_p, d_p+1)**k for k >= p(p-1) needs p <= 4: use (d4, d5).
    flags = _squaring_flags({4: _norm1(A4), 5: _norm1(A4 @ A)}, _THETA18, max_squarings)
    c = _scale_factor(flags)
    B, B2, B3, B4 = c * A, c**2 * A2, c**3 * A3, c**4 * A4
    powers = (eye, B, B2, B3)
    inv_fact = [1.0 / math.factorial(k) for k in range(19)]

    def chunk(j: int) -> Any:
        return sum(
            (inv_fact[4 * j + i] * powers[i] for i in range(4) if 4 * j + i <= 18),
            ca.DM.zeros(n, n),
        )

    T = chunk(4)
    for j in (3, 2, 1, 0):
        T = chunk(j) + B4 @ T
    return T, flags


def _expm_expr(A: Any, max_squarings: int, method: Method) -> Any:
    """Scaling and squaring on a symbolic square matrix ``A`` (SX or MX)."""
    n = A.shape[0]
    if method not in ("auto", "pade13", "taylor18"):
        raise ValueError(f"unknown method {method!r}")
    if n == 1:
        return ca.exp(A)
    if method == "auto":
        method = "pade13" if n <= MAX_PADE_SIZE else "taylor18"
    if method == "pade13":
        if n > MAX_PADE_SIZE:
            raise ValueError(f"pade13 is limited to n <= {MAX_PADE_SIZE} (got n = {n})")
        X, flags = _pade13(A, max_squarings)
    else:
        X, flags = _taylor18(A, max_squarings)
    for flag in flags:
        X = ca.if_else(flag, X @ X, X)
    return X


def _check(n: int, max_squarings: int) -> None:
    if not 0 <= max_squarings <= 100:
        raise ValueError(f"max_squarings must be in [0, 100], got {max_squarings}")
    if n < 0:
        raise ValueError(f"matrix size must be non-negative, got {n}")


@functools.lru_cache(maxsize=64)
def _cached_function(n: int, kind: str, max_squarings: int, method: Method) -> ca.Function:
    if kind == "SX":
        A = ca.SX.sym("A", n, n)
        out = _expm_expr(A, max_squarings, method) if n else ca.SX(0, 0)
    elif kind == "MX":
        A = ca.MX.sym("A", n, n)
        out = _cached_function(n, "SX", max_squarings, method)(A)
    else:
        raise ValueError(f"kind must be 'SX' or 'MX', got {kind!r}")
    return ca.Function(f"expm{n}", [A], [out], ["A"], ["expA"])


def expm_function(
    n: int, kind: str = "SX", *, max_squarings: int = 40, method: Method = "auto"
) -> ca.Function:
    """CasADi function ``expm{n}`` mapping an ``n x n`` matrix ``A`` to ``exp(A)``.

    Handy for code generation (see :func:`hybrid_opt.runtime.codegen.compiled`) and for
    ``Function.map``.

    Parameters
    ----------
    n : int
        Matrix size.
    kind : {"SX", "MX"}
        Symbol type of the function.  The ``MX`` function wraps a call to the
        ``SX`` one.
    max_squarings : int, optional
        Number of candidate squarings in the graph (see :func:`expm`).
    method : {"auto", "pade13", "taylor18"}, optional
        Approximant; ``"auto"`` picks Padé-13 for ``n <= 6`` and Taylor-18 above.

    Returns
    -------
    casadi.Function
        Function with input ``A`` (``n x n``) and output ``expA`` (``n x n``).
        Functions are cached and shared; do not mutate them.

    References
    ----------
    Higham (2005); Al-Mohy & Higham (2009); see the module docstring.
    """
    _check(n, max_squarings)
    return _cached_function(int(n), kind, int(max_squarings), method)


def expm(A: Any, *, max_squarings: int = 40, method: Method = "auto") -> Any:
    """Differentiable matrix exponential by scaling and squaring.

    The approximant is the [13/13] Padé approximant (Higham 2005) for ``n <= 6``
    and the degree-18 Taylor polynomial above; the number of squarings is chosen
    from ``eta = max(||A^6||_1^(1/6), ||A^8||_1^(1/8))`` (Al-Mohy & Higham
    2009) and expressed with ``max_squarings`` candidate squarings selected by
    ``casadi.if_else``, so the result is differentiable in ``A`` everywhere,
    including ``A = 0``.

    Parameters
    ----------
    A : casadi.SX, casadi.MX, casadi.DM or array_like
        Square matrix.
    max_squarings : int, optional
        Fixed maximum number of squarings, i.e. ``exp(A)`` is accurate for
        ``eta <= theta * 2**max_squarings`` (``theta = 5.37`` for Padé-13,
        ``1.09`` for Taylor-18); the default 40 covers ``||A|| ~ 1e12``.
    method : {"auto", "pade13", "taylor18"}, optional
        Approximant to use; ``"pade13"`` is limited to ``n <= 6``.

    Returns
    -------
    casadi.SX, casadi.MX, casadi.DM or numpy.ndarray
        ``exp(A)``, of the same CasADi type as ``A``; numpy (or other
        array-like) input gives a ``numpy.ndarray`` of floats.

    References
    ----------
    N. J. Higham, SIAM J. Matrix Anal. Appl. 26(4), 2005.
    A. H. Al-Mohy and N. J. Higham, SIAM J. Matrix Anal. Appl. 31(3), 2009.

    Examples
    --------
    >>> import casadi as ca
    >>> t = ca.SX.sym("t")
    >>> E = expm(ca.vertcat(ca.horzcat(0, 1), ca.horzcat(-1, 0)) * t)
    >>> f = ca.Function("f", [t], [E[0, 1], ca.jacobian(E[0, 1], t)])
    >>> [round(float(v), 12) for v in f(0.0)]
    [0.0, 1.0]
    """
    M = A if isinstance(A, ca.SX | ca.MX | ca.DM) else np.asarray(A, dtype=float)
    if len(M.shape) != 2 or M.shape[0] != M.shape[1]:
        raise ValueError(f"expm expects a square matrix, got shape {M.shape}")
    n = M.shape[0]
    _check(n, max_squarings)
    if isinstance(A, ca.SX):
        return _expm_expr(A, max_squarings, method) if n else ca.SX(0, 0)
    fun = expm_function(n, "SX", max_squarings=max_squarings, method=method)
    if isinstance(A, ca.MX | ca.DM):
        return fun(A)
    return np.array(fun(ca.DM(M)), dtype=float).reshape(n, n)
