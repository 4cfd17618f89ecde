"""Batched one-period maps and spectral radii of a matrix-route model over (n, k_e) grids.

For a :class:`hybrid_opt.models.ndof.resolve.KeFamily` (matrices affine in the stiffness scale
``s``, ``k_e = s E``) the one-period map (2.28), (3.46)

    A_dis = S_ia expm(A_a n delta) S_ai expm(A_i (1 - n) delta)

is evaluated with numpy on stacks (no derivative is needed), at a cost of a few ``m^3``
products per point:

* **Rank reduction.** ``S_ai`` has nonzero columns only for the states kept at the switch
  (the plant states, ``c``); the nonzero eigenvalues of ``A_dis`` are those of the
  ``|c| x |c|`` matrix ``expm(A_i (1 - n) delta)[c, :] S_ia expm(A_a n delta) S_ai[:, c]``
  (``eig(XY) = eig(YX)`` up to zeros), so rho needs an eigenvalue problem of half the size
  for the rigid models (``2N`` instead of ``4N``).
* **Batched exponentials.** :func:`expm_stack`, Pade-13 scaling and squaring with numpy
  stacked products (``scipy.linalg.expm`` spends most of its time per matrix outside
  BLAS for these sizes).
* **Uniform n grids.** With ``n_j = n_0 + j dn``, ``expm(A_a n_j delta) S_ai[:, c] =
  expm(A_a dn delta) (expm(A_a n_{j-1} delta) S_ai[:, c])`` and the impedance factor is
  built from the top of the grid down, ``expm(A_i (1 - n_j) delta)[c, :] =
  expm(A_i (1 - n_{j+1}) delta)[c, :] expm(A_i dn delta)``: two exponentials per k_e and
  one thin product per point, all products of contracting-or-bounded maps (no inverse
  exponential).  Other grids and single points take stacked exponentials.

The functions accept ``k_e`` as the scale ``s`` (``k_e = s E``); they do not validate
ranges (the callers in :mod:`hybrid_opt.analysis.stability` do).
"""

from __future__ import annotations

import numpy as np

from hybrid_opt.models.ndof.resolve import KeFamily
from hybrid_opt.numerics.rho_kernel import spectral_radius

__all__ = ["expm_stack", "kept_columns", "a_dis", "rho_points", "rho_grid", "rho_reduced",
           "uniform_step", "CHUNK"]

#: k_e values per stack (bounds memory: CHUNK x m x m floats per matrix)
CHUNK = 64


def kept_columns(fam: KeFamily) -> np.ndarray:
    """Columns of ``S_ai`` that are not identically zero (the states kept at the switch)."""
    s = np.abs(fam.base["S_ai"]) + np.abs(fam.slope["S_ai"])
    return np.flatnonzero(s.max(axis=0) > 0)


def _selection_rows(S: np.ndarray) -> np.ndarray | None:
    """Column index per row where ``S`` is a 0/1 selection (one 1 per row), else None."""
    if not (np.all((S == 0) | (S == 1)) and np.all(S.sum(axis=1) == 1)):
        return None
    return np.argmax(S, axis=1)


# [13/13] Pade coefficients and threshold (Higham 2005), as in hybrid_opt.numerics.expm
_B13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
        129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0,
        40840800.0, 960960.0, 16380.0, 182.0, 1.0)
_THETA13 = 5.371920351148152


def expm_stack(A: np.ndarray) -> np.ndarray:
    """``expm`` of every matrix of a stack ``(..., m, m)``: scaling and squaring with the
    [13/13] Pade approximant, batched matrix products only (numpy ``matmul``/``solve``).

    The number of squarings of each matrix is chosen from ``eta = max(||A^6||_1^(1/6),
    ||A^8||_1^(1/8))`` (Al-Mohy & Higham 2009), not from ``||A||_1``, which overscales
    strongly non-normal matrices (``K_p = 1e6`` next to 1) and loses digits; every matrix
    of the stack gets its own count.  ``scipy.linalg.expm`` (the reference in the tests)
    computes the same approximant with more bookkeeping per matrix.
    """
    A = np.asarray(A, dtype=float)
    shape = A.shape
    m = shape[-1]
    A = A.reshape((-1, m, m))
    eye = np.eye(m)
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    A8 = A4 @ A4

    def norm1(X):
        return np.abs(X).sum(axis=1).max(axis=1)

    with np.errstate(divide="ignore"):
        eta = np.maximum(norm1(A6) ** (1 / 6), norm1(A8) ** (1 / 8))
        s = np.where(eta > _THETA13, np.ceil(np.log2(eta / _THETA13)), 0.0)
    s = np.clip(s, 0, 1000).astype(int)
    c = (2.0 ** -s)[:, None, None]
    A, A2, A4, A6 = A * c, A2 * c**2, A4 * c**4, A6 * c**6
    b = _B13
    U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2)
             + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * eye)
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 \
        + b[0] * eye
    X = np.linalg.solve(V - U, V + U)
    for k in range(int(s.max(initial=0))):
        sq = X @ X
        X = np.where((s > k)[:, None, None], sq, X)
    return X.reshape(shape)


def _expm(A: np.ndarray) -> np.ndarray:
    return expm_stack(A)


def rho_reduced(M: np.ndarray) -> np.ndarray:
    """Spectral radius of each matrix of a stack ``(..., r, r)``."""
    return spectral_radius(M)  # compiled guarded QR kernel, numpy fallback


def a_dis(fam: KeFamily, delta: float, n: float, s: float) -> tuple[np.ndarray,
                                                                   np.ndarray | None]:
    """``(A_dis, B_dis)`` at one point (2.28), (3.47); ``B_dis`` None without ``B_ai``.

    Parameters
    ----------
    fam : KeFamily
        The model's matrices affine in the stiffness scale.
    delta, n : float
        Period (s) and admittance fraction.
    s : float
        Stiffness scale (``k_e = s E``).
    """
    m = fam.at(s)
    Ea = _expm(m["A_a"] * (n * delta))
    Ei = _expm(m["A_i"] * ((1.0 - n) * delta))
    A = m["S_ia"] @ Ea @ m["S_ai"] @ Ei
    B = m["S_ia"] @ Ea @ m["B_ai"] if "B_ai" in m else None
    return A, B


def rho_points(fam: KeFamily, delta: float, n: np.ndarray, s: np.ndarray) -> np.ndarray:
    """rho(A_dis) at points ``(n_m, s_m)`` (broadcast), by stacked exponentials.

    Parameters
    ----------
    fam : KeFamily
        The model's matrices affine in the stiffness scale.
    delta : float
        Period (s).
    n, s : numpy.ndarray
        Admittance fractions and stiffness scales, broadcast against each other.
    """
    n, s = np.broadcast_arrays(np.asarray(n, dtype=float).ravel(),
                               np.asarray(s, dtype=float).ravel())
    c = kept_columns(fam)
    out = np.empty(n.size)
    for a in range(0, n.size, CHUNK):
        b = min(a + CHUNK, n.size)
        nn, ss = n[a:b, None, None], s[a:b]
        Ea = _expm(fam.stack("A_a", ss) * (nn * delta))
        Ei = _expm(fam.stack("A_i", ss)[:, :, :] * ((1.0 - nn) * delta))
        T = fam.stack("S_ia", ss) @ Ea @ fam.stack("S_ai", ss)[:, :, c]
        out[a:b] = rho_reduced(Ei[:, c, :] @ T)
    return out


def uniform_step(n: np.ndarray) -> tuple[float, float] | None:
    """``(n_0, dn)`` when the 1-D grid ``n`` (3 or more values) is uniform and increasing,
    else None: the grids on which the period maps are stepped (module docstring)."""
    if n.size < 3:
        return None
    d = np.diff(n)
    dn = (n[-1] - n[0]) / (n.size - 1)
    if dn <= 0 or not np.allclose(d, dn, rtol=1e-9, atol=1e-14):
        return None
    return float(n[0]), float(dn)


def rho_grid(fam: KeFamily, delta: float, n: np.ndarray, s: np.ndarray) -> np.ndarray:
    """rho(A_dis) on the grid ``n x s``, shape ``(len n, len s)`` (uniform-n fast path).

    Parameters
    ----------
    fam : KeFamily
        The model's matrices affine in the stiffness scale.
    delta : float
        Period (s).
    n, s : numpy.ndarray
        The grid's admittance fractions and stiffness scales.
    """
    n = np.asarray(n, dtype=float).ravel()
    s = np.asarray(s, dtype=float).ravel()
    uni = uniform_step(n)
    if uni is None:
        nn, ss = np.meshgrid(n, s, indexing="ij")
        return rho_points(fam, delta, nn.ravel(), ss.ravel()).reshape(n.size, s.size)
    n0, dn = uni
    J = n.size
    c = kept_columns(fam)
    rows = None if np.any(fam.slope["S_ia"]) else _selection_rows(fam.base["S_ia"])
    out = np.empty((J, s.size))
    for a in range(0, s.size, CHUNK):
        b = min(a + CHUNK, s.size)
        ss = s[a:b]
        Aa, Ai = fam.stack("A_a", ss), fam.stack("A_i", ss)
        S_ai = fam.stack("S_ai", ss)[:, :, c]
        step_a = _expm(Aa * (dn * delta))
        step_i = _expm(Ai * (dn * delta))
        V = _expm(Aa * (n0 * delta)) @ S_ai  # expm(A_a n_j delta) S_ai[:, c]
        U = _expm(Ai * ((1.0 - n[-1]) * delta))[:, c, :]  # expm(A_i (1 - n_j) delta)[c, :]
        Vs = np.empty((J,) + V.shape)
        Us = np.empty((J,) + U.shape)
        for j in range(J):
            Vs[j] = V
            V = step_a @ V
        for j in range(J - 1, -1, -1):
            Us[j] = U
            U = U @ step_i
        if rows is not None:  # S_ia keeps states: a gather, not a product
            W = Vs if rows.size == Vs.shape[2] and np.all(rows == np.arange(rows.size)) \
                else Vs[:, :, rows, :]
        else:
            W = fam.stack("S_ia", ss)[None] @ Vs
        out[:, a:b] = rho_reduced(Us @ W)
    return out
